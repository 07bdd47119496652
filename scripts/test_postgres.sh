#!/usr/bin/env bash
# A throwaway PostgreSQL 15 cluster for the tests (CTest fixture "postgres", tests/CMakeLists.txt):
#   test_postgres.sh start DIR   initdb into DIR/data (trust auth, fsync off: nothing in it is
#                                kept) and start it on the Unix socket DIR/socket, port 5432,
#                                listening on no TCP address; prints the conninfo
#   test_postgres.sh stop DIR    stop it (immediate) and remove DIR
# As root the server runs as the `postgres` user (it refuses root); DIR is created for it.
set -euo pipefail
action="${1:?usage: test_postgres.sh start|stop DIR}"
dir="${2:?usage: test_postgres.sh start|stop DIR}"
bin="$(ls -d /usr/lib/postgresql/15/bin 2>/dev/null || dirname "$(command -v pg_ctl)")"
run() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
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
    run "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
      -o "-p 5432 -k $dir/socket -c listen_addresses= -c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=200" \
      start >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
    echo "host=$dir/socket port=5432 user=postgres dbname=postgres"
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
