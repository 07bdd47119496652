#!/usr/bin/env bash
# A throwaway PostgreSQL 15 cluster for the tests (CTest fixture "postgres", tests/CMakeLists.txt):
#   test_postgres.sh start DIR   initdb into DIR/data (trust auth, fsync off: nothing in it is
#                                kept) and start it on the Unix socket DIR/socket, port 5432,
#                                listening on no TCP address; prints the conninfo
#   test_postgres.sh crash DIR
#                                stop it as a power cut would (immediate: no checkpoint, the
#                                next start replays the WAL) and start it again on the same data
#   test_postgres.sh stop DIR    stop it (immediate) and remove DIR
# As root the server runs as the `postgres` user (it refuses root); DIR is created for it.
set -euo pipefail
action="${1:?usage: test_postgres.sh start|stop DIR}"
dir="${2:?usage: test_postgres.sh start|stop DIR}"
bin="$(ls -d /usr/lib/postgresql/15/bin 2>/dev/null || dirname "$(command -v pg_ctl)")"
run() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}
start_server() {
  # fsync off and no full-page writes: a test cluster keeps nothing worth the disk time (a crash
  # of the server process, which the tests make, still replays the WAL; only a power cut could
  # lose it). MOCAPDB_PG_DURABLE=1 keeps PostgreSQL's durable defaults (benchmarks).
  local settings="-c fsync=off -c synchronous_commit=off -c full_page_writes=off"
  if [ "${MOCAPDB_PG_DURABLE:-0}" = 1 ]; then settings=""; fi
  run "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
    -o "-p 5432 -k $dir/socket -c listen_addresses= -c max_connections=200 $settings" \
    start >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
}
case "$action" in
  start)
    if [ -f "$dir/data/postmaster.pid" ]; then
      run "$bin/pg_ctl" -D "$dir/data" -m immediate stop >/dev/null 2>&1 || true
    fi
    rm -rf "$dir"
    mkdir -p "$dir/socket"
    if [ "$(id -u)" -eq 0 ]; then chown -R postgres: "$dir"; fi
    run "$bin/initdb" -D "$dir/data" -A trust -U postgres --no-sync -E UTF8 --locale=C.UTF-8 \
      >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    start_server
    echo "host=$dir/socket port=5432 user=postgres dbname=postgres"
    ;;
  crash)
    run "$bin/pg_ctl" -D "$dir/data" -m immediate stop >/dev/null
    start_server
    ;;
  stop)
    if [ -d "$dir/data" ]; then
      run "$bin/pg_ctl" -D "$dir/data" -m immediate stop >/dev/null 2>&1 || true
    fi
    rm -rf "$dir"
    ;;
  *)
    echo "test_postgres.sh: unknown action $action" >&2
    exit 2
    ;;
esac
