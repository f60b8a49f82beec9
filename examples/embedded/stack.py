#!/usr/bin/env python3
"""Worst-case stack of a function in a Thumb-2 ELF, by static analysis of its disassembly.

usage: stack.py ELF FUNCTION [MCPU]   (MCPU for llvm-objdump --mcpu, default cortex-m4)

Each function's frame is read from its prologue (push/stmdb: 4 bytes a register; vpush: 8 bytes a
d-register, 4 an s-register; sub sp, #N); calls are the `bl`/`b.w`/`b` instructions whose target
is another function's start (tail calls add no frame of the caller below the callee, but are
counted as calls here, which can only over-estimate). The result is the deepest path through the
call graph from FUNCTION. Indirect calls (`blx rN`) are reported: there must be none for the bound
to hold. Recursion is reported as an error.
"""
import re
import subprocess
import sys

elf, root = sys.argv[1], sys.argv[2]
mcpu = sys.argv[3] if len(sys.argv) > 3 else "cortex-m4"
text = subprocess.run(["llvm-objdump", "-d", "--no-show-raw-insn", f"--mcpu={mcpu}", elf], check=True,
                      capture_output=True, text=True).stdout

funcs, order, cur = {}, [], None
head = re.compile(r"^([0-9a-f]+) <(.+)>:$")
for line in text.splitlines():
    m = head.match(line.strip())
    if m:
        cur = m.group(2)
        if cur.startswith("$"):
            continue
        funcs[cur] = {"addr": int(m.group(1), 16), "ins": []}
        order.append(cur)
        continue
    if cur in funcs and ":" in line:
        ins = line.split(":", 1)[1].strip()
        funcs[cur]["ins"].append(ins)


def regs(s):
    n = 0
    for part in s.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(b[1:]) - int(a[1:]) + 1
        elif part:
            n += 1
    return n


indirect = []
for name, f in funcs.items():
    frame, calls = 0, set()
    for ins in f["ins"]:
        op = ins.split()[0] if ins else ""
        m = re.match(r"(push|push\.w|stmdb(\.w)?\s+sp!,)\s*\{(.*)\}", ins)
        if m and op.startswith(("push", "stmdb")):
            frame += 4 * regs(m.group(3))
        m = re.match(r"vpush(\.\d+)?\s*\{(.*)\}", ins)
        if m:
            r = m.group(2)
            frame += (8 if r.strip().startswith("d") else 4) * regs(r)
        m = re.match(r"sub(\.w|w)?\s+sp,\s*(sp,\s*)?#(\d+)", ins)
        if m:
            frame += int(m.group(3))
        m = re.match(r"(bl|b\.w|b)\s+0x[0-9a-f]+ <([^>+]+)>", ins)
        if m and m.group(2) in funcs and m.group(2) != name:
            calls.add(m.group(2))
        if re.match(r"blx\s+r\d+", ins):
            indirect.append(name)
    f["frame"], f["calls"] = frame, calls

memo, stack = {}, []


def depth(name):
    if name in memo:
        return memo[name]
    if name in stack:
        raise SystemExit(f"recursion through {name}: no static bound")
    stack.append(name)
    f = funcs[name]
    best, via = 0, None
    for c in f["calls"]:
        d, _ = depth(c)
        if d > best:
            best, via = d, c
    stack.pop()
    memo[name] = (f["frame"] + best, via)
    return memo[name]


if root not in funcs:
    raise SystemExit(f"{root} not found in {elf}")
total, _ = depth(root)
path, n = [], root
while n:
    path.append(f"{n} ({funcs[n]['frame']} B)")
    n = memo[n][1]
reach, todo = set(), [root]
while todo:
    n = todo.pop()
    if n not in reach:
        reach.add(n)
        todo.extend(funcs[n]["calls"])
bad = sorted(set(indirect) & reach)
print(f"worst-case stack of {root}: {total} bytes")
print("deepest path: " + " -> ".join(path))
print(f"functions reachable: {len(reach)}; indirect calls among them: {bad if bad else 'none'}")
sys.exit(1 if bad else 0)
