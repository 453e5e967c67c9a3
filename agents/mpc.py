"""A privileged short-horizon optimisation teacher for v residuals (sampling / shooting MPC).

The anticipation teacher (:func:`agents.anticipation.anticipate_row`) is a closed-form rule: push
toward a jump ahead at full authority from lag + |J| / (2 R) before it.  This teacher instead
*searches* for the residual: every ``every`` agent steps it copies the true plant's state (the
plant, the base controller's state, the future sensor noise: privileged, a rig has none of
it), rolls a few candidate residual sequences over the next ``horizon`` agent steps through
the very same jitted :func:`pneumatic_env.closed_loop.step_row` the envs run, scores each by
the closed-loop force error itself,

    J = sum over the horizon's control periods of (F_m - F_d)^2
        + peak_weight * max over them of (F_m - F_d)^2
        + rate_weight * n * sum over its agent steps of (a_k - a_{k-1})^2        [N^2]

(``n`` control periods per agent step, F_m the measured force, as the benchmark scores it),
and applies the best sequence's first ``every`` actions.  The candidates (:data:`N_CAND`):

0. zero (the base alone), 1. the anticipation rule run closed loop over the horizon,
2. the previous best shifted by ``every`` (warm start),
3-5. the rule's sequence of candidate 1 shifted 1 and 2 agent steps earlier and 1 later
   (1 and 3-5 are skipped, being 0, without a jump within the rule's preview of the horizon),
6-9. the best of 0-5 with its first and its second block of ``block`` agent steps moved by
   +-``delta`` (+-``delta_smooth`` without a jump in sight),

all clipped to [-1, 1].  Zero and the rule are candidates and a rollout is exact (the same
noise, the same floats), so over every horizon it plans the teacher scores no worse than
either (``tests/test_mpc.py``); over a whole episode it is a receding-horizon controller, so
the gain there is measured, not guaranteed (``scripts/teacher_headroom.py``).

A second, much stronger teacher searches by sampling (:class:`CemSettings`,
:func:`cem_plan_row`): the cross-entropy method over a residual linear between knots every
``block`` agent steps, ``samples`` x ``iterations`` rollouts per plan over ``horizon`` steps
plus a scored ``tail`` of zero residual (the terminal cost: what the base loop makes of the
state the plan leaves), warm-started by the previous plan shifted, with the zero residual
and the warm start always among the candidates (so a plan is never worse than either over
what it scores), the score the sum of squared force errors (optionally + the peak term).
Put on ``design1_preview_ff`` as the base (``scripts/teacher_headroom.py``) its zero residual is
the strongest classical row, and what it gains bounds from below what any residual on that
base can gain (docs/mpc_teacher.md).  Its draws come from a counter-based generator keyed by
the seed, the agent step, the iteration, the sample and the knot: deterministic, and a row's
result does not depend on the batch it runs in.  (:func:`cem_plan_rows`, :func:`cem_run_rows`:
many plants in parallel, ``prange`` over plants.)

Everything runs inside numba: :func:`plan_row` for one plant, :func:`run_rows` a whole
episode of many plants (``prange`` over plants), :func:`plan_rows` the first actions of many
plants at their current states (the DAgger labels, :mod:`agents.distill`).  :func:`episode_logs` sets the rows up from a policy file's env as
:func:`agents.evaluate.policy_logs` does.  The jitted part is framework free.

size: about 650 lines, not split: the shooting and the sampling teachers share the packed
settings, the rollout of a candidate and the episode driver; numba inlines them best together.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit, prange

from agents.anticipation import anticipate_row
from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as K
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.references import next_jump

__all__ = ["MpcSettings", "CemSettings", "N_CAND", "MODES", "plan_row", "plan_rows", "run_rows", "rollout",
           "cem_plan_row", "cem_plan_rows", "cem_run_rows", "episode_logs", "MpcTeacher"]

#: what :func:`run_rows` drives the rows with: its ``mode`` codes
MODES = {"base": 0, "rule": 1, "mpc": 2, "cem": 3}
#: number of candidate sequences per plan (module docstring)
N_CAND = 10
# slots of the packed settings vector of the jitted functions
_H, _EVERY, _BLOCK, _DELTA, _RATE, _JH, _JMIN, _PERIOD, _DSMOOTH, _PEAK = range(10)


@dataclass(frozen=True)
class MpcSettings:
    """The teacher's settings (module docstring).

    ``horizon`` and ``block`` and ``every`` in agent steps (1 ms each with the shipped
    ``agent_period``), ``delta`` [-] the knot move with a jump in sight, ``delta_smooth``
    without (a smooth reference needs corrections of a few hundred N/s, a jump a push of
    thousands), ``rate_weight`` [N^2] the action-rate weight per control period,
    ``peak_weight`` [control periods] the weight of the horizon's largest squared error.
    """

    horizon: int = 30
    every: int = 5
    block: int = 5
    delta: float = 0.15
    delta_smooth: float = 0.03
    rate_weight: float = 1.0
    peak_weight: float = 50.0

    def __post_init__(self) -> None:
        for name in ("horizon", "every", "block"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"mpc {name}={v!r}: must be an integer >= 1 (agent steps)")
        if self.every > self.horizon or 2 * self.block > self.horizon:
            raise ConfigError(f"mpc every={self.every}, block={self.block}: need every <= horizon and "
                              f"2 block <= horizon={self.horizon}")
        for name in ("delta", "delta_smooth"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 < v <= 1.0):
                raise ConfigError(f"mpc {name}={v!r}: must be in (0, 1]")
        for name in ("rate_weight", "peak_weight"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"mpc {name}={v!r}: must be >= 0")

    def packed(self, jump_horizon: float, jump_min: float, period: float) -> np.ndarray:
        """The settings vector of the jitted functions, with the rule's preview ``jump_horizon``
        [s] and ``jump_min`` [N] and the agent ``period`` [s].
        """
        v = np.zeros(10)
        v[_DSMOOTH] = self.delta_smooth
        v[_PEAK] = self.peak_weight
        v[_H], v[_EVERY], v[_BLOCK], v[_DELTA], v[_RATE] = (self.horizon, self.every, self.block, self.delta,
                                                         self.rate_weight)
        v[_JH], v[_JMIN], v[_PERIOD] = jump_horizon, jump_min, period
        return v


@njit(cache=True, error_model="numpy")
def rollout(s0: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, pn: np.ndarray, c: np.ndarray,
            cs0: np.ndarray, cfg0: np.ndarray, seq: np.ndarray, closed: bool, a_prev: float, SET: np.ndarray,
            s: np.ndarray, cs: np.ndarray, cfg: np.ndarray, obs: np.ndarray, rec: np.ndarray) -> float:
    """The cost J [N^2] (module docstring) of ``seq`` (or of the rule, ``closed``) from state ``s0``.

    ``s0``, ``cs0``, ``cfg0``: the plant's state, controller state and step configuration
    (left unchanged; ``s``, ``cs``, ``cfg``, ``obs`` are scratch copies); ``noise`` its noise
    block (a rollout past its end reads it again from the start); ``a_prev`` the action
    applied before.  The actions taken are written to ``rec``.  A rollout that diverges costs
    +inf.
    """
    n = int(cfg0[CL.G_N])
    log = np.empty((n if SET[_PEAK] > 0.0 else 0, CL.N_LOG))  # the trace, for the largest error
    return score_steps(s0, p, r, noise, pn, c, cs0, cfg0, seq, int(SET[_H]), int(SET[_H]) if closed else 0, a_prev,
                       SET[_JH], SET[_PERIOD], SET[_JMIN], SET[_RATE], SET[_PEAK], s, cs, cfg, obs, log, rec)


@njit(cache=True, error_model="numpy")
def score_steps(s0: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, pn: np.ndarray, c: np.ndarray,
                cs0: np.ndarray, cfg0: np.ndarray, seq: np.ndarray, n_steps: int, n_closed: int, a_prev: float,
                jump_h: float, period: float, jump_min: float, rate_w: float, peak_w: float,
                s: np.ndarray, cs: np.ndarray, cfg: np.ndarray, obs: np.ndarray, log: np.ndarray,
                rec: np.ndarray) -> float:
    """The cost [N^2] of ``n_steps`` agent steps from state ``s0``: both teachers' rollout.

    The first ``n_closed`` steps take the anticipation rule (``jump_h``, ``period``,
    ``jump_min``), the rest ``seq`` clipped to [-1, 1]; the actions taken go to ``rec``.  The
    cost: the squared force errors, ``rate_w`` n (a - a_prev)^2 per step, and ``peak_w`` times
    the largest squared error over ``log``'s rows (``log``: (n, N_LOG) if ``peak_w`` > 0).
    ``s0``, ``cs0``, ``cfg0`` are left unchanged (``s``, ``cs``, ``cfg``, ``obs`` are scratch
    copies); a rollout past the noise block's end reads it again from the start; one that
    diverges costs +inf.
    """
    s[:] = s0
    cs[:] = cs0
    cfg[:] = cfg0
    # the observation is not read in a rollout: skip its preview, jump search and rate limits
    # (written to observation-only slots; the control law never reads them)
    cfg[CL.G_NPREV] = 0.0
    cfg[CL.G_JUMPH] = 0.0
    cfg[CL.G_RLIMOBS] = 0.0
    n = int(cfg[CL.G_N])
    w = rate_w * n
    cost = 0.0
    peak = 0.0
    prev = a_prev
    for k in range(n_steps):
        if k < n_closed:
            a = anticipate_row(s, p, r, jump_h, period, jump_min)
        else:
            a = min(1.0, max(-1.0, seq[k]))
        rec[k] = a
        if cfg[CL.G_K0] + n > noise.shape[0]:
            cfg[CL.G_K0] = 0
        cost += CL.step_row(s, p, r, noise, a, pn, c, cs, cfg, obs, log) + w * (a - prev) ** 2
        if peak_w > 0.0:
            for q in range(log.shape[0]):
                e2 = (log[q, 1] - log[q, 2]) ** 2
                if e2 > peak:
                    peak = e2
        prev = a
    cost += peak_w * peak
    if not math.isfinite(cost):
        return math.inf
    return cost


@njit(cache=True, error_model="numpy")
def plan_row(s0: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, pn: np.ndarray, c: np.ndarray,
             cs0: np.ndarray, cfg0: np.ndarray, a_prev: float, warm: np.ndarray, has_warm: bool,
             SET: np.ndarray, plan: np.ndarray, costs: np.ndarray) -> int:
    """Plan one plant from its current state: the best candidate's actions into ``plan`` (horizon,).

    ``warm``: the previous plan already shifted (used if ``has_warm``).  ``costs`` (N_CAND,)
    receives every candidate's J (+inf for a candidate not tried); returns the best's index.
    """
    H = int(SET[_H])
    blk = int(SET[_BLOCK])
    s = np.empty_like(s0)
    cs = np.empty_like(cs0)
    cfg = np.empty_like(cfg0)
    obs = np.empty(16 + int(cfg0[CL.G_NPREV]))
    rec = np.empty(H)
    rule = np.zeros(H)
    seq = np.zeros(H)
    costs[:] = math.inf
    best = 0
    costs[0] = rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, False, a_prev, SET, s, cs, cfg, obs, rec)
    plan[:] = rec
    # no jump within the rule's preview of any step of the horizon: the rule's sequence is 0
    jump, _, _ = next_jump(r, s0[K.S_T], SET[_JH] + H * SET[_PERIOD], SET[_JMIN])
    if jump != 0.0:
        costs[1] = rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, True, a_prev, SET, s, cs, cfg, obs, rule)
    else:
        costs[1] = costs[0]
    if costs[1] < costs[best]:
        best = 1
        plan[:] = rule
    for j in range(2, 6):
        if j > 2 and jump == 0.0:
            continue  # the shifted rule sequences are 0 as well
        if j == 2:
            if not has_warm:
                continue
            seq[:] = warm
        else:
            shift = (1, 2, -1)[j - 3]
            for k in range(H):
                m = k + shift
                seq[k] = rule[m] if 0 <= m < H else 0.0
        costs[j] = rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, False, a_prev, SET, s, cs, cfg, obs, rec)
        if costs[j] < costs[best]:
            best = j
            plan[:] = rec
    base = plan.copy()
    for j in range(6, N_CAND):
        seq[:] = base
        b = (j - 6) // 2
        d = SET[_DELTA] if jump != 0.0 else SET[_DSMOOTH]
        if (j - 6) % 2 == 1:
            d = -d
        for k in range(b * blk, min(H, (b + 1) * blk)):
            seq[k] += d
        costs[j] = rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, False, a_prev, SET, s, cs, cfg, obs, rec)
        if costs[j] < costs[best]:
            best = j
            plan[:] = rec
    return best


@njit(cache=True, parallel=True, error_model="numpy")
def plan_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, PN: np.ndarray, C: np.ndarray,
              CS: np.ndarray, CFG: np.ndarray, A_PREV: np.ndarray, WARM: np.ndarray, HAS: np.ndarray,
              SET: np.ndarray, PLAN: np.ndarray, ROWS: np.ndarray) -> None:
    """:func:`plan_row` for the rows ``ROWS`` of a batch, in parallel; PLAN[i] receives row i's plan."""
    for j in prange(ROWS.shape[0]):
        i = ROWS[j]
        costs = np.empty(N_CAND)
        plan_row(S[i], P[i], R[i], NOISE[i], PN[i], C[i], CS[i], CFG[i], A_PREV[i], WARM[i], HAS[i], SET,
                 PLAN[i], costs)


