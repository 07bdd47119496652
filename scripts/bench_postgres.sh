#!/usr/bin/env bash
# Runs bench/search/backends_bench (SQLite against PostgreSQL in one run) on a throwaway
# PostgreSQL 15 cluster of its own, durable as in production (fsync and synchronous_commit on,
# unlike the tests' cluster), stopped at the end whatever happened.
# Usage: scripts/bench_postgres.sh BUILD_DIR [backends_bench flags, e.g. --motions=10000]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:?usage: bench_postgres.sh BUILD_DIR [flags]}"
shift
dir="/tmp/mocapdb-pg-bench-$$"
trap 'bash "$root/scripts/test_postgres.sh" stop "$dir"' EXIT
MOCAPDB_PG_DURABLE=1 bash "$root/scripts/test_postgres.sh" start "$dir" >/dev/null
admin="postgresql:///postgres?host=$dir/socket&port=5432&user=postgres"
psql -q "$admin" -c "CREATE DATABASE bench_one" -c "CREATE DATABASE bench_two"
"$build/bench/backends_bench" --postgres="$admin" "$@"
