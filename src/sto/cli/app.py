"""The ``sto`` command line (also ``python -m sto``).

Every numeric input is validated here with :func:`sto.errors.check_number`, so a bad
value ends with exit status 2 and one line naming the field and its allowed range.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from sto.arm.geometry import D_MAX
from sto.arm.limits import TF_MAX, check_bound, check_distance, check_mu
from sto.cli.atlas import HANDLERS as ATLAS_HANDLERS
from sto.cli.atlas import add_parser as add_atlas_parser
from sto.cli.pipeline import HANDLERS as PIPELINE_HANDLERS
from sto.cli.pipeline import add_parsers as add_pipeline_parsers
from sto.cli.robots import HANDLERS as ROBOT_HANDLERS
from sto.cli.robots import add_parser as add_robot_parser
from sto.core.status import is_extremal, residual_text
from sto.errors import InputError, check_number
from sto.io.records import read_json, write_json

EXIT_INPUT = 2
EXIT_NOT_CONVERGED = 3
SEED_B_MAX = 1e6  # penalty weight of Eq. (31); the paper: 100
SWEEP_STEP_MIN = 1e-3  # step in D of a sweep (at most 4000 points)

DESCRIPTION = """\
Time-optimal rest-to-rest maneuvers of the two-link arm of Meier & Bryson (1990) by
Switch Time Optimization (STO). Units: lengths in link lengths L, time in
1/sqrt(Tmax/(m L^2)), torques in Tmax; mu is the tip mass over the link mass.
"""

SOLVE_EPILOG = """\
examples:
  sto solve --distance 1.4 --ts 1.08 --te 0.56 --tf 2.16 --theta-e0 0.16
  sto solve --distance 3.9 --ts 1.13 1.44 1.77 --te 1.46 --tf 2.91 --json
  sto solve --fixed-endpoints --theta-s0-deg 0 --theta-e0-deg 0 \\
            --theta-s-f-deg 135 --theta-e-f-deg -360 --ts 0.4 1.5 2.6 --te 1.5 --tf 3.0
  sto solve --distance 2.6          # no guess: Seed + STO global search

