"""sto: Switch Time Optimization for time-optimal bang-bang control.

A reproduction of E.-B. Meier and A. E. Bryson Jr., "Efficient Algorithm for Time-Optimal
Control of a Two-Link Manipulator", J. Guidance, Control, and Dynamics (1990).

>>> import sto
>>> arm = sto.TwoLinkArm(mu=1.0)
>>> sol = sto.solve(sto.GivenDistance(arm, 1.4),
...                 sto.Guess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16))
>>> round(sol.tf, 2), sol.status
(2.16, 'strict local minimum')
"""

from importlib import import_module
from typing import TYPE_CHECKING

# Public names, imported on first use (PEP 562): `sto table ...` or `sto figure ...` jobs
# of the workflow then do not pay for numba and scipy, nor solver jobs for matplotlib.
_LAZY = {
    "solve": "api",
    "InputError": "errors",
    "TwoLinkArm": "arm.model",
    "distance": "arm.geometry",
    "tip_position": "arm.geometry",
    "Certificate": "core.pontryagin",
    "Tolerances": "core.pontryagin",
    "FixedEndpoints": "arm.problems",
    "GivenDistance": "arm.problems",
    "RestToRest": "examples.double_integrator",
    "Guess": "arm.guess",
    "Solution": "core.solution",
    "BangBangSystem": "core.system",
    "SymbolicSystem": "core.symbolic",
    "SymbolicProblem": "core.symbolic",
    "fixed_endpoints": "core.symbolic",
    "DoubleIntegrator": "examples.double_integrator",
}

_ATTR = {"Guess": "ArmGuess"}  # a public name that is another name in its module

if TYPE_CHECKING:  # what the lazy names are, for type checkers and IDEs
    from sto.api import solve
    from sto.arm.geometry import distance, tip_position
    from sto.arm.guess import ArmGuess as Guess
    from sto.arm.model import TwoLinkArm
    from sto.arm.problems import FixedEndpoints, GivenDistance
    from sto.core.pontryagin import Certificate, Tolerances
    from sto.core.solution import Solution
    from sto.core.symbolic import SymbolicProblem, SymbolicSystem, fixed_endpoints
    from sto.core.system import BangBangSystem
    from sto.errors import InputError
    from sto.examples.double_integrator import DoubleIntegrator, RestToRest

__all__ = [*sorted(_LAZY), "__version__"]


def _version() -> str:
    """The installed distribution's version (importlib.metadata: ~0.1 s of CPU to import,
    so looked up on first use, not by every `import sto`)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("sto")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0.0.0"


def __getattr__(name: str):
    if name == "__version__":
        value = globals()["__version__"] = _version()
        return value
    if name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), _ATTR.get(name, name))
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sto' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
