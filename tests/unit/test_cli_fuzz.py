"""Bad input never ends in a traceback: the command line and the tables fuzzed.

A fixed random sample (``np.random.default_rng(SEED)``, so every run tries the same inputs)
of numbers over the whole double range, signs, non-numbers and specials, one field at a
time, on Fig. 5's guess (``sto solve``) and on a valid record (``sto table``). Every input
either solves (exit 0 converged, 3 not certified) or ends with exit 2 and one line that
names the field; nothing else may happen.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_tables import record

from sto.arm.guess import ArmGuess
from sto.arm.limits import BOUND_MAX, BOUND_MIN, MU_MAX
from sto.cli.app import EXIT_INPUT, EXIT_NOT_CONVERGED, main

SEED = 20261215
N_SOLVE = 40  # fuzzed `sto solve` calls
N_TABLE = 60  # fuzzed records through `sto table cases`
FIG5 = ["solve", "--distance", "1.4", "--ts", "1.08", "--te", "0.56", "--tf", "2.16"]
FIG5_THE0 = 0.16
SOLVE_FLAGS = ("--distance", "--mu", "--us-max", "--ue-max", "--tf", "--ts", "--te", "--theta-e0")
SPECIALS = ("nan", "inf", "-inf", "1e999", "", "fast", "0", "-0", "0x10", "1,5", "--")


def fuzz_values(rng: np.random.Generator, n: int) -> list[str]:
    """``n`` inputs: 10^k (k uniform over the double range) with a random sign and mantissa,
    or a special."""
    out = []
    for _ in range(n):
        if rng.random() < 0.25:
            out.append(str(rng.choice(SPECIALS)))
        else:
            k = rng.uniform(-320.0, 310.0)
            v = float(rng.uniform(1.0, 10.0)) * 10.0**k * (1 if rng.random() < 0.7 else -1)
            out.append(repr(v))
    return out


def solve_cases() -> list[tuple[str, str]]:
    rng = np.random.default_rng(SEED)
    flags = rng.choice(SOLVE_FLAGS, size=N_SOLVE)
    values = fuzz_values(rng, N_SOLVE)
    # the edges of the accepted ranges solve (converged or not), never crash
    edges = [("--mu", repr(MU_MAX)), ("--us-max", repr(BOUND_MAX)), ("--ue-max", repr(BOUND_MIN))]
    return [(str(f), v) for f, v in zip(flags, values, strict=True)] + edges


def run(argv: list[str], capsys) -> tuple[int, str]:
    rc = main(argv)
    return rc, capsys.readouterr().err


def assert_named(rc: int, err: str, field: str) -> None:
    lines = [line for line in err.strip().splitlines() if line]
    assert rc == EXIT_INPUT, err
    assert len(lines) == 1 and lines[0].startswith("sto: error: "), err
    assert field in lines[0], (field, lines[0])


@pytest.mark.parametrize(("flag", "value"), solve_cases())
def test_fuzzed_solve_input_solves_or_exits_2(flag, value, capsys):
    argv = [*FIG5, "--theta-e0", repr(FIG5_THE0), "-q"]
    if flag in argv:  # replace the guess's value; "--flag=value" also passes "-1e5" or "--"
        i = argv.index(flag)
        del argv[i : i + 2]
    argv.append(f"{flag}={value}")
    try:
        rc, err = run(argv, capsys)
    except SystemExit as exc:  # argparse refused the token: exit 2 with its usage line
        assert exc.code == EXIT_INPUT
        return
    if rc == EXIT_INPUT:
        field = {"--distance": "D"}.get(flag, flag[2:].replace("-", "_"))
        if flag == "--tf" and ("sto: error: ts:" in err or "sto: error: te:" in err):
            field = "t"  # the guess's switch times no longer fit inside (0, tf): named
        assert_named(rc, err, field)
    else:
        assert rc in (0, EXIT_NOT_CONVERGED), err


def test_huge_mu_is_refused_naming_the_field(capsys):
    """Before issue 12: `sto solve --mu 1e300 ...` ended in a LinAlgError traceback."""
    rc, err = run([*FIG5, "--mu", "1e300"], capsys)
    assert_named(rc, err, "mu")
    assert f"<= {MU_MAX:g}" in err


def test_theta_e0_a_hair_past_two_pi_is_wrapped(capsys):
    """An angle is an angle: 2 pi + theta_e0 solves as theta_e0 (a collocation result may
    land a hair past 2 pi)."""
    rc1 = main([*FIG5, "--theta-e0", repr(FIG5_THE0), "--json", "-q"])
    a = json.loads(capsys.readouterr().out)
    rc2 = main([*FIG5, "--theta-e0", repr(FIG5_THE0 + 2 * math.pi), "--json", "-q"])
    b = json.loads(capsys.readouterr().out)
    assert rc1 == rc2 == 0
    assert b["tf"] == pytest.approx(a["tf"], abs=1e-9)
    assert math.remainder(b["theta_e0"] - a["theta_e0"], 2 * math.pi) == pytest.approx(0, abs=1e-7)


def test_guess_wraps_theta_e0():
    from sto.arm.model import TwoLinkArm
    from sto.arm.problems import GivenDistance

    problem = GivenDistance(TwoLinkArm(), 1.4)
    *_, p0, _ = ArmGuess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=6.2831853642).resolve(problem)
    assert p0[0] == pytest.approx(6.2831853642 - 2 * math.pi, abs=1e-12)
    *_, p0, _ = ArmGuess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=-1e6).resolve(problem)
    assert abs(p0[0]) <= math.pi


# -- the tables ----------------------------------------------------------------------------
TABLE_FIELDS = ("tf", "mu", "us_max", "ue_max", "D", "theta_e0", "us0", "ts", "te", "status")


def table_cases() -> list[tuple[str, object]]:
    rng = np.random.default_rng(SEED + 1)
    fields = rng.choice(TABLE_FIELDS, size=N_TABLE)
    out = []
    for field, v in zip(fields, fuzz_values(rng, N_TABLE), strict=True):
        try:
            value: object = float(v)
        except ValueError:
            value = v
        if field in ("ts", "te"):
            value = [value] if rng.random() < 0.5 else [1.0, value]
        out.append((str(field), value))
    return out


@pytest.mark.parametrize(("field", "value"), table_cases())
def test_fuzzed_records_are_tabled_or_exit_2(field, value, tmp_path, capsys):
    path = tmp_path / "fig05.json"
    rec = record(figure="5", **{field: value})
    path.write_text(json.dumps(rec, allow_nan=True))
    rc, err = run(
        ["table", "cases", "--in", str(path), "--out", str(tmp_path / "c.parquet")], capsys
    )
    if rc == EXIT_INPUT:
        if field == "tf" and "inside (0, tf = " in err:  # the switch times no longer fit
            field = "t"
        assert_named(rc, err, f"{path}: {field}")
        assert not (tmp_path / "c.parquet").exists()
    else:
        assert rc == 0, err
