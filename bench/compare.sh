#!/usr/bin/env bash
# dzctl against SciPy's solve_ivp (LSODA, Radau) on the two paper cases, equal work: the same
# closed loop, tolerances, segments and output grid. Builds the release binary, times
# `dzctl bench` with rows on the output grid (`--sink metrics`, against SciPy with t_eval) and
# without any (`--sink discard`, the solve alone, against SciPy without t_eval), writes dzctl's
# trajectory with `dzctl run`, runs
# bench/scipy_reference.py on the same scenario files, and prints the tables of
# docs/PERFORMANCE.md.
#
# Usage: bash bench/compare.sh            (from anywhere; creates bench/.venv when missing)
# Env:   REPEATS (dzctl timed runs, default 20), PY_REPEATS (SciPy solves, default 7, >= 5),
#        OUT (result folder, default target/bench-compare), CASES (default "paper-case1 paper-case2")
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
repeats="${REPEATS:-20}"
py_repeats="${PY_REPEATS:-7}"
out="${OUT:-target/bench-compare}"
cases="${CASES:-paper-case1 paper-case2}"

[ -x bench/.venv/bin/python ] || bash bench/setup.sh
py=bench/.venv/bin/python
cargo build --release -p dzctl --quiet
dz=target/release/dzctl
mkdir -p "$out"
for c in $cases; do
    sc="scenarios/$c.toml"
    echo "== $c" >&2
    "$dz" bench "$sc" --repeats "$repeats" --json --sink metrics >"$out/$c.dzctl-metrics.json"
    "$dz" bench "$sc" --repeats "$repeats" --json --sink discard >"$out/$c.dzctl-solve.json"
    "$dz" run "$sc" --out "$out/$c" >/dev/null
    "$py" bench/scipy_reference.py "$sc" --dzctl-csv "$out/$c/timeseries.csv" \
        --repeats "$py_repeats" --reference --match-accuracy --json "$out/$c.scipy.json"
done
"$py" bench/table.py "$out" $cases
