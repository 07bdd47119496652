#!/usr/bin/env bash
# Installs the Debian 12 packages mocapdb builds with (TOOLCHAIN.md). Needs root or sudo.
# --blender also installs Debian's blender 3.4 (about 300 MB with its dependencies), which the
# tests run headless to make binary FBX fixtures and to open exported files (issue 19;
# tests/testing/blender.h); scripts/test.sh passes it.
set -euo pipefail
packages=(
  build-essential cmake ccache sqlite3
  libsqlite3-dev libeigen3-dev libflann-dev liblz4-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libtbb-dev libxxhash-dev
  pkg-config libcpp-httplib-dev libcairo2-dev libfontconfig-dev
  libssl-dev openssl
  libassimp-dev assimp-utils
  libpq-dev postgresql-15 postgresql-server-dev-15
  python3-dev python3-venv python3-setuptools python3-numpy python3-pytest pybind11-dev
  python3-pybind11 python3-pandas
)
optional_test_packages=(blender)
if [ "${1:-}" = "--blender" ]; then packages+=("${optional_test_packages[@]}"); fi
# The front end is bundled with npm at build time (web/CMakeLists.txt); Debian's nodejs is 18.
command -v npm >/dev/null || packages+=(nodejs npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
