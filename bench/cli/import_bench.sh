#!/usr/bin/env bash
# The CLI's real import rate (issue 23): `mocapdb import` of the 174 Bandai Namco clips copied
# ten times under new names (1,740 BVH files: read, hashed, parsed, prepared, stored, index
# updated), in MB/s of BVH and motions/s of wall time, with the process's CPU seconds, next to
# the parser alone (bench/importers/bvh_bench, BM_ParseAndForwardKinematics: the same clips
# parsed in memory, one thread) in the same run. The copies are written before the clock starts
# (untimed) to a temporary folder, removed at the end with the archive.
# Usage: bench/cli/import_bench.sh [BUILD_DIR] [COPIES] [JOBS]
#   BUILD_DIR  a Release build with cli/mocapdb and bench/bvh_bench (default build-rel)
#   COPIES     copies of the folder (default 10); JOBS  mocapdb import -j (default 2)
# Figures, never pass/fail; say how loaded the machine was when you publish one (uptime is
# printed).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$root/build-rel}"
copies="${2:-10}"
jobs="${3:-2}"
data="$root/../shared/data/bandai-namco-1/data"
mocapdb="$build/cli/mocapdb"
parser="$build/bench/bvh_bench"
for f in "$mocapdb" "$parser"; do
  if [ ! -x "$f" ]; then
    echo "import_bench.sh: $f not built (cmake --build $build --target mocapdb bvh_bench)" >&2
    exit 1
  fi
done
if [ ! -d "$data" ]; then
  echo "import_bench.sh: $data: no such folder (the shared Bandai Namco clips)" >&2
  exit 1
fi
work="$(mktemp -d /tmp/mocapdb-import-bench.XXXXXX)"
trap 'rm -rf "$work"' EXIT
mkdir "$work/in"
# Copy c ends in c extra newlines, so every copy has its own bytes and content hash (identical
# copies would be skipped as already stored, and the run would measure hashing, not importing);
# the motions parse the same.
for ((c = 0; c < copies; ++c)); do
  for f in "$data"/*.bvh; do
    { cat "$f"; for ((i = 0; i < c; ++i)); do echo; done; } > "$work/in/copy${c}_$(basename "$f")"
  done
done
files=$(find "$work/in" -name '*.bvh' | wc -l)
bytes=$(du -cb "$work/in"/*.bvh | tail -n 1 | cut -f1)
echo "load: $(uptime)"
echo "input: $files BVH files, $bytes bytes ($copies copies of $data)"
TIMEFORMAT='%R %U %S'
{ time "$mocapdb" import "$work/db.mocapdb" "$work/in" -j "$jobs" > "$work/import.log" 2>&1; } \
  2> "$work/time"
read -r wall user sys < "$work/time"
tail -n 1 "$work/import.log"
awk -v j="$jobs" -v b="$bytes" -v n="$files" -v w="$wall" -v u="$user" -v s="$sys" 'BEGIN {
  printf "mocapdb import -j %s: wall %.2f s, CPU %.2f s (user %.2f, sys %.2f): %.1f MB/s, %.0f motions/s\n",
         j, w, u + s, u, s, b / 1e6 / w, n / w }'
"$parser" --benchmark_filter='BM_ParseAndForwardKinematics' --benchmark_min_time=0.5 2>&1 |
  grep -E '^BM_'
echo "(parser alone: bytes_per_second is MB/s of BVH per core, CPU time)"
