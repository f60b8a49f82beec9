#!/usr/bin/env python3
"""Prints the comparison tables of docs/PERFORMANCE.md from the files bench/compare.sh wrote.

Usage: python3 bench/table.py OUT_DIR CASE [CASE ...]
"""

import json
import sys


def ms(s):
    return f"{s * 1e3:.3f} ms" if s < 1.0 else f"{s:.3f} s"


def e(v):
    return f"{v:.1e}"


def main():
    out, cases = sys.argv[1], sys.argv[2:]
    rows, bare, acc, rhs = [], [], [], []
    for c in cases:
        dz = json.load(open(f"{out}/{c}.dzctl-metrics.json"))["results"][0]
        dzb = json.load(open(f"{out}/{c}.dzctl-solve.json"))["results"][0]
        sp = json.load(open(f"{out}/{c}.scipy.json"))
        ls, ra = sp["methods"]["LSODA"], sp["methods"]["Radau"]
        d, db = dz["median_s"], dzb["median_s"]
        rows.append(
            f"| {c} | {ms(d)} | {ms(ls['median_s'])} | {ms(ra['median_s'])} "
            f"| {ls['median_s'] / d:.0f}x | {ra['median_s'] / d:.0f}x "
            f"| {e(ls['vs_dzctl']['max_dx1'])} / {e(ra['vs_dzctl']['max_dx1'])} "
            f"| {e(ls['vs_dzctl']['max_du'])} / {e(ra['vs_dzctl']['max_du'])} |"
        )
        bare.append(
            f"| {c} | {ms(db)} | {ms(ls['bare_median_s'])} | {ms(ra['bare_median_s'])} "
            f"| {ls['bare_median_s'] / db:.0f}x | {ra['bare_median_s'] / db:.0f}x "
            f"| {dzb['steps']} / {dzb['rhs_evals']} | {ls['steps']} / {ls['nfev']} "
            f"| {ra['steps']} / {ra['nfev']} |"
        )
        rhs.append(f"{c}: {sp['rhs_call_s'] * 1e6:.2f} us")
        ref = sp.get("vs_tight_radau")
        if ref:
            m = sp.get("lsoda_matched", {})
            ch = m.get("chosen")
            matched = (
                f"rtol {ch['rtol']:.0e}: {ms(m['median_s'])} / {ms(m['bare_median_s'])}, "
                f"{m['median_s'] / d:.0f}x / {m['bare_median_s'] / db:.0f}x"
                if ch
                else "none"
            )
            acc.append(
                f"| {c} | {e(ref['dzctl']['max_dx1'])} | {e(ref['LSODA']['max_dx1'])} "
                f"| {e(ref['Radau']['max_dx1'])} | {e(ref['dzctl']['max_du'])} "
                f"| {e(ref['LSODA']['max_du'])} | {e(ref['Radau']['max_du'])} | {matched} |"
            )
    print(
        "Whole case, rows on the 0.001 min grid (dzctl: `dzctl bench --sink metrics`; SciPy: "
        "solve_ivp with t_eval on the same grid), median wall time per run\n"
    )
    print(
        "| case | dzctl | LSODA | Radau | LSODA/dzctl | Radau/dzctl "
        "| max abs dx1 vs dzctl (LSODA / Radau) | max abs du vs dzctl (LSODA / Radau) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    print("\n".join(rows))
    print("\nSolve alone (dzctl `--sink discard`: no rows; SciPy without t_eval)\n")
    print(
        "| case | dzctl | LSODA | Radau | LSODA/dzctl | Radau/dzctl "
        "| dzctl steps / rhs | LSODA steps / rhs | Radau steps / rhs |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    print("\n".join(bare))
    print(
        "\nOne call of the SciPy right-hand side (pure Python, closed loop + plant): "
        + ", ".join(rhs)
    )
    if acc:
        print(
            "\nDistance from a tight reference (Radau, rtol 1e-12, atol 1e-16) on the grid, and "
            "LSODA at matched accuracy (loosest scaled tolerances with max abs dx1 within dzctl's), "
            "timed with t_eval / without, and the ratios against dzctl with rows / the solve alone\n"
        )
        print(
            "| case | dzctl dx1 | LSODA dx1 | Radau dx1 | dzctl du | LSODA du | Radau du "
            "| LSODA at matched accuracy |"
        )
        print("|---|---:|---:|---:|---:|---:|---:|---|")
        print("\n".join(acc))


if __name__ == "__main__":
    main()
