#!/usr/bin/env bash
# Installs the mocapdb Python package on Debian 12 (issue 20): the Debian packages
# (scripts/install-deps.sh; it uses sudo when not root), a virtual environment that sees them
# (--system-site-packages; PyPI is not needed), and the package built from this checkout into it
# (python/setup.py drives the CMake build in build-python/).
# Usage: scripts/install_python.sh [VENV]   (default <checkout>/.venv)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${1:-$root/.venv}"
bash "$root/scripts/install-deps.sh"
[ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --no-build-isolation --no-index "$root/python"
echo "install_python: done; try: $venv/bin/python -c 'import mocapdb; help(mocapdb)'"