@njit(cache=True, parallel=True, error_model="numpy")
def run_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, PN: np.ndarray, C: np.ndarray,
             CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray, LOG: np.ndarray, n_steps: int, mode: int,
             SET: np.ndarray, plan_from: int = 0) -> None:
    """Run ``n_steps`` agent steps of every row, logging every control period into LOG[i].

    ``mode`` 0: the zero residual (the base alone), 1: the anticipation rule, 2: this teacher
    (plans every ``every`` steps from agent step ``plan_from`` on, applies the plan in
    between; the rule before, e.g. over a settling time that is not scored).  ``NOISE[i]``
    must hold the whole episode's noise (and a horizon more for mode 2): rows are never
    refilled here.
    """
    n = int(CFG[0, CL.G_N])
    H = int(SET[_H])
    every = int(SET[_EVERY])
    for i in prange(S.shape[0]):
        plan = np.zeros(H)
        warm = np.zeros(H)
        costs = np.empty(N_CAND)
        a_prev = 0.0
        for k in range(n_steps):
            if mode == 0:
                a = 0.0
            elif mode == 1 or k < plan_from:
                a = anticipate_row(S[i], P[i], R[i], SET[_JH], SET[_PERIOD], SET[_JMIN])
            else:
                j = (k - plan_from) % every
                if j == 0:
                    for q in range(H):
                        warm[q] = plan[q + every] if q + every < H else 0.0
                    plan_row(S[i], P[i], R[i], NOISE[i], PN[i], C[i], CS[i], CFG[i], a_prev, warm, k > plan_from,
                             SET, plan, costs)
                a = plan[j]
            CL.step_row(S[i], P[i], R[i], NOISE[i], a, PN[i], C[i], CS[i], CFG[i], OBS[i],
                        LOG[i, k * n:(k + 1) * n])
            a_prev = a


