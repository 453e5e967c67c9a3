"""The fast inner loop: sensors -> (optional base controller) -> valve -> plant, per 100 us.

Framework free and jitted.  One entry point, :func:`step_row`, advances one plant by ``n``
control periods with the agent's normalised action held, optionally running a classical base
controller (Design 1 or Design 2) at every control period underneath it (the residual
setting); it then writes the observation.  :func:`step_batch` does the same for a batch of
plants in parallel.  The same code serves the single env, the residual env, the vector env
and the benchmark's rollouts, so they cannot drift apart.

Also the one definition of what every env derives from a step: the per-step configuration
vector built from an :class:`~pneumatic_env.config.EnvConfig` (:func:`loop_config`), the
reward (:func:`step_reward`), the ``info`` values (:func:`fill_info`, :func:`info_dict`) and
the divergence-checked step (:func:`step_row_checked`).

The one batch loop, :func:`step_rows` (and its one-core twin :func:`step_rows_serial`), runs
:func:`step_row` over a batch of rows for every caller that has a batch: the vector envs,
:class:`~pneumatic_env.rows.RowBatch`, the rollouts, the benchmark (its statistics folded in
by :func:`accumulate`) and the frequency response.

The control laws, the controller array layout and the residual rule live in
:mod:`pneumatic_env.laws` (re-exported here under their old names).

size: the step, what every env derives from it and the one batch loop over it stay in one
module, so that the loop and the step it repeats are read (and changed) together.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import kernel as K
from .config import EnvConfig
from .laws import (  # noqa: F401  (re-exported: the laws' home is pneumatic_env.laws)
    C_ADAPT,
    C_ALPHA_N,
    C_AW,
    C_BETA_N,
    C_HMIN,
    C_K1,
    C_K2,
    C_KAPPA,
    C_KI,
    C_KP,
    C_PI10,
    C_PI11,
    C_THETA,
    C_UMAX,
    CS_G,
    CS_H,
    CS_I,
    CS_SAT,
    CS_URAW,
    CS_V,
    N_CSTATE,
    N_CTRL,
    N_ROW,
    RESIDUAL_SPACES,
    X_BRATIO,
    X_DFD,
    X_ERR,
    X_FD,
    X_FM,
    X_IERR,
    X_RDN,
    X_RMODEL,
    X_RUP,
    X_UAPP,
    X_UBASE,
    X_URES,
    _base_command,
    _saturate_and_integrate,
    control_command,
    design1_law,
    design1_law_dv,
    design1_law_kv,
    design2_law,
    rate_limits,
    residual_space_code,
)
from .references import next_jump, ref_eval
from .stability import row_finite

__all__ = ["step_row", "step_rows", "step_rows_serial", "reset_rows", "step_batch", "accumulate", "N_ACC", "step_row_checked", "reset_row", "fill_obs", "clip_obs", "loop_config", "obs_size",
           "step_reward", "reward_weights", "fill_info", "info_dict", "INFO_KEYS", "INFO_FLOAT_KEYS", "N_INFO", "extra_entries",
           "design1_law", "design2_law", "control_command", "residual_space_code",
           "RESIDUAL_SPACES", "N_CTRL", "N_CSTATE", "N_CFG", "N_ROW"]

# ---- per-step configuration vector cfg ----------------------------------------------------
G_N = 0  # control periods per agent step
G_KIND = 1  # 0: agent alone, 1: Design 1 + residual, 2: Design 2 + residual
G_SCALE = 2  # residual authority: fraction of u_max (spool), N/s (v) or the largest gain factor (gain)
G_FS = 3  # observation force scale [N]
G_DS = 4  # observation force-rate scale [N/s]
G_IS = 5  # observation error-integral scale [N s]
G_PS = 6  # observation pressure scale [Pa]
G_VS = 7  # observation velocity scale [m/s]
G_NPREV = 8  # number of preview samples
G_DTPREV = 9  # preview spacing [s]
G_OBSCLIP = 10  # observation clip
G_K0 = 11  # read position in the noise block
G_BASEOBS = 12  # 1: include the base command in the observation
G_RSPACE = 13  # residual space: 0 spool command, 1 Design 1's virtual input v, 2 Design 1's gain (control_command)
G_RATEOBS = 14  # 1: the base slot of the observation is Design 1's model force rate, not its command
G_ESTOBS = 15  # 1: the observation ends with the online log10(beta / beta_n) estimate
G_RLIMOBS = 16  # 1: ... then with the corrected model's full-stroke force rates up and down (env.rate_limits)
G_JUMPH = 17  # > 0: ... then with the next jump of the reference within this horizon [s] (env.jump_preview)
G_JUMPMIN = 18  # the smallest jump it shows [N] (env.jump_min)
N_CFG = 19
#: what the observation's base slot (index 10 of a residual env) shows: ``env.base_obs``
BASE_OBS = {"command": 0.0, "model_rate": 1.0}
#: columns of an optional trace log
LOG_COLUMNS = ("t", "force_measured", "force_ref", "command", "p_left", "p_right", "x", "v", "force_true")
N_LOG = len(LOG_COLUMNS)
#: Per-step ``info`` keys (physical values, SI units) shared by the sim and hardware envs.
INFO_KEYS: tuple[str, ...] = (
    "time", "force_true", "force_measured", "force_ref", "force_ref_rate", "force_error",
    "p_left", "p_right", "p_left_measured", "p_right_measured", "x", "v", "x_measured",
    "v_filtered", "spool", "spool_command", "u_base", "u_residual", "u_applied", "alpha",
    "beta", "action_clipped",
)
#: The float info keys :func:`fill_info` writes, in its order (all but ``action_clipped``,
#: which comes from the action check, not from the state).
INFO_FLOAT_KEYS: tuple[str, ...] = INFO_KEYS[:-1]
N_INFO = len(INFO_FLOAT_KEYS)


def loop_config(cfg: EnvConfig, kind: int = 0, *, residual_scale: float = 0.0, residual_space: int = 0,
                base_obs: bool | None = None, n: int | None = None) -> np.ndarray:
    """The per-step configuration vector (``G_*`` slots, :data:`N_CFG`) of an env config.

    ``kind``: the base controller run inside the loop (0 none, 1 Design 1, 2 Design 2);
    ``residual_scale``, ``residual_space`` (a code of :data:`RESIDUAL_SPACES`, checked by
    :func:`residual_space_code`): how the action enters on top of it; ``base_obs``: the base
    command in the observation (default: ``kind != 0``; the hardware loop runs its base
    controller outside the jitted loop, so it asks for it with ``kind`` 0; ``cfg.base_obs``
    says whether that slot is the command ``u_base / u_max`` or Design 1's model force rate
    ``(beta_n h u - alpha_n g) / force_rate_scale``); ``n``: control
    periods per call of :func:`step_row` (default ``cfg.frame_skip``).  The observation scales,
    the preview and the clip come from ``cfg``; the read position in the noise block is 0.
    """
    v = np.zeros(N_CFG)
    v[G_N] = cfg.frame_skip if n is None else n
    v[G_KIND] = kind
    v[G_SCALE] = residual_scale
    v[G_FS] = cfg.force_scale
    v[G_DS] = cfg.force_rate_scale
    v[G_IS] = cfg.integral_scale
    v[G_PS] = cfg.pressure_scale
    v[G_VS] = cfg.velocity_scale
    v[G_NPREV] = cfg.preview_steps
    v[G_DTPREV] = cfg.preview_dt
    v[G_OBSCLIP] = cfg.obs_clip
    v[G_BASEOBS] = 1.0 if (kind != 0 if base_obs is None else base_obs) else 0.0
    v[G_RSPACE] = residual_space
    v[G_RATEOBS] = BASE_OBS[cfg.base_obs]
    v[G_ESTOBS] = 1.0 if cfg.beta_estimate else 0.0
    v[G_RLIMOBS] = 1.0 if cfg.rate_limits else 0.0
    v[G_JUMPH] = cfg.jump_preview
    v[G_JUMPMIN] = cfg.jump_min
    return v


def obs_size(cfg: EnvConfig, base_obs: bool) -> int:
    """Length of the observation of an env with ``cfg``: 10 signals, the base slot of a
    residual env (``base_obs``), the preview samples, then :func:`extra_entries`.
    """
    return 10 + (1 if base_obs else 0) + cfg.preview_steps + extra_entries(cfg)


def extra_entries(cfg: EnvConfig) -> int:
    """Entries after the preview: 1 for the online beta estimate, 2 for the rate limits, 2 for the next jump."""
    return (1 if cfg.beta_estimate else 0) + (2 if cfg.rate_limits else 0) + (2 if cfg.jump_preview > 0 else 0)


def reward_weights(cfg: EnvConfig) -> tuple[float, float, float]:
    """(1 / frame_skip, 1 / reward_force_scale^2 [1/N^2], action_rate_penalty) for :func:`step_reward`."""
    return 1.0 / cfg.frame_skip, 1.0 / cfg.reward_force_scale**2, float(cfg.action_rate_penalty)


@njit(cache=True, error_model="numpy")
def step_reward(sse: float, inv_n: float, rw: float, pen: float, da: float) -> float:
    """The reward of a step: ``-mean((F - F_d)^2) / reward_force_scale^2 - penalty (a - a_prev)^2``.

    ``sse`` [N^2] the step's sum of squared errors (:func:`step_row`), ``da`` the action change;
    the weights from :func:`reward_weights`.  One definition for the single, vector and
    hardware envs (the same floating-point operations in each).
    """
    return -sse * inv_n * rw - pen * da * da


@njit(cache=True, error_model="numpy")
def fill_info(s: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """Write the :data:`INFO_FLOAT_KEYS` values of state row ``s`` (plant ``p``) into ``out``.

    ``spool`` is the simulated spool position, or the command when the valve has no dynamics
    (``valve_order`` 0).  ``out`` may be a strided column of a (N_INFO, N) array.
    """
    out[0] = s[K.S_T]
    out[1] = p[K.P_SL] * s[K.S_PL] - p[K.P_SR] * s[K.S_PR]
    out[2] = s[X_FM]
    out[3] = s[X_FD]
    out[4] = s[X_DFD]
    out[5] = s[X_ERR]
    out[6] = s[K.S_PL]
    out[7] = s[K.S_PR]
    out[8] = s[K.S_PLM]
    out[9] = s[K.S_PRM]
    out[10] = s[K.S_X]
    out[11] = s[K.S_V]
    out[12] = s[K.S_XM]
    out[13] = s[K.S_VF]
    out[14] = s[K.S_SP] if p[K.P_VORD] > 0 else s[K.S_UCMD]
    out[15] = s[K.S_UCMD]
    out[16] = s[X_UBASE]
    out[17] = s[X_URES]
    out[18] = s[X_UAPP]
    out[19] = s[K.S_ALPHA_T]
    out[20] = s[K.S_BETA_T]


def info_dict(s: np.ndarray, p: np.ndarray, clipped: bool, buf: np.ndarray | None = None) -> dict[str, object]:
    """The ``info`` dict of one env step (:data:`INFO_KEYS`, Python floats); ``buf`` a scratch array."""
    out = np.empty(N_INFO) if buf is None else buf
    fill_info(s, p, out)
    info: dict[str, object] = dict(zip(INFO_FLOAT_KEYS, out.tolist(), strict=True))
    info["action_clipped"] = clipped
    return info


if INFO_KEYS[-1] != "action_clipped" or N_INFO != 21:  # pragma: no cover - guards fill_info's layout
    raise ImportError("pneumatic_env.closed_loop: INFO_KEYS layout changed; update fill_info")


@njit(cache=True, error_model="numpy")
def _sample(s: np.ndarray, p: np.ndarray, r: np.ndarray) -> None:
    fd, dfd = ref_eval(r, s[K.S_T])
    s[X_FD] = fd
    s[X_DFD] = dfd
    fm = p[K.P_SL] * s[K.S_PLM] - p[K.P_SR] * s[K.S_PRM]
    s[X_FM] = fm
    s[X_ERR] = fm - fd


@njit(cache=True, error_model="numpy")
def reset_row(s: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, cs: np.ndarray) -> None:
    """Initial state, first sensor sample and reference; clears the controller state."""
    K.reset_state(s, p, noise[0], noise[1], noise[2])
    for i in range(K.N_STATE, N_ROW):
        s[i] = 0.0
    for i in range(cs.shape[0]):
        cs[i] = 0.0
    _sample(s, p, r)


@njit(cache=True, error_model="numpy")
def step_row(s: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, action: float,
             pn: np.ndarray, c: np.ndarray, cs: np.ndarray, cfg: np.ndarray, obs: np.ndarray,
             log: np.ndarray) -> float:
    """Advance one plant by ``cfg[G_N]`` control periods; return the sum of squared errors [N^2].

    ``action`` in [-1, 1] is held over the step: the spool command (agent alone) or the
    residual of the base controller in the space ``cfg[G_RSPACE]`` with authority
    ``cfg[G_SCALE]`` (:func:`control_command`).
    ``noise`` is a (B, 3) block of standard normals read from row ``cfg[G_K0]`` on; ``log``
    (n, N_LOG) receives a trace if it has at least n rows.
    """
    n = int(cfg[G_N])
    kind = int(cfg[G_KIND])
    umax = p[K.P_UMAX]
    dt = p[K.P_DT]
    k0 = int(cfg[G_K0])
    do_log = log.shape[0] >= n
    sse = 0.0
    space = int(cfg[G_RSPACE])
    scale = cfg[G_SCALE]
    for i in range(n):
        u = control_command(s, r, action, kind, space, scale, pn, c, cs, dt, umax)
        if i == n - 1 and kind == 1 and cfg[G_RLIMOBS] > 0.0:  # read by the observation only
            rate_limits(s, c, cs, pn)
        K.rk4_period(s, u, p)
        nz = noise[k0 + i]
        K.measure(s, p, nz[0], nz[1], nz[2], False)
        _sample(s, p, r)
        e = s[X_ERR]
        s[X_IERR] += e * dt
        sse += e * e
        if do_log:
            log[i, 0] = s[K.S_T]
            log[i, 1] = s[X_FM]
            log[i, 2] = s[X_FD]
            log[i, 3] = u
            log[i, 4] = s[K.S_PL]
            log[i, 5] = s[K.S_PR]
            log[i, 6] = s[K.S_X]
            log[i, 7] = s[K.S_V]
            log[i, 8] = p[K.P_SL] * s[K.S_PL] - p[K.P_SR] * s[K.S_PR]
    cfg[G_K0] = k0 + n
    fill_obs(s, p, r, cfg, action, obs)
    return sse


@njit(cache=True, error_model="numpy")
def fill_obs(s: np.ndarray, p: np.ndarray, r: np.ndarray, cfg: np.ndarray, prev_action: float,
             obs: np.ndarray) -> None:
    """Write the scaled observation (layout: :func:`pneumatic_env.signals.observation_spec`)."""
    fs = cfg[G_FS]
    clip = cfg[G_OBSCLIP]
    obs[0] = s[X_FM] / fs
    obs[1] = s[X_FD] / fs
    obs[2] = s[X_DFD] / cfg[G_DS]
    obs[3] = s[X_ERR] / fs
    obs[4] = s[X_IERR] / cfg[G_IS]
    obs[5] = s[K.S_PLM] / cfg[G_PS]
    obs[6] = s[K.S_PRM] / cfg[G_PS]
    obs[7] = 2.0 * s[K.S_XM] / p[K.P_L] - 1.0
    obs[8] = s[K.S_VF] / cfg[G_VS]
    obs[9] = prev_action
    j = 10
    if cfg[G_BASEOBS] > 0.0:
        if cfg[G_RATEOBS] > 0.0:
            obs[j] = s[X_RMODEL] / cfg[G_DS]
        else:
            obs[j] = s[X_UBASE] / p[K.P_UMAX]
        j += 1
    t = s[K.S_T]
    for k in range(int(cfg[G_NPREV])):
        fd, _ = ref_eval(r, t + (k + 1) * cfg[G_DTPREV])
        obs[j] = fd / fs
        j += 1
    if cfg[G_ESTOBS] > 0.0:
        obs[j] = s[X_BRATIO]
        j += 1
    if cfg[G_RLIMOBS] > 0.0:
        obs[j] = s[X_RUP] / cfg[G_DS]
        obs[j + 1] = s[X_RDN] / cfg[G_DS]
        j += 2
    if cfg[G_JUMPH] > 0.0:
        jump, tj, _ = next_jump(r, t, cfg[G_JUMPH], cfg[G_JUMPMIN])
        obs[j] = jump / fs
        obs[j + 1] = tj / cfg[G_JUMPH]
        j += 2
    clip_obs(obs, j, clip)


@njit(cache=True, error_model="numpy")
def clip_obs(obs: np.ndarray, n: int, clip: float) -> None:
    """Clip the first ``n`` observation entries to [-clip, clip] in place (the env's Box bounds)."""
    for i in range(n):
        if obs[i] > clip:
            obs[i] = clip
        elif obs[i] < -clip:
            obs[i] = -clip


# ---- the one batch loop ------------------------------------------------------------------
# acc row of :func:`accumulate`: [peak |e| (N), sum e^2 (N^2), samples, samples at the spool limit]
N_ACC = 4
#: slots of the env weights ``W`` of :func:`step_rows` (an empty ``W``: no env bookkeeping)
W_MAXSTEPS = 0  # steps after which a sub-env truncates (0: never)
W_INVN = 1  # 1 / frame_skip
W_RW = 2  # 1 / reward_force_scale^2 [1/N^2]
W_PEN = 3  # action-rate penalty
W_DIVREW = 4  # reward of a diverged step
N_W = 5


@njit(cache=True, error_model="numpy")
def accumulate(buf: np.ndarray, m: int, k0: int, k_start: int, umax: float, acc: np.ndarray) -> None:
    """Fold ``m`` logged control periods (samples k0+1 .. k0+m) into ``acc`` for k >= k_start.

    ``acc`` (:data:`N_ACC`): the largest |F - F_d| [N] (a non-finite error wins), the sum of
    (F - F_d)^2 [N^2], the number of samples and those with the spool command at +-u_max.
    """
    lim = umax * (1.0 - 1e-9)
    for j in range(m):
        if k0 + j + 1 < k_start:
            continue
        e = buf[j, 1] - buf[j, 2]
        ae = abs(e)
        if ae > acc[0] or not math.isfinite(ae):
            acc[0] = ae
        acc[1] += e * e
        acc[2] += 1.0
        if abs(buf[j, 3]) >= lim:
            acc[3] += 1.0


@njit(cache=True, error_model="numpy", inline="always")
def _drive_row(i: int, S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, NIDX: np.ndarray,
               A: np.ndarray, PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray,
               SSE: np.ndarray, LOG: np.ndarray, LOGROW: np.ndarray, j0: int, ACC: np.ndarray, k_start: int,
               ACTIVE: np.ndarray, W: np.ndarray, PREV: np.ndarray, STEPS: np.ndarray, REW: np.ndarray,
               TRUNC: np.ndarray, DIV: np.ndarray, INFO: np.ndarray, OBSPREV: np.ndarray,
               nolog: np.ndarray) -> int:
    """Row i's share of :func:`step_rows`; returns 1 if its next step needs a noise refill."""
    if ACTIVE.shape[0] > 0 and not ACTIVE[i]:
        return 0
    s, p, r, pn, c, cs, cfg, obs = S[i], P[i], R[i], PN[i], C[i], CS[i], CFG[i], OBS[i]
    noise = NOISE[i] if NIDX.shape[0] == 0 else NOISE[NIDX[i]]
    li = np.int64(i) if LOGROW.shape[0] == 0 else LOGROW[i]  # (a prange index may be unsigned)
    logged = LOG.shape[1] > 0 and li >= 0
    acc = ACC.shape[0] > 0
    env = W.shape[0] > 0
    sse = 0.0
    for t in range(A.shape[1]):
        a = A[i, t]
        n = int(cfg[G_N])
        if env:
            for j in range(obs.shape[0]):
                OBSPREV[i, j] = obs[j]
        if logged:
            lg = LOG[li, j0 + t * n:j0 + (t + 1) * n]
        elif acc:
            lg = np.empty((n, N_LOG))
        else:
            lg = nolog
        sse = step_row(s, p, r, noise, a, pn, c, cs, cfg, obs, lg)
        if acc:
            accumulate(lg, n, j0 + t * n, k_start, p[K.P_UMAX], ACC[i])
        if env:
            da = a - PREV[i]
            REW[i] = step_reward(sse, W[W_INVN], W[W_RW], W[W_PEN], da)  # PneumaticForceEnv.step's reward
            if not (math.isfinite(sse) and row_finite(s)):
                # diverged (as PneumaticForceEnv._diverge): last finite observation, worst reward
                DIV[i] = True
                REW[i] = W[W_DIVREW]
                for j in range(obs.shape[0]):
                    obs[j] = OBSPREV[i, j]
            PREV[i] = a
            STEPS[i] += 1
            TRUNC[i] = W[W_MAXSTEPS] > 0 and STEPS[i] >= W[W_MAXSTEPS]
            if INFO.shape[0] > 0:
                fill_info(s, p, INFO[:, i])
    if SSE.shape[0] > 0:
        SSE[i] = sse
    # 1 if the next step would read past the noise block (the caller refills it first)
    return 1 if cfg[G_K0] + cfg[G_N] > noise.shape[0] else 0


@njit(cache=True, parallel=True, error_model="numpy")
def step_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, NIDX: np.ndarray,
              A: np.ndarray, PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray,
              SSE: np.ndarray, LOG: np.ndarray, LOGROW: np.ndarray, j0: int, ACC: np.ndarray, k_start: int,
              ACTIVE: np.ndarray, W: np.ndarray, PREV: np.ndarray, STEPS: np.ndarray, REW: np.ndarray,
              TRUNC: np.ndarray, DIV: np.ndarray, INFO: np.ndarray, OBSPREV: np.ndarray) -> int:
    """The one batch loop: :func:`step_row` over the rows of a batch, rows in parallel over cores.

    Every batch of rows (the vector envs, :class:`~pneumatic_env.rows.RowBatch`, the rollouts,
    the benchmark, the frequency response) is advanced here, so they share one compiled loop.
    Row i runs ``A.shape[1]`` agent steps of ``CFG[i, G_N]`` control periods, step t with the
    action ``A[i, t]``.  Optional parts are switched on by non-empty arrays:

    * ``NIDX`` (int64): row i reads the noise block ``NOISE[NIDX[i]]`` (rows sharing a plant's
      sensor-noise stream); empty: its own ``NOISE[i]``;
    * ``LOG`` (rows, time, N_LOG): the control periods of step t go to
      ``LOG[LOGROW[i], j0 + t n : j0 + (t + 1) n]`` (``LOGROW`` empty: row i; -1: not logged);
      a ``LOG`` with no columns of time logs nothing;
    * ``ACC`` (N, N_ACC): the error statistics of :func:`accumulate` folded in, sample index
      ``j0 + ...``, from sample ``k_start`` on;
    * ``SSE`` (N,): the last step's sum of squared errors [N^2];
    * ``ACTIVE`` (bool): only these rows step;
    * ``W`` (:data:`N_W`): the env's bookkeeping (the vector env): the reward ``REW`` of
      :func:`step_reward` from the action change against ``PREV`` (then updated), the step
      count ``STEPS`` and truncation ``TRUNC``, the divergence flag ``DIV`` (a non-finite
      state keeps the last finite observation, saved in ``OBSPREV``, and the divergence
      reward) and, if ``INFO`` (N_INFO, N) is not empty, the ``info`` values of :func:`fill_info`.

    Returns how many rows need a noise refill before their next step.
    """
    nolog = np.empty((0, N_LOG))
    refill = 0
    for i in prange(S.shape[0]):
        refill += _drive_row(i, S, P, R, NOISE, NIDX, A, PN, C, CS, CFG, OBS, SSE, LOG, LOGROW, j0, ACC, k_start,
                             ACTIVE, W, PREV, STEPS, REW, TRUNC, DIV, INFO, OBSPREV, nolog)
    return refill


