"""`sto solve`: output formats and bad input (exit 2, one line naming the field)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from sto.cli.app import main

FIG5 = [
    "solve",
    "--distance",
    "1.4",
    "--ts",
    "1.08",
    "--te",
    "0.56",
    "--tf",
    "2.16",
    "--theta-e0",
    "0.16",
]


def test_solve_json(capsys):
    assert main([*FIG5, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in (
        "problem",
        "mu",
        "us_max",
        "ue_max",
        "D",
        "tf",
        "theta_e0",
        "ts",
        "te",
        "us0",
        "ue0",
        "status",
        "iterations",
        "seconds",
        "certificate",
    ):
        assert key in d
    assert d["status"] == "strict local minimum" and abs(d["tf"] - 2.1589) < 1e-3


def test_solve_summary_and_plot(capsys, tmp_path):
    out = tmp_path / "fig.png"
    assert main([*FIG5, "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    assert "strict local minimum" in text and "tf" in text
    assert out.stat().st_size > 10_000
    pdf = tmp_path / "fig.pdf"
    for k in (1, 2):
        assert main([*FIG5, "--quiet", "--plot", str(pdf)]) == 0
        if k == 1:
            first = pdf.read_bytes()
    assert pdf.read_bytes() == first and b"CreationDate" not in first  # the same bytes


def test_fixed_endpoints(capsys):
    args = [
        "solve",
        "--fixed-endpoints",
        "--theta-s-f-deg",
        "135",
        "--theta-e-f-deg",
        "-360",
        "--ts",
        "0.9",
        "1.5",
        "2.1",
        "--te",
        "1.5",
        "--tf",
        "3.0",
        "--json",
    ]
    assert main(args) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["problem"] == "fixed_endpoints" and abs(d["tf"] - 2.9588) < 1e-3


BAD = [
    (["--distance", "-1"], "D"),
    (["--distance", "4.5"], "D"),
    (["--distance", "abc"], "D"),
    (["--distance", "nan"], "D"),
    (["--mu", "101"], "mu"),
    (["--mu", "-2"], "mu"),
    (["--us-max", "0"], "us_max"),
    (["--ue-max", "-1"], "ue_max"),
    (["--tf", "0"], "tf"),
    (["--tf", "-3"], "tf"),
    (["--ts", "1.5", "1.2"], "ts"),
    (["--te", "-0.5"], "te"),
    (["--ts", "x"], "ts"),
    (["--ts", "2.5"], "ts"),
    (["--us0", "2"], "us0"),
]


@pytest.mark.parametrize("change,field", BAD, ids=[f"{c[0]}={c[-1]}" for c, _ in BAD])
def test_bad_input_names_the_field(capsys, change, field):
    args = {"--distance": "1.4", "--ts": "1.08", "--te": "0.56", "--tf": "2.16"}
    extra = []
    key = change[0]
    if key in args:
        args[key] = change[1:]
    else:
        extra = change
    argv = ["solve"]
    for k, v in args.items():
        argv += [k] + (v if isinstance(v, list) else [v])
    assert main(argv + extra) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"sto: error: {field}:")
    assert "must" in err[0]


def test_bad_input_from_the_shell_has_no_traceback():
    r = subprocess.run(
        [sys.executable, "-m", "sto", "solve", "--distance", "5"], capture_output=True, text=True
    )
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert (
        r.stderr.strip() == "sto: error: D: must be a finite number with 0 < value <= 4 (got '5')"
    )


def test_help_explains():
    r = subprocess.run(
        [sys.executable, "-m", "sto", "solve", "--help"], capture_output=True, text=True
    )
    assert r.returncode == 0
    for word in ("--distance", "--fixed-endpoints", "--method", "examples", "exit status"):
        assert word in r.stdout
