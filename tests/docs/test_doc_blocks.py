#!/usr/bin/env python3
"""Every shell command and JSON example of README.md and docs/*.md, run as a reader would run it
from the repository root (the built `dyntraj` first on PATH, /tmp/ redirected to a scratch folder):
each must exit 0, and what it prints as JSON must parse strictly. A command that is not run names
its reason in NOT_RUN (a build, an install, a benchmark); a block or command matching no rule fails
the test, so a new example is either run here or says why not. ```cpp blocks are compiled and run
by docs_cpp_snippets, ```python blocks by python/tests/test_docs.py.

usage: test_doc_blocks.py PATH/TO/dyntraj REPO_ROOT
"""
import json
import math
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_blocks import blocks  # noqa: E402

EXE = None
ROOT = None

# Command prefixes (after environment assignments are dropped) that are not run here, and why. An
# install step (True) also skips the rest of its block, which depends on it.
NOT_RUN = {
    "scripts/race_demo.sh": ("the quick start: .ci/run runs it after the test suite", False),
    "scripts/test.sh": ("the quick start: .ci/run runs it (it is this test suite)", False),
    "cmake --install": ("installs into a prefix: the install test does that (tests/install)", True),
    "cmake": ("a build step: these tests run inside the build it makes", False),
    "sudo": ("installs system-wide", True),
    "python3 -m venv": ("the pip recipe, a build from scratch (minutes)", True),
    "/usr/bin/python3 -m venv": ("the pip recipe, a build from scratch (minutes)", True),
    ".venv/bin/pip": ("the pip recipe, a build from scratch (minutes)", True),
    "/usr/bin/python3 benchmarks/": ("a benchmark (minutes on a quiet machine): scripts/bench.sh", False),
}
# Languages that are not commands: run elsewhere, or not code.
OTHER_LANGUAGES = {
    "cpp": "compiled and run by docs_cpp_snippets",
    "python": "run by python/tests/test_docs.py",
    "cmake": "the install test builds examples/consumer with these lines (tests/install)",
    "": "a diagram, not code",
}


def refuse_constant(name):
    raise ValueError(f"non-finite number {name}")


def commands(body):
    """The commands of a shell block: continuation lines joined, comments dropped, `&&` split."""
    text = re.sub(r"\\\n", " ", body)
    out, current = [], ""
    for line in text.splitlines():
        current = (current + "\n" + line) if current else line
        try:  # a quoted string may span lines (echo '{...}' | dyntraj solve -)
            parts = shlex.split(current, comments=True)
        except ValueError:
            continue
        if parts:
            for piece in re.split(r"\s&&\s", current):
                if shlex.split(piece, comments=True):
                    out.append(piece.strip())
        current = ""
    return out


def program_of(command):
    """The command without leading VAR=value assignments."""
    words = command.split()
    while words and re.match(r"^[A-Z_]+=", words[0]):
        words.pop(0)
    return " ".join(words)


class DocBlocks(unittest.TestCase):
    ran = []
    skipped = []

    def run_shell(self, command, scratch, from_docs=True):
        # /tmp/ paths of the examples go to the scratch folder; the built dyntraj comes first.
        text = command.replace("/tmp/", f"{scratch}/") if from_docs else command
        env = dict(os.environ, PATH=f"{Path(EXE).parent}{os.pathsep}{os.environ['PATH']}", MPLBACKEND="Agg")
        started = time.perf_counter()
        p = subprocess.run(["bash", "-o", "pipefail", "-c", text], cwd=ROOT, env=env, capture_output=True,
                           timeout=600)
        self.ran.append(f"{time.perf_counter() - started:6.1f} s  {command[:100]}")
        self.assertEqual(p.returncode, 0, f"{command}\nexit {p.returncode}\nstderr: {p.stderr.decode()[-2000:]}")
        out = p.stdout.decode().strip()
        if out.startswith("{"):
            for line in out.splitlines():  # one JSON document per line
                json.loads(line, parse_constant=refuse_constant)
        return out

    def test_every_command_and_example(self):
        with tempfile.TemporaryDirectory() as scratch:
            for b in blocks(ROOT):
                where = f"{b.file}:{b.line}"
                if b.language in OTHER_LANGUAGES:
                    self.skipped.append(f"{where} [{b.language or 'text'}]: {OTHER_LANGUAGES[b.language]}")
                    continue
                with self.subTest(block=where):
                    if b.language == "json":
                        self.run_json_example(b, scratch)
                        continue
                    self.assertIn(b.language, ("sh", "bash"), f"{where}: no rule for ```{b.language} blocks")
                    after_install = None
                    for command in commands(b.body):
                        program = program_of(command)
                        rule = next((r for prefix, r in NOT_RUN.items() if program.startswith(prefix)), None)
                        if rule is None and after_install:
                            rule = (f"follows {after_install!r}, which is not run here", False)
                        if rule is not None:
                            self.skipped.append(f"{where}: {command[:70]}: {rule[0]}")
                            if rule[1]:
                                after_install = command[:40]
                            continue
                        self.assertTrue(re.match(r"^(dyntraj|build/release/tools/dyntraj/dyntraj|echo|/usr/bin/python3)\b",
                                                 program), f"{where}: no rule for the command {command!r}")
                        self.run_shell(command, scratch)
        print("\nran:\n  " + "\n  ".join(self.ran), file=sys.stderr)
        print("not run:\n  " + "\n  ".join(self.skipped), file=sys.stderr)

    def run_json_example(self, b, scratch):
        """An input document of docs/cli.md, fed to the command of the section it stands in."""
        document = json.loads(b.body)
        path = Path(scratch) / f"example_{b.line}.json"
        path.write_text(json.dumps(document))
        if b.heading == "Scenario files":
            out = self.run_shell(f"dyntraj race --scenario {path} --no-plots --out {scratch}/scenario_{b.line}",
                                 scratch, from_docs=False)
            self.assertEqual(json.loads(out)["scenario"], document.get("name", "stadium"))
        elif b.section.startswith("`dyntraj solve`"):
            out = self.run_shell(f"dyntraj solve {path}", scratch, from_docs=False)
            self.assertEqual(json.loads(out)["status"], "ok")
        elif b.section.startswith("`dyntraj replay`"):
            out = self.run_shell(f"dyntraj replay {path}", scratch, from_docs=False)
            self.assertEqual(json.loads(out)["status"], "ok")
        else:
            self.fail(f"{b.file}:{b.line}: a JSON block outside a section that says which command reads it "
                      f"(section {b.section!r})")


if __name__ == "__main__":
    EXE = sys.argv[1]
    ROOT = Path(sys.argv[2]).resolve()
    unittest.main(argv=sys.argv[:1], verbosity=1)