def episode_logs(policy: Any, plants: Sequence[Any], references: Sequence[Any], seeds: Sequence[int],
                 duration: float, mode: str, settings: MpcSettings | CemSettings | None = None,
                 nominal: Any = None, plan_from: float = 0.0) -> np.ndarray:
    """Logs (N, n, LOG_COLUMNS) at the control period of ``policy``'s env driven by ``mode``.

    ``mode``: ``"base"`` (zero residual), ``"rule"`` (the privileged anticipation rule, the
    ``anticipate`` teacher), ``"mpc"`` (this teacher, ``settings`` an :class:`MpcSettings`) or
    ``"cem"`` (the sampling teacher, ``settings`` a :class:`CemSettings`; the zero residual
    before ``plan_from``).  Row i is (plants[i],
    references[i], seeds[i]) with the sensor noise of ``seeds[i]``: the same rows, noise and
    floats as :func:`agents.evaluate.policy_logs` (``tests/test_mpc.py``).  ``nominal``: the
    base controller's model (as there).  ``plan_from`` [s]: the teacher plans from then on
    (the rule before).
    """
    from pneumatic_env.residual import ResidualForceEnv

    if mode not in MODES:
        raise ConfigError(f"episode_logs mode={mode!r}: must be one of {list(MODES)}")
    if settings is None:
        settings = CemSettings() if mode == "cem" else MpcSettings()
    if (mode == "cem") != isinstance(settings, CemSettings):
        raise ConfigError(f"episode_logs mode={mode!r}: settings must be "
                          f"{'CemSettings' if mode == 'cem' else 'MpcSettings'}, not {type(settings).__name__}")
    m = len(plants)
    if not (len(references) == len(seeds) == m) or m == 0:
        raise ConfigError("episode_logs: plants, references and seeds must be non-empty and of one length")
    period = float(policy.env_kwargs.get("agent_period", 1e-3))
    n_steps = int(round(duration / period))
    if n_steps < 1 or abs(n_steps * period - duration) > 1e-9:
        raise ConfigError(f"duration={duration} s must be a positive multiple of the agent period {period} s")
    kw = dict(policy.env_kwargs)
    if kw.pop("task", "force") != "force":
        raise ConfigError("episode_logs: the MPC teacher drives force residuals only")
    envs = [ResidualForceEnv(**kw, nominal=nominal) for _ in range(m)]
    for env, pl, rf, sd in zip(envs, plants, references, seeds, strict=True):
        env.reset(options={"noise_seed": int(sd), "plant": pl, "reference": rf})
    S, P, R, PN, C, CS, CFG = (np.stack([getattr(e, k) for e in envs]) for k in
                               ("_s", "_p", "_r", "_pn", "_c", "_cs", "_cfg"))
    OBS = np.stack([e._obs for e in envs]).astype(np.float64)
    n = int(CFG[0, CL.G_N])
    if np.any(CFG[:, CL.G_N] != n) or np.any(CFG[:, CL.G_K0] != 1):
        raise ConfigError("episode_logs: every row must have the same frame_skip and a fresh noise block")
    # one continuous noise stream per row (the env's block and its refills), a horizon beyond the end
    rows = (n_steps + settings.horizon + getattr(settings, "tail", 0) + 1) * n
    NOISE = np.stack([np.random.default_rng(int(sd)).standard_normal((rows, 3)) for sd in seeds])
    cfg = envs[0].config
    horizon = float(cfg.jump_preview) or cfg.preview_steps * cfg.preview_dt
    SET = settings.packed(horizon, float(cfg.jump_min), period)
    LOG = np.zeros((m, n_steps * n, CL.N_LOG))
    if mode == "cem":
        cem_run_rows(S, P, R, NOISE, PN, C, CS, CFG, OBS, LOG, n_steps, SET, int(round(plan_from / period)))
    else:
        run_rows(S, P, R, NOISE, PN, C, CS, CFG, OBS, LOG, n_steps, MODES[mode], SET, int(round(plan_from / period)))
    for env in envs:
        env.close()
    return LOG


