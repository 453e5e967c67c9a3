"""The fast position loop: sensors -> outer position law -> Design 1 (or a spool PID) -> plant.

Framework free and jitted, in the style of :mod:`pneumatic_env.closed_loop` and built from the
same pieces: the plant kernel (:mod:`pneumatic_env.kernel`), the sensors, and the paper's
force law :func:`pneumatic_env.closed_loop.design1_law`, which the cascade calls unchanged as
its inner loop.  :func:`step_row` advances one plant by ``n`` control periods of 100 us with
the agent's action held; :func:`step_rows` runs many rows in parallel (the
position stack's one batch loop, in the shape of :func:`pneumatic_env.closed_loop.step_rows`).

Base controllers (``cfg[Q_KIND]``):

* 0: none; the action is the normalised spool command (PneumaticPosition-v0);
* 1: the cascade (:func:`cascade_objective` + Design 1); the action is a residual on the
  force objective, ``F_d += cfg[Q_RFORCE] * a`` [N] (PneumaticPositionResidual-v0);
* 2: the plain PID on the spool (:func:`pid_spool_law`); the action is a residual spool
  command ``cfg[Q_RSPOOL] * u_max * a``.

Everything works from measured signals only: measured position x_m, the filtered velocity
v_f, the measured pressures (hence the measured force), the reference and its derivatives.
The acceleration, which the derivative of the force objective needs, is not measured (the
carriage weighs 0.326 kg: 1.8 N of pressure-sensor noise alone is 5.5 m/s^2 in a model
estimate); the law takes the desired acceleration a_d in its place and leaves the
difference to the inner loop as a bounded disturbance (docs/position.md).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, prange

from . import closed_loop as CL
from . import kernel as K
from .position_refs import pos_ref_eval

__all__ = [
    "step_row", "step_rows", "step_rows_serial", "reset_row", "fill_obs", "loop_config", "cascade_objective", "pid_spool_law",
    "observer_zss", "N_PC", "N_PCS", "N_QCFG", "N_PROW", "LOG_COLUMNS", "N_LOG", "N_OBS_BASE",
]

# ---- position controller parameters pc ---------------------------------------------------
PC_M = 0  # nominal moving mass m_n [kg]
PC_KP = 1  # position gain [N/m]
PC_KD = 2  # velocity gain [N s/m]
PC_KI = 3  # integral gain [N/(m s)]
PC_FC = 4  # 1: LuGre friction compensation on
PC_FS = 5  # nominal static friction f_s [N]
PC_FCOUL = 6  # nominal Coulomb friction f_c [N]
PC_S0 = 7  # nominal sigma_0 [N/m]
PC_S1 = 8  # nominal sigma_1 [N s/m]
PC_S2 = 9  # nominal sigma_2 [N s/m]
PC_VS = 10  # nominal Stribeck velocity [m/s]
PC_EPS = 11  # width of sat() replacing sgn() [m/s]
PC_KZ = 12  # observer feedback v_z = -k_z (x - x_d) [1/s]
PC_IMAX = 13  # clamp of the integral action |K_i int e| [N]
PC_UKP = 14  # PID on spool: proportional [m/m]
PC_UKI = 15  # PID on spool: integral [m/(m s)]
PC_UKD = 16  # PID on spool: derivative [m s/m]
PC_UMAX = 17  # controller's spool limit [m]
PC_AW = 18  # 1: conditional-integration anti-windup
N_PC = 19
# ---- position controller state pcs -------------------------------------------------------
PCS_I = 0  # integral of the position error [m s]
PCS_Z = 1  # LuGre observer state z-hat [m]
PCS_ZD = 2  # its last derivative [m/s]
PCS_THETA = 3  # last Theta [N/s]
N_PCS = 4
# ---- per-step configuration cfg -----------------------------------------------------------
Q_N = 0  # control periods per agent step
Q_KIND = 1  # 0 agent alone, 1 cascade, 2 PID on spool
Q_RFORCE = 2  # residual force authority [N] (kind 1)
Q_RSPOOL = 3  # residual spool authority [fraction of u_max] (kind 2)
Q_K0 = 4  # read position in the noise block
Q_ES = 5  # observation position-error scale [m]
Q_IS = 6  # observation error-integral scale [m s]
Q_VS = 7  # observation velocity scale [m/s]
Q_AS = 8  # observation acceleration scale [m/s^2]
Q_PS = 9  # observation pressure scale [Pa]
Q_FS = 10  # observation force scale [N]
Q_OBSCLIP = 11  # observation clip
Q_BASEOBS = 12  # 1: residual-env observation extras (F_d, base command)
N_QCFG = 13
# ---- extra state slots (after the plant's) -----------------------------------------------
Y_XD = K.N_STATE + 0  # reference x_d [m]
Y_VD = K.N_STATE + 1  # v_d [m/s]
Y_AD = K.N_STATE + 2  # a_d [m/s^2]
Y_JD = K.N_STATE + 3  # j_d [m/s^3]
Y_E = K.N_STATE + 4  # measured position error x_m - x_d [m]
Y_IE = K.N_STATE + 5  # its integral [m s] (observation)
Y_FD = K.N_STATE + 6  # force objective F_d [N] (cascade)
Y_DFD = K.N_STATE + 7  # its derivative [N/s]
Y_FHAT = K.N_STATE + 8  # friction estimate [N]
Y_UBASE = K.N_STATE + 9  # base command [m]
Y_URES = K.N_STATE + 10  # residual command [m] (or the force residual's effect: 0)
Y_UAPP = K.N_STATE + 11  # applied command [m]
Y_FM = K.N_STATE + 12  # measured force [N]
Y_FRES = K.N_STATE + 13  # residual force [N]
N_PROW = K.N_STATE + 14


def loop_config(cfg: Any, kind: int, residual_force: float, residual_spool: float) -> np.ndarray:
    """The position loop's per-step configuration vector (``Q_*`` slots, :data:`N_QCFG`).

    ``cfg`` a :class:`~pneumatic_env.position.PositionConfig` (frame skip, observation scales,
    clip); ``kind`` 0 agent alone, 1 cascade, 2 PID on spool; ``residual_force`` [N] and
    ``residual_spool`` [fraction of u_max] the residual authorities.  The position twin of
    :func:`pneumatic_env.closed_loop.loop_config` (its own layout).
    """
    q = np.zeros(N_QCFG)
    q[Q_N] = cfg.frame_skip
    q[Q_KIND] = kind
    q[Q_RFORCE] = residual_force
    q[Q_RSPOOL] = residual_spool
    for k, v in ((Q_ES, cfg.error_scale), (Q_IS, cfg.integral_scale), (Q_VS, cfg.velocity_scale),
                 (Q_AS, cfg.acceleration_scale), (Q_PS, cfg.pressure_scale),
                 (Q_FS, cfg.force_scale), (Q_OBSCLIP, cfg.obs_clip)):
        q[k] = v
    q[Q_BASEOBS] = 1.0 if kind else 0.0
    return q


#: columns of a trace log (SI units)
LOG_COLUMNS = ("t", "x", "x_ref", "x_measured", "v", "force_measured", "force_ref", "command",
               "p_left", "p_right", "friction", "friction_est")
N_LOG = len(LOG_COLUMNS)
#: observation length without residual extras
N_OBS_BASE = 11


@njit(cache=True, error_model="numpy")
def _stribeck(v: float, fs: float, fc: float, vs: float) -> tuple[float, float]:
    """phi(v) = f_c + (f_s - f_c) exp(-(v/v_s)^2) [N] and dphi/dv [N s/m]."""
    ex = math.exp(-(v / vs) * (v / vs))
    return fc + (fs - fc) * ex, (fs - fc) * ex * (-2.0 * v / (vs * vs))


@njit(cache=True, error_model="numpy")
def observer_zss(v: float, pc: np.ndarray) -> float:
    """Steady state of the z-hat observer at constant velocity ``v`` [m/s] (v_z = 0): [m].

    With dz/dt = v - sigma_0 |v| z / phi(v) = 0: z_ss = phi(v) sgn(v) / sigma_0.
    """
    phi, _ = _stribeck(v, pc[PC_FS], pc[PC_FCOUL], pc[PC_VS])
    if v == 0.0:
        return 0.0
    return phi * (1.0 if v > 0 else -1.0) / pc[PC_S0]


@njit(cache=True, error_model="numpy")
def cascade_objective(xm: float, vf: float, xd: float, vd: float, ad: float, jd: float,
                      pc: np.ndarray, pcs: np.ndarray, dt: float, hold_integral: bool
                      ) -> tuple[float, float, float, float]:
    """The outer loop: force objective F_d [N], dF_d/dt [N/s], Theta [N/s], friction estimate [N].

    F_d = m_n a_d - K_p e - K_d (v_f - v_d) - K_i int e + f_hat, e = x_m - x_d, with the
    Appendix's LuGre estimate f_hat = sigma_0 z + sigma_1 dz/dt + sigma_2 v_f (if on):
    dz/dt = v_f - sigma_0 |v_f| z / phi(v_f) + v_z, v_z = -k_z e.  dF_d/dt is the derivative
    along the motion with the unmeasured acceleration replaced by a_d, and sgn(v) in the
    derivative of |v| replaced by sat(v / eps).  Theta = |sigma_0 sigma_1 z a_d / phi| is the
    size of that replaced term (the Theta of eq. 17).  Advances the integral (unless
    ``hold_integral``) and z-hat by ``dt`` (z-hat exactly for a velocity held over dt).
    """
    e = xm - xd
    ev = vf - vd
    m = pc[PC_M]
    integ = pcs[PCS_I]
    fd = m * ad - pc[PC_KP] * e - pc[PC_KD] * ev - pc[PC_KI] * integ
    dfd = m * jd - pc[PC_KP] * ev - pc[PC_KI] * e
    theta = 0.0
    fhat = 0.0
    if pc[PC_FC] > 0.0:
        s0 = pc[PC_S0]
        s1 = pc[PC_S1]
        s2 = pc[PC_S2]
        z = pcs[PCS_Z]
        vo = vf
        phi, dphi = _stribeck(vo, pc[PC_FS], pc[PC_FCOUL], pc[PC_VS])
        av = abs(vo)
        kz = pc[PC_KZ]
        zd = vo - s0 * av * z / phi - kz * e
        fhat = s0 * z + s1 * zd + s2 * vo
        sat = vo / pc[PC_EPS]
        if sat > 1.0:
            sat = 1.0
        elif sat < -1.0:
            sat = -1.0
        # d/dt(|v| z / phi) = sgn(v) a z / phi + |v| dz / phi - |v| z phi' a / phi^2, a -> a_d
        zdd = ad - s0 * (sat * ad * z / phi + av * zd / phi - av * z * dphi * ad / (phi * phi)) - kz * ev
        fd += fhat
        dfd += s0 * zd + s1 * zdd + s2 * ad
        theta = abs(s0 * s1 * z * ad / phi)
        # advance z-hat: exact for v held over dt (stiff: sigma_0 |v| / phi reaches 1e4 1/s)
        lam = s0 * av / phi
        drive = vo - kz * e
        if lam * dt > 1e-12:
            zss = drive / lam
            z = zss + (z - zss) * math.exp(-lam * dt)
        else:
            z += drive * dt
        pcs[PCS_Z] = z
        pcs[PCS_ZD] = zd
    pcs[PCS_THETA] = theta
    if not hold_integral:
        i_new = integ + e * dt
        imax = pc[PC_IMAX]
        if pc[PC_KI] > 0.0 and abs(pc[PC_KI] * i_new) > imax:
            i_new = math.copysign(imax / pc[PC_KI], i_new)
        pcs[PCS_I] = i_new
    return fd, dfd, theta, fhat


@njit(cache=True, error_model="numpy")
def pid_spool_law(xm: float, vf: float, xd: float, vd: float, pc: np.ndarray, pcs: np.ndarray,
                  dt: float) -> float:
    """Plain PID on the spool [m]: u = -(k_p e + k_i int e + k_d (v_f - v_d)), saturated.

    Conditional-integration anti-windup (no integration that pushes further into the limit).
    """
    e = xm - xd
    u = -(pc[PC_UKP] * e + pc[PC_UKI] * pcs[PCS_I] + pc[PC_UKD] * (vf - vd))
    umax = pc[PC_UMAX]
    if not math.isfinite(u):
        u = 0.0
    sat = False
    if u > umax:
        u = umax
        sat = True
    elif u < -umax:
        u = -umax
        sat = True
    # saturated at +u_max means "x too low" (e < 0): integrating e < 0 would push further
    if not (pc[PC_AW] > 0.0 and sat and u * e < 0.0):
        pcs[PCS_I] += e * dt
    return u


@njit(cache=True, error_model="numpy")
def _sample(s: np.ndarray, p: np.ndarray, r: np.ndarray) -> None:
    xd, vd, ad, jd = pos_ref_eval(r, s[K.S_T])
    s[Y_XD] = xd
    s[Y_VD] = vd
    s[Y_AD] = ad
    s[Y_JD] = jd
    s[Y_E] = s[K.S_XM] - xd
    s[Y_FM] = p[K.P_SL] * s[K.S_PLM] - p[K.P_SR] * s[K.S_PRM]


@njit(cache=True, error_model="numpy")
def reset_row(s: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, cs: np.ndarray,
              pcs: np.ndarray) -> None:
    """Initial state, first sensor sample and reference; clears both controller states."""
    K.reset_state(s, p, noise[0], noise[1], noise[2])
    for i in range(K.N_STATE, N_PROW):
        s[i] = 0.0
    for i in range(cs.shape[0]):
        cs[i] = 0.0
    for i in range(pcs.shape[0]):
        pcs[i] = 0.0
    _sample(s, p, r)


@njit(cache=True, error_model="numpy")
def _base(s: np.ndarray, kind: int, fres: float, pn: np.ndarray, c: np.ndarray, cs: np.ndarray,
          pc: np.ndarray, pcs: np.ndarray, dt: float) -> float:
    if kind == 1:
        # anti-windup of the outer integral: hold it while Design 1 saturates in the direction
        # the position error asks for (u > 0 saturated and x behind: e < 0)
        hold = pc[PC_AW] > 0.0 and cs[CL.CS_SAT] > 0.0 and cs[CL.CS_URAW] * s[Y_E] < 0.0
        fd, dfd, theta, fhat = cascade_objective(s[K.S_XM], s[K.S_VF], s[Y_XD], s[Y_VD], s[Y_AD],
                                                 s[Y_JD], pc, pcs, dt, hold)
        fd += fres
        c[CL.C_THETA] = theta
        s[Y_FD] = fd
        s[Y_DFD] = dfd
        s[Y_FHAT] = fhat
        return CL.design1_law(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], fd, dfd, pn, c, cs, dt)
    if kind == 2:
        return pid_spool_law(s[K.S_XM], s[K.S_VF], s[Y_XD], s[Y_VD], pc, pcs, dt)
    return 0.0


@njit(cache=True, error_model="numpy")
def step_row(s: np.ndarray, p: np.ndarray, r: np.ndarray, noise: np.ndarray, action: float,
             pn: np.ndarray, c: np.ndarray, cs: np.ndarray, pc: np.ndarray, pcs: np.ndarray,
             cfg: np.ndarray, obs: np.ndarray, log: np.ndarray) -> float:
    """Advance one plant by ``cfg[Q_N]`` control periods; return the sum of squared errors [m^2].

    The error is the *true* position minus the reference (what the task is about; the
    controllers only see the measured position).  ``action`` in [-1, 1] is held over the step
    (its meaning per ``cfg[Q_KIND]`` in the module docstring).  ``noise`` is a (B, 3) block of
    standard normals read from row ``cfg[Q_K0]`` on; ``log`` (n, N_LOG) receives a trace if
    it has at least n rows.
    """
    n = int(cfg[Q_N])
    kind = int(cfg[Q_KIND])
    umax = p[K.P_UMAX]
    dt = p[K.P_DT]
    k0 = int(cfg[Q_K0])
    do_log = log.shape[0] >= n
    sse = 0.0
    fres = 0.0
    res = 0.0
    if kind == 0:
        res = action * umax
    elif kind == 1:
        fres = cfg[Q_RFORCE] * action
    else:
        res = cfg[Q_RSPOOL] * action * umax
    s[Y_FRES] = fres
    for i in range(n):
        base = _base(s, kind, fres, pn, c, cs, pc, pcs, dt)
        u = base + res
        if u > umax:
            u = umax
        elif u < -umax:
            u = -umax
        s[Y_UBASE] = base
        s[Y_URES] = res
        s[Y_UAPP] = u
        K.rk4_period(s, u, p)
        nz = noise[k0 + i]
        K.measure(s, p, nz[0], nz[1], nz[2], False)
        _sample(s, p, r)
        s[Y_IE] += s[Y_E] * dt
        et = s[K.S_X] - s[Y_XD]
        sse += et * et
        if do_log:
            log[i, 0] = s[K.S_T]
            log[i, 1] = s[K.S_X]
            log[i, 2] = s[Y_XD]
            log[i, 3] = s[K.S_XM]
            log[i, 4] = s[K.S_V]
            log[i, 5] = s[Y_FM]
            log[i, 6] = s[Y_FD]
            log[i, 7] = u
            log[i, 8] = s[K.S_PL]
            log[i, 9] = s[K.S_PR]
            log[i, 10] = s[K.S_FFR]
            log[i, 11] = s[Y_FHAT]
    cfg[Q_K0] = k0 + n
    fill_obs(s, p, cfg, action, obs)
    return sse


@njit(cache=True, error_model="numpy")
def fill_obs(s: np.ndarray, p: np.ndarray, cfg: np.ndarray, prev_action: float, obs: np.ndarray) -> None:
    """Write the scaled observation (table in :mod:`pneumatic_env.position`)."""
    half = 0.5 * p[K.P_L]
    obs[0] = s[Y_E] / cfg[Q_ES]
    obs[1] = s[Y_IE] / cfg[Q_IS]
    obs[2] = (s[K.S_XM] - half) / half
    obs[3] = s[K.S_VF] / cfg[Q_VS]
    obs[4] = (s[Y_XD] - half) / half
    obs[5] = s[Y_VD] / cfg[Q_VS]
    obs[6] = s[Y_AD] / cfg[Q_AS]
    obs[7] = s[K.S_PLM] / cfg[Q_PS]
    obs[8] = s[K.S_PRM] / cfg[Q_PS]
    obs[9] = s[Y_FM] / cfg[Q_FS]
    obs[10] = prev_action
    j = N_OBS_BASE
    if cfg[Q_BASEOBS] > 0.0:
        obs[j] = (s[Y_FD] - s[Y_FRES]) / cfg[Q_FS]
        obs[j + 1] = s[Y_FHAT] / cfg[Q_FS]
        obs[j + 2] = s[Y_UBASE] / p[K.P_UMAX]
        j += 3
    CL.clip_obs(obs, j, cfg[Q_OBSCLIP])


# ---- the position stack's one batch loop (the shape of closed_loop.step_rows) ---------------
@njit(cache=True, error_model="numpy")
def _drive_row(i: int, S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, A: np.ndarray,
               PN: np.ndarray, C: np.ndarray, CS: np.ndarray, PC: np.ndarray, PCS: np.ndarray, CFG: np.ndarray,
               OBS: np.ndarray, SSE: np.ndarray, LOG: np.ndarray, ACTIVE: np.ndarray, W: np.ndarray,
               PREV: np.ndarray, REW: np.ndarray, nolog: np.ndarray) -> None:
    """Row i's share of :func:`step_rows`."""
    if ACTIVE.shape[0] > 0 and not ACTIVE[i]:
        return
    a = A[i]
    lg = LOG[i] if LOG.shape[1] > 0 else nolog
    sse = step_row(S[i], P[i], R[i], NOISE[i], a, PN[i], C[i], CS[i], PC[i], PCS[i], CFG[i], OBS[i], lg)
    if SSE.shape[0] > 0:
        SSE[i] = sse
    if W.shape[0] > 0:
        REW[i] = CL.step_reward(sse, W[CL.W_INVN], W[CL.W_RW], W[CL.W_PEN], a - PREV[i])  # PneumaticPositionEnv.step's
        PREV[i] = a


