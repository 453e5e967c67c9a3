"""Robust pole-clustering (D-stability) synthesis of the force-loop gains by LMIs.

Paper Sec. 5 (eqs. 19-27) and ``docs/model.md`` sec. 11.  The linear part of the force error
dynamics is the double integrator ``X' = (A - b B K) X`` with ``X = (int F~ dt, F~)`` in
``(N s, N)``, ``A = [[0, 1], [0, 0]]``, ``B = [0, 1]^T`` and an uncertain scalar input gain
``b`` in a known interval:

* Design 1 (feedback linearisation + PI + nonlinear damping): ``b = beta~ = beta / beta_n``
  (dimensionless, Table 2 gives ``[0.1068, 1.8933]``) and ``K = [k_1, k_2]`` in
  ``(1/s^2, 1/s)``, ``v_1 = F'_d - K X``.
* Design 2 (pure linear PI, volume variation neglected): ``b = beta h(P_l, P_r, x, sgn u)``
  in N/(s m) and ``K = [K_i, K_p]`` in ``(m/(N s), m/N)``, ``u = -K_p F~ - K_i int F~ dt``.

The D-region is the strip ``lambda_min <= Re s <= lambda_max`` intersected with the sector
``|Im s| <= tan(theta) (-Re s)`` (damping ratio >= cos theta).  The LMIs are written in
``P = P^T > 0`` and ``W = K P`` (Chilali-Gahinet), imposed at both vertices of the gain
interval (they are affine in ``b``, so the whole interval is covered by one common ``P``), and
every answer is re-checked with numpy eigenvalues on a dense grid of ``b``.

Two facts found with this module (see :func:`run_synthesize`):

* The paper's Design 1 gain ``K = [177.8, 74.9]`` has its fast pole at about -139.4 rad/s at
  ``beta~_max = 1.8933``, outside ``lambda_min = -120``: it is not D-stable over the full
  Table 2 range, so its margin is negative.
* Any ``K`` that keeps both poles in the strip for every ``b`` in ``[b_min, b_max]`` needs
  ``b_max / b_min <= lambda_min / lambda_max`` (the pole sum is ``-b k_2``; both real parts
  lie in the strip).  With a common ``P`` the LMIs of the paper region are feasible up to a
  ratio of about 30.5 (:func:`max_uncertainty_ratio`).  The Design 2 envelope of Table 2
  (``beta`` in [0.075, 1.3297], full stroke, ``|F| <= 110`` N) has a ratio of about 200, so
  Design 2 on the paper region is infeasible for *any* PI gain; :func:`design2_envelope`
  takes narrower ``beta_range`` / ``position_range`` arguments to get a feasible design.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast, get_args

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from pneumatic_env.exceptions import (
    ConfigError,
    InfeasibleRegionError,
    SolverError,
    SynthesisError,
)
from pneumatic_env.params import PlantParams, flow_constants

__all__ = [
    "BETA_RANGE",
    "BETA_NOMINAL",
    "BETA_TILDE_RANGE",
    "PAPER_K_DESIGN1",
    "PAPER_KP_DESIGN2",
    "PAPER_KI_DESIGN2",
    "Objective",
    "DESIGN2_FALLBACK",
    "DRegion",
    "LmiResult",
    "Design2Envelope",
    "synthesize_gains",
    "synthesize_design2",
    "design2_envelope",
    "compare_design2",
    "closed_loop_poles",
    "d_stability_margin",
    "dstable_interval",
    "max_uncertainty_ratio",
    "plot_dregion",
    "run_synthesize",
]

#: Table 2: bounds of the lumped flow coefficient beta (dimensionless).
BETA_RANGE: tuple[float, float] = (0.075, 1.3297)
#: Table 2: nominal beta_n (dimensionless).
BETA_NOMINAL: float = 0.7023
#: Multiplicative uncertainty beta~ = beta / beta_n of Design 1, ~ (0.1068, 1.8933).
BETA_TILDE_RANGE: tuple[float, float] = (BETA_RANGE[0] / BETA_NOMINAL, BETA_RANGE[1] / BETA_NOMINAL)
#: Paper Sec. 6, Design 1: K = [k_1, k_2] on X = (int F~, F~), in (1/s^2, 1/s).
PAPER_K_DESIGN1: tuple[float, float] = (177.8, 74.9)
#: Paper Sec. 6, Design 2 as printed: proportional gain K_p in m/N.
PAPER_KP_DESIGN2: float = 11.17e-6
#: Paper Sec. 6, Design 2 as printed: integral gain K_i in m/(N s).
PAPER_KI_DESIGN2: float = 3.21e-6

Objective = Literal["feasibility", "fastest_decay", "min_gain"]
_OBJECTIVES: tuple[str, ...] = get_args(Objective)

_A = np.array([[0.0, 1.0], [0.0, 0.0]])
_B = np.array([[0.0], [1.0]])
_I2 = np.eye(2)
_I4 = np.eye(4)
_FEASIBLE = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
_INFEASIBLE = (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE)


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


# ----------------------------------------------------------------------------------------------
# Result
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class LmiResult:
    """Outcome of an LMI synthesis, re-checked by eigenvalues (arrays are read-only copies).

    ``K`` (2,): Design 1 ``[k_1, k_2]`` in (1/s^2, 1/s); Design 2 ``[K_i, K_p]`` in
    (m/(N s), m/N).  ``P`` (2, 2): Lyapunov matrix of the LMIs, normalised to ``trace P = 1``
    (the Lyapunov function is ``X^T P^-1 X / 2``; the ``kappa`` of eq. 17 is defined with respect
    to this ``P``).  ``status``: cvxpy status of the final solve.  ``margin``: smallest signed
    distance (rad/s) of a grid pole to the D-region boundary, positive inside.  ``poles_min`` /
    ``poles_max``: poles (rad/s) at the lower / upper end of ``beta_tilde_range``, which holds
    beta~ (dimensionless) for Design 1 and ``(b_min, b_max)`` in N/(s m) for Design 2.
    ``decay_rate``: ``-max Re`` of the grid poles (rad/s).  ``objective_value``: slack ``t`` for
    "feasibility", guaranteed decay bound ``sigma`` (rad/s) for "fastest_decay", the bound
    ``sqrt(mu) >= ||K||_2`` for "min_gain" (units of ``K``).
    """

    K: np.ndarray
    P: np.ndarray
    status: str
    margin: float
    poles_min: np.ndarray
    poles_max: np.ndarray
    beta_tilde_range: tuple[float, float]
    region: DRegion
    objective: str
    design: str = "design1"
    decay_rate: float = float("nan")
    objective_value: float = float("nan")
    grid: int = 2001

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _readonly(self.K, float, (2,)))
        object.__setattr__(self, "P", _readonly(self.P, float, (2, 2)))
        object.__setattr__(self, "poles_min", _readonly(self.poles_min, complex))
        object.__setattr__(self, "poles_max", _readonly(self.poles_max, complex))
        lo, hi = self.beta_tilde_range
        object.__setattr__(self, "beta_tilde_range", (float(lo), float(hi)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (complex poles as ``[re, im]`` pairs)."""
        return {
            "design": self.design,
            "objective": self.objective,
            "status": self.status,
            "K": self.K.tolist(),
            "P": self.P.tolist(),
            "margin": self.margin,
            "decay_rate": self.decay_rate,
            "objective_value": self.objective_value,
            "poles_min": _poles_json(self.poles_min),
            "poles_max": _poles_json(self.poles_max),
            "beta_tilde_range": list(self.beta_tilde_range),
            "region": self.region.to_dict(),
        }