exit status: 0 first-order conditions hold ("strict local minimum", "extremal" or
"extremal, singular arc approximated"), 2 bad input, 3 not converged (see "status").
"""


def _times(field: str, values) -> list[float]:
    out = []
    for v in values or []:
        for part in str(v).replace(",", " ").split():
            out.append(check_number(field, part, lo=0.0, hi=TF_MAX, lo_open=True))
    return out


def _sign(field: str, v) -> int | None:
    if v is None:
        return None
    x = check_number(field, v)
    if x not in (-1.0, 1.0):
        raise InputError(field, "must be +1 or -1", v)
    return int(x)


def _add_problem_args(s) -> None:
    g = s.add_argument_group("problem")
    g.add_argument(
        "--distance",
        "-D",
        metavar="D",
        help="given distance of the tip, 0 < D <= 4 link lengths (free theta_e0)",
    )
    g.add_argument(
        "--fixed-endpoints",
        action="store_true",
        help="fixed joint angles at t0 and tf instead of a given distance (Fig. 3)",
    )
    g.add_argument("--theta-s0-deg", default="0", metavar="DEG", help="shoulder angle at t0")
    g.add_argument("--theta-e0-deg", default="0", metavar="DEG", help="elbow angle at t0")
    g.add_argument("--theta-s-f-deg", metavar="DEG", help="shoulder angle at tf")
    g.add_argument("--theta-e-f-deg", metavar="DEG", help="elbow angle at tf")
    g.add_argument("--mu", default="1", help="tip mass / link mass, 0 <= mu <= 100 (default 1)")
    g.add_argument("--us-max", default="1", help="shoulder torque bound, 0.001 to 100 (default 1)")
    g.add_argument("--ue-max", default="1", help="elbow torque bound, 0.001 to 100 (default 1)")


def _add_solve_parser(sub) -> None:
    """The ``sto solve`` subcommand."""
    s = sub.add_parser(
        "solve",
        help="solve one minimum-time problem",
        description="Solve one minimum-time problem and certify the result "
        "with Pontryagin's conditions (Eqs 15-21).",
        epilog=SOLVE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_problem_args(s)
    g = s.add_argument_group("guess (omit --ts/--te/--tf to run the global search)")
    g.add_argument("--ts", nargs="+", metavar="T", help="shoulder switch times, ascending")
    g.add_argument("--te", nargs="+", metavar="T", help="elbow switch times, ascending")
    g.add_argument("--tf", metavar="T", help="final time, 0 < tf <= 100")
    g.add_argument(
        "--theta-e0", metavar="RAD", help="initial elbow angle (given distance; wrapped)"
    )
    g.add_argument(
        "--us0", metavar="SIGN", help="initial shoulder sign, +1 or -1 (default: try every pattern)"
    )
    g.add_argument("--ue0", metavar="SIGN", help="initial elbow sign, +1 or -1")
    g = s.add_argument_group("solver and output")
    g.add_argument(
        "--method",
        default="newton",
        choices=("newton", "slsqp", "gradient"),
        help="newton: Newton-KKT with the exact Hessian, SLSQP fallback (default); "
        "slsqp: quasi-Newton SQP; gradient: the paper's Eqs (28)-(30)",
    )
    g.add_argument(
        "--no-singular",
        action="store_true",
        help="skip the singular form: by default a singular-arc candidate of the solution "
        "is resolved by sto.arm.singular (a direct fallback on the arc) and reported "
        "beside the bang-bang solution as 'singular'",
    )
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.add_argument("--plot", metavar="FILE", help="draw the trajectory (PNG, PDF, SVG)")
    g.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    g.add_argument("--out", metavar="FILE", help="also write the JSON record to FILE")


def _add_seed_parser(sub) -> None:
    """The ``sto seed`` subcommand."""
    s = sub.add_parser(
        "seed",
        help="run the Seed program (Eqs 31-32) for a first guess",
        description="Solve the penalised continuous problem of Eq. (31) from "
        "zero controls; its control zero crossings are the STO "
        "first guess.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_problem_args(s)
    s.add_argument("--B", default="100", help="penalty weight of Eq. (31), >= 0 (default 100)")
    s.add_argument("--N", default="100", help="control intervals, 10..2000 (default 100)")
    s.add_argument(
        "--method",
        default="fcnopt",
        choices=("fcnopt", "fast"),
        help="fcnopt: the paper's steepest descent in function space; fast: SQP",
    )
    s.add_argument(
        "--start",
        default="zero",
        choices=("zero", "lowfreq"),
        help="initial controls: zero (the paper) or the first cosine mode of each control "
        "(u_s from -bound, u_e from +bound; sto.arm.seed.lowfreq_u0)",
    )
    s.add_argument("--out", metavar="FILE", help="write the JSON record to FILE")
    s.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")


def _add_case_parser(sub) -> None:
    """The ``sto case`` subcommand."""
    s = sub.add_parser(
        "case",
        help="solve one printed case of the paper by figure",
        description="Solve the trajectory printed in figure FIGURE (see "
        "shared/paper/published_values.csv): the global search, "
        "plus the Seed guess of --seed as one more start.",
    )
    s.add_argument("figure", help="3a, 3b, 5, 6, 7, 8, 9, 11, 12, 14, 15opt or 15conv")
    s.add_argument("--seed", metavar="JSON", help="output of `sto seed` for this case")
    s.add_argument("--out", metavar="FILE", required=True, help="JSON record")
    s.add_argument(
        "--history",
        metavar="PARQUET",
        help="also write the case's time history, as `sto history --case OUT` would",
    )
    s.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")


def _add_sweep_parser(sub) -> None:
    """The ``sto sweep`` subcommand."""
    s = sub.add_parser(
        "sweep",
        help="minimum tf against D (Figs 4, 10, 13)",
        description="Anchors (global search every 0.5 in D), continuation "
        "along every minimum found, best certified tf per point.",
    )
    s.add_argument("--mu", default="1", help="tip mass / link mass, > 0")
    s.add_argument("--us-max", default="1", help="shoulder torque bound, > 0")
    s.add_argument("--ue-max", default="1", help="elbow torque bound, > 0")
    s.add_argument("--d-start", default="0.1", help="first D, 0 < D <= 4")
    s.add_argument("--d-stop", default="4.0", help="last D, d_start <= D <= 4")
    s.add_argument("--d-step", default="0.1", help="step in D, > 0")
    s.add_argument("--anchor-step", default="0.5", help="global searches every this in D")
    s.add_argument("--out", metavar="FILE", required=True, help="JSON list of records")
    s.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")


def _add_sweep_link_parser(sub) -> None:
    """The ``sto sweep-link`` and ``sto sweep-audit`` subcommands."""
    s = sub.add_parser(
        "sweep-link",
        help="link sweep sets: continuation across parameters, cases, collocation audit",
        description="Each point becomes the best of its own sweep, the continuation from "
        "every other set at the same D (a homotopy in mu, us_max, ue_max), the case records "
        "at its parameters, polish passes along D, and (--audit-N > 0) a collocation "
        "multistart at every point (sto.arm.sweep.link). With --link-only the audit and "
        "the singular forms are left to `sto sweep-audit`, one set per job.",
    )
    s.add_argument("--in", dest="inputs", nargs="+", required=True, help="sweep JSONs")
    s.add_argument("--cases", nargs="*", default=[], help="case JSONs (sto case)")
    s.add_argument("--out", nargs="+", required=True, help="linked JSONs, one per --in")
    s.add_argument("--audit-N", default="0", help="collocation intervals of the audit, 0: none")
    s.add_argument(
        "--link-only", action="store_true", help="no audit, no singular forms (sto sweep-audit)"
    )
    s.add_argument("--summary", metavar="FILE", help="JSON summary of the linking and audit")
    s.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    s = sub.add_parser(
        "sweep-audit",
        help="one linked sweep set: collocation audit of every point, singular forms",
        description="The per-set steps of `sto sweep-link` (sto.arm.sweep.finish_set): "
        "with --audit-N > 0 a broad collocation multistart at every point (where it is "
        "lower than the point by more than its mesh error + 1e-3, STO restarts from its "
        "structure), then the singular form of every point with a singular-arc candidate.",
    )
    s.add_argument("--in", dest="input", required=True, help="linked sweep JSON")
    s.add_argument("--out", required=True, help="audited sweep JSON")
    s.add_argument("--audit-N", default="0", help="collocation intervals of the audit, 0: none")
    s.add_argument("--summary", metavar="FILE", help="JSON summary of this set's audit")
    s.add_argument(
        "--compiled-solvers",
        metavar="DIR",
        help="compile the audit's IPOPT solver to machine code (CasADi JIT, the system C "
        "compiler) once and keep it in DIR: the same results, faster solves "
        "(benchmarks/RESULTS.md); see `sto compile-solvers`",
    )
    s.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    s = sub.add_parser(
        "compile-solvers",
        help="compile the collocation audit's IPOPT solver once, for `sto sweep-audit`",
        description="Build the solver that `sto sweep-audit --audit-N N --compiled-solvers "
        "DIR` uses (the broad collocation multistart on N intervals), compiled to machine "
        "code by CasADi's JIT and saved in DIR with the binary embedded, so that parallel "
        "audit jobs load it instead of each compiling it (about 8 s of gcc for N = 40). "
        "A stale solver (another model or CasADi version) is rebuilt.",
    )
    s.add_argument("--audit-N", required=True, help="collocation intervals of the audit")
    s.add_argument("--dir", required=True, help="directory of the compiled solvers")
    s.add_argument("--out", required=True, help="JSON record of what was built")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sto", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    _add_solve_parser(sub)
    _add_seed_parser(sub)
    _add_case_parser(sub)
    _add_sweep_parser(sub)
    _add_sweep_link_parser(sub)
    add_pipeline_parsers(sub)
    add_atlas_parser(sub)
    add_robot_parser(sub)
    return p


# the record keys of the end angles, as the error messages name them here
_ANGLE_FLAGS = {
    "ths0_deg": "theta_s0_deg",
    "the0_deg": "theta_e0_deg",
    "ths_f_deg": "theta_s_f_deg",
    "the_f_deg": "theta_e_f_deg",
}


def _problem(a):
    from sto.arm.problems import problem_from_spec
    from sto.arm.spec import ProblemKind

    spec = {"mu": a.mu, "us_max": a.us_max, "ue_max": a.ue_max}
    if a.fixed_endpoints:
        if a.distance is not None:
            raise InputError("--distance", "give either --distance or --fixed-endpoints")
        if a.theta_s_f_deg is None or a.theta_e_f_deg is None:
            raise InputError(
                "--theta-s-f-deg/--theta-e-f-deg",
                "both final angles are needed with --fixed-endpoints",
            )
        spec.update(
            problem=ProblemKind.FIXED_ENDPOINTS.value,
            ths0_deg=a.theta_s0_deg,
            the0_deg=a.theta_e0_deg,
        )
        spec.update(ths_f_deg=a.theta_s_f_deg, the_f_deg=a.theta_e_f_deg)
        return problem_from_spec(spec, labels=_ANGLE_FLAGS)
    if a.distance is None:
        raise InputError("--distance", "required (0 < D <= 4), or use --fixed-endpoints")
    return problem_from_spec({**spec, "problem": ProblemKind.GIVEN_DISTANCE.value, "D": a.distance})


def _guess(a, problem):
    from sto.arm.guess import ArmGuess

    if a.ts is None and a.te is None and a.tf is None:
        return None
    if a.tf is None:
        raise InputError("tf", "a guess needs --tf (> 0) with --ts/--te")
    tf = check_number("tf", a.tf, lo=0.0, hi=TF_MAX, lo_open=True)
    the0 = None
    if a.theta_e0 is not None:  # an angle: any finite value, wrapped by ArmGuess.resolve
        the0 = check_number("theta_e0", a.theta_e0)
    guess = ArmGuess(
        ts=_times("ts", a.ts),
        te=_times("te", a.te),
        tf=tf,
        theta_e0=the0,
        us0=_sign("us0", a.us0),
        ue0=_sign("ue0", a.ue0),
    )
    guess.resolve(problem)  # validates ordering and ranges against tf
    return guess


def _summary(sol) -> str:
    from sto.arm.spec import ProblemKind

    d = sol.problem.describe()
    c = sol.certificate
    lines = []
    if d["problem"] == ProblemKind.GIVEN_DISTANCE:
        lines.append(
            f"given distance D = {d['D']:g} L, mu = {d['mu']:g}, "
            f"|u_s| <= {d['us_max']:g}, |u_e| <= {d['ue_max']:g}"
        )
    else:
        lines.append(
            f"fixed end points ({d['ths0_deg']:g}, {d['the0_deg']:g}) deg -> "
            f"({d['ths_f_deg']:g}, {d['the_f_deg']:g}) deg, D = {d['D']:.4f} L, "
            f"mu = {d['mu']:g}"
        )
    lines.append(
        f"status     {sol.status}  ({sol.method}, {sol.iterations} iterations, "
        f"{sol.seconds * 1e3:.1f} ms)"
    )
    lines.append(f"tf         {sol.tf:.6f}")
    if sol.theta_e0 is not None:
        lines.append(f"theta_e0   {sol.theta_e0:+.6f} rad ({math.degrees(sol.theta_e0):+.3f} deg)")
    for name, s0, sw in (("u_s", sol.us0, sol.ts), ("u_e", sol.ue0, sol.te)):
        times = ", ".join(f"{t:.4f}" for t in sw) or "none"
        lines.append(f"{name}        starts at {s0:+d}; switches at {times}")
    r = residual_text
    lines.append(
        f"certificate terminal {r(c.terminal_residual)}, "
        f"switching {r(c.switching_violation)}, |H| {r(c.hamiltonian_max_abs)}, "
        f"transversality {r(c.transversality_residual)}, "
        f"H_u at switches {r(c.switch_gradient)}"
    )
    if c.singular_arcs:
        arcs = "; ".join(f"{n} on [{a:.2f}, {b:.2f}]" for n, a, b in c.singular_arcs)
        lines.append(f"singular-arc candidates (|H_u| near 0): {arcs}")
    if sol.local_minima:
        lines.append("local minima found:")
        for m in sol.local_minima:
            lines.append(
                f"  tf = {m['tf']:.4f}  ts = {[round(t, 3) for t in m['ts']]}  "
                f"te = {[round(t, 3) for t in m['te']]}  {m['status']}"
            )
    return "\n".join(lines)


def cmd_solve(a) -> int:
    from sto.api import solve

    problem = _problem(a)
    guess = _guess(a, problem)
    kwargs = {} if guess is not None else {"progress": not a.quiet}
    sol = solve(problem, guess, method=a.method, **kwargs)
    d = sol.to_dict()
    if sol.local_minima:
        d["local_minima"] = sol.local_minima
    if not a.no_singular and sol.converged and sol.certificate.singular_arcs:
        from sto.arm.singular import singular_record

        d["singular"] = singular_record(sol)
    if a.out:
        write_json(a.out, d)
    if a.json:
        print(json.dumps(d, indent=None, default=float))
    else:
        print(_summary(sol))
        if d.get("singular"):
            sg = d["singular"]
            print(
                f"singular   {sg['status']}: tf {sg['tf']:.7f} (bang-bang {sol.tf:.7f}), "
                f"arc from {sg['junctions'][0]:.4f} to {sg['junctions'][1]:.4f}, "
                f"error {sg['error']:.1e}"
            )
    if a.plot:
        from sto.arm.draw import trajectory_figure
        from sto.paper.figures import SAVE_METADATA, save_figure

        fig = trajectory_figure(sol)
        if os.path.splitext(a.plot)[1].lower() in SAVE_METADATA:
            save_figure(fig, a.plot, 150)  # the same bytes on every run
        else:
            fig.savefig(a.plot, dpi=150)
    return 0 if sol.converged else EXIT_NOT_CONVERGED


#: keys of wall-clock times: printed to stderr (the job logs), never written to a record
def cmd_seed(a) -> int:
    import numpy as np

    from sto.arm.seed import lowfreq_u0, seed

    problem = _problem(a)
    B = check_number("B", a.B, lo=0.0, hi=SEED_B_MAX)
    N = int(check_number("N", a.N, lo=10, hi=2000))
    u0 = lowfreq_u0(N, (1, 1), (-1, 1)) * problem.system.bounds if a.start == "lowfreq" else None
    if not a.quiet:
        print(
            f"[sto seed] {problem!r}: B = {B:g}, N = {N}, {a.method}, start {a.start}",
            file=sys.stderr,
            flush=True,
        )
    r = seed(problem, B=B, N=N, method=a.method, u0=u0)
    g = r.guess()
    rec = dict(problem.describe())
    rec.update(
        {
            "seed": {
                "tf": r.tf,
                "J": r.J,
                "terminal_residual": r.terminal_residual,
                "iterations": r.iterations,
                "seconds": r.seconds,
                "converged": r.converged,
                "message": r.message,
                "method": r.method,
                "B": r.B,
                "N": N,
                "start": a.start,
                "free0": [float(v) for v in np.atleast_1d(r.free0)],
                "zero_crossings": r.zero_crossings(),
            },
            "guess": {
                "ts": list(g.ts),
                "te": list(g.te),
                "tf": g.tf,
                "theta_e0": g.theta_e0,
                "us0": g.us0,
                "ue0": g.ue0,
            },
        }
    )
    if not a.quiet:
        print(
            f"[sto seed] tf = {r.tf:.4f}, zero crossings {rec['seed']['zero_crossings']}, "
            f"{r.message} ({r.seconds:.2f} s)",
            file=sys.stderr,
            flush=True,
        )
    if a.out:
        write_json(a.out, rec)
    else:
        print(json.dumps(rec, default=float))
    return 0


def cmd_case(a) -> int:
    from sto.paper.cases import solve_case

    rec = solve_case(a.figure, seed_json=a.seed, progress=not a.quiet)
    write_json(a.out, rec)
    if a.history:  # from the file just written: the bytes of `sto history --case OUT`
        from sto.cli.pipeline import write_history

        write_history(a.out, a.history, quiet=a.quiet, prog="sto case")
    if not a.quiet:
        print(
            f"[sto case] figure {a.figure}: tf = {rec['tf']:.5f} ({rec['status']}, "
            f"{float(rec.get('seconds', 0.0)):.2f} s)",
            file=sys.stderr,
            flush=True,
        )
    return 0 if is_extremal(rec["status"]) else EXIT_NOT_CONVERGED


def cmd_sweep(a) -> int:
    from sto.arm.sweep import grid, stderr_progress, sweep

    mu = check_mu("mu", a.mu)
    us = check_bound("us_max", a.us_max)
    ue = check_bound("ue_max", a.ue_max)
    d0 = check_distance("d_start", a.d_start)
    d1 = check_number("d_stop", a.d_stop, lo=d0, hi=D_MAX)
    step = check_number("d_step", a.d_step, lo=SWEEP_STEP_MIN, hi=D_MAX)
    anchor = check_number("anchor_step", a.anchor_step, lo=SWEEP_STEP_MIN, hi=D_MAX)
    recs = sweep(
        mu,
        us,
        ue,
        grid(d0, d1, step),
        anchor_step=anchor,
        progress=None if a.quiet else stderr_progress(),
    )
    write_json(a.out, recs)
    return 0


def _load_sweep(field: str, path: str) -> list:
    recs = read_json(field, path)
    if not isinstance(recs, list) or not recs:
        raise InputError(field, "must be a non-empty JSON list of sweep records", path)
    return recs


def cmd_sweep_link(a) -> int:
    from sto.arm.sweep import link, link_sets, stderr_progress

    if len(a.inputs) != len(a.out):
        raise InputError("out", f"needs one file per --in ({len(a.inputs)})", len(a.out))
    N = int(check_number("audit_N", a.audit_N, lo=0, hi=2000))
    sets = {path: _load_sweep("in", path) for path in a.inputs}
    cases = [read_json("cases", path) for path in a.cases]
    say = None if a.quiet else stderr_progress()
    if a.link_only:
        linked, summary = link_sets(sets, cases, progress=say)
    else:
        linked, summary = link(sets, cases, audit=N > 0, audit_N=max(N, 2), progress=say)
    for path, out in zip(a.inputs, a.out, strict=True):
        write_json(out, linked[path])
    if a.summary:
        write_json(a.summary, summary)
    return 0


def cmd_sweep_audit(a) -> int:
    from sto.arm.sweep import finish_set, stderr_progress

    N = int(check_number("audit_N", a.audit_N, lo=0, hi=2000))
    recs = _load_sweep("in", a.input)
    say = None if a.quiet else stderr_progress()
    out, summary = finish_set(
        a.input, recs, audit=N > 0, audit_N=max(N, 2), progress=say, compiled=a.compiled_solvers
    )
    write_json(a.out, out)
    if a.summary:
        write_json(a.summary, summary)
    return 0


def cmd_compile_solvers(a) -> int:
    from sto.arm.collocation import compile_multistart_solvers
    from sto.arm.sweep import AUDIT_MAX_ITER

    N = int(check_number("audit_N", a.audit_N, lo=2, hi=2000))
    rec = compile_multistart_solvers(N, a.dir, max_iter=AUDIT_MAX_ITER)
    print(
        f"[sto compile-solvers] {rec['solvers']} in {a.dir}: {rec['seconds']:.1f} s",
        file=sys.stderr,
    )
    # no absolute path of this machine in an output: the home directory as "~"
    home = os.path.expanduser("~")
    d = os.path.abspath(a.dir)
    rec["directory"] = "~" + d[len(home) :] if d == home or d.startswith(home + os.sep) else d
    write_json(a.out, rec)
    return 0


def main(argv=None) -> int:
    parser = build_parser()
    a = parser.parse_args(argv)
    if a.command is None:
        parser.print_help()
        return EXIT_INPUT
    try:
        handlers = {
            "solve": cmd_solve,
            "seed": cmd_seed,
            "case": cmd_case,
            "sweep": cmd_sweep,
            "sweep-link": cmd_sweep_link,
            "sweep-audit": cmd_sweep_audit,
            "compile-solvers": cmd_compile_solvers,
        }
        return {**handlers, **PIPELINE_HANDLERS, **ATLAS_HANDLERS, **ROBOT_HANDLERS}[a.command](a)
    except InputError as err:
        print(f"sto: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as err:  # a path the system refused (an output directory that cannot be made)
        path = err.filename or ""
        print(f"sto: error: {_option_of(a, path)}: {path}: {err.strerror}", file=sys.stderr)
        return EXIT_INPUT
    except (ArithmeticError, ValueError) as err:
        if not _arithmetic_failure(err):
            raise
        print(f"sto: not converged: the solver's arithmetic failed ({err!r})", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    except KeyboardInterrupt:
        print("sto: interrupted", file=sys.stderr)
        return 130


def _option_of(a: argparse.Namespace, path: str) -> str:
    """The command-line option whose value is ``path`` or a file below it (a directory
    that could not be made), as ``--name``; "path" if none is."""
    target = os.path.abspath(str(path)) if path else ""
    for key, value in vars(a).items():
        for v in value if isinstance(value, list) else [value]:
            if not isinstance(v, str) or not v or not target:
                continue
            full = os.path.abspath(v)
            if full == target or full.startswith(target.rstrip(os.sep) + os.sep):
                return "--" + key.replace("_", "-")
    return "path"


def _arithmetic_failure(err: Exception) -> bool:
    """An overflow or a failed factorisation inside a solve (numpy's ``LinAlgError``, a
    ``ValueError``; ``FloatingPointError``, ``OverflowError``): a solve that found no
    answer, exit 3. Any other ``ValueError`` is a bug and keeps its traceback."""
    np = sys.modules.get("numpy")
    linalg = getattr(getattr(np, "linalg", None), "LinAlgError", ())
    return isinstance(err, ArithmeticError) or (bool(linalg) and isinstance(err, linalg))
