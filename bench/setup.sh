#!/usr/bin/env bash
# Creates bench/.venv with the pinned numpy and SciPy used by bench/scipy_reference.py.
# Usage: bash bench/setup.sh   (idempotent; PYTHON=python3.12 to pick another interpreter)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
py="${PYTHON:-python3}"
"$py" -c 'import sys; assert sys.version_info >= (3, 11), "Python >= 3.11 is needed (tomllib)"'
if [ ! -x "$here/.venv/bin/python" ]; then
    "$py" -m venv "$here/.venv"
fi
"$here/.venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r "$here/requirements.txt"
"$here/.venv/bin/python" -c 'import numpy, scipy, sys; print(f"bench/.venv: Python {sys.version.split()[0]}, numpy {numpy.__version__}, scipy {scipy.__version__}")'