@njit(cache=True, error_model="numpy")
def step_rows_serial(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, NIDX: np.ndarray,
                     A: np.ndarray, PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray,
                     SSE: np.ndarray, LOG: np.ndarray, LOGROW: np.ndarray, j0: int, ACC: np.ndarray, k_start: int,
                     ACTIVE: np.ndarray, W: np.ndarray, PREV: np.ndarray, STEPS: np.ndarray, REW: np.ndarray,
                     TRUNC: np.ndarray, DIV: np.ndarray, INFO: np.ndarray, OBSPREV: np.ndarray) -> int:
    """:func:`step_rows` on one core (no parallel-region cost, for small batches); same rows, same floats."""
    nolog = np.empty((0, N_LOG))
    refill = 0
    for i in range(S.shape[0]):
        refill += _drive_row(i, S, P, R, NOISE, NIDX, A, PN, C, CS, CFG, OBS, SSE, LOG, LOGROW, j0, ACC, k_start,
                             ACTIVE, W, PREV, STEPS, REW, TRUNC, DIV, INFO, OBSPREV, nolog)
    return refill


@njit(cache=True, error_model="numpy")
def reset_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, CS: np.ndarray,
                CFG: np.ndarray, OBS: np.ndarray, PREV: np.ndarray, STEPS: np.ndarray,
                IDX: np.ndarray, INFO: np.ndarray) -> None:
    """Set the initial state, first sample and observation of rows ``IDX`` (as env.reset).

    Row i reads its first noise sample from ``NOISE[i, 0]``; the loop then reads from row 1
    (``CFG[i, G_K0] = 1``); ``PREV`` and ``STEPS`` are zeroed; ``INFO`` (N_INFO, N), if not
    empty, gets the first ``info`` values.  The batch reset of every batch of rows (the vector
    env, the benchmark).
    """
    for j in range(IDX.shape[0]):
        i = IDX[j]
        reset_row(S[i], P[i], R[i], NOISE[i, 0], CS[i])
        CFG[i, G_K0] = 1.0
        PREV[i] = 0.0
        STEPS[i] = 0
        fill_obs(S[i], P[i], R[i], CFG[i], 0.0, OBS[i])
        if INFO.shape[0] > 0:
            fill_info(S[i], P[i], INFO[:, i])



