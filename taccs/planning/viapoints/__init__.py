"""Motions through via-points (method ``"viapoints"``, issue 12): OMPL per arm in joint space, Ruckig timing.

When every straight joint-space motion to the reachable targets collides (a canopy over the work site, a truss
bay), the two-phase structure is kept (arm 1 moves with arm 2 at its start, then arm 2 with arm 1 at its
target) but each arm moves along a path of straight edges through via-points, each edge certified for the
true shapes and timed by the time-optimal rest-to-rest profile. The modules, in the order they run:

* :mod:`~taccs.planning.viapoints.targets`: targets clear at the target and the hand-over, best lower bound
  first;
* :mod:`~taccs.planning.viapoints.checks`: the planning model (certified envelope bound per state and per
  edge, batched);
* :mod:`~taccs.planning.viapoints.arm_path`: OMPL's RRT-Connect per arm, seeded, then
  :mod:`~taccs.planning.viapoints.shortcut` (shortening for F);
* :mod:`~taccs.planning.viapoints.timing`: rest-to-rest durations, F;
* :mod:`~taccs.planning.viapoints.planner`: :func:`plan_viapoints`, the method (best of straight and
  via-point motions, failures that say which they were).
"""

from taccs.planning.viapoints.arm_path import ArmPath, ArmSearch, seed_ompl
from taccs.planning.viapoints.planner import plan_viapoints
from taccs.planning.viapoints.targets import TargetScreen, screen_targets
from taccs.planning.viapoints.timing import timed_motion

__all__ = [
    "ArmPath",
    "TargetScreen",
    "ArmSearch",
    "plan_viapoints",
    "screen_targets",
    "seed_ompl",
    "timed_motion",
]
