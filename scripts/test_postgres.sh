#!/usr/bin/env bash
# A throwaway PostgreSQL 15 cluster for the tests (CTest fixture "postgres", tests/CMakeLists.txt):
#   test_postgres.sh start DIR   initdb into DIR/data (trust auth, fsync off: nothing in it is
#                                kept) and start it on the Unix socket DIR/socket, port 5432,
#                                listening on no TCP address; prints the conninfo
#   test_postgres.sh crash DIR
#                                stop it as a power cut would (immediate: no checkpoint, the
#                                next start replays the WAL) and start it again on the same data
#   test_postgres.sh stop DIR    stop it (immediate) and remove DIR
# Replicas (tests/cli/postgres_replicas_test.cc), on 127.0.0.1 (TCP) and DIR/socket:
#   test_postgres.sh start-replicas DIR PORT1 PORT2
#                                a primary (DIR/data, PORT1) and a hot standby made from it by
#                                pg_basebackup -R (DIR/standby, PORT2) streaming from it; waits
#                                until the standby streams; prints the multi-host URI
#   test_postgres.sh stop-primary DIR
#                                stop the primary as a crash would (immediate)
#   test_postgres.sh promote DIR promote the standby to a primary (waits until it is one)
#   test_postgres.sh stop-replicas DIR
#                                stop both (immediate) and remove DIR
# Shards (tests/cli/postgres_shards_test.cc), on 127.0.0.1 (TCP) and DIR/socket:
#   test_postgres.sh start-shards DIR PORT...
#                                one cluster per port (DIR/shardN, N = 0, 1, ...); prints the
#                                shard list (one URI a line, as NAME.shards holds it)
#   test_postgres.sh stop-shard DIR N
#                                stop shard N (immediate), keeping its data
#   test_postgres.sh stop-shards DIR
#                                stop every shard (immediate) and remove DIR
# As root the server runs as the `postgres` user (it refuses root); DIR is created for it.
set -euo pipefail
action="${1:?usage: test_postgres.sh start|stop DIR}"
dir="${2:?usage: test_postgres.sh start|stop DIR}"
bin="$(ls -d /usr/lib/postgresql/15/bin 2>/dev/null || dirname "$(command -v pg_ctl)")"
run() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}
# Stops (immediately) each cluster data folder given that has a running server.
stop_clusters() {
  local data
  for data in "$@"; do
    if [ -f "$data/postmaster.pid" ]; then
      run "$bin/pg_ctl" -D "$data" -m immediate stop >/dev/null 2>&1 || true
    fi
  done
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
    stop_clusters "$dir/data"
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
  start-replicas)
    port1="${3:?usage: test_postgres.sh start-replicas DIR PORT1 PORT2}"
    port2="${4:?usage: test_postgres.sh start-replicas DIR PORT1 PORT2}"
    stop_clusters "$dir/data" "$dir/standby"
    rm -rf "$dir"
    mkdir -p "$dir/socket"
    if [ "$(id -u)" -eq 0 ]; then chown -R postgres: "$dir"; fi
    run "$bin/initdb" -D "$dir/data" -A trust -U postgres --no-sync -E UTF8 --locale=C.UTF-8 \
      >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    # initdb's pg_hba.conf trusts replication connections from 127.0.0.1; wal_level is replica.
    # As start: fsync off unless MOCAPDB_PG_DURABLE=1 (benchmarks).
    replica_settings="-c listen_addresses=127.0.0.1 -k $dir/socket -c max_connections=100 \
      -c wal_keep_size=256MB"
    if [ "${MOCAPDB_PG_DURABLE:-0}" != 1 ]; then
      replica_settings="$replica_settings -c fsync=off -c synchronous_commit=off \
        -c full_page_writes=off"
    fi
    run "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
      -o "-p $port1 $replica_settings" start >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
    run "$bin/pg_basebackup" -h 127.0.0.1 -p "$port1" -U postgres -D "$dir/standby" -R \
      -X stream --checkpoint=fast --no-sync >"$dir/basebackup.log" 2>&1 ||
      { cat "$dir/basebackup.log" >&2; exit 1; }
    run "$bin/pg_ctl" -D "$dir/standby" -l "$dir/standby.log" -w -t 60 \
      -o "-p $port2 $replica_settings" start >/dev/null || { cat "$dir/standby.log" >&2; exit 1; }
    for _ in $(seq 1 100); do
      streaming="$(psql -XAtq "host=127.0.0.1 port=$port1 user=postgres dbname=postgres" \
        -c "SELECT count(*) FROM pg_stat_replication WHERE state = 'streaming'" 2>/dev/null || true)"
      if [ "$streaming" = 1 ]; then break; fi
      sleep 0.1
    done
    if [ "$streaming" != 1 ]; then
      echo "test_postgres.sh: the standby on port $port2 does not stream" >&2
      cat "$dir/standby.log" >&2
      exit 1
    fi
    echo "postgresql://postgres@127.0.0.1:$port1,127.0.0.1:$port2/postgres"
    ;;
  stop-primary)
    run "$bin/pg_ctl" -D "$dir/data" -m immediate stop >/dev/null
    ;;
  promote)
    run "$bin/pg_ctl" -D "$dir/standby" -w -t 60 promote >/dev/null
    ;;
  stop-replicas)
    stop_clusters "$dir/data" "$dir/standby"
    rm -rf "$dir"
    ;;
  start-shards)
    shift 2
    [ "$#" -ge 1 ] || { echo "usage: test_postgres.sh start-shards DIR PORT..." >&2; exit 2; }
    stop_clusters "$dir"/shard*
    rm -rf "$dir"
    mkdir -p "$dir/socket"
    if [ "$(id -u)" -eq 0 ]; then chown -R postgres: "$dir"; fi
    shard_settings="-c listen_addresses=127.0.0.1 -k $dir/socket -c max_connections=50"
    if [ "${MOCAPDB_PG_DURABLE:-0}" != 1 ]; then
      shard_settings="$shard_settings -c fsync=off -c synchronous_commit=off \
        -c full_page_writes=off"
    fi
    # One initdb, copied for the other shards (a cluster's files name no port).
    run "$bin/initdb" -D "$dir/template" -A trust -U postgres --no-sync -E UTF8 \
      --locale=C.UTF-8 >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    n=0
    for port in "$@"; do
      run cp -a "$dir/template" "$dir/shard$n"
      run "$bin/pg_ctl" -D "$dir/shard$n" -l "$dir/shard$n.log" -w -t 60 \
        -o "-p $port $shard_settings" start >/dev/null || { cat "$dir/shard$n.log" >&2; exit 1; }
      n=$((n + 1))
    done
    for port in "$@"; do echo "postgresql://postgres@127.0.0.1:$port/postgres"; done
    ;;
  stop-shard)
    n="${3:?usage: test_postgres.sh stop-shard DIR N}"
    run "$bin/pg_ctl" -D "$dir/shard$n" -m immediate stop >/dev/null
    ;;
  stop-shards)
    stop_clusters "$dir"/shard*
    rm -rf "$dir"
    ;;
  *)
    echo "test_postgres.sh: unknown action $action" >&2
    exit 2
    ;;
esac