class MpcTeacher:
    """The teacher on a residual vector env's sub-envs, with a plan kept per sub-env (DAgger).

    :meth:`act` returns the action of every sub-env: the current plan's next action,
    re-planned from the sub-env's present state when the plan is ``every`` steps old or when
    ``fresh`` (a DAgger label of a state the student reached).  The previous plan, shifted,
    is the warm start.  ``settings``: :class:`MpcSettings` (the shooting teacher) or
    :class:`CemSettings` (the sampling one).  Privileged: it reads the env's true state, base-controller state and
    noise block (``venv._s`` ..., as the other teachers of :mod:`agents.distill`).
    """

    def __init__(self, venv: Any, settings: MpcSettings | CemSettings = MpcSettings()) -> None:
        cfg = venv.config
        n, h = venv.num_envs, settings.horizon
        self.settings = settings
        horizon = float(cfg.jump_preview) or cfg.preview_steps * cfg.preview_dt
        self.SET = settings.packed(horizon, float(cfg.jump_min), float(venv.agent_period))
        self.plan = np.zeros((n, h))
        self.age = np.full(n, settings.every)
        self.has = np.zeros(n, dtype=np.bool_)
        self.prev = np.zeros(n)

    def act(self, venv: Any, fresh: bool = False) -> np.ndarray:
        """The teacher's action of every sub-env (see the class docstring), shape (N,)."""
        h, every = self.settings.horizon, self.settings.every
        rows = np.arange(venv.num_envs) if fresh else np.flatnonzero(self.age >= every)
        if rows.size:
            warm = np.zeros_like(self.plan)
            for i in rows:
                k = int(min(self.age[i], h))
                warm[i, :h - k] = self.plan[i, k:]
            planner = cem_plan_rows if isinstance(self.settings, CemSettings) else plan_rows
            planner(venv._s, venv._p, venv._r, venv._noise, venv._pn, venv._c, venv._cs, venv._cfg, self.prev,
                    warm, self.has, self.SET, self.plan, rows.astype(np.int64))
            self.has[rows] = True
            self.age[rows] = 0
        a = self.plan[np.arange(venv.num_envs), self.age].copy()
        self.age += 1
        return a

    def applied(self, actions: np.ndarray) -> None:
        """Record the actions the sub-envs were stepped with (the action-rate term's a_{k-1})."""
        self.prev[:] = actions


