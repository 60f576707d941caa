"""sto: Switch Time Optimization for time-optimal bang-bang control.

A reproduction of E.-B. Meier and A. E. Bryson Jr., "Efficient Algorithm for Time-Optimal
Control of a Two-Link Manipulator", J. Guidance, Control, and Dynamics (1990).

>>> import sto
>>> arm = sto.TwoLinkArm(mu=1.0)
>>> sol = sto.solve(sto.GivenDistance(arm, 1.4),
...                 sto.Guess(ts=[1.08], te=[0.56], tf=2.16, theta_e0=0.16))
>>> round(sol.tf, 2), sol.status
(2.16, 'converged')
"""

from importlib.metadata import PackageNotFoundError, version

from .api import solve
from .errors import InputError
from .model import TwoLinkArm, distance, tip_position
from .pontryagin import Certificate, Tolerances
from .problems import FixedEndpoints, GivenDistance, RestToRest
from .solution import Guess, Solution
from .system import BangBangSystem, DoubleIntegrator

try:
    __version__ = version("sto")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = [
    "BangBangSystem",
    "Certificate",
    "DoubleIntegrator",
    "FixedEndpoints",
    "GivenDistance",
    "Guess",
    "InputError",
    "RestToRest",
    "Solution",
    "Tolerances",
    "TwoLinkArm",
    "distance",
    "solve",
    "tip_position",
    "__version__",
]