def _poles_json(poles: ArrayLike) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in np.asarray(poles, dtype=complex).reshape(-1)]


# ----------------------------------------------------------------------------------------------
# LMI core (on a normalised gain interval)
# ----------------------------------------------------------------------------------------------
def _region_lmis(
    P: cp.Expression,
    W: cp.Expression,
    b: float,
    lambda_min: float,
    lambda_max: float | None,
    theta: float,
    margin: cp.Expression | float,
    decay: cp.Expression | None = None,
) -> list[cp.Constraint]:
    """Eqs. 25-27 at one vertex ``b``; ``decay`` (a parameter sigma) replaces ``-lambda_max``."""
    M = _A @ P + P @ _A.T - b * (_B @ W + W.T @ _B.T)
    N = _A @ P - P @ _A.T - b * (_B @ W - W.T @ _B.T)
    s, c = math.sin(theta), math.cos(theta)
    cons = [M - 2.0 * lambda_min * P >> margin * _I2]
    if decay is not None:
        cons.append(M + 2.0 * decay * P << -margin * _I2)
    else:
        assert lambda_max is not None
        cons.append(M - 2.0 * lambda_max * P << -margin * _I2)
    cons.append(cp.bmat([[s * M, c * N], [-c * N, s * M]]) << -margin * _I4)
    return cons


def _solve(problem: cp.Problem, solver: str, what: str) -> None:
    try:
        with warnings.catch_warnings():
            # "Solution may be inaccurate": the status is checked and every K is re-verified.
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=solver)
    except cp.error.SolverError as exc:
        raise SolverError(f"{what}: solver {solver} failed ({exc})") from exc
    if problem.status not in _FEASIBLE and problem.status not in _INFEASIBLE:
        raise SolverError(f"{what}: solver {solver} returned status {problem.status!r}")


