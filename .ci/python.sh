#!/usr/bin/env bash
# Python bindings (crates/dzctl-py): build and install the wheel in a fresh venv, run the pytest
# suite (CLI agreement, errors, controller, sweeps, Dask LocalCluster), check the README's
# one-liner, and execute the notebook headless. Called by .ci/run after the release build of
# the CLI (target/release/dzctl).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
TARGET=${CARGO_TARGET_DIR:-$ROOT/target}
export DZCTL_BIN=${DZCTL_BIN:-$TARGET/release/dzctl}
VENV=$TARGET/py-venv
start=$SECONDS

echo "== python: fresh venv in $VENV"
test -x "$DZCTL_BIN" || { echo "missing $DZCTL_BIN: build the CLI first (cargo build --release -p dzctl)"; exit 1; }
rm -rf "$VENV"
python3 -m venv "$VENV"
PY=$VENV/bin/python
"$PY" -m pip install -q --upgrade pip
"$PY" -m pip install -q -r crates/dzctl-py/requirements-ci.txt

echo "== python: pip install ./crates/dzctl-py (maturin, abi3 wheel)"
"$PY" -m pip install ./crates/dzctl-py

echo "== python: the README's one-liner prints the CLI's last x1"
got=$("$PY" -c "import dzctl; r = dzctl.run('scenarios/paper-case2.toml'); print(r.timeseries['x1'][-1])")
"$DZCTL_BIN" run scenarios/paper-case2.toml --out "$TARGET/py-oneliner" >/dev/null
want=$("$PY" -c "import csv,sys; rows=list(csv.reader(open(sys.argv[1]))); print(float(rows[-1][rows[0].index('x1')]))" "$TARGET/py-oneliner/timeseries.csv")
echo "   dzctl.run: $got   CLI timeseries.csv: $want"
test "$got" = "$want"

echo "== python: pytest (bit-for-bit agreement with the CLI, errors, controller, sweeps, Dask LocalCluster)"
junit=$TARGET/py-junit.xml
# pytest's exit code 5 (no tests collected) fails this script like any other failure; the
# count below also fails it when fewer tests ran than the suite holds.
"$PY" -m pytest crates/dzctl-py/tests -q -p no:cacheprovider --junitxml="$junit"
"$PY" - "$junit" <<'PYEOF'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
suite = root if root.tag == "testsuite" else root.find("testsuite")
n, fail, err, skip = (int(suite.get(k, 0)) for k in ("tests", "failures", "errors", "skipped"))
print(f"   pytest: {n - fail - err - skip} passed, {fail + err} failed, {skip} skipped")
if n < 40 or fail or err:
    sys.exit(f"expected at least 40 tests and no failure, got {n} tests, {fail + err} failed")
PYEOF

echo "== python: notebook examples/python/paper.py executed headless (jupytext + nbclient)"
MPLBACKEND=Agg "$PY" - "$TARGET/paper-executed.ipynb" <<'PYEOF'
import sys
import jupytext, nbformat
from nbclient import NotebookClient
nb = jupytext.read("examples/python/paper.py")
twin = nbformat.read("examples/python/paper.ipynb", as_version=4)
src = lambda n: [(c.cell_type, c.source) for c in n.cells]
assert src(nb) == src(twin), "examples/python/paper.ipynb is out of date: jupytext --to ipynb examples/python/paper.py"
NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": "."}}).execute()
nbformat.write(nb, sys.argv[1])
print(f"   executed {sum(c.cell_type == 'code' for c in nb.cells)} code cells -> {sys.argv[1]}")
PYEOF

echo "== python: done in $((SECONDS - start)) s"
