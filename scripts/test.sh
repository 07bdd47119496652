#!/usr/bin/env bash
# Installs the packages, builds everything with AddressSanitizer and UBSan, and runs every test
# (including the end-to-end runs on ../shared/data). This is what CI runs (.ci/run).
# The benchmarks are compiled here too (under the sanitizers and -Werror, so that none can rot
# unnoticed) but never run: ctest does not know them, and timings under sanitizers mean nothing;
# scripts/demo.sh builds them in Release to run them.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/scripts/install-deps.sh" --blender
bash "$root/scripts/check_layers.sh"
build="$root/build-test"
# Release (-O2 -DNDEBUG) without -g: debug info made the sanitizer build about a quarter slower
# to compile and link; sanitizer reports still name the functions (symbols are kept).
# ccache (when installed) hashes paths relative to the checkout, so clones at other paths share
# its cache.
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
# The plain (not sanitized) Release build: the Python package and the PostgreSQL extension run
# inside a plain python3 and a plain server, which cannot load sanitized code. The Python step
# builds the module and the CLI there and runs its suite; the extension is built from the same
# objects, and the tests install it from there (tests/CMakeLists.txt); the serve load run
# (serve_load_bench) runs there too.
plain="$root/build-python"
bash "$root/scripts/python_test.sh" "$plain"
# python_test.sh configures the tree without benchmarks; the load run needs its one bench.
cmake -S "$root" -B "$plain" -DMOCAPDB_BUILD_BENCH=ON >/dev/null
cmake --build "$plain" -j2 --target mocapdb_postgres serve_load_bench
bash "$root/scripts/build.sh" "$build" -DCMAKE_BUILD_TYPE=Release -DMOCAPDB_SANITIZE=ON \
  -DMOCAPDB_WERROR=ON -DMOCAPDB_BUILD_BENCH=ON -DMOCAPDB_BUILD_PYTHON=OFF \
  -DMOCAPDB_POSTGRES_EXTENSION_FROM="$plain"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$build" -j2 --output-on-failure
# The scorers pick the widest cost-kernel path the CPU has at run time (AVX-512, then AVX2+FMA;
# AVX-512 also runs the wavefront DP); ctest above ran that one. Run their tests once more on
# each other path this machine supports, so that every path is covered: the suites of the
# scorers, their kernels and the experiments (engine/evaluation.h). Each suite named must exist
# in engine_tests (a renamed suite would otherwise drop out of this run without a word);
# CostKernelsTest checks that the path asked for is the one in use.
isa_suites=(AltkTest AmssTest AmssBandTest AmssSketchTest AmssSubsequenceEstimateTest
  DtwTest DtwLowerBoundsTest DpTest LocalMatrixTest PartialTest BatchTest ScorerTest
  LeaveOneOutTest CompositeTest RepeatedCompositeTest CostKernelsTest)
isa_filter=""
for suite in "${isa_suites[@]}"; do
  listed="$("$build/tests/engine_tests" --gtest_list_tests --gtest_filter="$suite.*")"
  if ! grep -q '^  ' <<<"$listed"; then
    echo "scripts/test.sh: engine_tests has no test in suite $suite (ISA-path rerun)" >&2
    exit 1
  fi
  isa_filter+="${isa_filter:+:}$suite.*"
done
# ctest ran the widest path: AVX-512 where the CPU has F and VL (every such CPU also has
# AVX2+FMA, which then needs its own run), else AVX2+FMA or portable.
isa_paths=(portable)
if grep -qw avx512f /proc/cpuinfo && grep -qw avx512vl /proc/cpuinfo; then isa_paths+=(avx2); fi
for isa in "${isa_paths[@]}"; do
  MOCAPDB_SCORER_ISA=$isa "$build/tests/engine_tests" --gtest_filter="$isa_filter" \
    --gtest_brief=1
done
# The browser view end to end: the demo archive served by this build's mocapdb, the page driven
# in Debian's headless Chromium (the script installs Chromium and playwright-core if missing).
bash "$root/scripts/web_test.sh" "$build/cli/mocapdb" "$build/web-screenshot.png"
