#!/usr/bin/env bash
# A sharded archive on 1, 2 and 3 shards of this machine (docs/scale.md "Shards"): the 174 Bandai
# clips imported through a shard list, then QUERIES queries (stored motions, A-LTK, -k 10, the
# default candidates, and again with --exact), interleaved over the shard counts' rounds.
# Reports per shard count: import rate, query wall time (median, p95), each shard's CPU per
# query (the shard's postmaster's reaped children: its backends), candidates each shard
# reranked, and the bytes moved between the client and the shards per query. Then rebalancing:
# the clips imported on 2 shards, a third appended, `mocapdb rebalance` timed (motions moved a
# second, against that import's motions a second in the same run).
# Usage: scripts/bench_shards.sh BUILD_DIR [QUERIES]   (e.g. build-rel 20)
# Needs root or the postgres user (as scripts/test_postgres.sh) and the extension installed
# (cmake --build BUILD_DIR --target install_postgres_extension).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:?usage: bench_shards.sh BUILD_DIR [QUERIES]}"
queries="${2:-20}"
mocapdb="$build/cli/mocapdb"
data="${MOCAPDB_SHARED_DATA:-$root/../shared/data}/bandai-namco-1/data"
work="$(mktemp -d /tmp/mocapdb-bench-shards.XXXXXX)"
chmod 755 "$work"  # the servers run as postgres
base_port="${MOCAPDB_BENCH_PORT:-25431}"
cleanup() {
  for n in 1 2 3 r; do bash "$root/scripts/test_postgres.sh" stop-shards "$work/s$n" || true; done
  rm -rf "$work"
}
trap cleanup EXIT

cpu_of() {  # the CPU seconds of a cluster's backends so far (postmaster's cutime + cstime)
  local pid
  pid="$(head -1 "$1/postmaster.pid")"
  awk -v hz="$(getconf CLK_TCK)" '{print ($16 + $17) / hz}' "/proc/$pid/stat"
}

for n in 1 2 3; do
  ports=""
  for i in $(seq 0 $((n - 1))); do ports="$ports $((base_port + 10 * n + i))"; done
  # shellcheck disable=SC2086
  bash "$root/scripts/test_postgres.sh" start-shards "$work/s$n" $ports >"$work/list$n.shards"
  start=$(date +%s.%N)
  "$mocapdb" import "$work/list$n.shards" "$data" --labels '{dataset}_{content}_{style}_{take}' \
    -q >/dev/null
  end=$(date +%s.%N)
  echo "$n $(echo "$end - $start" | bc)" >>"$work/import"
  while read -r uri; do
    psql -XAtq "$uri" -c "CREATE EXTENSION IF NOT EXISTS mocapdb" >/dev/null
  done < <(grep -v '^#' "$work/list$n.shards")
done

# The query motions: every other motion of shard 0 of each list (ids are per shard).
for n in 1 2 3; do
  uri="$(grep -v '^#' "$work/list$n.shards" | head -1)"
  psql -XAtq "$uri" -c "SELECT id FROM mocapdb.motions ORDER BY id" | awk 'NR % 2 == 1' |
    head -"$queries" >"$work/ids$n"
done
for mode in default exact; do
  flag=""
  if [ "$mode" = exact ]; then flag="--exact"; fi
  for n in 1 2 3; do
    for i in $(seq 0 $((n - 1))); do cpu_of "$work/s$n/shard$i" >"$work/cpu$n.$i.$mode.start"; done
  done
  for q in $(seq 1 "$queries"); do
    for n in 1 2 3; do
      id="$(sed -n "${q}p" "$work/ids$n")"
      [ -n "$id" ] || continue
      s=$(date +%s%N)
      # shellcheck disable=SC2086
      "$mocapdb" query "$work/list$n.shards" --id "$id" --shard 0 -k 10 $flag --json \
        >"$work/q$n.$mode.$q.json"
      e=$(date +%s%N)
      echo "$(((e - s) / 1000))" >>"$work/wall$n.$mode"
    done
  done
  for n in 1 2 3; do
    for i in $(seq 0 $((n - 1))); do cpu_of "$work/s$n/shard$i" >"$work/cpu$n.$i.$mode.end"; done
  done
done

python3 - "$work" "$queries" <<'EOF'
import glob, json, statistics, sys
work, queries = sys.argv[1], int(sys.argv[2])
imports = dict(line.split() for line in open(f"{work}/import"))
print(f"174 Bandai clips; {queries} queries of stored motions, A-LTK, -k 10; "
      "load average " + open('/proc/loadavg').read().split()[0])
print()
print("| shards | mode | import, motions/s | query wall median / p95 (ms) | CPU per query, each shard "
      "(ms) | candidates each shard reranked (mean) | bytes sent / received per query |")
print("|---|---|---|---|---|---|---|")
for mode in ("default", "exact"):
    for n in (1, 2, 3):
        walls = sorted(int(x) / 1000 for x in open(f"{work}/wall{n}.{mode}"))
        p95 = walls[min(len(walls) - 1, int(round(0.95 * (len(walls) - 1))))]
        cpus = []
        for i in range(n):
            a = float(open(f"{work}/cpu{n}.{i}.{mode}.start").read())
            b = float(open(f"{work}/cpu{n}.{i}.{mode}.end").read())
            cpus.append(f"{1000 * (b - a) / len(walls):.0f}")
        scored = [[] for _ in range(n)]
        sent = received = 0
        files = glob.glob(f"{work}/q{n}.{mode}.*.json")
        for f in files:
            d = json.load(open(f))
            for i, s in enumerate(d["shards"]):
                scored[i].append(s["scored"])
                sent += s["bytes_sent"]
                received += s["bytes_received"]
        cands = " / ".join(f"{statistics.mean(c):.0f}" for c in scored)
        rate = 174 / float(imports[str(n)])
        print(f"| {n} | {mode} | {rate:.0f} | {statistics.median(walls):.0f} / {p95:.0f} | "
              f"{' / '.join(cpus)} | {cands} | {sent / len(files):.0f} / "
              f"{received / len(files):.0f} |")
EOF

# Rebalancing: 174 clips on 2 shards, a third appended.
bash "$root/scripts/test_postgres.sh" start-shards "$work/sr" $((base_port + 40)) \
  $((base_port + 41)) $((base_port + 42)) >"$work/listr3.shards"
head -2 "$work/listr3.shards" >"$work/listr2.shards"
start=$(date +%s.%N)
"$mocapdb" import "$work/listr2.shards" "$data" --labels '{dataset}_{content}_{style}_{take}' \
  -q >/dev/null
end=$(date +%s.%N)
import_s="$(echo "$end - $start" | bc)"
"$mocapdb" rebalance "$work/listr3.shards" --json >"$work/rebalance.json"
python3 - "$work/rebalance.json" "$import_s" <<'EOF2'
import json, sys
r, import_s = json.load(open(sys.argv[1])), float(sys.argv[2])
moved_rate = r["moved"] / r["seconds"]
print()
print(f"rebalance 2 -> 3 shards: moved {r['moved']}, kept {r['kept']} in {r['seconds']:.2f} s: "
      f"{moved_rate:.0f} motions/s moved; the import onto 2 shards: {174 / import_s:.0f} "
      f"motions/s (ratio {moved_rate / (174 / import_s):.2f})")
EOF2
