"""The status words of a solution, the same in Solution, JSON, tables, REPORT and README.

Kept free of heavy imports: the table and report jobs read statuses without numba or
scipy.
"""

from __future__ import annotations

__all__ = [
    "STRICT_LOCAL_MINIMUM",
    "EXTREMAL",
    "SINGULAR_APPROXIMATED",
    "NOT_CONVERGED",
    "EXTREMAL_STATUSES",
    "status_of",
    "is_extremal",
    "RESIDUAL_FLOOR",
    "residual_text",
]

# The status words, the same in Solution, JSON, tables, REPORT and README (issue 13).
STRICT_LOCAL_MINIMUM = "strict local minimum"  # first-order conditions and the SSC hold
EXTREMAL = "extremal"  # first-order conditions hold; the SSC fails or is undecided
SINGULAR_APPROXIMATED = "extremal, singular arc approximated"  # switches approximate an arc
NOT_CONVERGED = "not converged"  # followed by ": <failed checks>"
EXTREMAL_STATUSES = (STRICT_LOCAL_MINIMUM, EXTREMAL, SINGULAR_APPROXIMATED)


def status_of(cert) -> str:
    """The status word of a certificate.

    ``"not converged: <failed checks>"`` unless every first-order check passed; then
    ``"extremal, singular arc approximated"`` where |H_ui| stays near zero on an interval
    (a singular-arc candidate) and Eq. (21) is violated inside it by more than the
    switching tolerance (``cert.singular_violation``), ``"strict local minimum"`` where
    the second-order sufficient conditions hold, else ``"extremal"`` (``cert.ssc_reason``
    says whether the SSC failed or could not be decided).
    """
    if not cert.passed:
        return f"{NOT_CONVERGED}: " + ", ".join(cert.failed)
    if cert.singular_approximated:
        return SINGULAR_APPROXIMATED
    return STRICT_LOCAL_MINIMUM if cert.ssc == "holds" else EXTREMAL


#: residuals below this are rounding (a terminal residual of 3e-14 on one CPU is 2e-14 on
#: another): printed as a bound, not as digits
RESIDUAL_FLOOR = 1e-12


def residual_text(v) -> str:
    """A residual or violation as printed: ``"0"``, ``"< 1e-12"`` below
    :data:`RESIDUAL_FLOOR`, else two significant digits (``"3.7e-07"``); ``"-"`` where
    it is missing (None or NaN)."""
    if v is None or v != v:
        return "-"
    v = float(v)
    if v == 0.0:
        return "0"
    if abs(v) < RESIDUAL_FLOOR:
        return f"< {RESIDUAL_FLOOR:.0e}"
    return f"{v:.1e}"


def is_extremal(status: str) -> bool:
    """True for the statuses whose first-order conditions hold (``Solution.converged``)."""
    return status in EXTREMAL_STATUSES
