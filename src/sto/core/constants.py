"""Numerical constants shared by the modules of the core, one home each.

Each constant that more than one module needs lives here, with a line saying what it
means; a module's own constants stay beside the code that uses them.
"""

from __future__ import annotations

__all__ = [
    "H_MAX",
    "NODE_TOL",
    "MERGE_TOL",
    "SAME_MINIMUM_TF",
    "FLAG_TOL",
    "SAME_SOLUTION_TF",
    "POLISH_PASSES",
    "MANY_SWITCHES",
    "JUMP_TOL",
]

H_MAX = 0.01  # largest RK4 step (time units); see tests/unit/test_simulate.py for accuracy
# a grid node this close (relative to the grid spacing) to where a step starts or to the
# end of its arc is that point itself: no step of rounding-level length, whichever side of
# the node a switch time or tf = n h falls on the machine at hand
NODE_TOL = 1e-9
MERGE_TOL = 1e-6  # consecutive switches of one control closer than this (time units) coalesce
# two minima of the search with tf this close (relative) and as many switches are one (the
# same minimum computed on two RK4 grids differs by up to ~1e-7 in tf)
SAME_MINIMUM_TF = 1e-6
# a direct-collocation tf lower than STO's by more than its mesh error + this is flagged
# (the sweeps' audit and the cross-check: a collocation tf bounds its minimum from above)
FLAG_TOL = 1e-3

# -- sweeps over the given distance D (sto.arm.sweep, sto.arm.atlas, sto.robots.regime_map)
# a tf this close (relative) to the one held at a distance is the same solution: a new
# solve replaces the held one only where it is faster by more
SAME_SOLUTION_TF = 1e-7
POLISH_PASSES = 3  # at most this many up-and-down passes of a sweep's polish
MANY_SWITCHES = 5  # this many switches of one control: a chattering (singular) arc
JUMP_TOL = 5e-4  # a best-tf change at a regime boundary above this (time units): a jump
