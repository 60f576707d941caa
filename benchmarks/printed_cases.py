"""The printed cases as the benchmarks start them: every case of
``sto.paper.published`` with its problem, its warm guess (the printed switch times, tf
and theta_e0, canonical signs; Fig. 3 prints no switch times: the guesses below) and the
keyword arguments of the project's collocation (:mod:`sto.arm.collocation`). One home for
``bench_solve.py`` and ``bench_collocation.py``."""

from __future__ import annotations

import math

import sto
from sto.paper.published import published_cases

FIG3_GUESSES = {
    "3a": sto.Guess(ts=[1.8, 3.8], te=[0.66, 2.7], tf=4.0, us0=1, ue0=-1),
    "3b": sto.Guess(ts=[0.9, 1.5, 2.1], te=[1.5], tf=3.0, us0=1, ue0=-1),
}


def cases():
    """(figure, problem, guess, collocation keyword arguments) of every printed case."""
    for c in published_cases():
        if c.problem == "given_distance":
            kw = {"kind": "distance", "D": c.D, "mu": c.mu, "us_max": c.us_max, "ue_max": c.ue_max}
            yield c.figure, c.build_problem(), c.guess(), kw
        elif c.problem == "fixed_endpoints":
            thf = (math.radians(c.ths_f_deg), math.radians(c.the_f_deg))
            p = sto.FixedEndpoints(sto.TwoLinkArm(), (0.0, 0.0), thf)
            kw = {"kind": "endpoints", "theta0": (0.0, 0.0), "thetaf": thf}
            kw.update(mu=1.0, us_max=1.0, ue_max=1.0)
            yield c.figure, p, FIG3_GUESSES[c.figure], kw
