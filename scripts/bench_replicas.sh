#!/usr/bin/env bash
# Read replicas, measured (README "Beyond one machine", docs/scale.md): a durable primary and a
# hot standby streaming from it (scripts/test_postgres.sh start-replicas, fsync on with
# MOCAPDB_PG_DURABLE=1) on 127.0.0.1, stopped at the end whatever happened. In one run:
# - import rate of the Bandai clips through the multi-host URI against the primary's own URI
#   (two databases of the same primary);
# - replay lag: one clip imported on the primary until the standby shows it (10 times);
# - `mocapdb query --id I -k 10` for I = 1..Q on the primary's URI and through the multi-host
#   URI listing the standby first (reads on the standby): wall time per command, median and
#   p95, and each server's CPU per query; the CPU also with the primary listed first (user + system time of the server's processes, from its postmaster's children
#   in /proc, so it includes only the work the server did: the rerank runs in mocapdb).
# Usage: scripts/bench_replicas.sh BUILD_DIR [QUERIES=20]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:?usage: bench_replicas.sh BUILD_DIR [QUERIES]}"
queries="${2:-20}"
mocapdb="$build/cli/mocapdb"
data="$root/../shared/data/bandai-namco-1/data"
dir="/tmp/mocapdb-pg-bench-replicas-$$"
trap 'bash "$root/scripts/test_postgres.sh" stop-replicas "$dir"' EXIT
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
port1="$(free_port)"
port2="$(free_port)"
both="$(MOCAPDB_PG_DURABLE=1 bash "$root/scripts/test_postgres.sh" start-replicas "$dir" "$port1" "$port2")"
primary="postgresql://postgres@127.0.0.1:$port1/postgres"
standby="postgresql://postgres@127.0.0.1:$port2/postgres"
direct="postgresql://postgres@127.0.0.1:$port1/direct"
psql -XAtq "$primary" -c "CREATE DATABASE direct"
now_ms() { echo $(($(date +%s%N) / 1000000)); }
# CPU seconds (user + system, with reaped children) of the server whose data folder is $1.
server_cpu() {
  local pid
  pid="$(head -1 "$1/postmaster.pid")"
  awk '{ printf "%.2f\n", ($14 + $15 + $16 + $17) / 100 }' "/proc/$pid/stat"
}
mapfile -t files < <(ls "$data"/*.bvh | sort)
last=$((${#files[@]} - 11))

t0="$(now_ms)"
"$mocapdb" import "$both" "${files[@]:0:$last}" -q -j 2
t1="$(now_ms)"
"$mocapdb" import "$direct" "${files[@]:0:$last}" -q -j 2
t2="$(now_ms)"
echo "import of $last clips: multi-host URI $((t1 - t0)) ms ($(awk -v n="$last" -v t=$((t1 - t0)) 'BEGIN{printf "%.0f", n*1000/t}') motions/s), primary's URI $((t2 - t1)) ms ($(awk -v n="$last" -v t=$((t2 - t1)) 'BEGIN{printf "%.0f", n*1000/t}') motions/s)"

# pg_stat_replication.replay_lag: from the primary's WAL flush of a commit to the standby's
# report that it replayed it (PostgreSQL's own measure; kept for a while after the last write).
lags=()
for i in $(seq 0 9); do
  "$mocapdb" import "$both" "${files[$((last + i))]}" -q 2>/dev/null
  lags+=("$(psql -XAtq "$primary" -c "SELECT round(extract(epoch FROM replay_lag) * 1000, 1) FROM pg_stat_replication")")
done
echo "replay lag of the standby after each of 10 one-clip imports (ms): ${lags[*]}"

# No autovacuum worker during the measured queries (its ANALYZE of the new rows would count as
# the servers' CPU): analysed once here, then off.
psql -XAtq "$primary" -c "VACUUM ANALYZE" -c "ALTER SYSTEM SET autovacuum = off" \
  -c "SELECT pg_reload_conf()" >/dev/null
psql -XAtq "$direct" -c "VACUUM ANALYZE" >/dev/null
# The standby first: libpq tries the hosts in order, and prefer-standby connects to (then
# leaves) every primary it meets before a standby.
reversed="postgresql://postgres@127.0.0.1:$port2,127.0.0.1:$port1/postgres"

stats() {  # median and p95 of the numbers on stdin
  sort -n | awk '{ v[NR] = $1 } END { m = v[int((NR + 1) / 2)]; p = v[int(NR * 0.95 + 0.999)];
    printf "median %d ms, p95 %d ms", m, p }'
}
# Wall time per command, the two locations interleaved (the machine's noise shared).
"$mocapdb" query "$primary" --id 1 -k 10 >/dev/null  # warm both servers' caches
"$mocapdb" query "$reversed" --id 1 -k 10 >/dev/null
for i in $(seq 1 "$queries"); do
  for where in primary reversed; do
    location="$primary"
    if [ "$where" = reversed ]; then location="$reversed"; fi
    t0="$(now_ms)"
    "$mocapdb" query "$location" --id "$i" -k 10 --json >/dev/null
    t1="$(now_ms)"
    echo $((t1 - t0)) >>"$dir/times.$where"
  done
done
# Server CPU per query: each server's own, over `queries` queries of one location at a time.
cpu_per_query() {  # $1: location; prints the primary's and the standby's CPU ms per query
  sleep 0.5
  local p0 s0 p1 s1
  p0="$(server_cpu "$dir/data")"
  s0="$(server_cpu "$dir/standby")"
  for i in $(seq 1 "$queries"); do "$mocapdb" query "$1" --id "$i" -k 10 --json >/dev/null; done
  sleep 0.5
  p1="$(server_cpu "$dir/data")"
  s1="$(server_cpu "$dir/standby")"
  awk -v p0="$p0" -v p1="$p1" -v s0="$s0" -v s1="$s1" -v q="$queries" \
    'BEGIN { printf "server CPU per query: primary %.1f ms, standby %.1f ms", (p1-p0)*1000/q, (s1-s0)*1000/q }'
}
echo "query -k 10, $queries queries, primary's URI:        $(stats <"$dir/times.primary"); $(cpu_per_query "$primary")"
echo "query -k 10, $queries queries, multi-host, standby first: $(stats <"$dir/times.reversed"); $(cpu_per_query "$reversed")"
echo "query -k 10, $queries queries, multi-host, primary first: $(cpu_per_query "$both")"