#: the empty arrays of the optional parts of :func:`step_rows` (never written)
NO_I = np.zeros(0, dtype=np.int64)
NO_F = np.zeros(0)
NO_B = np.zeros(0, dtype=np.bool_)
NO_ACC = np.zeros((0, N_ACC))
NO_INFO = np.zeros((0, 0))
NO_OBS = np.zeros((0, 0), dtype=np.float32)


def no_log(rows: int) -> np.ndarray:
    """A log of no time columns for ``rows`` rows: :func:`step_rows` logs nothing."""
    return np.zeros((rows, 0, N_LOG))


def step_batch(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, A: np.ndarray,
               PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray,
               SSE: np.ndarray, LOG: np.ndarray, j0: int) -> None:
    """One agent step of every row with actions ``A`` (N,): :func:`step_rows` with its SSE and log.

    Row i's control periods are logged into ``LOG[i, j0:j0 + n]`` (``n = CFG[i, G_N]``); a
    ``LOG`` with no columns of time (shape (N, 0, N_LOG)) logs nothing.
    """
    step_rows(S, P, R, NOISE, NO_I, np.ascontiguousarray(A, dtype=np.float64).reshape(-1, 1), PN, C, CS, CFG,
              OBS, SSE, LOG, NO_I, j0, NO_ACC, 0, NO_B, NO_F, NO_F, NO_I, NO_F, NO_B, NO_B, NO_INFO, NO_OBS)


@njit(cache=True, error_model="numpy")
def step_row_checked(s: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, action: float,
                     pn: np.ndarray, c: np.ndarray, cs: np.ndarray, cfg: np.ndarray, obs: np.ndarray,
                     log: np.ndarray) -> float:
    """:func:`step_row`, returning NaN if the state is not finite after it.

    One jitted call (no second dispatch from Python) for the single env's divergence check
    (:func:`pneumatic_env.stability.row_finite`).
    """
    sse = step_row(s, p, r, noise, action, pn, c, cs, cfg, obs, log)
    if not row_finite(s):
        return math.nan
    return sse