@njit(cache=True, parallel=True, error_model="numpy")
def step_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, A: np.ndarray,
              PN: np.ndarray, C: np.ndarray, CS: np.ndarray, PC: np.ndarray, PCS: np.ndarray, CFG: np.ndarray,
              OBS: np.ndarray, SSE: np.ndarray, LOG: np.ndarray, ACTIVE: np.ndarray, W: np.ndarray,
              PREV: np.ndarray, REW: np.ndarray) -> None:
    """The position stack's one batch loop: :func:`step_row` over the rows, in parallel over cores.

    The shape of :func:`pneumatic_env.closed_loop.step_rows`, with optional parts switched on by
    non-empty arrays: ``SSE`` (N,) the step's sum of squared position errors [m^2]; ``LOG``
    (N, n, N_LOG) row i's trace (no columns of time: none); ``ACTIVE`` (bool) only these rows
    step; ``W`` (``closed_loop.N_W``, its ``W_INVN``, ``W_RW``, ``W_PEN`` slots) the reward
    ``REW`` of :func:`~pneumatic_env.closed_loop.step_reward` from the action change against
    ``PREV`` (then updated).  Used by the position vector env and the cascade's batch rollout.
    """
    nolog = np.empty((0, N_LOG))
    for i in prange(S.shape[0]):
        _drive_row(i, S, P, R, NOISE, A, PN, C, CS, PC, PCS, CFG, OBS, SSE, LOG, ACTIVE, W, PREV, REW, nolog)


@njit(cache=True, error_model="numpy")
def step_rows_serial(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, A: np.ndarray,
                     PN: np.ndarray, C: np.ndarray, CS: np.ndarray, PC: np.ndarray, PCS: np.ndarray,
                     CFG: np.ndarray, OBS: np.ndarray, SSE: np.ndarray, LOG: np.ndarray, ACTIVE: np.ndarray,
                     W: np.ndarray, PREV: np.ndarray, REW: np.ndarray) -> None:
    """:func:`step_rows` on one core (for small batches); same rows, same floats."""
    nolog = np.empty((0, N_LOG))
    for i in range(S.shape[0]):
        _drive_row(i, S, P, R, NOISE, A, PN, C, CS, PC, PCS, CFG, OBS, SSE, LOG, ACTIVE, W, PREV, REW, nolog)
