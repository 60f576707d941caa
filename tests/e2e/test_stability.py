"""The stability harness (issue 30, tests/stability/harness.py) in CI: the same solves
under the environments of other machines give the same answers.

Each variant is a process of its own (OpenBLAS reads its kernel, and numba its target
CPU, when they load). Two emulated other machines, each changing several things at once:
OpenBLAS's Prescott kernel on one BLAS thread; OpenBLAS's Sandybridge kernel with the
numba twins of the C kernels compiled for a generic x86-64. And the guesses perturbed by
a relative 1e-9. Pass: the same status word and switch counts, tf within 1e-8, for every
solve. This is how CI sees the CPUs it never runs on.

The four environment changes are paired into two variants: paired they find any
difference either one alone finds (two differences that cancel exactly are not a case to
plan for), in half the time (benchmarks/RESULTS.md). A variant that fails is taken apart
by hand: ``OPENBLAS_CORETYPE=Prescott python tests/stability/harness.py --out x.json``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HARNESS = Path(__file__).resolve().parents[1] / "stability" / "harness.py"
VARIANTS = {
    "prescott_one_blas_thread": (
        {"OPENBLAS_CORETYPE": "Prescott", "OPENBLAS_NUM_THREADS": "1"},
        (),
    ),
    # the numba twins of the C kernels (sto.core.kernels), compiled for a generic x86-64
    "sandybridge_numba_generic": (
        {"OPENBLAS_CORETYPE": "Sandybridge", "NUMBA_CPU_NAME": "generic", "STO_KERNELS": "numba"},
        (),
    ),
    "perturbed_1e-9": ({}, ("--perturb", "1e-9")),
}
TIMEOUT_S = 900


def _run(tmp: Path, name: str, env: dict, args: tuple) -> dict:
    out = tmp / f"{name}.json"
    res = subprocess.run(
        [sys.executable, str(HARNESS), "--out", str(out), *args],
        env=dict(os.environ, **env),
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def default(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("stability"), "default", {}, ())


def test_the_harness_covers_printed_unit_and_search_solves(default):
    names = set(default)
    assert {"fig5", "fig7", "fig12", "fig12_no_signs", "fig7_no_guess"} <= names
    assert {"minimum_principle_d38", "one_switch_d15", "insertion_d39"} <= names
    assert sum(n.startswith("search_") for n in names) >= 4
    # the harness compares outcomes that are answers: certified or extremal solutions
    assert all(not v["status"].startswith("not converged") for v in default.values())


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_solve_gives_the_same_answer_under(variant, default, tmp_path):
    sys.path.insert(0, str(HARNESS.parent))
    try:
        from harness import compare
    finally:
        sys.path.pop(0)
    env, args = VARIANTS[variant]
    other = _run(tmp_path, variant, env, args)
    assert set(other) <= set(default) and len(other) >= 15  # the perturbed run: guesses only
    diffs = compare(default, other)
    assert not diffs, f"{variant}: {len(diffs)} of {len(other)} solves differ:\n" + "\n".join(diffs)
