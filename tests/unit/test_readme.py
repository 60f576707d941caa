"""README.md's examples are tests: every ``>>>`` line of its Python blocks runs as a
doctest, and every ``$ sto ...`` line of its ``console`` blocks runs as a command whose
output must match the lines below it (``...`` matches anything, as in a doctest), so a
stated number or status word that the code no longer gives fails here."""

from __future__ import annotations

import doctest
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def console_examples(text: str) -> list[tuple[str, str]]:
    """(command, expected output) of every ``$ `` line of the ``console`` blocks."""
    out = []
    for block in re.findall(r"```console\n(.*?)```", text, re.S):
        for chunk in re.split(r"^\$ ", block, flags=re.M)[1:]:
            command, _, want = chunk.partition("\n")
            out.append((command, want))
    return out


def test_readme_has_examples_of_both_kinds():
    text = README.read_text()
    assert len(console_examples(text)) >= 2
    assert len(doctest.DocTestParser().get_examples(text)) >= 8


def test_readme_python_examples():
    text = README.read_text()
    test = doctest.DocTestParser().get_doctest(text, {}, "README.md", str(README), 0)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    runner.run(test)
    assert runner.failures == 0, f"{runner.failures} README example(s) failed (output above)"


@pytest.mark.parametrize(
    ("command", "want"), console_examples(README.read_text()), ids=lambda v: v[:40]
)
def test_readme_console_examples(command, want, tmp_path):
    argv = shlex.split(command)
    assert argv[0] == "sto"
    res = subprocess.run(
        [sys.executable, "-m", "sto", *argv[1:]], capture_output=True, text=True, cwd=tmp_path
    )
    assert res.returncode == 0, res.stderr[-2000:]
    checker = doctest.OutputChecker()
    assert checker.check_output(want, res.stdout, FLAGS), f"want:\n{want}\ngot:\n{res.stdout}"
