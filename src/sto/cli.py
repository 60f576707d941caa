"""The ``sto`` command line (also ``python -m sto``).

Every numeric input is validated here with :func:`sto.errors.check_number`, so a bad
value ends with exit status 2 and one line naming the field and its allowed range.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from .errors import InputError, check_number

EXIT_INPUT = 2
EXIT_NOT_CONVERGED = 3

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

exit status: 0 converged, 2 bad input, 3 solved but not certified (see "status").
"""


def _times(field: str, values) -> list[float]:
    out = []
    for v in values or []:
        for part in str(v).replace(",", " ").split():
            out.append(check_number(field, part, lo=0.0, lo_open=True))
    return out


def _sign(field: str, v) -> int | None:
    if v is None:
        return None
    x = check_number(field, v)
    if x not in (-1.0, 1.0):
        raise InputError(field, "must be +1 or -1", v)
    return int(x)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sto", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    s = sub.add_parser(
        "solve",
        help="solve one minimum-time problem",
        description="Solve one minimum-time problem and certify the result "
        "with Pontryagin's conditions (Eqs 15-21).",
        epilog=SOLVE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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
    g.add_argument("--mu", default="1", help="tip mass / link mass, > 0 (default 1)")
    g.add_argument("--us-max", default="1", help="shoulder torque bound, > 0 (default 1)")
    g.add_argument("--ue-max", default="1", help="elbow torque bound, > 0 (default 1)")
    g = s.add_argument_group("guess (omit --ts/--te/--tf to run the global search)")
    g.add_argument("--ts", nargs="+", metavar="T", help="shoulder switch times, ascending")
    g.add_argument("--te", nargs="+", metavar="T", help="elbow switch times, ascending")
    g.add_argument("--tf", metavar="T", help="final time, > 0")
    g.add_argument("--theta-e0", metavar="RAD", help="initial elbow angle (given distance)")
    g.add_argument(
        "--us0", metavar="SIGN", help="initial shoulder sign, +1 or -1 (default: try every pattern)"
    )
    g.add_argument("--ue0", metavar="SIGN", help="initial elbow sign, +1 or -1")
    g = s.add_argument_group("solver and output")
    g.add_argument(
        "--method",
        default="newton",
        choices=("newton", "gradient"),
        help="newton: SQP with exact gradients (default); gradient: the paper's Eqs (28)-(30)",
    )
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.add_argument("--plot", metavar="FILE", help="draw the trajectory (PNG, PDF, SVG)")
    g.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    return p


def _problem(a):
    from .model import TwoLinkArm
    from .problems import FixedEndpoints, GivenDistance

    arm = TwoLinkArm(
        mu=check_number("mu", a.mu, lo=0.0, lo_open=True),
        us_max=check_number("us_max", a.us_max, lo=0.0, lo_open=True),
        ue_max=check_number("ue_max", a.ue_max, lo=0.0, lo_open=True),
    )
    if a.fixed_endpoints:
        if a.distance is not None:
            raise InputError("--distance", "give either --distance or --fixed-endpoints")
        if a.theta_s_f_deg is None or a.theta_e_f_deg is None:
            raise InputError(
                "--theta-s-f-deg/--theta-e-f-deg",
                "both final angles are needed with --fixed-endpoints",
            )
        deg = [
            check_number(f, v, lo=-720.0, hi=720.0)
            for f, v in (
                ("theta_s0_deg", a.theta_s0_deg),
                ("theta_e0_deg", a.theta_e0_deg),
                ("theta_s_f_deg", a.theta_s_f_deg),
                ("theta_e_f_deg", a.theta_e_f_deg),
            )
        ]
        r = [math.radians(v) for v in deg]
        return FixedEndpoints(arm, (r[0], r[1]), (r[2], r[3]))
    if a.distance is None:
        raise InputError("--distance", "required (0 < D <= 4), or use --fixed-endpoints")
    return GivenDistance(arm, check_number("D", a.distance, lo=0.0, hi=4.0, lo_open=True))


def _guess(a, problem):
    from .solution import Guess

    if a.ts is None and a.te is None and a.tf is None:
        return None
    if a.tf is None:
        raise InputError("tf", "a guess needs --tf (> 0) with --ts/--te")
    tf = check_number("tf", a.tf, lo=0.0, lo_open=True)
    the0 = None
    if a.theta_e0 is not None:
        the0 = check_number("theta_e0", a.theta_e0, lo=-2 * math.pi, hi=2 * math.pi)
    guess = Guess(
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
    d = sol.problem.describe()
    c = sol.certificate
    lines = []
    if d["problem"] == "given_distance":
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
    lines.append(
        f"certificate terminal {c.terminal_residual:.1e}, "
        f"switching {c.switching_violation:.1e}, |H| {c.hamiltonian_max_abs:.1e}, "
        f"transversality "
        f"{c.transversality_residual:.1e}, H_u at switches {c.switch_gradient:.1e}"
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
    from .api import solve

    problem = _problem(a)
    guess = _guess(a, problem)
    kwargs = {} if guess is not None else {"progress": not a.quiet}
    sol = solve(problem, guess, method=a.method, **kwargs)
    if a.json:
        d = sol.to_dict()
        if sol.local_minima:
            d["local_minima"] = sol.local_minima
        print(json.dumps(d, indent=None, default=float))
    else:
        print(_summary(sol))
    if a.plot:
        from .plots import trajectory_figure

        fig = trajectory_figure(sol)
        fig.savefig(a.plot, dpi=150)
    return 0 if sol.converged else EXIT_NOT_CONVERGED


def main(argv=None) -> int:
    parser = build_parser()
    a = parser.parse_args(argv)
    if a.command is None:
        parser.print_help()
        return EXIT_INPUT
    try:
        return {"solve": cmd_solve}[a.command](a)
    except InputError as err:
        print(f"sto: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("sto: interrupted", file=sys.stderr)
        return 130