class _SlackProblem:
    """Phase-1 problem: maximise the slack ``t`` added to every margin, ``trace P = 1``.

    It is always strictly feasible (``t`` is free below), so the solver never has to certify
    infeasibility: the LMIs with ``margin`` are feasible iff ``t* >= 0``.  The ``trace P = 1``
    normalisation bounds ``t`` by ``(lambda_max - lambda_min) / 2`` (subtract the two strip
    LMIs); the explicit cap restates that bound.  ``sigma`` (optional) is a parameter that
    replaces ``-lambda_max`` for the decay-rate bisection.
    """

    def __init__(
        self, region: DRegion, b_range: tuple[float, float], margin: float, with_decay: bool
    ) -> None:
        self.P = cp.Variable((2, 2), symmetric=True)
        self.W = cp.Variable((1, 2))
        self.t = cp.Variable()
        self.sigma = cp.Parameter(nonneg=True) if with_decay else None
        cap = 0.5 * (region.lambda_max - region.lambda_min)
        m = margin + self.t
        cons: list[cp.Constraint] = [
            self.P >> margin * _I2,
            cp.trace(self.P) == 1.0,
            self.t <= cap,
        ]
        for b in sorted(set(b_range)):
            cons += _region_lmis(
                self.P, self.W, b, region.lambda_min, region.lambda_max, region.theta, m,
                self.sigma,
            )
        self.problem = cp.Problem(cp.Maximize(self.t), cons)

    def solve(self, solver: str, what: str, sigma: float | None = None) -> float:
        if sigma is not None:
            assert self.sigma is not None
            self.sigma.value = sigma
        _solve(self.problem, solver, what)
        if self.problem.status in _INFEASIBLE:
            # Cannot happen for a strictly feasible problem; treat as a solver fault.
            raise SolverError(f"{what}: phase-1 problem reported {self.problem.status!r}")
        return float(self.t.value)

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        P = np.asarray(self.P.value, dtype=float)
        W = np.asarray(self.W.value, dtype=float).reshape(1, 2)
        return (W @ np.linalg.inv(P)).reshape(2), P


def _infeasible_message(region: DRegion, b_range: tuple[float, float], what: str, detail: str) -> str:
    ratio = b_range[1] / b_range[0]
    strip_ratio = region.lambda_min / region.lambda_max
    return (
        f"{what}: no gain places every pole of A - b B K in D(lambda_min={region.lambda_min:g},"
        f" lambda_max={region.lambda_max:g} rad/s, theta={region.theta:.4g} rad) for all b in"
        f" [{b_range[0]:.6g}, {b_range[1]:.6g}] (uncertainty ratio {ratio:.4g}); {detail}."
        f" Necessary for any K: ratio <= lambda_min/lambda_max = {strip_ratio:.4g}."
        " Hint: the strip is too thin or the sector too narrow for this uncertainty ratio;"
        " widen the strip, open the sector, or narrow the gain range."
    )


def _necessary_check(region: DRegion, b_range: tuple[float, float], what: str) -> None:
    # The pole sum is -b k_2 and both real parts lie in the strip, so
    # 2 lambda_min <= -b k_2 <= 2 lambda_max for all b: b_max/b_min <= lambda_min/lambda_max.
    if b_range[1] / b_range[0] > region.lambda_min / region.lambda_max * (1.0 + 1e-12):
        raise InfeasibleRegionError(
            _infeasible_message(region, b_range, what, "the strip condition alone fails")
        )


def _lmi_core(
    region: DRegion,
    b_range: tuple[float, float],
    objective: str,
    margin: float,
    solver: str,
    backoff: float,
    what: str,
) -> tuple[np.ndarray, np.ndarray, str, float]:
    """Solve on a gain interval of moderate scale; returns ``(K, P, status, objective_value)``."""
    _necessary_check(region, b_range, what)
    base = _SlackProblem(region, b_range, margin, with_decay=False)
    t_star = base.solve(solver, what)
    if t_star < 0.0:
        raise InfeasibleRegionError(
            _infeasible_message(
                region, b_range, what,
                f"the largest common LMI slack is t* = {t_star:.3g} < 0 (margin {margin:g})",
            )
        )
    if objective == "feasibility":
        K, P = base.gains()
        return K, P, str(base.problem.status), t_star

    inner = region.shrunk(backoff)
    if objective == "fastest_decay":
        prob = _SlackProblem(inner, b_range, margin, with_decay=True)
        lo, hi = -inner.lambda_max, -inner.lambda_min
        if prob.solve(solver, what, sigma=lo) < 0.0:
            raise InfeasibleRegionError(
                _infeasible_message(
                    inner, b_range, what,
                    f"infeasible once the region is shrunk by backoff={backoff:g}; use backoff=0",
                )
            )
        for _ in range(60):
            if hi - lo <= 1e-4 * max(1.0, lo):
                break
            mid = 0.5 * (lo + hi)
            if prob.solve(solver, what, sigma=mid) >= 0.0:
                lo = mid
            else:
                hi = mid
        # Re-solve at the last feasible decay bound: the max-slack point there is the answer.
        if prob.solve(solver, what, sigma=lo) < 0.0:
            raise SolverError(f"{what}: decay bisection lost feasibility at sigma={lo:g}")
        K, P = prob.gains()
        return K, P, str(prob.problem.status), lo

    # min_gain: minimise mu with [[mu, W], [W^T, P]] >= 0 and P >= I, so that
    # ||K||^2 <= K P K^T <= mu.  P >= I replaces trace P = 1 (the LMIs are homogeneous in (P, W));
    # (P, W) are rescaled to trace P = 1 afterwards, which leaves K = W P^-1 unchanged.
    P = cp.Variable((2, 2), symmetric=True)
    W = cp.Variable((1, 2))
    mu = cp.Variable((1, 1))
    cons: list[cp.Constraint] = [P >> _I2, cp.bmat([[mu, W], [W.T, P]]) >> 0]
    for b in sorted(set(b_range)):
        cons += _region_lmis(P, W, b, inner.lambda_min, inner.lambda_max, inner.theta, margin)
    problem = cp.Problem(cp.Minimize(mu[0, 0]), cons)
    _solve(problem, solver, what)
    if problem.status in _INFEASIBLE:
        raise InfeasibleRegionError(
            _infeasible_message(
                inner, b_range, what,
                f"infeasible once the region is shrunk by backoff={backoff:g}; use backoff=0",
            )
        )
    Pv = np.asarray(P.value, dtype=float)
    Wv = np.asarray(W.value, dtype=float).reshape(1, 2)
    K = (Wv @ np.linalg.inv(Pv)).reshape(2)
    return K, Pv / np.trace(Pv), str(problem.status), math.sqrt(max(float(mu.value[0, 0]), 0.0))


