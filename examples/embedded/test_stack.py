#!/usr/bin/env python3
"""Tests of stack.py's reading of `llvm-objdump -d` text (needs only Python; .ci/deploy.sh runs it).

The fixture testdata/thumb-mapping.objdump has the layout of the firmware's disassembly: literal
pools (`$d`, `$d.2`, `$d.4`) inside functions, each followed by a `$t`/`$t.N` symbol where the
code resumes, and calls after them. Frames, by the rules of stack.py:
  step     push {r4, r5, r7, lr} 16 + vpush {d8, d9} 16 + sub sp, #24 = 56 B; calls inner after $t.1
  inner    push.w {r4-r8, lr} 24 + sub.w sp, sp, #104 = 128 B; calls leaf after $d.2/$t.3
  leaf     push {r7, lr} = 8 B
  dispatch push {r4, lr} = 8 B; `blx r3` after $d.4/$t.5
  deep     4116 B, reached only from a line inside `$d` (data decoded as `bl`), so never.
"""
import contextlib
import io
import os
import stat
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import stack  # noqa: E402


def fixture():
    with open(os.path.join(HERE, "testdata", "thumb-mapping.objdump")) as f:
        funcs = stack.parse(f.read())
    indirect = stack.analyse(funcs)
    return funcs, indirect


class MappingSymbols(unittest.TestCase):
    def test_names(self):
        for name in ["$t", "$d", "$a", "$x", "$t.1", "$d.12", "$x.0", "$a.foo"]:
            self.assertTrue(stack.MAPPING.match(name), name)
        for name in ["$tx", "t", "_$t", "dzctl_fw_step", "$e", "$d1"]:
            self.assertFalse(stack.MAPPING.match(name), name)

    def test_mapping_symbols_are_not_functions(self):
        funcs, _ = fixture()
        self.assertEqual(sorted(funcs), ["deep", "dispatch", "inner", "leaf", "step"])

    def test_function_continues_past_mapping_symbols(self):
        funcs, _ = fixture()
        # step's code after $t.1 (bl inner ... pop) belongs to step, and the data in $d does not.
        addrs = [a for a, _ in funcs["step"]["ins"]]
        self.assertIn(0x8000046, addrs)
        self.assertFalse(any(0x8000020 <= a < 0x8000030 for a in addrs))
        self.assertEqual(funcs["step"]["calls"], {"inner"})
        self.assertEqual(funcs["inner"]["calls"], {"leaf"})

    def test_frames(self):
        funcs, _ = fixture()
        want = {"step": 16 + 16 + 24, "inner": 4 * 6 + 104, "leaf": 8, "dispatch": 8,
                "deep": 4 * 5 + 4096}
        self.assertEqual({n: f["frame"] for n, f in funcs.items()}, want)

    def test_worst_case_follows_calls_after_mapping_symbols(self):
        funcs, _ = fixture()
        total, path, reach = stack.worst(funcs, "step")
        frames = {n: f["frame"] for n, f in funcs.items()}
        self.assertEqual([n for n, _ in path], ["step", "inner", "leaf"])
        self.assertEqual(total, frames["step"] + frames["inner"] + frames["leaf"])
        self.assertEqual(reach, {"step", "inner", "leaf"})
        self.assertNotIn("deep", reach)

    def test_branch_inside_a_function_is_not_a_call(self):
        funcs, _ = fixture()
        # `beq <$t.1+0x10>` and `b <step+0xe>` stay inside step.
        self.assertNotIn("step", funcs["step"]["calls"])

    def test_indirect_call_after_mapping_symbol(self):
        _, indirect = fixture()
        self.assertEqual(indirect, ["dispatch"])

    def test_recursion_through_code_after_mapping_symbol(self):
        text = "\n".join([
            "08000000 <a>:", " 8000000:\tpush\t{r7, lr}", " 8000002:\tb\t0x8000008 <$t>",
            "08000004 <$d>:", " 8000004:\t00 00 00 00\t.word\t0x00000000",
            "08000008 <$t>:", " 8000008:\tbl\t0x8000010 <b>",
            "08000010 <b>:", " 8000010:\tpush\t{r7, lr}", " 8000012:\tbl\t0x8000000 <a>",
        ])
        funcs = stack.parse(text)
        stack.analyse(funcs)
        with self.assertRaises(SystemExit) as e:
            stack.worst(funcs, "a")
        self.assertIn("recursion", str(e.exception))


class CommandLine(unittest.TestCase):
    """main() on the fixture, through a stand-in `llvm-objdump` that prints it."""

    def run_main(self, root):
        with tempfile.TemporaryDirectory() as d:
            tool = os.path.join(d, "llvm-objdump")
            with open(tool, "w") as f:
                f.write(f"#!/bin/sh\ncat '{os.path.join(HERE, 'testdata', 'thumb-mapping.objdump')}'\n")
            os.chmod(tool, stat.S_IRWXU)
            path = os.environ.get("PATH", "")
            os.environ["PATH"] = d + os.pathsep + path
            out = io.StringIO()
            try:
                with contextlib.redirect_stdout(out):
                    rc = stack.main(["stack.py", "fixture.elf", root])
            finally:
                os.environ["PATH"] = path
        return rc, out.getvalue()

    def test_bound_and_exit_status(self):
        rc, out = self.run_main("step")
        self.assertEqual(rc, 0)
        self.assertIn("worst-case stack of step: 192 bytes", out)
        self.assertIn("step (56 B) -> inner (128 B) -> leaf (8 B)", out)

    def test_reachable_indirect_call_fails(self):
        rc, out = self.run_main("dispatch")
        self.assertEqual(rc, 1)
        self.assertIn("['dispatch']", out)

    def test_unknown_function(self):
        with self.assertRaises(SystemExit) as e:
            self.run_main("nothere")
        self.assertIn("nothere not found", str(e.exception))


if __name__ == "__main__":
    unittest.main()
