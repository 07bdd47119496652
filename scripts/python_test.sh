#!/usr/bin/env bash
# Builds the Python package (python/, issue 20) and runs its pytest suite; run by scripts/test.sh.
# Usage: scripts/python_test.sh [BUILD_DIR]   (default <checkout>/build-python)
#
# A Release build of its own, not the sanitizer build: a module built with -fsanitize cannot be
# loaded into a plain python3 without LD_PRELOAD of libasan, and ASan's quarantine would make the
# suite's memory check (RSS over 10,000 queries) meaningless. Only what the suite needs is built:
# the extension module and the `mocapdb` executable whose JSON it is compared with, from the
# same objects. The package is then installed the way the README says (pip into a venv with the
# system site packages, no index, no build isolation) and tested against Debian's /usr/bin/python3.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(realpath -m "${1:-$root/build-python}")"  # absolute: pip runs the build from python/
python=/usr/bin/python3
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DMOCAPDB_BUILD_PYTHON=ON \
  -DMOCAPDB_BUILD_TESTS=OFF -DMOCAPDB_BUILD_BENCH=OFF -DMOCAPDB_BUILD_WEB=OFF -DMOCAPDB_WERROR=ON \
  -DPython_EXECUTABLE="$python" >/dev/null
cmake --build "$build" -j2 --target mocapdb_python mocapdb
[ -x "$build/venv/bin/python" ] || "$python" -m venv --system-site-packages "$build/venv"
MOCAPDB_BUILD_DIR="$build" "$build/venv/bin/pip" install -q --no-build-isolation --no-index \
  --force-reinstall --no-deps "$root/python"
data="$(sed -n 's/^MOCAPDB_SHARED_DATA:PATH=//p' "$build/CMakeCache.txt")"
# From the checkout's root, so that the installed package (not python/mocapdb/ of the source
# tree, which lacks the compiled module) is imported.
cd "$root"
MOCAPDB_CLI="$build/cli/mocapdb" MOCAPDB_SHARED_DATA="$data" \
  "$build/venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