def _verified_result(
    K: np.ndarray,
    P: np.ndarray,
    status: str,
    value: float,
    region: DRegion,
    b_range: tuple[float, float],
    objective: str,
    grid: int,
    design: str,
) -> LmiResult:
    P = 0.5 * (P + P.T)
    if not np.all(np.isfinite(K)) or np.min(np.linalg.eigvalsh(P)) <= 0.0:
        raise SynthesisError(f"{design}: solver returned a non-finite K or a P that is not > 0")
    poles = closed_loop_poles(K, _grid(b_range[0], b_range[1], grid))
    dist = region.distance(poles)
    margin = float(np.min(dist))
    if margin <= 0.0:
        i = int(np.unravel_index(np.argmin(dist), dist.shape)[0])
        raise SynthesisError(
            f"{design}: LMI status {status!r} but the eigenvalue re-check finds pole(s)"
            f" {poles[i]} outside D at b = {np.linspace(*b_range, grid)[i]:.6g}"
            f" (margin {margin:.3g} rad/s); K = {K}"
        )
    return LmiResult(
        K=K,
        P=P,
        status=status,
        margin=margin,
        poles_min=poles[0],
        poles_max=poles[-1],
        beta_tilde_range=b_range,
        region=region,
        objective=objective,
        design=design,
        decay_rate=float(-np.max(poles.real)),
        objective_value=value,
        grid=int(grid),
    )


def _check_objective(objective: str) -> None:
    if objective not in _OBJECTIVES:
        raise ConfigError(f"objective={objective!r}: must be one of {list(_OBJECTIVES)}")


def synthesize_gains(
    region: DRegion,
    beta_tilde_range: Sequence[float] = BETA_TILDE_RANGE,
    objective: Objective = "feasibility",
    margin: float = 1e-6,
    solver: str = "CLARABEL",
    grid: int = 2001,
    backoff: float = 0.01,
) -> LmiResult:
    """Design 1 gains ``K = [k_1, k_2]`` (1/s^2, 1/s) from the pole-clustering LMIs (24)-(27).

    Variables ``P = P^T`` and ``W = K P``; at both vertices of ``beta_tilde_range``
    (dimensionless), with ``M = A P + P A^T - b (B W + W^T B^T)`` and
    ``N = A P - P A^T - b (B W - W^T B^T)``: ``M - 2 lambda_min P >> margin I``,
    ``M - 2 lambda_max P << -margin I``, ``[[sin M, cos N], [-cos N, sin M]] << -margin I``,
    ``P >> margin I`` and ``trace P = 1`` (the normalisation with respect to which the
    ``kappa`` of eq. 17 is defined; the LMIs are homogeneous in ``(P, W)``).

    Objectives (the set of feasible ``K`` is large; the paper's ``K`` is one point of it):

    * ``"feasibility"``: maximise a slack ``t >= 0`` added to every margin (bounded by
      ``(lambda_max - lambda_min)/2`` through ``trace P = 1``), which puts the answer well inside
      the LMI set instead of on its edge.
    * ``"fastest_decay"``: bisection on ``sigma`` with ``-sigma`` in place of ``lambda_max``
      (``M + 2 sigma P << 0``), in the region shrunk by ``backoff`` (see :meth:`DRegion.shrunk`)
      so that the answer keeps a positive margin; the last feasible ``sigma`` (rad/s, a bound on
      the decay rate over the whole range) is ``objective_value`` and the max-slack point there
      is returned.
    * ``"min_gain"``: minimise ``mu`` with ``[[mu, W], [W^T, P]] >= 0`` and ``P >= I`` (so
      ``||K||_2^2 <= K P K^T <= mu``) in the region shrunk by ``backoff``; ``P`` is then rescaled
      to trace 1.

    Raises :class:`InfeasibleRegionError` when no gain fits (with the ratio, the region and a
    hint), :class:`SolverError` when the solver fails, :class:`SynthesisError` when the
    eigenvalue re-check on ``grid`` points of the range finds a pole outside D.
    """
    _check_objective(objective)
    b_range = _check_range(beta_tilde_range)
    if not (math.isfinite(margin) and margin >= 0.0):
        raise ConfigError(f"margin={margin}: must be finite and >= 0")
    K, P, status, value = _lmi_core(
        region, b_range, objective, margin, solver, backoff, "Design 1 synthesis"
    )
    return _verified_result(K, P, status, value, region, b_range, objective, grid, "design1")


