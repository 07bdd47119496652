#!/usr/bin/env bash
# Configures and builds mocapdb. Usage: scripts/build.sh [BUILD_DIR] [extra cmake -D flags...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
shift || true
cmake -S "$root" -B "$build" "$@"
cmake --build "$build" -j2
