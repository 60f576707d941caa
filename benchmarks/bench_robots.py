"""Rest-to-rest moves of robot arms through ``sto.robots``, without a guess (issue 31).

Each move is solved by ``sto.solve(problem)`` (the no-guess search of ``sto.core.search``)
in this process, twice: the first solve compiles the model's kernels (cached under
``$STO_CACHE``), the second is timed warm. Prints one markdown row per move: tf (time
units and seconds), status, switch counts per joint, the two wall times.

    python benchmarks/bench_robots.py [--only NAME ...]
"""

from __future__ import annotations

import argparse
import math
import time

DEG = math.pi / 180.0
UR5_WRIST = {"wrist_1_joint": -math.pi / 2, "wrist_2_joint": math.pi / 2, "wrist_3_joint": 0.0}


def moves():
    """name -> (problem builder, time unit in s): the moves of RESULTS.md."""
    from sto.robots import (
        EXAMPLE_ROBOTS,
        example_robot_urdf,
        planar_urdf,
        rest_to_rest,
        robot_system,
        urdf_dynamics,
    )

    def planar3():  # three unit rods, tip mass 1 (the paper's mu = 1), unit torque bounds
        system = robot_system(urdf_dynamics(planar_urdf(3, payload=1.0), gravity=0.0))
        return rest_to_rest(system, [0.0] * 3, [90 * DEG, -45 * DEG, 45 * DEG], rough_tf=2.0)

    def ur5_three():  # the first three joints, the wrist locked, gravity, URDF torque limits
        urdf = example_robot_urdf("ur5")
        dyn = urdf_dynamics(urdf, joints=EXAMPLE_ROBOTS["ur5"][1][:3], locked=UR5_WRIST)
        system = robot_system(dyn, time_unit=0.1)
        q0, qf = [0.0, -90 * DEG, 0.0], [90 * DEG, -45 * DEG, 90 * DEG]
        return rest_to_rest(system, q0, qf, rough_tf=5.0)

    return {"planar3": (planar3, 1.0), "ur5_three": (ur5_three, 0.1)}


def main() -> None:
    import sto

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", default=None)
    args = parser.parse_args()
    print("| move | tf (units) | tf (s) | status | switches | first s | warm s |")
    print("|---|---|---|---|---|---|---|")
    for name, (build, unit) in moves().items():
        if args.only and name not in args.only:
            continue
        times = []
        for _ in range(2):
            t = time.perf_counter()
            sol = sto.solve(build())
            times.append(time.perf_counter() - t)
        counts = [len(s) for s in sol.switches]
        print(
            f"| {name} | {sol.tf:.6f} | {sol.tf * unit:.6f} | {sol.status} | {counts} "
            f"| {times[0]:.1f} | {times[1]:.1f} |"
        )


if __name__ == "__main__":
    main()
