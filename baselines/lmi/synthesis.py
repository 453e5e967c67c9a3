"""The LMI synthesis of the force-loop gains (cvxpy): Design 1's K and Design 2's PI gains.

Paper Sec. 5 (eqs. 19-27).  The LMIs are written in ``P = P^T > 0`` and ``W = K P``
(Chilali-Gahinet), imposed at both vertices of the gain interval (they are affine in ``b``, so
the whole interval is covered by one common ``P``), and every answer is re-checked with numpy
eigenvalues on a dense grid of ``b`` (:class:`LmiResult`).  :func:`synthesize_gains` (Design 1,
``b = beta~``), :func:`synthesize_design2` (Design 2, ``b = beta h`` over an envelope of
:mod:`~baselines.lmi.envelope`) and :func:`max_uncertainty_ratio` (how wide an interval the
LMIs of a region accept).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, get_args

import cvxpy as cp
import numpy as np

from baselines.lmi.envelope import Design2Envelope, design2_envelope
from baselines.lmi.region import (
    _A,
    _B,
    BETA_TILDE_RANGE,
    DRegion,
    _check_range,
    _grid,
    _poles_json,
    _readonly,
    closed_loop_poles,
)
from pneumatic_env.exceptions import ConfigError, InfeasibleRegionError, SolverError, SynthesisError

__all__ = [
    "Objective",
    "LmiResult",
    "synthesize_gains",
    "synthesize_design2",
    "max_uncertainty_ratio",
]


Objective = Literal["feasibility", "fastest_decay", "min_gain"]
_OBJECTIVES: tuple[str, ...] = get_args(Objective)

_I2 = np.eye(2)
_I4 = np.eye(4)
_FEASIBLE = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
_INFEASIBLE = (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE)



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
