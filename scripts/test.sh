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
cmake --build "$plain" -j2 --target mocapdb_postgres serve_load_bench
bash "$root/scripts/build.sh" "$build" -DCMAKE_BUILD_TYPE=Release -DMOCAPDB_SANITIZE=ON \
  -DMOCAPDB_WERROR=ON -DMOCAPDB_BUILD_BENCH=ON -DMOCAPDB_BUILD_PYTHON=OFF \
  -DMOCAPDB_POSTGRES_EXTENSION_FROM="$plain"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$build" -j2 --output-on-failure
# The scorers pick an AVX2+FMA kernel at run time where the CPU has one; run their tests once
# more on the portable path so that both are covered on every machine: the suites of the
# scorers, their kernels and the experiments (engine/evaluation.h). Each suite named must exist
# in engine_tests (a renamed suite would otherwise drop out of this run without a word).
portable_suites=(AltkTest AmssTest AmssBandTest AmssSketchTest AmssSubsequenceEstimateTest
  DtwTest DtwLowerBoundsTest DpTest LocalMatrixTest PartialTest BatchTest ScorerTest
  LeaveOneOutTest CompositeTest RepeatedCompositeTest)
portable_filter=""
for suite in "${portable_suites[@]}"; do
  listed="$("$build/tests/engine_tests" --gtest_list_tests --gtest_filter="$suite.*")"
  if ! grep -q '^  ' <<<"$listed"; then
    echo "scripts/test.sh: engine_tests has no test in suite $suite (portable-path rerun)" >&2
    exit 1
  fi
  portable_filter+="${portable_filter:+:}$suite.*"
done
MOCAPDB_SCORER_ISA=portable "$build/tests/engine_tests" --gtest_filter="$portable_filter" \
  --gtest_brief=1
# The browser view end to end: the demo archive served by this build's mocapdb, the page driven
# in Debian's headless Chromium (the script installs Chromium and playwright-core if missing).
bash "$root/scripts/web_test.sh" "$build/cli/mocapdb" "$build/web-screenshot.png"
