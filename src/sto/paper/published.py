"""The paper's printed numbers (packaged copy of shared/paper/published_values.csv)."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib.resources import files

from sto.arm.spec import ProblemKind
from sto.errors import InputError

__all__ = [
    "PublishedCase",
    "published_cases",
    "published_case",
    "case_spec",
    "fig15_spec",
    "FIG15_CASE",
]

#: Fig. 15's case, which the paper does not state: **identified by fitting the printed
#: values** (:mod:`sto.paper.fig15`, docs/fig15-identification.md), not printed. Arm
#: parameters and joint-angle end points in degrees; the optimum winds the elbow once
#: (-360 deg), the "conventional" trajectory does not (0 deg).
FIG15_CASE = {
    "mu": 1.0,
    "us_max": 1.0,
    "ue_max": 1.0,
    "problem": ProblemKind.FIXED_ENDPOINTS.value,
    "theta0_deg": (0.0, 0.0),
    "thetaf_opt_deg": (45.0, -360.0),
    "thetaf_conv_deg": (45.0, 0.0),
}


@dataclass(frozen=True)
class PublishedCase:
    figure: str
    problem: str
    mu: float | None
    us_max: float | None
    ue_max: float | None
    D: float | None
    ths_f_deg: float | None
    the_f_deg: float | None
    tf: float
    the0_rad: float | None
    ts: tuple[float, ...]
    te: tuple[float, ...]
    note: str

    #: how the paper's text names a trajectory it prints as a suboptimal local minimum
    #: (the note column of published_values.csv: Fig. 11)
    SUBOPTIMAL_NOTE = "suboptimal local minimum"

    @property
    def printed_suboptimal(self) -> bool:
        """Whether the paper prints this trajectory as a suboptimal local minimum (its
        record is then the next-best minimum: :mod:`sto.paper.cases`)."""
        return self.note.startswith(self.SUBOPTIMAL_NOTE)

    def spec(self) -> dict | None:
        """The problem of this row as record keys (the input of
        :func:`sto.arm.problems.problem_from_spec`); None for the unstated case of
        Fig. 15 (:func:`case_spec` has the identified one)."""
        if self.problem == "unstated":
            return None
        spec = {"problem": self.problem, "mu": self.mu, "us_max": self.us_max}
        spec.update(ue_max=self.ue_max, D=self.D, ths_f_deg=self.ths_f_deg)
        spec.update(the_f_deg=self.the_f_deg)
        if self.problem == ProblemKind.FIXED_ENDPOINTS:  # the printed end points start stretched
            spec.update(ths0_deg=0.0, the0_deg=0.0)
        return spec

    def build_problem(self):
        """The sto problem of this row (None for the unstated case of Fig. 15)."""
        from sto.arm.problems import problem_from_spec

        spec = self.spec()
        return None if spec is None else problem_from_spec(spec, f"published Fig. {self.figure}")

    def guess(self):
        """The printed switch times as a guess, with u_s(0) = -1, u_e(0) = +1 (the
        canonical form of sto.arm.symmetry, which the printed theta_e0 values fit)."""
        from sto.arm.guess import ArmGuess

        return ArmGuess(
            ts=list(self.ts), te=list(self.te), tf=self.tf, theta_e0=self.the0_rad, us0=-1, ue0=1
        )


def _num(s: str) -> float | None:
    return float(s) if s.strip() else None


def _times(s: str) -> tuple[float, ...]:
    return tuple(float(v) for v in s.split(";")) if s.strip() else ()


def published_cases() -> list[PublishedCase]:
    """Every row of the printed table, in the order of the paper."""
    text = files("sto").joinpath("data/published_values.csv").read_text()
    rows = csv.DictReader(text.splitlines())
    return [
        PublishedCase(
            figure=r["figure"],
            problem=r["problem"],
            mu=_num(r["mu"]),
            us_max=_num(r["us_max"]),
            ue_max=_num(r["ue_max"]),
            D=_num(r["D"]),
            ths_f_deg=_num(r["ths_f_deg"]),
            the_f_deg=_num(r["the_f_deg"]),
            tf=float(r["tf"]),
            the0_rad=_num(r["the0_rad"]),
            ts=_times(r["ts"]),
            te=_times(r["te"]),
            note=r["note"],
        )
        for r in rows
    ]


def published_case(figure: str) -> PublishedCase:
    """The printed row of ``figure`` (e.g. "5", "3a", "15opt"); InputError if unknown."""
    cases = {c.figure: c for c in published_cases()}
    if figure not in cases:
        raise InputError("figure", f"must be one of {', '.join(cases)}", figure)
    return cases[figure]


def case_spec(figure: str) -> dict:
    """The problem ``sto case FIGURE`` solves, as record keys (the input of
    :func:`sto.arm.problems.problem_from_spec`): the printed row's, or for "15opt" and
    "15conv" the identified :data:`FIG15_CASE`. Cheap (no solver is imported): the
    workflow checks its config with it every time a Snakefile is read."""
    case = published_case(figure)
    spec = case.spec()
    if spec is not None:
        return spec
    return fig15_spec("thetaf_opt_deg" if figure == "15opt" else "thetaf_conv_deg")


def fig15_spec(end: str, case: dict = FIG15_CASE) -> dict:
    """The record keys of one Fig. 15 problem of ``case`` (:data:`FIG15_CASE` or a
    variant of it): ``end`` is "thetaf_opt_deg" or "thetaf_conv_deg"."""
    (s0, e0), (sf, ef) = case["theta0_deg"], case[end]
    arm = {k: case[k] for k in ("mu", "us_max", "ue_max")}
    angles = {"ths0_deg": s0, "the0_deg": e0, "ths_f_deg": sf, "the_f_deg": ef}
    return {"problem": ProblemKind.FIXED_ENDPOINTS.value, **arm, **angles}
