#!/usr/bin/env python3
"""Prints the criterion results under target/criterion as a Markdown table: for each benchmark
its median estimate (and the 95 % confidence interval of that median) and the slope estimate
that criterion's `time:` line shows.

Usage: python3 bench/criterion_summary.py [TARGET_DIR/criterion]
"""

import json
import pathlib
import sys


def fmt(ns: float) -> str:
    if ns < 1e3:
        return f"{ns:.1f} ns"
    if ns < 1e6:
        return f"{ns / 1e3:.1f} µs"
    return f"{ns / 1e6:.3f} ms"


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
    files = sorted(root.glob("*/*/new/estimates.json"))
    if not files:
        raise SystemExit(f"no criterion results under {root}")
    print("| benchmark | median | 95 % CI of the median | slope (criterion's `time:`) |")
    print("|---|---:|---:|---:|")
    for f in files:
        est = json.loads(f.read_text())
        m = est["median"]
        ci = m["confidence_interval"]
        slope = est.get("slope") or est["mean"]
        name = f"{f.parent.parent.parent.name}/{f.parent.parent.name}"
        print(
            f"| {name} | {fmt(m['point_estimate'])} "
            f"| {fmt(ci['lower_bound'])} – {fmt(ci['upper_bound'])} "
            f"| {fmt(slope['point_estimate'])} |"
        )


if __name__ == "__main__":
    main()