def max_uncertainty_ratio(
    region: DRegion, margin: float = 1e-6, solver: str = "CLARABEL", rtol: float = 1e-4
) -> float:
    """Largest ``b_max / b_min`` for which the LMIs of ``region`` are feasible (dimensionless).

    Feasibility depends on the ratio only (a scale of ``b`` is absorbed by ``K``).  Bisection on
    the phase-1 slack between 1 and the necessary bound ``lambda_min / lambda_max``; about 30.5
    for the paper's region.  Returns 0.0 if even ``b`` known exactly is infeasible.
    """
    lo, hi = 1.0, region.lambda_min / region.lambda_max
    if _SlackProblem(region, (1.0, 1.0), margin, False).solve(solver, "ratio bisection") < 0.0:
        return 0.0
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        t = _SlackProblem(region, (1.0, mid), margin, False).solve(solver, "ratio bisection")
        if t >= 0.0:
            lo = mid
        else:
            hi = mid
    return lo


# ----------------------------------------------------------------------------------------------
# Design 2: envelope of the input gain b = beta h and the PI synthesis
# ----------------------------------------------------------------------------------------------
def _flow(p_in: np.ndarray, p_port: np.ndarray, c1: float, c2: float, pcr: float, zeta: float) -> np.ndarray:
    """Signed flow function f_i (Pa) of a chamber at ``p_in`` against a port at ``p_port``."""
    up = np.maximum(p_in, p_port)
    down = np.minimum(p_in, p_port)
    r = np.clip(down / up, 0.0, 1.0)
    sub = c2 * r ** (1.0 / zeta) * np.sqrt(np.clip(1.0 - r ** ((zeta - 1.0) / zeta), 0.0, None))
    fbar = np.where(r <= pcr, c1, sub)
    return np.where(p_in <= p_port, up * fbar, -up * fbar)


def _input_gain_h(
    p_left: ArrayLike, p_right: ArrayLike, x: ArrayLike, sgn_u: ArrayLike, params: PlantParams
) -> np.ndarray:
    """``h`` of eq. 10 in N/(s m) (``dF/dt = beta h u`` with volume variation neglected).

    ``h u = S_l sqrt(R T_a) W |u| f_l / V_l - S_r sqrt(R T_a) W |u| f_r / V_r`` with
    ``V_l = V_d,l + S_l x`` and ``V_r = V_d,r + S_r (L - x)``; for ``u > 0`` the left chamber is
    fed from the supply and the right one vents to the exhaust, for ``u < 0`` the ports swap.
    Pressures in Pa (absolute), ``x`` in m, ``sgn_u`` = +-1.  Plain numpy, vectorised.
    """
    c1, c2, pcr = flow_constants(params.zeta)
    pl, pr = np.asarray(p_left, float), np.asarray(p_right, float)
    xx, sg = np.asarray(x, float), np.sign(np.asarray(sgn_u, float))
    ps, pe = params.supply_pressure, params.exhaust_pressure
    port_l = np.where(sg > 0, ps, pe)
    port_r = np.where(sg > 0, pe, ps)
    v_l = params.dead_volume_left + params.area_left * xx
    v_r = params.dead_volume_right + params.area_right * (params.stroke - xx)
    k = math.sqrt(params.gas_constant * params.ambient_temperature) * params.port_width
    f_l = _flow(pl, port_l, c1, c2, pcr, params.zeta)
    f_r = _flow(pr, port_r, c1, c2, pcr, params.zeta)
    return sg * k * (params.area_left * f_l / v_l - params.area_right * f_r / v_r)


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
    h = _input_gain_h(PL, PR, X, SG, p)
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


def synthesize_design2(
    region: DRegion | None = None,
    envelope: Design2Envelope | Sequence[float] | None = None,
    objective: Objective = "feasibility",
    margin: float = 1e-6,
    solver: str = "CLARABEL",
    grid: int = 2001,
    backoff: float = 0.01,
) -> LmiResult:
    """Design 2 PI gains ``K = [K_i, K_p]`` in (m/(N s), m/N) for ``u = -K_p F~ - K_i int F~``.

    Same LMIs as :func:`synthesize_gains` with ``beta~`` replaced by ``b`` in
    ``envelope.gain_range`` (N/(s m); a :class:`Design2Envelope` or a pair ``(b_min, b_max)``;
    default :func:`design2_envelope` with the Table 2 values).  The LMIs are solved on
    ``b / b_n`` with ``b_n = sqrt(b_min b_max)`` for conditioning, and ``K`` is scaled back by
    ``1/b_n`` (``P`` is the same matrix).  The result has ``design = "design2"`` and
    ``beta_tilde_range = (b_min, b_max)``.

    The default envelope (ratio ~ 200) is infeasible on the paper region for any PI gain: the
    raised :class:`InfeasibleRegionError` says so; pass a narrower envelope (see
    :func:`design2_envelope`) to get a design.
    """
    _check_objective(objective)
    reg = DRegion.paper() if region is None else region
    env = design2_envelope() if envelope is None else envelope
    b_range = _check_range(
        env.gain_range if isinstance(env, Design2Envelope) else env, "Design 2 gain range"
    )
    b_n = math.sqrt(b_range[0] * b_range[1])
    scaled = (b_range[0] / b_n, b_range[1] / b_n)
    what = "Design 2 synthesis"
    try:
        K, P, status, value = _lmi_core(reg, scaled, objective, margin, solver, backoff, what)
    except InfeasibleRegionError as exc:
        raise InfeasibleRegionError(
            f"{exc} [Design 2: b in [{b_range[0]:.4g}, {b_range[1]:.4g}] N/(s m). Narrow the"
            " envelope, e.g. design2_envelope(beta_range=(0.7023, 0.7023)) (beta known) or a"
            " smaller position_range/force_max.]"
        ) from exc
    K = K / b_n
    if objective == "min_gain":
        value = value / b_n
    return _verified_result(K, P, status, value, reg, b_range, objective, grid, "design2")


