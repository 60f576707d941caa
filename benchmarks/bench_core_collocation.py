"""The generic collocation (``sto.core.collocation``) against STO (issues 31 and 33).

For each problem: STO's tf (warm from the library entry's guess, or the three-link arm's
no-guess structure of RESULTS.md, "Robots (issue 31)"), the collocation on N = 200
intervals from the broad starts and warm from STO's solution, the mesh error
|tf_200 - tf_400| and the wall times. Prints one markdown row per problem and start.

    python benchmarks/bench_core_collocation.py [--only NAME ...]
"""

from __future__ import annotations

import argparse
import math
import time

N = 200


def problems():
    """name -> (problem builder, STO guess)."""
    from sto.core.solution import Guess
    from sto.examples.library import LIBRARY
    from sto.robots import planar_urdf, rest_to_rest, robot_system, urdf_dynamics

    def planar3():
        deg = math.pi / 180.0
        system = robot_system(urdf_dynamics(planar_urdf(3, payload=1.0), gravity=0.0))
        return rest_to_rest(system, [0.0] * 3, [90 * deg, -45 * deg, 45 * deg], rough_tf=2.0)

    planar3_guess = Guess(
        switches=[[2.175822, 4.070106, 4.175566], [0.451961, 2.855533], [0.928049, 3.664683]],
        tf=4.562563,
        signs0=[1, -1, 1],
    )
    out = {k: (LIBRARY[k].build, LIBRARY[k].guess) for k in ("double_integrator", "rayleigh")}
    out.update({k: (LIBRARY[k].build, LIBRARY[k].guess) for k in ("f8_aircraft", "cops_robot")})
    out["planar3"] = (planar3, planar3_guess)
    return out


def main() -> None:
    import sto
    from sto.core.collocation import collocate, mesh_error

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", default=None)
    args = parser.parse_args()
    print(f"| problem | STO tf | start | tf_{N} | tf_{N} - STO | mesh error | iterations | s |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (build, guess) in problems().items():
        if args.only and name not in args.only:
            continue
        problem = build()
        ref = sto.solve(problem, guess)
        for label, g in (("broad", None), ("warm (STO)", ref)):
            t = time.perf_counter()
            r = collocate(problem, N, guess=g)
            secs = time.perf_counter() - t
            err = mesh_error(r) if g is not None else float("nan")
            print(
                f"| {name} | {ref.tf:.6f} ({ref.status}) | {label}: {r.start} | {r.tf:.6f} "
                f"| {r.tf - ref.tf:+.1e} | {err:.1e} | {r.iterations} | {secs:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
