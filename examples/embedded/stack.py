#!/usr/bin/env python3
"""Worst-case stack of a function in a Thumb-2 ELF, by static analysis of its disassembly.

usage: stack.py ELF FUNCTION [MCPU]   (MCPU for llvm-objdump --mcpu, default cortex-m4)

A function runs from its symbol to the next symbol that is not a mapping symbol. Mapping symbols
(`$a`, `$t`, `$d`, `$x`, optionally followed by `.` and any text: ARM ELF ABI, AAELF32 §5.5.5 and
AAELF64 §5.7) only mark where code turns into a literal pool and back inside one function; lines
of a `$d` region are data, not instructions, and are skipped.

Each function's frame is read from its prologue (push/stmdb: 4 bytes a register; vpush: 8 bytes a
d-register, 4 an s-register; sub sp, #N; every such instruction in the function is added, which can
only over-estimate); calls are the `bl`/`b.w`/`b` instructions whose target address lies in
another function (tail calls add no frame of the caller below the callee, but are counted as
calls here, which can only over-estimate). Targets are resolved by address, not by the name
llvm-objdump prints, since that name can be a mapping symbol (`<$t+0x48>`). The result is the
deepest path through the call graph from FUNCTION. Indirect calls (`blx rN`, and `bx rN` other
than `bx lr`) are reported: there must be none for the bound to hold. Recursion is reported as an
error.
"""
import bisect
import re
import subprocess
import sys

HEAD = re.compile(r"^([0-9a-f]+) <(.+)>:$")
MAPPING = re.compile(r"^\$[atdx](\..*)?$")
LINE = re.compile(r"^\s*([0-9a-f]+):\s*(.*)$")


def parse(text):
    """Functions of `llvm-objdump -d` output: name -> {"addr": start, "ins": [(addr, text)]}."""
    funcs, cur, data = {}, None, False
    for line in text.splitlines():
        m = HEAD.match(line.strip())
        if m:
            name = m.group(2)
            if MAPPING.match(name):
                data = name.startswith("$d")
                continue
            cur, data = name, False
            funcs[cur] = {"addr": int(m.group(1), 16), "ins": []}
            continue
        m = LINE.match(line)
        if cur is None or data or not m:
            continue
        funcs[cur]["ins"].append((int(m.group(1), 16), m.group(2).strip()))
    return funcs


def regs(s):
    """Number of registers in a register list such as `r4, r5, r8-r11` or `d8-d15`."""
    n = 0
    for part in s.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(b.strip()[1:]) - int(a.strip()[1:]) + 1
        elif part:
            n += 1
    return n


def analyse(funcs):
    """Adds "frame" (bytes) and "calls" (callee names) to every function; returns the names of
    the functions that make an indirect call."""
    starts = sorted((f["addr"], name) for name, f in funcs.items())
    addrs = [a for a, _ in starts]

    def owner(addr):
        i = bisect.bisect_right(addrs, addr) - 1
        return starts[i][1] if i >= 0 else None

    indirect = []
    for name, f in funcs.items():
        frame, calls = 0, set()
        for _, ins in f["ins"]:
            m = re.match(r"(push(\.w)?|stmdb(\.w)?\s+sp!,)\s*\{(.*)\}", ins)
            if m:
                frame += 4 * regs(m.group(4))
            m = re.match(r"vpush(\.\d+)?\s*\{(.*)\}", ins)
            if m:
                r = m.group(2)
                frame += (8 if r.strip().startswith("d") else 4) * regs(r)
            m = re.match(r"sub(\.w|w)?\s+sp,\s*(sp,\s*)?#(\d+)", ins)
            if m:
                frame += int(m.group(3))
            m = re.match(r"(bl|b\.w|b)\s+0x([0-9a-f]+)\b", ins)
            if m:
                callee = owner(int(m.group(2), 16))
                if callee is not None and callee != name:
                    calls.add(callee)
            if re.match(r"blx\s+(r\d+|ip|lr)\b", ins) or re.match(r"bx\s+(r\d+|ip)\b", ins):
                indirect.append(name)
        f["frame"], f["calls"] = frame, calls
    return indirect


def worst(funcs, root):
    """(bytes, deepest path as [(name, frame)], reachable names) of `root`; `funcs` analysed."""
    memo, stack = {}, []

    def depth(name):
        if name in memo:
            return memo[name]
        if name in stack:
            raise SystemExit(f"recursion through {name}: no static bound")
        stack.append(name)
        best, via = 0, None
        for c in sorted(funcs[name]["calls"]):
            d, _ = depth(c)
            if d > best:
                best, via = d, c
        stack.pop()
        memo[name] = (funcs[name]["frame"] + best, via)
        return memo[name]

    if root not in funcs:
        raise SystemExit(f"{root} not found")
    total, _ = depth(root)
    path, n = [], root
    while n:
        path.append((n, funcs[n]["frame"]))
        n = memo[n][1]
    reach, todo = set(), [root]
    while todo:
        n = todo.pop()
        if n not in reach:
            reach.add(n)
            todo.extend(funcs[n]["calls"])
    return total, path, reach


def main(argv):
    if len(argv) < 3:
        raise SystemExit(__doc__.split("\n\n")[1])
    elf, root = argv[1], argv[2]
    mcpu = argv[3] if len(argv) > 3 else "cortex-m4"
    text = subprocess.run(["llvm-objdump", "-d", "--no-show-raw-insn", f"--mcpu={mcpu}", elf],
                          check=True, capture_output=True, text=True).stdout
    funcs = parse(text)
    indirect = analyse(funcs)
    if root not in funcs:
        raise SystemExit(f"{root} not found in {elf}")
    total, path, reach = worst(funcs, root)
    bad = sorted(set(indirect) & reach)
    print(f"worst-case stack of {root}: {total} bytes")
    print("deepest path: " + " -> ".join(f"{n} ({b} B)" for n, b in path))
    print(f"functions reachable: {len(reach)}; indirect calls among them: {bad if bad else 'none'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
