"""A solved move as data: its JSON record and its time history (STO and collocation).

The record holds what the tables and the report need (tf, switch times and initial
signs per joint, the status word and whether it is certified, the certificate with its
singular-arc candidates, the collocation's tf, IPOPT status and mesh error); no wall
times (they go to the job's log, so two runs write the same bytes). The history is a
long table: one row per (source, joint, time) with q (rad), qd (rad per time unit) and
u = tau / tau_max.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sto.robots.moves import MoveResult

__all__ = ["move_record", "move_history", "HISTORY_SAMPLES"]

HISTORY_SAMPLES = 401  # STO's trajectory sampled at this many instants over [0, tf]


def _number(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def move_record(result: MoveResult) -> dict:
    """The JSON record of a solved move (``sto robot solve --out``)."""
    sol, col, spec = result.solution, result.collocation, result.spec
    joints = list(result.system.dynamics.joints)
    return {
        "move": spec.name,
        "spec": spec.to_dict(),
        "joints": joints,
        "torque_limits": [float(v) for v in result.system.dynamics.torque_limits],
        "time_unit_s": spec.time_unit_s,
        "tf": float(sol.tf),
        "tf_s": float(sol.tf) * spec.time_unit_s,
        "switches": [[float(t) for t in s] for s in sol.switches],
        "signs0": [int(s) for s in sol.signs0],
        "status": sol.status,
        "certified": result.certified,
        "message": sol.message,
        "certificate": sol.certificate.to_dict(),
        "local_minima": [{"tf": float(m["tf"]), "status": m["status"]} for m in sol.local_minima],
        "collocation": {
            "N": int(col.N),
            "tf": float(col.tf),
            "success": bool(col.success),
            "status": col.status,
            "mesh_error": _number(result.mesh_error),
            "constraint_violation": float(col.constraint_violation),
        },
    }


def move_history(result: MoveResult, samples: int = HISTORY_SAMPLES) -> pd.DataFrame:
    """STO's trajectory at ``samples`` instants (controls from its switch times) and the
    collocation's nodes (each node's control: that of the interval it starts; the last
    node repeats the last interval's), as one long table: ``source`` ("sto",
    "collocation"), ``joint``, ``t``, ``q``, ``qd``, ``u``."""
    sol, col = result.solution, result.collocation
    joints = list(result.system.dynamics.joints)
    n = len(joints)
    t = np.linspace(0.0, sol.tf, samples)
    X, U = sol.trajectory(t), sol.controls(t)
    Uc = np.vstack([col.u, col.u[-1:]])
    frames = []
    for source, tt, XX, UU in (("sto", t, X, U), ("collocation", col.t, col.x, Uc)):
        for i, j in enumerate(joints):
            frames.append(
                pd.DataFrame(
                    {
                        "source": source,
                        "joint": j,
                        "t": tt,
                        "q": XX[:, i],
                        "qd": XX[:, n + i],
                        "u": UU[:, i] / result.system.bounds[i],
                    }
                )
            )
    return pd.concat(frames, ignore_index=True)
