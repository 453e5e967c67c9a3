"""The fast inner loop: sensors -> (optional base controller) -> valve -> plant, per 100 us.

Framework free and jitted.  One entry point, :func:`step_row`, advances one plant by ``n``
control periods with the agent's normalised action held, optionally running a classical base
controller (Design 1 or Design 2) at every control period underneath it (the residual
setting); it then writes the observation.  :func:`step_batch` does the same for a batch of
plants in parallel.  The same code serves the single env, the residual env, the vector env
and the benchmark's rollouts, so they cannot drift apart.

Controller laws (docs/model.md sec. 11) work only on measured signals: measured pressures,
measured position, filtered velocity, the reference and its exact derivative.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import kernel as K
from .references import ref_eval

__all__ = ["step_row", "step_batch", "design1_law", "design1_law_dv", "design1_law_kv", "design2_law", "control_command", "residual_space_code",
           "RESIDUAL_SPACES", "N_CTRL", "N_CSTATE", "N_CFG"]

# ---- controller parameter vector c ------------------------------------------------------
C_ALPHA_N = 0  # nominal alpha_n [-]
C_BETA_N = 1  # nominal beta_n [-]
C_K1 = 2  # gain on int F~ [1/s^2]
C_K2 = 3  # gain on F~ [1/s]
C_KAPPA = 4  # nonlinear damping gain kappa [s^2/N^2 ... see baselines.design1]
C_PI10 = 5  # (P^-1)[1, 0] [-]
C_PI11 = 6  # (P^-1)[1, 1] [-]
C_THETA = 7  # Theta of eq. 17 [N/s] (0 for a pure force reference)
C_HMIN = 8  # floor on h [N/(s m)]
C_KP = 9  # Design 2 proportional gain [m/N]
C_KI = 10  # Design 2 integral gain [m/(N s)]
C_AW = 11  # anti-windup: 1 = conditional integration, 0 = none
C_UMAX = 12  # controller's spool limit [m]
N_CTRL = 13
# ---- controller state cs ------------------------------------------------------------------
CS_I = 0  # integral of the force error [N s]
CS_URAW = 1  # last unsaturated command [m]
CS_SAT = 2  # 1 if the last command saturated
CS_G = 3  # last g [N/s]
CS_H = 4  # last h [N/(s m)]
CS_V = 5  # last outer control v [N/s]
N_CSTATE = 6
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
N_CFG = 14
#: residual spaces by name -> code of cfg[G_RSPACE]
RESIDUAL_SPACES = {"spool": 0, "v": 1, "gain": 2}
# ---- extra state slots (after the plant's) -------------------------------------------------
X_FD = K.N_STATE + 0  # reference at the last sample [N]
X_DFD = K.N_STATE + 1  # its derivative [N/s]
X_ERR = K.N_STATE + 2  # measured force error [N]
X_IERR = K.N_STATE + 3  # its integral [N s] (observation)
X_UBASE = K.N_STATE + 4  # base command [m]
X_URES = K.N_STATE + 5  # residual command [m]
X_UAPP = K.N_STATE + 6  # applied command [m]
X_FM = K.N_STATE + 7  # measured force [N]
N_ROW = K.N_STATE + 8
#: columns of an optional trace log
LOG_COLUMNS = ("t", "force_measured", "force_ref", "command", "p_left", "p_right", "x", "v", "force_true")
N_LOG = len(LOG_COLUMNS)


@njit(cache=True, error_model="numpy")
def design1_law(plm: float, prm: float, xm: float, vf: float, fd: float, dfd: float,
                pn: np.ndarray, c: np.ndarray, cs: np.ndarray, dt: float) -> float:
    """Design 1 (eqs. 11, 15-17) spool command [m], saturated, with anti-windup.

    ``pn`` is the controller's *nominal* plant model (packed PlantParams), ``c`` the gains.
    """
    return design1_law_dv(plm, prm, xm, vf, fd, dfd, pn, c, cs, dt, 0.0)


@njit(cache=True, error_model="numpy")
def design1_law_dv(plm: float, prm: float, xm: float, vf: float, fd: float, dfd: float,
                   pn: np.ndarray, c: np.ndarray, cs: np.ndarray, dt: float, dv: float) -> float:
    """:func:`design1_law` with ``dv`` [N/s] added to the virtual input v before eq. 11.

    u = (v + dv + alpha_n g) / (beta_n h): on the nominal plant dF/dt = v + dv, so ``dv`` acts
    on the force rate with the same gain at every position, supply pressure and piston area.
    ``dv == 0`` is Design 1 exactly (the same floating-point operations).
    """
    return design1_law_kv(plm, prm, xm, vf, fd, dfd, pn, c, cs, dt, dv, 1.0)


@njit(cache=True, error_model="numpy")
def design1_law_kv(plm: float, prm: float, xm: float, vf: float, fd: float, dfd: float,
                   pn: np.ndarray, c: np.ndarray, cs: np.ndarray, dt: float, dv: float,
                   kg: float) -> float:
    """:func:`design1_law_dv` with the linearizing command multiplied by ``kg`` [-] > 0.

    u = kg (v + dv + alpha_n g) / (beta_n h), i.e. Design 1 with its model's beta_n replaced
    by beta_n / kg: on a plant whose true beta is beta_n / kg the loop is linearized exactly
    again (the ``"gain"`` residual space of :func:`control_command`).  ``kg == 1`` is
    :func:`design1_law_dv` exactly (the same floating-point operations).
    """
    force = pn[K.P_SL] * plm - pn[K.P_SR] * prm
    e = force - fd
    integ = cs[CS_I]
    g = K.force_g(plm, prm, xm, vf, pn)
    v1 = dfd - c[C_K1] * integ - c[C_K2] * e
    ptx = c[C_PI10] * integ + c[C_PI11] * e
    vnd = -c[C_KAPPA] * (g * g + dfd * dfd + c[C_THETA] * c[C_THETA]) * ptx
    v = v1 + vnd
    if dv != 0.0:
        v = v + dv
    num = v + c[C_ALPHA_N] * g
    direction = 1.0 if num >= 0.0 else -1.0
    h = K.force_h(plm, prm, xm, direction, pn)
    if h < c[C_HMIN]:
        h = c[C_HMIN]
    if kg != 1.0:
        u = kg * num / (c[C_BETA_N] * h)
    else:
        u = num / (c[C_BETA_N] * h)
    return _saturate_and_integrate(u, e, c, cs, dt, g, h, v)


@njit(cache=True, error_model="numpy")
def design2_law(plm: float, prm: float, fd: float, pn: np.ndarray, c: np.ndarray,
                cs: np.ndarray, dt: float) -> float:
    """Design 2: u = -K_p F~ - K_i int F~ [m], saturated, with anti-windup."""
    e = pn[K.P_SL] * plm - pn[K.P_SR] * prm - fd
    u = -c[C_KP] * e - c[C_KI] * cs[CS_I]
    return _saturate_and_integrate(u, e, c, cs, dt, 0.0, 0.0, 0.0)


@njit(cache=True, error_model="numpy")
def _saturate_and_integrate(u: float, e: float, c: np.ndarray, cs: np.ndarray, dt: float,
                            g: float, h: float, v: float) -> float:
    umax = c[C_UMAX]
    if not math.isfinite(u):
        u = 0.0
    cs[CS_URAW] = u
    sat = False
    if u > umax:
        u = umax
        sat = True
    elif u < -umax:
        u = -umax
        sat = True
    cs[CS_SAT] = 1.0 if sat else 0.0
    cs[CS_G] = g
    cs[CS_H] = h
    cs[CS_V] = v
    # Conditional integration: while saturated, do not integrate an error that would push
    # the command further into the limit (u > 0 saturated means the force is too low, e < 0).
    if not (c[C_AW] > 0.0 and sat and u * e < 0.0):
        cs[CS_I] += e * dt
    return u


@njit(cache=True, error_model="numpy")
def _base_command(s: np.ndarray, r: np.ndarray, kind: int, pn: np.ndarray, c: np.ndarray,
                  cs: np.ndarray, dt: float) -> float:
    if kind == 1:
        return design1_law(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                           pn, c, cs, dt)
    if kind == 2:
        return design2_law(s[K.S_PLM], s[K.S_PRM], s[X_FD], pn, c, cs, dt)
    return 0.0


@njit(cache=True, error_model="numpy")
def control_command(s: np.ndarray, r: np.ndarray, action: float, kind: int, space: int, scale: float,
                    pn: np.ndarray, c: np.ndarray, cs: np.ndarray, dt: float, umax: float) -> float:
    """The command [m] applied for one control period; writes X_UBASE, X_URES, X_UAPP of ``s``.

    ``kind`` 0 (no base controller): ``u = action * umax``.  Otherwise the base controller
    (1: Design 1, 2: Design 2) runs on the measured signals of ``s`` and the residual
    ``action`` in [-1, 1] enters in the residual space ``space``:

    * 0, spool: ``u = u_base + scale * umax * action`` (``scale`` a fraction of u_max);
    * 1, v (Design 1 only): ``dv = scale * action`` [N/s] is added to Design 1's virtual
      input before the division by ``beta_n h`` (see :func:`design1_law_dv`); ``u_base`` is
      then Design 1's command without ``dv`` at the same h, ``u_res = u - u_base``;
    * 2, gain (Design 1 only): Design 1's linearizing command is multiplied by
      ``kg = scale ** action`` (``scale`` > 1 the largest factor, so ``kg`` in
      [1/scale, scale]), i.e. the model's beta_n becomes beta_n / kg (see
      :func:`design1_law_kv`): the learned residual is a correction of the model, on a plant
      whose true beta differs from beta_n the action ``log(beta_n / beta) / log(scale)``
      restores the exact linearization.  ``u_base`` is Design 1's command (kg = 1) at the
      same state, ``u_res = u - u_base``.

    The sum is clipped to +-``umax`` (the plant's spool limit).  A zero action gives exactly
    the base controller's command in both spaces.
    """
    if kind == 0:
        base = 0.0
        res = action * umax
        u = base + res
    elif space == 1 and kind == 1:
        dv = scale * action
        tot = design1_law_dv(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                             pn, c, cs, dt, dv)
        base = tot
        if dv != 0.0:
            cu = c[C_UMAX]
            base = cs[CS_URAW] - dv / (c[C_BETA_N] * cs[CS_H])
            if not math.isfinite(base):
                base = 0.0
            elif base > cu:
                base = cu
            elif base < -cu:
                base = -cu
        res = tot - base
        u = tot
    elif space == 2 and kind == 1:
        kg = math.exp(math.log(scale) * action) if action != 0.0 else 1.0
        tot = design1_law_kv(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                             pn, c, cs, dt, 0.0, kg)
        base = tot
        if kg != 1.0:
            cu = c[C_UMAX]
            base = cs[CS_URAW] / kg
            if not math.isfinite(base):
                base = 0.0
            elif base > cu:
                base = cu
            elif base < -cu:
                base = -cu
        res = tot - base
        u = tot
    else:
        base = _base_command(s, r, kind, pn, c, cs, dt)
        res = scale * action * umax
        u = base + res
    if u > umax:
        u = umax
    elif u < -umax:
        u = -umax
    s[X_UBASE] = base
    s[X_URES] = res
    s[X_UAPP] = u
    return u


def residual_space_code(space: str, scale: float, kind: int = 1) -> int:
    """Check a residual space name and its authority ``scale``; return the code of cfg[G_RSPACE].

    ``"spool"``: ``scale`` a fraction of u_max in [0, 2]; ``"v"``: ``scale`` [N/s] in
    [0, 1e6]; ``"gain"``: ``scale`` [-] the largest gain factor, in [1, 100]; ``"v"`` and
    ``"gain"`` only on Design 1 (``kind`` 1: Design 2 has no virtual input, no model).
    """
    from .exceptions import ConfigError

    if space not in RESIDUAL_SPACES:
        raise ConfigError(f"residual_space={space!r}: must be one of {sorted(RESIDUAL_SPACES)}")
    if isinstance(scale, bool) or not isinstance(scale, int | float | np.floating | np.integer) \
            or not math.isfinite(float(scale)):
        raise ConfigError(f"residual_scale={scale!r}: must be a finite number")
    if space == "spool" and not 0.0 <= scale <= 2.0:
        raise ConfigError(f"residual_scale={scale}: must be in [0, 2] (fraction of u_max) in the spool space")
    if space == "v":
        if not 0.0 <= scale <= 1e6:
            raise ConfigError(f"residual_scale={scale}: must be in [0, 1e6] N/s in the v space")
        if kind != 1:
            raise ConfigError("residual_space='v' needs the Design 1 base controller (Design 2 has no "
                              "virtual input v)")
    if space == "gain":
        if not 1.0 <= scale <= 100.0:
            raise ConfigError(f"residual_scale={scale}: must be in [1, 100] in the gain space (the largest "
                              "factor on Design 1's linearizing command; 1 = no authority)")
        if kind != 1:
            raise ConfigError("residual_space='gain' needs the Design 1 base controller (Design 2 has no "
                              "model to correct)")
    return RESIDUAL_SPACES[space]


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
        obs[j] = s[X_UBASE] / p[K.P_UMAX]
        j += 1
    t = s[K.S_T]
    for k in range(int(cfg[G_NPREV])):
        fd, _ = ref_eval(r, t + (k + 1) * cfg[G_DTPREV])
        obs[j] = fd / fs
        j += 1
    clip_obs(obs, j, clip)


@njit(cache=True, error_model="numpy")
def clip_obs(obs: np.ndarray, n: int, clip: float) -> None:
    """Clip the first ``n`` observation entries to [-clip, clip] in place (the env's Box bounds)."""
    for i in range(n):
        if obs[i] > clip:
            obs[i] = clip
        elif obs[i] < -clip:
            obs[i] = -clip


@njit(cache=True, parallel=True, error_model="numpy")
def step_batch(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, A: np.ndarray,
               PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray,
               SSE: np.ndarray) -> None:
    """:func:`step_row` over the rows of a batch, in parallel over cores."""
    nolog = np.empty((0, N_LOG))
    for i in prange(S.shape[0]):
        SSE[i] = step_row(S[i], P[i], R[i], NOISE[i], A[i], PN[i], C[i], CS[i], CFG[i], OBS[i], nolog)
