"""D-region geometry and the poles of the uncertain force loop (no solver needed).

The linear part of the force error dynamics is ``X' = (A - b B K) X`` with
``X = (int F~ dt, F~)``, ``A = [[0, 1], [0, 0]]``, ``B = [0, 1]^T`` and an uncertain input gain
``b`` in an interval; :class:`DRegion` is the strip-and-sector region the poles must stay in,
:func:`closed_loop_poles` the poles for given ``K`` and ``b``, :func:`d_stability_margin` and
:func:`dstable_interval` how far inside (or outside) they stay over an interval.  Also the
uncertainty of Table 2 (:data:`BETA_RANGE`, :data:`BETA_TILDE_RANGE`) and the paper's gains
(defined in :mod:`pneumatic_env.controllers.design1` and :mod:`pneumatic_env.controllers.design2`, named here for the LMI
reports).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pneumatic_env.controllers.design1 import PAPER_K
from pneumatic_env.controllers.design2 import PAPER_KI, PAPER_KP
from pneumatic_env.controllers.nominal import TABLE2_BETA_N
from pneumatic_env.exceptions import ConfigError, InfeasibleRegionError

__all__ = [
    "BETA_RANGE",
    "BETA_NOMINAL",
    "BETA_TILDE_RANGE",
    "PAPER_K_DESIGN1",
    "PAPER_KP_DESIGN2",
    "PAPER_KI_DESIGN2",
    "DRegion",
    "closed_loop_poles",
    "d_stability_margin",
    "dstable_interval",
]

#: Table 2: bounds of the lumped flow coefficient beta (dimensionless).
BETA_RANGE: tuple[float, float] = (0.075, 1.3297)
#: Table 2: nominal beta_n (dimensionless), :data:`pneumatic_env.controllers.nominal.TABLE2_BETA_N`.
BETA_NOMINAL: float = TABLE2_BETA_N
#: Multiplicative uncertainty beta~ = beta / beta_n of Design 1, ~ (0.1068, 1.8933).
BETA_TILDE_RANGE: tuple[float, float] = (BETA_RANGE[0] / BETA_NOMINAL, BETA_RANGE[1] / BETA_NOMINAL)
#: Paper Sec. 6, Design 1: K = [k_1, k_2] on X = (int F~, F~), in (1/s^2, 1/s)
#: (:data:`pneumatic_env.controllers.design1.PAPER_K`).
PAPER_K_DESIGN1: tuple[float, float] = PAPER_K
#: Paper Sec. 6, Design 2 as printed: proportional gain K_p in m/N (:data:`pneumatic_env.controllers.design2.PAPER_KP`).
PAPER_KP_DESIGN2: float = PAPER_KP
#: Paper Sec. 6, Design 2 as printed: integral gain K_i in m/(N s) (:data:`pneumatic_env.controllers.design2.PAPER_KI`).
PAPER_KI_DESIGN2: float = PAPER_KI

#: The double integrator of the force error: X' = A X + B b v with X = (int F~, F~).
_A = np.array([[0.0, 1.0], [0.0, 0.0]])
_B = np.array([[0.0], [1.0]])


def _readonly(a: ArrayLike, dtype: Any = None, shape: tuple[int, ...] | None = None) -> np.ndarray:
    out = np.array(a, dtype=dtype, copy=True)
    if shape is not None:
        out = out.reshape(shape)
    out.setflags(write=False)
    return out



# ----------------------------------------------------------------------------------------------
# D-region
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DRegion:
    """LMI region: strip ``lambda_min <= Re s <= lambda_max`` and sector of half-angle theta.

    ``lambda_min`` and ``lambda_max`` are in rad/s, ``theta`` in rad, measured from the negative
    real axis (``|Im s| <= tan(theta) (-Re s)``, i.e. damping ratio >= cos(theta)).  Ill-formed
    regions (empty strip, strip touching the imaginary axis, degenerate sector) are refused with
    :class:`~pneumatic_env.exceptions.InfeasibleRegionError`.
    """

    lambda_min: float
    lambda_max: float
    theta: float

    def __post_init__(self) -> None:
        for name in ("lambda_min", "lambda_max", "theta"):
            val = getattr(self, name)
            if isinstance(val, bool) or not isinstance(val, int | float | np.floating | np.integer):
                raise InfeasibleRegionError(f"DRegion.{name}={val!r}: must be a real number")
            if not math.isfinite(float(val)):
                raise InfeasibleRegionError(f"DRegion.{name}={val!r}: must be finite")
            object.__setattr__(self, name, float(val))
        if not self.lambda_min < self.lambda_max:
            raise InfeasibleRegionError(
                f"lambda_min={self.lambda_min} rad/s must be < lambda_max={self.lambda_max} rad/s:"
                " the vertical strip of the D-region is empty"
            )
        if not self.lambda_max < 0.0:
            raise InfeasibleRegionError(
                f"lambda_max={self.lambda_max} rad/s must be < 0: the strip must lie in the open"
                " left half-plane (it bounds the slowest decay rate)"
            )
        if not 0.0 < self.theta < math.pi / 2:
            raise InfeasibleRegionError(
                f"theta={self.theta} rad must lie in (0, pi/2): the conic sector is degenerate"
                " (theta = 0 is the real axis only, theta >= pi/2 is no constraint at all)"
            )

    @classmethod
    def paper(cls) -> DRegion:
        """Paper Sec. 6: lambda_min = -120 rad/s, lambda_max = -2 rad/s, theta = arccos(0.7)."""
        return cls(-120.0, -2.0, math.acos(0.7))

    @property
    def min_damping(self) -> float:
        """Smallest damping ratio allowed by the sector, ``cos(theta)`` (dimensionless)."""
        return math.cos(self.theta)

    def distance(self, poles: ArrayLike) -> np.ndarray:
        """Signed distance (rad/s) of each pole to the boundary; positive inside.

        The region is an intersection of half-planes (two vertical lines and the two sector
        rays), so the distance is the minimum of the signed distances to these lines: exact
        Euclidean distance to the boundary for poles inside, a negative number for poles outside.
        """
        s = np.asarray(poles, dtype=complex)
        re, im = s.real, np.abs(s.imag)
        d_left = re - self.lambda_min
        d_right = self.lambda_max - re
        d_sector = -(re * math.sin(self.theta) + im * math.cos(self.theta))
        return np.minimum(np.minimum(d_left, d_right), d_sector)

    def contains(self, poles: ArrayLike, tol: float = 0.0) -> bool:
        """Return True if every pole lies in D, allowing ``tol`` rad/s outside the boundary."""
        d = self.distance(poles)
        return bool(d.size == 0 or np.min(d) >= -tol)

    def shrunk(self, fraction: float) -> DRegion:
        """Return a region strictly inside this one (``fraction`` dimensionless, in [0, 1)).

        Each bound moves inwards by ``fraction`` of itself: ``lambda_min (1 - fraction)``,
        ``lambda_max (1 + fraction)``, ``theta (1 - fraction)``.
        """
        if not 0.0 <= fraction < 1.0:
            raise ConfigError(f"backoff fraction={fraction}: must lie in [0, 1)")
        return DRegion(
            self.lambda_min * (1.0 - fraction),
            self.lambda_max * (1.0 + fraction),
            self.theta * (1.0 - fraction),
        )

    def to_dict(self) -> dict[str, float]:
        """Plain dict (rad/s, rad/s, rad) for JSON."""
        return {"lambda_min": self.lambda_min, "lambda_max": self.lambda_max, "theta": self.theta}


# ----------------------------------------------------------------------------------------------
# Closed-loop poles and margins
# ----------------------------------------------------------------------------------------------
def _gain_vector(K: ArrayLike) -> np.ndarray:
    k = np.asarray(K, dtype=float).reshape(-1)
    if k.shape != (2,) or not np.all(np.isfinite(k)):
        raise ConfigError(f"K={K!r}: must be two finite numbers [k_integral, k_proportional]")
    return k


def closed_loop_poles(K: ArrayLike, beta_tilde: ArrayLike) -> np.ndarray:
    """Eigenvalues (rad/s) of ``A - b B K`` for the gain(s) ``b = beta_tilde``.

    ``K`` is ``[k_1, k_2]`` on ``X = (int F~, F~)``; the characteristic polynomial is
    ``s^2 + b k_2 s + b k_1``.  A scalar ``beta_tilde`` gives shape ``(2,)``, an array of shape
    ``(n,)`` gives ``(n, 2)``; each row is sorted by real part (fastest first), then imaginary.
    """
    k = _gain_vector(K)
    b = np.asarray(beta_tilde, dtype=float)
    scalar = b.ndim == 0
    b = b.reshape(-1)
    mats = np.broadcast_to(_A, (b.size, 2, 2)).copy()
    mats[:, 1, :] -= b[:, None] * k[None, :]
    poles = np.sort(np.linalg.eigvals(mats), axis=1)
    return poles[0] if scalar else poles


def _check_range(gain_range: Sequence[float], what: str = "beta_tilde_range") -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in gain_range)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{what}={gain_range!r}: must be a pair (min, max)") from exc
    if not (math.isfinite(lo) and math.isfinite(hi)) or not 0.0 < lo <= hi:
        raise ConfigError(f"{what}=({lo}, {hi}): need finite 0 < min <= max")
    return lo, hi


def _grid(lo: float, hi: float, grid: int) -> np.ndarray:
    if isinstance(grid, bool) or int(grid) != grid or grid < 2:
        raise ConfigError(f"grid={grid!r}: need an integer >= 2")
    return np.linspace(lo, hi, int(grid))


def d_stability_margin(
    K: ArrayLike,
    region: DRegion,
    beta_tilde_range: Sequence[float] = BETA_TILDE_RANGE,
    grid: int = 2001,
) -> float:
    """Smallest signed distance (rad/s) of any closed-loop pole to the D-region boundary.

    Poles of ``A - b B K`` for ``grid`` values of ``b`` evenly spaced over ``beta_tilde_range``
    (endpoints included).  Positive: every pole inside; negative: some pole outside (the paper's
    Design 1 ``K`` gives about -19.4 rad/s on the Table 2 range).
    """
    lo, hi = _check_range(beta_tilde_range)
    poles = closed_loop_poles(K, _grid(lo, hi, grid))
    return float(np.min(region.distance(poles)))


def dstable_interval(
    K: ArrayLike, region: DRegion, b_lo: float, b_hi: float, grid: int = 4001
) -> tuple[float, float] | None:
    """First and last ``b`` of a log-spaced grid over ``[b_lo, b_hi]`` with all poles in D.

    ``None`` if no grid point is D-stable.  For the double integrator with PI feedback the
    D-stable set of ``b`` is an interval (damping and fast pole grow with ``b``, the slow pole
    first grows then shrinks), so this is that interval to grid resolution (units of ``b``).
    """
    lo, hi = _check_range((b_lo, b_hi), "b range")
    bs = np.geomspace(lo, hi, max(int(grid), 2))
    inside = np.min(region.distance(closed_loop_poles(K, bs)), axis=1) >= 0.0
    if not np.any(inside):
        return None
    idx = np.flatnonzero(inside)
    return float(bs[idx[0]]), float(bs[idx[-1]])



def _poles_json(poles: ArrayLike) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in np.asarray(poles, dtype=complex).reshape(-1)]