def _poles_at(K: ArrayLike, b_range: tuple[float, float]) -> dict[str, Any]:
    return {
        "K": np.asarray(K, float).tolist(),
        "poles_at_b_min": _poles_json(closed_loop_poles(K, b_range[0])),
        "poles_at_b_max": _poles_json(closed_loop_poles(K, b_range[1])),
    }


def compare_design2(
    envelope: Design2Envelope | None = None,
    result: LmiResult | None = None,
    region: DRegion | None = None,
    grid: int = 2001,
) -> dict[str, Any]:
    """Paper Design 2 gains vs a synthesised ``result`` on ``envelope`` (JSON-able dict).

    For each gain: ``K = [K_i, K_p]``, the closed-loop poles (rad/s) at ``b_min`` and ``b_max``,
    the D-stability margin (rad/s) over the envelope, and the interval of ``b`` (N/(s m)) over
    which it is D-stable (searched over ``[b_min/100, 100 b_max]``).  Two readings of the
    paper's gains are reported: "paper" as printed (``K_p = 11.17e-6`` m/N, ``K_i = 3.21e-6``
    m/(N s)) and "paper_swapped" (the two numbers exchanged, i.e. the printed pair read in the
    order ``K = [k_1, k_2]`` of Design 1).  As printed the slow pole never exceeds
    ``2 K_i / K_p = 0.575`` rad/s in magnitude, so it can never reach ``lambda_max = -2``.
    """
    env = design2_envelope() if envelope is None else envelope
    reg = DRegion.paper() if region is None else region
    b_range = env.gain_range
    gains: dict[str, np.ndarray] = {
        "paper": np.array([PAPER_KI_DESIGN2, PAPER_KP_DESIGN2]),
        "paper_swapped": np.array([PAPER_KP_DESIGN2, PAPER_KI_DESIGN2]),
    }
    if result is not None:
        gains["synthesised"] = result.K
    out: dict[str, Any] = {"envelope": env.to_dict(), "region": reg.to_dict()}
    for name, k in gains.items():
        entry = _poles_at(k, b_range)
        entry["margin"] = d_stability_margin(k, reg, b_range, grid)
        entry["slowest_pole_bound"] = float(2.0 * k[0] / k[1])
        interval = dstable_interval(k, reg, b_range[0] / 100.0, b_range[1] * 100.0)
        entry["dstable_b_interval"] = None if interval is None else list(interval)
        out[name] = entry
    return out


