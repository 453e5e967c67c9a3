"""The envelope of Design 2's input gain ``b = beta h`` over the operating set (N/(s m)).

Volume variation neglected, ``dF/dt = beta h(P_l, P_r, x, sgn u) u`` (eq. 10).  ``h`` is the
kernel's own :func:`pneumatic_env.kernel.force_h` (the valve flow function with choked and
subsonic flow and flow reversal, the chamber volumes), evaluated on a grid by one jitted loop,
so the envelope and the simulated plant share one definition of the valve physics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from baselines.lmi.region import BETA_RANGE, _check_range
from pneumatic_env import kernel as K
from pneumatic_env.exceptions import ConfigError, SynthesisError
from pneumatic_env.params import PlantParams

__all__ = ["Design2Envelope", "design2_envelope", "input_gain_h"]


@njit(cache=True, error_model="numpy")
def _force_h_grid(pl: np.ndarray, pr: np.ndarray, x: np.ndarray, sg: np.ndarray, p: np.ndarray,
                  out: np.ndarray) -> None:
    for i in range(pl.size):
        out[i] = K.force_h(pl[i], pr[i], x[i], sg[i], p)


def input_gain_h(
    p_left: ArrayLike, p_right: ArrayLike, x: ArrayLike, sgn_u: ArrayLike, params: PlantParams
) -> np.ndarray:
    """``h`` of eq. 10 in N/(s m) (``dF/dt = beta h u`` with volume variation neglected).

    ``h u = S_l sqrt(R T_a) W |u| f_l / V_l - S_r sqrt(R T_a) W |u| f_r / V_r`` with
    ``V_l = V_d,l + S_l x`` and ``V_r = V_d,r + S_r (L - x)``; for ``u > 0`` the left chamber is
    fed from the supply and the right one vents to the exhaust, for ``u < 0`` the ports swap.
    Pressures in Pa (absolute), ``x`` in m, ``sgn_u`` = +-1 (the sign of the spool command);
    the arguments broadcast against each other.  Evaluates :func:`pneumatic_env.kernel.force_h`
    point by point.
    """
    pl, pr, xx, sg = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (p_left, p_right, x, sgn_u)))
    if not np.all(np.abs(sg) == 1.0):
        raise ConfigError("input_gain_h: sgn_u must be +1 or -1 (the direction of the spool command)")
    out = np.empty(pl.size)
    _force_h_grid(np.ascontiguousarray(pl).ravel(), np.ascontiguousarray(pr).ravel(),
                  np.ascontiguousarray(xx).ravel(), np.ascontiguousarray(sg).ravel(), params.to_array(), out)
    return out.reshape(pl.shape)


@dataclass(frozen=True)
class Design2Envelope:
    """Sampled interval of the Design 2 input gain ``b = beta h`` (N/(s m)).

    ``h_min``/``h_max`` (N/(s m)) over the sampled operating set, ``b_min = beta_min h_min``,
    ``b_max = beta_max h_max``; ``argmin``/``argmax`` are the operating points
    ``(P_l [Pa], P_r [Pa], x [m], sgn u)`` where ``h`` is smallest/largest.  The bounds are grid
    estimates of the true extremes (the grid includes the boundary of the operating set).
    """

    b_min: float
    b_max: float
    h_min: float
    h_max: float
    beta_range: tuple[float, float]
    force_max: float
    pressure_margin: float
    position_range: tuple[float, float]
    samples: int
    argmin: tuple[float, float, float, float]
    argmax: tuple[float, float, float, float]

    @property
    def gain_range(self) -> tuple[float, float]:
        """``(b_min, b_max)`` in N/(s m)."""
        return (self.b_min, self.b_max)

    @property
    def ratio(self) -> float:
        """Uncertainty ratio ``b_max / b_min`` (dimensionless)."""
        return self.b_max / self.b_min

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return {
            "b_min": self.b_min, "b_max": self.b_max, "ratio": self.ratio,
            "h_min": self.h_min, "h_max": self.h_max, "beta_range": list(self.beta_range),
            "force_max": self.force_max, "pressure_margin": self.pressure_margin,
            "position_range": list(self.position_range), "samples": self.samples,
            "argmin_Pl_Pr_x_sgn": list(self.argmin), "argmax_Pl_Pr_x_sgn": list(self.argmax),
        }


def design2_envelope(
    params: PlantParams | None = None,
    force_max: float = 110.0,
    pressure_margin: float = 10e3,
    beta_range: Sequence[float] = BETA_RANGE,
    position_range: Sequence[float] | None = None,
    samples: int = 61,
) -> Design2Envelope:
    """Polytope (interval) of the input gain ``b = beta h`` of Design 2, in N/(s m).

    Volume variation neglected: ``dF/dt = beta h(P_l, P_r, x, sgn u) u``.  Sampled set:
    ``|S_l P_l - S_r P_r| <= force_max`` (N), both pressures in
    ``[P_e + pressure_margin, P_s - pressure_margin]`` (Pa; default margin 10 kPa, a project
    ASSUMPTION: a chamber is never held exactly at supply or exhaust), ``x`` over
    ``position_range`` (m; default the full stroke ``[0, L]``), both signs of ``u``, and
    ``beta`` over ``beta_range`` (Table 2 by default; ``b`` is linear in ``beta``, so only its
    ends matter).  ``samples`` points per axis, boundary included.

    The full default envelope has ``b_max / b_min`` of about 200, beyond the ratio any PI gain
    can handle in the paper's region (<= 60, and <= ~30.5 with the LMIs).  Narrow it to get a
    feasible design, e.g. ``beta_range=(0.7023, 0.7023)`` (beta known: ratio ~ 11.5 over the
    whole stroke) or a band of beta and positions.
    """
    p = PlantParams() if params is None else params
    if not (math.isfinite(force_max) and force_max > 0.0):
        raise ConfigError(f"force_max={force_max}: must be > 0 N")
    lo_p = p.exhaust_pressure + pressure_margin
    hi_p = p.supply_pressure - pressure_margin
    if not (math.isfinite(pressure_margin) and pressure_margin >= 0.0) or lo_p >= hi_p:
        raise ConfigError(
            f"pressure_margin={pressure_margin} Pa: must be >= 0 and leave P_e + margin <"
            f" P_s - margin ({p.exhaust_pressure} Pa, {p.supply_pressure} Pa)"
        )
    beta_lo, beta_hi = _check_range(beta_range, "beta_range")
    x_lo, x_hi = (0.0, p.stroke) if position_range is None else (float(v) for v in position_range)
    if not 0.0 <= x_lo <= x_hi <= p.stroke:
        raise ConfigError(f"position_range=({x_lo}, {x_hi}) m: must lie within [0, {p.stroke}]")
    if isinstance(samples, bool) or int(samples) != samples or samples < 3:
        raise ConfigError(f"samples={samples!r}: need an integer >= 3")
    n = int(samples)
    s_l, s_r = p.area_left, p.area_right
    forces = np.linspace(-force_max, force_max, n)
    # (a) P_l grid x force grid (lines |F| = force_max included); (b) P_r on its bounds.
    pl_a, f_a = np.meshgrid(np.linspace(lo_p, hi_p, n), forces, indexing="ij")
    pr_a = (s_l * pl_a - f_a) / s_r
    pr_b, f_b = np.meshgrid(np.array([lo_p, hi_p]), forces, indexing="ij")
    pl_b = (s_r * pr_b + f_b) / s_l
    pl = np.concatenate([pl_a.ravel(), pl_b.ravel()])
    pr = np.concatenate([pr_a.ravel(), pr_b.ravel()])
    tol = 1e-9 * hi_p
    ok = (pl >= lo_p - tol) & (pl <= hi_p + tol) & (pr >= lo_p - tol) & (pr <= hi_p + tol)
    if not np.any(ok):
        raise ConfigError("design2_envelope: the operating set is empty (force/pressure bounds)")
    pl, pr = np.clip(pl[ok], lo_p, hi_p), np.clip(pr[ok], lo_p, hi_p)
    xs = np.linspace(x_lo, x_hi, n)
    PL = np.broadcast_to(pl[:, None, None], (pl.size, n, 2))
    PR = np.broadcast_to(pr[:, None, None], (pl.size, n, 2))
    X = np.broadcast_to(xs[None, :, None], (pl.size, n, 2))
    SG = np.broadcast_to(np.array([-1.0, 1.0])[None, None, :], (pl.size, n, 2))
    h = input_gain_h(PL, PR, X, SG, p)
    if not np.all(np.isfinite(h)) or np.min(h) <= 0.0:
        raise SynthesisError("design2_envelope: h <= 0 somewhere in the operating set")
    i_min, i_max = np.unravel_index(np.argmin(h), h.shape), np.unravel_index(np.argmax(h), h.shape)

    def _pt(i: tuple[Any, ...]) -> tuple[float, float, float, float]:
        return (float(PL[i]), float(PR[i]), float(X[i]), float(SG[i]))

    h_min, h_max = float(h[i_min]), float(h[i_max])
    return Design2Envelope(
        b_min=beta_lo * h_min,
        b_max=beta_hi * h_max,
        h_min=h_min,
        h_max=h_max,
        beta_range=(beta_lo, beta_hi),
        force_max=float(force_max),
        pressure_margin=float(pressure_margin),
        position_range=(x_lo, x_hi),
        samples=n,
        argmin=_pt(i_min),
        argmax=_pt(i_max),
    )
