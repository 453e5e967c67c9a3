"""The paper's classical force controllers and their LMI gain synthesis.

* :class:`baselines.design1.Design1`: feedback linearization + PI + nonlinear damping;
* :class:`baselines.design2.Design2`: the pure linear PI;
* :mod:`baselines.lmi`: D-region pole-clustering synthesis with cvxpy.
"""

from __future__ import annotations

from .design1 import Design1
from .design2 import Design2
from .rollout import ClosedLoopRun, simulate

__all__ = ["Design1", "Design2", "ClosedLoopRun", "simulate"]