# ----------------------------------------------------------------------------------------------
# Plot
# ----------------------------------------------------------------------------------------------
def plot_dregion(
    results_or_gains: Mapping[str, LmiResult | ArrayLike],
    region: DRegion,
    beta_tilde_range: Sequence[float],
    path: str | os.PathLike[str],
    grid: int = 400,
    title: str | None = None,
) -> str:
    """PNG of the D-region (strip and sector shaded) with each gain's pole loci over the range.

    ``results_or_gains`` maps a label to an :class:`LmiResult` or a gain ``K`` (units of the
    design); the loci are the poles of ``A - b B K`` for ``grid`` log-spaced values of ``b`` over
    ``beta_tilde_range`` (x marks ``b_min``, o marks ``b_max``).  Axes in rad/s.  Uses the Agg
    canvas directly (no global backend switch).  Returns the path written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    lo, hi = _check_range(beta_tilde_range)
    _grid(lo, hi, grid)  # validates grid
    bs = np.geomspace(lo, hi, int(grid))  # log spacing: Design 2 ranges span decades
    loci = {
        name: closed_loop_poles(r.K if isinstance(r, LmiResult) else r, bs)
        for name, r in results_or_gains.items()
    }
    all_poles = np.concatenate([p.reshape(-1) for p in loci.values()]) if loci else np.zeros(0)
    re_min = min(region.lambda_min, float(np.min(all_poles.real)) if all_poles.size else 0.0)
    re_max = max(0.0, float(np.max(all_poles.real)) if all_poles.size else 0.0)
    x0 = 1.08 * re_min
    x1 = re_max + 0.05 * (re_max - x0) + 1.0
    im_max = float(np.max(np.abs(all_poles.imag))) if all_poles.size else 0.0
    y1 = max(1.3 * im_max, 0.25 * (x1 - x0), 1.0)

    fig = Figure(figsize=(12.0, 5.0), dpi=110)
    FigureCanvasAgg(fig)
    tan = math.tan(region.theta)
    # Right panel: zoom on the slow end, where the sector and lambda_max bind.
    zx0 = 6.0 * region.lambda_max - 3.0
    zx1 = 0.5
    views = [(x0, x1, y1, "full view"), (zx0, zx1, 0.5 * (zx1 - zx0), "zoom near lambda_max")]
    colours = ["tab:red", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive"]
    for j, (vx0, vx1, vy, sub) in enumerate(views):
        ax = fig.add_subplot(1, 2, j + 1)
        ax.axvspan(region.lambda_min, region.lambda_max, color="tab:blue", alpha=0.12,
                   label="strip")
        far = -x0 * 2.0
        ax.add_patch(
            Polygon([(0.0, 0.0), (-far, far * tan), (-far, -far * tan)], closed=True,
                    color="tab:green", alpha=0.12,
                    label=f"sector (zeta >= {region.min_damping:.2f})")
        )
        ax.add_patch(
            Polygon(
                [
                    (region.lambda_max, -region.lambda_max * tan),
                    (region.lambda_min, -region.lambda_min * tan),
                    (region.lambda_min, region.lambda_min * tan),
                    (region.lambda_max, region.lambda_max * tan),
                ],
                closed=True, fill=False, edgecolor="k", linewidth=1.0, label="D-region",
            )
        )
        for i, (name, poles) in enumerate(loci.items()):
            c = colours[i % len(colours)]
            margin = float(np.min(region.distance(poles)))
            ax.plot(poles.real.ravel(), poles.imag.ravel(), ".", ms=2.0, color=c,
                    label=f"{name} (margin {margin:.3g} rad/s)")
            ax.plot(poles[0].real, poles[0].imag, "x", ms=8, color=c)
            ax.plot(poles[-1].real, poles[-1].imag, "o", ms=6, mfc="none", color=c)
        ax.axhline(0.0, color="0.5", linewidth=0.5)
        ax.axvline(0.0, color="0.5", linewidth=0.5)
        ax.set_xlim(vx0, vx1)
        ax.set_ylim(-vy, vy)
        ax.set_xlabel("Re s (rad/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.set_title(sub, fontsize=9)
        if j == 0:
            ax.legend(loc="upper left", fontsize=7)
    fig.suptitle(title or "closed-loop poles", fontsize=10)
    fig.text(0.5, 0.005, f"b in [{lo:.4g}, {hi:.4g}]; x: poles at b_min, o: poles at b_max",
             ha="center", fontsize=8)
    fig.tight_layout(rect=(0.0, 0.03, 1.0, 0.97))
    out = os.fspath(path)
    fig.savefig(out, format="png")
    return out


# ----------------------------------------------------------------------------------------------
# Entry point of ``pneumatic-force synthesize``
# ----------------------------------------------------------------------------------------------
#: Narrower Design 2 envelope used when the Table 2 envelope is infeasible: beta known (nominal).
DESIGN2_FALLBACK: dict[str, Any] = {"beta_range": (BETA_NOMINAL, BETA_NOMINAL)}


def _fmt_poles(poles: ArrayLike) -> str:
    return ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in np.asarray(poles, complex).reshape(-1))


def run_synthesize(
    plant: PlantParams | None = None,
    out_dir: str = ".",
    region: DRegion | None = None,
    objective: Objective = "feasibility",
) -> dict[str, Any]:
    """Synthesise and report Design 1 and Design 2 gains; write two PNGs; return a JSON dict.

    Prints ``K``, ``P``, the poles at both vertices and the margin (rad/s) of the synthesised
    Design 1 gain and of the paper's (whose margin is negative), then the Design 2 envelope and
    synthesis against the paper's ``K_p``, ``K_i``.  If the Table 2 envelope is infeasible, the
    error is reported and Design 2 is synthesised on :data:`DESIGN2_FALLBACK` (beta known) as
    well.  Writes ``dregion_design1.png`` and ``dregion_design2.png`` into ``out_dir``.
    """
    plant = PlantParams() if plant is None else plant
    reg = DRegion.paper() if region is None else region
    os.makedirs(out_dir, exist_ok=True)
    report: dict[str, Any] = {"region": reg.to_dict(), "objective": objective}

    # ---- Design 1
    d1 = synthesize_gains(reg, BETA_TILDE_RANGE, objective=objective)
    paper_k = np.array(PAPER_K_DESIGN1)
    paper_margin = d_stability_margin(paper_k, reg, BETA_TILDE_RANGE)
    print(f"D-region: lambda in [{reg.lambda_min:g}, {reg.lambda_max:g}] rad/s, "
          f"theta = {reg.theta:.4f} rad (zeta >= {reg.min_damping:.3f})")
    print(f"Design 1, beta~ in [{BETA_TILDE_RANGE[0]:.4f}, {BETA_TILDE_RANGE[1]:.4f}], "
          f"objective {objective!r}: status {d1.status}")
    print(f"  K = [{d1.K[0]:.4f}, {d1.K[1]:.4f}]  (1/s^2, 1/s)")
    print(f"  P (trace 1) = {np.array2string(d1.P, precision=5)}")
    print(f"  poles at beta~_min: {_fmt_poles(d1.poles_min)}")
    print(f"  poles at beta~_max: {_fmt_poles(d1.poles_max)}")
    print(f"  margin = {d1.margin:.4g} rad/s, decay rate = {d1.decay_rate:.4g} rad/s")
    print(f"Paper K = [{paper_k[0]}, {paper_k[1]}]: poles at beta~_min: "
          f"{_fmt_poles(closed_loop_poles(paper_k, BETA_TILDE_RANGE[0]))}; at beta~_max: "
          f"{_fmt_poles(closed_loop_poles(paper_k, BETA_TILDE_RANGE[1]))}; "
          f"margin = {paper_margin:.4g} rad/s ({'inside' if paper_margin > 0 else 'OUTSIDE'} D)")
    report["design1"] = {
        "synthesised": d1.to_dict(),
        "paper": {**_poles_at(paper_k, BETA_TILDE_RANGE), "margin": paper_margin},
    }
    path1 = plot_dregion(
        {"synthesised": d1, "paper K": paper_k}, reg, BETA_TILDE_RANGE,
        os.path.join(out_dir, "dregion_design1.png"), title="Design 1: poles over beta~ range",
    )

    # ---- Design 2
    env = design2_envelope(plant)
    ratio_limit = max_uncertainty_ratio(reg)
    print(f"Design 2 envelope: h in [{env.h_min:.4g}, {env.h_max:.4g}] N/(s m), "
          f"b in [{env.b_min:.4g}, {env.b_max:.4g}] N/(s m), ratio {env.ratio:.4g} "
          f"(LMI limit for this region ~ {ratio_limit:.4g})")
    d2_report: dict[str, Any] = {"envelope": env.to_dict(), "lmi_ratio_limit": ratio_limit}
    d2: LmiResult | None = None
    d2_title = "the Table 2 envelope"
    try:
        d2 = synthesize_design2(reg, env, objective)
    except InfeasibleRegionError as exc:
        print(f"  full envelope: INFEASIBLE: {exc}")
        d2_report["full_envelope_error"] = str(exc)
        env = design2_envelope(plant, **DESIGN2_FALLBACK)
        print(f"  fallback envelope {DESIGN2_FALLBACK}: b in [{env.b_min:.4g}, "
              f"{env.b_max:.4g}] N/(s m), ratio {env.ratio:.4g}")
        d2_title = f"the fallback envelope {DESIGN2_FALLBACK} (Table 2 envelope infeasible)"
        d2_report["fallback"] = {"arguments": {k: list(v) for k, v in DESIGN2_FALLBACK.items()},
                                 "envelope": env.to_dict()}
        try:
            d2 = synthesize_design2(reg, env, objective)
        except InfeasibleRegionError as exc2:
            print(f"  fallback envelope: INFEASIBLE: {exc2}")
            d2_report["fallback_error"] = str(exc2)
    if d2 is not None:
        print(f"  synthesised K_i = {d2.K[0]:.4g} m/(N s), K_p = {d2.K[1]:.4g} m/N; "
              f"poles at b_min: {_fmt_poles(d2.poles_min)}; at b_max: {_fmt_poles(d2.poles_max)};"
              f" margin {d2.margin:.4g} rad/s")
        d2_report["synthesised"] = d2.to_dict()
    cmp = compare_design2(env, d2, reg)
    for name in ("paper", "paper_swapped"):
        e = cmp[name]
        print(f"  {name}: K_i = {e['K'][0]:.4g}, K_p = {e['K'][1]:.4g}; poles at b_min "
              f"{_fmt_poles([complex(*q) for q in e['poles_at_b_min']])}; at b_max "
              f"{_fmt_poles([complex(*q) for q in e['poles_at_b_max']])}; margin "
              f"{e['margin']:.4g} rad/s; D-stable for b in {e['dstable_b_interval']}")
    d2_report["comparison"] = cmp
    gains2: dict[str, LmiResult | ArrayLike] = {
        "paper (K_p=11.17e-6, K_i=3.21e-6)": cmp["paper"]["K"],
        "paper swapped": cmp["paper_swapped"]["K"],
    }
    if d2 is not None:
        gains2 = {"synthesised": d2, **gains2}
    path2 = plot_dregion(
        gains2, reg, env.gain_range, os.path.join(out_dir, "dregion_design2.png"),
        title=f"Design 2: poles over b = beta h in {d2_title}",
    )
    report["design2"] = d2_report
    report["figures"] = [path1, path2]
    return cast(dict[str, Any], _jsonable(report))


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.floating | np.integer):
        return obj.item()
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    return obj
