#!/usr/bin/env python3
"""Compare columns of two CSV files row by row (matched on column t).

usage: compare_csv.py A.csv B.csv --cols x1,u --rtol 1e-12 [--shift N]

Every compared value must satisfy |a - b| <= rtol * max(|a|, |b|, floor), floor = 1e-300 by
default, i.e. a purely relative test (zero only matches zero). --floor sets an absolute floor
for values that cross zero. --shift N compares row k of A with row k+N of B (both trimmed).
Prints the largest deviation per column; exits 1 on failure.
"""
import argparse
import csv
import sys


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    return head, [[float(v) for v in r] for r in rows[1:] if r]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--cols", required=True)
    ap.add_argument("--rtol", type=float, default=1e-12)
    ap.add_argument("--floor", type=float, default=1e-300)
    ap.add_argument("--shift", type=int, default=0)
    args = ap.parse_args()
    ha, ra = read(args.a)
    hb, rb = read(args.b)
    rb = rb[args.shift:]
    n = min(len(ra), len(rb))
    if n == 0 or abs(len(ra) - len(rb)) > max(1, args.shift):
        print(f"FAIL: row counts differ: {len(ra)} vs {len(rb) + args.shift}")
        return 1
    ok = True
    ta, tb = ha.index("t"), hb.index("t")
    for k in range(n):
        if abs(ra[k][ta] - rb[k][tb]) > 1e-9 * max(1.0, abs(ra[k][ta])) and args.shift == 0:
            print(f"FAIL: row {k}: t = {ra[k][ta]} vs {rb[k][tb]}")
            return 1
    for col in args.cols.split(","):
        ia, ib = ha.index(col), hb.index(col)
        worst, at = 0.0, 0
        for k in range(n):
            a, b = ra[k][ia], rb[k][ib]
            rel = abs(a - b) / max(abs(a), abs(b), args.floor)
            if rel > worst:
                worst, at = rel, k
        good = worst <= args.rtol
        ok &= good
        print(f"  {col}: {n} rows, largest relative deviation {worst:.3e} "
              f"(row {at}, t = {ra[at][ta]}) {'<=' if good else '>'} {args.rtol:g}: "
              f"{'ok' if good else 'FAIL'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