# ---------------------------------------------------------------------------------------------
# The sampling teacher: cross-entropy search over the residual sequence (a bound on the headroom)
# ---------------------------------------------------------------------------------------------
# slots of the packed CEM settings vector
(_C_H, _C_EVERY, _C_BLOCK, _C_N, _C_IT, _C_ELITE, _C_SIG, _C_SIGS, _C_SMIN, _C_TAIL, _C_RATE, _C_PEAK, _C_JH,
 _C_JMIN, _C_PERIOD, _C_SEED, _C_RULE, _C_NSET) = range(18)


@dataclass(frozen=True)
class CemSettings:
    """The sampling teacher's settings (:func:`cem_plan_row`).

    Times in agent steps (1 ms each with the shipped ``agent_period``): ``horizon`` the
    optimised part of the plan, ``tail`` more steps of zero residual after it that are scored
    as well (the terminal cost: what the base loop makes of the state the plan leaves),
    ``every`` how often it re-plans, ``block`` the knot spacing (the residual is linear between
    knots).  ``samples`` sequences per iteration, ``iterations`` cross-entropy iterations,
    ``elites`` the best samples the next iteration's mean and spread come from; ``sigma`` [-]
    the first spread of a knot with a jump of the reference within the horizon (plus the
    rule's preview), ``sigma_smooth`` without one, ``sigma_min`` the spread's floor.
    ``rate_weight`` [N^2] and ``peak_weight`` [control periods] as in :class:`MpcSettings`
    (0: the score is the sum of squared errors alone, the benchmark's rms); ``seed`` the
    sampler's (the draws depend on the seed, the agent step and the sample only, so a row's
    result does not depend on the batch it runs in); ``rule``: also try the anticipation rule
    (useful on a base without the jump rule of its own).
    """

    horizon: int = 40
    tail: int = 20
    every: int = 10
    block: int = 5
    samples: int = 32
    iterations: int = 2
    elites: int = 6
    sigma: float = 0.3
    sigma_smooth: float = 0.05
    sigma_min: float = 0.01
    rate_weight: float = 1.0
    peak_weight: float = 0.0
    seed: int = 0
    rule: bool = False

    def __post_init__(self) -> None:
        for name, lo in (("horizon", 1), ("every", 1), ("block", 1), ("samples", 2), ("iterations", 1),
                         ("elites", 1), ("tail", 0), ("seed", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ConfigError(f"cem {name}={v!r}: must be an integer >= {lo}")
        if self.every > self.horizon or self.block > self.horizon:
            raise ConfigError(f"cem every={self.every}, block={self.block}: both must be <= horizon={self.horizon}")
        if self.elites > self.samples:
            raise ConfigError(f"cem elites={self.elites}: at most samples={self.samples}")
        for name in ("sigma", "sigma_smooth", "sigma_min"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 2.0):
                raise ConfigError(f"cem {name}={v!r}: must be in [0, 2]")
        for name in ("rate_weight", "peak_weight"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"cem {name}={v!r}: must be >= 0")

    def packed(self, jump_horizon: float, jump_min: float, period: float) -> np.ndarray:
        """The settings vector of the jitted functions (as :meth:`MpcSettings.packed`)."""
        v = np.zeros(_C_NSET)
        v[_C_H], v[_C_EVERY], v[_C_BLOCK], v[_C_N], v[_C_IT], v[_C_ELITE] = (
            self.horizon, self.every, self.block, self.samples, self.iterations, self.elites)
        v[_C_SIG], v[_C_SIGS], v[_C_SMIN], v[_C_TAIL] = self.sigma, self.sigma_smooth, self.sigma_min, self.tail
        v[_C_RATE], v[_C_PEAK], v[_C_SEED], v[_C_RULE] = self.rate_weight, self.peak_weight, self.seed, self.rule
        v[_C_JH], v[_C_JMIN], v[_C_PERIOD] = jump_horizon, jump_min, period
        return v

    def cost_per_plan(self) -> int:
        """Agent steps simulated per plan (at most): the rollouts times their length."""
        return (2 + int(self.rule) + self.samples * self.iterations) * (self.horizon + self.tail)


@njit(cache=True)
def _gauss(seed: int, step: int, it: int, j: int, q: int) -> float:
    """A standard normal draw keyed by (seed, agent step, iteration, sample, knot): splitmix64 + Box-Muller."""
    key = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)
    for v in (step, it, j, q):
        key = (key ^ np.uint64(v & 0xFFFFFFFF)) * np.uint64(0xBF58476D1CE4E5B9) + np.uint64(0x94D049BB133111EB)
    u = np.empty(2)
    for m in range(2):
        z = key + np.uint64(m + 1) * np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
        u[m] = (float(z >> np.uint64(11)) + 0.5) / 9007199254740992.0
    return math.sqrt(-2.0 * math.log(u[0])) * math.cos(2.0 * math.pi * u[1])


@njit(cache=True, error_model="numpy")
def cem_rollout(s0: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, pn: np.ndarray, c: np.ndarray,
                cs0: np.ndarray, cfg0: np.ndarray, seq: np.ndarray, n_closed: int, a_prev: float, SET: np.ndarray,
                s: np.ndarray, cs: np.ndarray, cfg: np.ndarray, obs: np.ndarray, log: np.ndarray,
                rec: np.ndarray) -> float:
    """The cost [N^2] of ``seq`` (length horizon + tail) from state ``s0``, as :func:`rollout`.

    Its first ``n_closed`` steps take the anticipation rule instead of ``seq``.  The actions
    taken (clipped to [-1, 1]) go to ``rec``; a rollout that diverges costs +inf.
    """
    return score_steps(s0, p, r, noise, pn, c, cs0, cfg0, seq, seq.shape[0], n_closed, a_prev, SET[_C_JH],
                       SET[_C_PERIOD], SET[_C_JMIN], SET[_C_RATE], SET[_C_PEAK], s, cs, cfg, obs, log, rec)


@njit(cache=True, error_model="numpy")
def cem_plan_row(s0: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, pn: np.ndarray, c: np.ndarray,
                 cs0: np.ndarray, cfg0: np.ndarray, a_prev: float, warm: np.ndarray, has_warm: bool,
                 SET: np.ndarray, plan: np.ndarray) -> float:
    """Plan one plant by the cross-entropy method; the best sequence's ``horizon`` actions into ``plan``.

    The candidates scored (each over horizon + tail, the tail at zero residual): the zero
    residual (the base alone), the warm start ``warm`` (the previous plan already shifted, if
    ``has_warm``), the anticipation rule (if ``SET`` says so and a jump is in sight), then
    ``iterations`` x ``samples`` sequences linear between knots every ``block`` steps, drawn
    around a mean (first the warm start's knots, else zero) with a spread per knot, the mean
    itself always the first sample; after each iteration the mean and spread become the
    ``elites`` best samples' (the spread floored at ``sigma_min``).  Returns the best cost:
    never above the zero residual's or the warm start's, whose rollouts are exact.
    """
    H = int(SET[_C_H])
    L = H + int(SET[_C_TAIL])
    blk = int(SET[_C_BLOCK])
    N = int(SET[_C_N])
    n_it = int(SET[_C_IT])
    n_el = int(SET[_C_ELITE])
    nk = (H - 1) // blk + 2  # knots at steps 0, blk, 2 blk, ... (the last one at or past H - 1)
    n = int(cfg0[CL.G_N])
    s = np.empty_like(s0)
    cs = np.empty_like(cs0)
    cfg = np.empty_like(cfg0)
    obs = np.empty(16 + int(cfg0[CL.G_NPREV]))
    log = np.empty((n, CL.N_LOG))
    rec = np.empty(L)
    seq = np.zeros(L)
    best = np.zeros(L)
    best_cost = cem_rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, 0, a_prev, SET, s, cs, cfg, obs, log, rec)
    mean = np.zeros(nk)
    if has_warm:
        seq[:H] = warm[:H]
        cw = cem_rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, 0, a_prev, SET, s, cs, cfg, obs, log, rec)
        if cw < best_cost:
            best_cost = cw
            best[:] = rec
        for q in range(nk):
            mean[q] = warm[min(q * blk, H - 1)]
    jump, _, _ = next_jump(r, s0[K.S_T], SET[_C_JH] + H * SET[_C_PERIOD], SET[_C_JMIN])
    if SET[_C_RULE] > 0.0 and jump != 0.0:
        seq[:] = 0.0
        cr = cem_rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, H, a_prev, SET, s, cs, cfg, obs, log, rec)
        if cr < best_cost:
            best_cost = cr
            best[:] = rec
            for q in range(nk):
                mean[q] = rec[min(q * blk, H - 1)]
    sig = np.full(nk, SET[_C_SIG] if jump != 0.0 else SET[_C_SIGS])
    step = int(round(s0[K.S_T] / SET[_C_PERIOD]))
    seed = int(SET[_C_SEED])
    cand = np.empty((N, nk))
    costs = np.empty(N)
    for it in range(n_it):
        for j in range(N):
            for q in range(nk):
                x = mean[q] if j == 0 else mean[q] + sig[q] * _gauss(seed, step, it, j, q)
                cand[j, q] = min(1.0, max(-1.0, x))
            seq[:] = 0.0
            for k in range(H):
                q = k // blk
                f = (k - q * blk) / blk
                seq[k] = (1.0 - f) * cand[j, q] + f * cand[j, q + 1]
            costs[j] = cem_rollout(s0, p, r, noise, pn, c, cs0, cfg0, seq, 0, a_prev, SET, s, cs, cfg, obs, log,
                                   rec)
            if costs[j] < best_cost:
                best_cost = costs[j]
                best[:] = rec
        order = np.argsort(costs)
        for q in range(nk):
            m = 0.0
            for e in range(n_el):
                m += cand[order[e], q]
            m /= n_el
            v = 0.0
            for e in range(n_el):
                v += (cand[order[e], q] - m) ** 2
            mean[q] = m
            sig[q] = max(math.sqrt(v / n_el), SET[_C_SMIN])
    plan[:H] = best[:H]
    return best_cost


