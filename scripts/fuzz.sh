#!/usr/bin/env bash
# scripts/fuzz.sh [SECONDS] [TARGET...]: builds the libFuzzer targets of fuzz/ with clang
# (AddressSanitizer, UndefinedBehaviorSanitizer, leak detection) and runs each for SECONDS
# (default 60). TARGETs default to all of bvh_reader importers labels motion_filter
# prepared_codec bvh_import c3d_import trc_import (the last three: the whole import path,
# fuzz/import_path.h).
# Seeds: fuzz/corpus/<target> (small hand-written files) and, made here at run time in the build
# folder (never in the repository), small inputs derived from ../shared/data: the Bandai Namco
# hierarchies with their first frames and the CMU sample for bvh_reader, the Bandai sidecar
# annotations for labels, the TRC samples and the C3D samples under 64 KB for importers (each
# with its reader's selector byte first). New inputs the fuzzer finds go to the build folder's work corpus.
# Exits non-zero when any target crashes, leaks, times out (-timeout, 10 s an input) or runs out
# of memory (-rss_limit_mb 2048); the reproducer is in BUILD/fuzz-artifacts/<target>/ and the
# log in BUILD/fuzz-logs/<target>.log.
# Environment: MOCAPDB_FUZZ_BUILD (default build-fuzz), MOCAPDB_SHARED_DATA (default ../shared/data),
# JOBS (build parallelism, default 2).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_PER_TARGET="${1:-60}"
shift || true
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=(bvh_reader importers labels motion_filter prepared_codec bvh_import c3d_import trc_import)
fi
BUILD="${MOCAPDB_FUZZ_BUILD:-$ROOT/build-fuzz}"
DATA="${MOCAPDB_SHARED_DATA:-$ROOT/../shared/data}"
JOBS="${JOBS:-2}"

# clang with libFuzzer's runtime (Debian 12: clang-14 and libclang-rt-14-dev).
if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a \
    >/dev/null 2>&1; then
  echo "fuzz.sh: installing clang and libFuzzer (clang, libclang-rt-14-dev)"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq clang libclang-rt-14-dev
fi

cmake -S "$ROOT" -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
  -DMOCAPDB_SANITIZE=ON -DMOCAPDB_FUZZ=ON -DMOCAPDB_BUILD_BENCH=OFF \
  "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link -O1 -g" >/dev/null
build_targets=()
for t in "${TARGETS[@]}"; do build_targets+=("${t}_fuzz"); done
cmake --build "$BUILD" -j"$JOBS" --target "${build_targets[@]}"

# Seeds derived from the shared data, rebuilt on every run.
SEEDS="$BUILD/fuzz-seeds"
rm -rf "$SEEDS"
mkdir -p "$SEEDS/bvh_reader" "$SEEDS/importers" "$SEEDS/labels" "$SEEDS/motion_filter" \
  "$SEEDS/prepared_codec" "$SEEDS/bvh_import" "$SEEDS/c3d_import" "$SEEDS/trc_import"
if [ -d "$DATA/bandai-namco-1/data" ]; then
  n=0
  for f in "$DATA"/bandai-namco-1/data/*.bvh; do
    # The hierarchy and the first 4 frames, with the frame count fixed to match.
    awk 'BEGIN { left = -1 }
         /^Frames:/ { print "Frames: 4"; next }
         /^Frame Time:/ { print; left = 4; next }
         left == -1 { print; next }
         left > 0 { print; left-- }' "$f" >"$SEEDS/bvh_reader/$(basename "$f")"
    n=$((n + 1))
    if [ "$n" -ge 8 ]; then break; fi
  done
  for j in "$DATA"/bandai-namco-1/data/*.json; do
    stem="$(basename "$j" .json)"
    { printf '{dataset}_{content}_{style}_{take}\n%s\n' "$stem"; cat "$j"; } \
      >"$SEEDS/labels/$stem.txt"
  done
fi
if [ -f "$DATA/samples/bvh/131_01.bvh" ]; then
  awk 'BEGIN { left = -1 }
       /^Frames:/ { print "Frames: 3"; next }
       /^Frame Time:/ { print; left = 3; next }
       left == -1 { print; next }
       left > 0 { print; left-- }' "$DATA/samples/bvh/131_01.bvh" >"$SEEDS/bvh_reader/cmu_131_01.bvh"
fi

if [ -d "$DATA/samples/c3d" ]; then
  # fuzz/importers_fuzz.cc: the first byte picks the reader (0 TRC, 1 C3D).
  while IFS= read -r f; do
    { printf '\000'; cat "$f"; } >"$SEEDS/importers/trc_$(basename "$f")"
  done < <(find "$DATA/samples/c3d" -name '*.trc' -size -64k)
  while IFS= read -r f; do
    { printf '\001'; cat "$f"; } >"$SEEDS/importers/c3d_$(basename "$f")"
    cp "$f" "$SEEDS/c3d_import/$(basename "$f")"
  done < <(find "$DATA/samples/c3d" -name '*.c3d' -size -64k)
  while IFS= read -r f; do
    cp "$f" "$SEEDS/trc_import/$(basename "$f")"
  done < <(find "$DATA/samples/c3d" -name '*.trc')
fi
# The whole-path BVH target starts from the shortened Bandai clips of bvh_reader.
cp "$SEEDS"/bvh_reader/* "$SEEDS/bvh_import/" 2>/dev/null || true

status=0
summary=""
for t in "${TARGETS[@]}"; do
  work="$BUILD/fuzz-corpus/$t"
  artifacts="$BUILD/fuzz-artifacts/$t"
  logs="$BUILD/fuzz-logs"
  mkdir -p "$work" "$artifacts" "$logs"
  echo "fuzz.sh: $t for ${SECONDS_PER_TARGET} s"
  set +e
  ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1" \
    UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    "$BUILD/fuzz/${t}_fuzz" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts/" \
    "$work" "$ROOT/fuzz/corpus/$t" "$SEEDS/$t" >"$logs/$t.log" 2>&1
  rc=$?
  set -e
  runs="$(grep -o "Done [0-9]* runs" "$logs/$t.log" | grep -o "[0-9]*" | tail -1 || true)"
  if [ "$rc" -ne 0 ]; then
    status=1
    summary+="$t: FAILED (exit $rc), see $logs/$t.log and $artifacts/"$'\n'
    grep -m 5 -E 'ERROR|SUMMARY|timeout|out-of-memory|leak' "$logs/$t.log" || true
  else
    summary+="$t: ok, ${runs:-?} runs in ${SECONDS_PER_TARGET} s, corpus $(ls "$work" | wc -l) files"$'\n'
  fi
done
printf '%s' "$summary"
exit "$status"