@njit(cache=True, parallel=True, error_model="numpy")
def cem_plan_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, PN: np.ndarray, C: np.ndarray,
                  CS: np.ndarray, CFG: np.ndarray, A_PREV: np.ndarray, WARM: np.ndarray, HAS: np.ndarray,
                  SET: np.ndarray, PLAN: np.ndarray, ROWS: np.ndarray) -> None:
    """:func:`cem_plan_row` for the rows ``ROWS`` of a batch, in parallel; PLAN[i] receives row i's plan."""
    for j in prange(ROWS.shape[0]):
        i = ROWS[j]
        cem_plan_row(S[i], P[i], R[i], NOISE[i], PN[i], C[i], CS[i], CFG[i], A_PREV[i], WARM[i], HAS[i], SET,
                     PLAN[i])


@njit(cache=True, parallel=True, error_model="numpy")
def cem_run_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, PN: np.ndarray, C: np.ndarray,
                 CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray, LOG: np.ndarray, n_steps: int, SET: np.ndarray,
                 plan_from: int = 0) -> None:
    """:func:`run_rows` with the sampling teacher: zero residual before agent step ``plan_from``,
    then a plan every ``every`` steps (warm-started by the last one, shifted), applied in between.
    """
    n = LOG.shape[1] // n_steps
    H = int(SET[_C_H])
    every = int(SET[_C_EVERY])
    for i in prange(S.shape[0]):
        plan = np.zeros(H)
        warm = np.zeros(H)
        a_prev = 0.0
        for k in range(n_steps):
            if k < plan_from:
                a = 0.0
            else:
                j = (k - plan_from) % every
                if j == 0:
                    for q in range(H):
                        warm[q] = plan[q + every] if q + every < H else 0.0
                    cem_plan_row(S[i], P[i], R[i], NOISE[i], PN[i], C[i], CS[i], CFG[i], a_prev, warm,
                                 k > plan_from, SET, plan)
                a = plan[j]
            CL.step_row(S[i], P[i], R[i], NOISE[i], a, PN[i], C[i], CS[i], CFG[i], OBS[i],
                        LOG[i, k * n:(k + 1) * n])
            a_prev = a
