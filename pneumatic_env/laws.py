"""The control laws: Design 1 and Design 2, saturation and anti-windup, and the residual rule.

Framework free and jitted (numba only): the single, vector and residual envs, the rollouts,
the benchmark and the hardware loop all run these very functions (the loop through
:func:`pneumatic_env.closed_loop.step_row`, the rig through :func:`control_command` called
from :mod:`pneumatic_env.hardware.loop`).  docs/model.md sec. 11 gives the equations.

What lives here:

* the **controller parameter vector** ``c`` (slots ``C_*``, :data:`N_CTRL`; filled by
  ``pneumatic_env.controllers.design1.Design1.arrays`` / ``pneumatic_env.controllers.design2.Design2.arrays``) and the
  **controller state** ``cs`` (slots ``CS_*``, :data:`N_CSTATE`: the integral, the last raw
  command, the saturation flag, g, h, v);
* the **state row's loop slots** ``X_*`` after the plant's ``kernel.S_*`` (:data:`N_ROW`):
  the reference sample, the error and its integral, the base / residual / applied commands,
  Design 1's model force rate of the applied command;
* :func:`design1_law` (:func:`design1_law_dv` with a virtual-input offset), :func:`design2_law`,
  their shared saturation and conditional-integration anti-windup;
* the **residual rule** :func:`control_command` (base controller + residual in the spool or
  the v space, clipped to +-u_max) and :func:`residual_space_code`, its argument check.

The laws work only on measured signals: measured pressures, measured position, filtered
velocity, the reference and its exact derivative.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import kernel as K
from .exceptions import ConfigError
from .preview import N_FF_MAX, next_jump_cached, push_toward_jump, valve_lag
from .references import ref_eval

__all__ = ["design1_law", "design1_law_dv", "design1_law_kv", "design2_law", "control_command", "residual_space_code",
           "RESIDUAL_SPACES", "N_CTRL", "N_CSTATE", "N_ROW"]

# ---- controller parameter vector c ------------------------------------------------------
C_ALPHA_N = 0  # nominal alpha_n [-]
C_BETA_N = 1  # nominal beta_n [-]
C_K1 = 2  # gain on int F~ [1/s^2]
C_K2 = 3  # gain on F~ [1/s]
C_KAPPA = 4  # nonlinear damping gain kappa [s^2/N^2 ... see pneumatic_env.controllers.design1]
C_PI10 = 5  # (P^-1)[1, 0] [-]
C_PI11 = 6  # (P^-1)[1, 1] [-]
C_THETA = 7  # Theta of eq. 17 [N/s] (0 for a pure force reference)
C_HMIN = 8  # floor on h [N/(s m)]
C_KP = 9  # Design 2 proportional gain [m/N]
C_KI = 10  # Design 2 integral gain [m/(N s)]
C_AW = 11  # anti-windup: 1 = conditional integration, 0 = none
C_UMAX = 12  # controller's spool limit [m]
C_ADAPT = 13  # 1: Design 1 divides its linearizing command by the online beta / beta_n estimate
# preview terms (design1_preview, design1_preview_ff; pneumatic_env.preview, preview_dv)
C_JUMP = 14  # 1: the jump rule pushes toward the next jump of the reference ahead
C_PUSH = 15  # the push's authority on v [N/s] (a = +-1 adds +-C_PUSH to v)
C_JHOR = 16  # how far ahead the rule looks for a jump [s]
C_JMIN = 17  # the smallest jump it acts on [N]
C_FFN = 18  # number of ZPETC feedforward taps on the reference's rate (0: none)
C_FFJ0 = 19  # the first tap's sample offset j0 [-] (tap j reads dF_d/dt at t + (j0 + j) dt)
C_FF0 = 20  # the taps, C_FF0 .. C_FF0 + N_FF_MAX - 1 [-]
N_CTRL = C_FF0 + N_FF_MAX
# ---- controller state cs ------------------------------------------------------------------
CS_I = 0  # integral of the force error [N s]
CS_URAW = 1  # last unsaturated command [m] (non-finite when the law's was; the applied one is then 0)
CS_SAT = 2  # 1 if the last command saturated
CS_G = 3  # last g [N/s]
CS_H = 4  # last h [N/(s m)]
CS_V = 5  # last outer control v [N/s]
# the online beta / beta_n estimate (beta_ratio_update), Design 1 only
CS_EINIT = 6  # 1 once the estimator's filters are initialised
CS_FF = 7  # low-passed measured force [N] (state-variable filter: its derivative estimate)
CS_GF = 8  # low-passed alpha_n g [N/s]
CS_QF = 9  # low-passed model flow rate beta_n h u [N/s]
CS_SYQ = 10  # forgetting average of y q [(N/s)^2]
CS_SQQ = 11  # forgetting average of q^2 [(N/s)^2]
CS_US = 12  # the model valve's spool [m] (the command through the nominal valve dynamics)
CS_USR = 13  # its rate [m/s]
CS_EHOLD = 14  # time left [s] in which the fit does not update (after a saturated command)
CS_ETIME = 15  # time [s] the fit has updated so far (the adaptive design waits for EST_WARMUP of it)
CS_JUMP0 = 16  # 5 slots: the jump rule's incremental scan of the reference (preview.next_jump_cached)
N_CSTATE = CS_JUMP0 + 5
#: the estimator's constants: filter bandwidth [rad/s], forgetting time [s], prior weight [(N/s)^2],
#: estimate range [-] (docs/residual.md, "The online beta estimate")
EST_OMEGA = 2.0 * math.pi * 20.0
EST_TAU = 1.0
EST_LAMBDA = 2500.0
EST_MIN, EST_MAX = 0.1, 10.0
#: after a saturated command the fit pauses this long [s]: the spool is still catching up and the
#: 20 Hz filters still carry the saturated interval (2.5 of their 8 ms time constants)
EST_HOLDOFF = 0.02
#: an adaptive Design 1 uses the estimate once the fit has updated this long [s]
EST_WARMUP = 0.2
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
X_RMODEL = K.N_STATE + 8  # Design 1's model force rate of the applied command, beta_n h u - alpha_n g [N/s]
X_BRATIO = K.N_STATE + 9  # log10 of the online estimate of beta / beta_n [-] (beta_ratio_update)
X_RUP = K.N_STATE + 10  # the corrected model's force rate at full stroke +u_max [N/s] (env.rate_limits)
X_RDN = K.N_STATE + 11  # ... and its magnitude at full stroke -u_max [N/s]
N_ROW = K.N_STATE + 12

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
    cs[CS_URAW] = u  # as the law computed it: a non-finite one stays visible (the rig's fault guard)
    if not math.isfinite(u):
        u = 0.0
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
        ka = adaptive_gain(s, c, cs)
        pdv = preview_dv(s, r, pn, c, cs, dt) if c[C_JUMP] > 0.0 or c[C_FFN] > 0.0 else 0.0
        if ka != 1.0 or pdv != 0.0:
            return design1_law_kv(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                                  pn, c, cs, dt, pdv, ka)
        return design1_law(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                           pn, c, cs, dt)
    if kind == 2:
        return design2_law(s[K.S_PLM], s[K.S_PRM], s[X_FD], pn, c, cs, dt)
    return 0.0


@njit(cache=True, error_model="numpy")
def adaptive_gain(s: np.ndarray, c: np.ndarray, cs: np.ndarray) -> float:
    """1 / theta of the online estimate for an adaptive Design 1 (``c[C_ADAPT]``), else 1.

    theta = 10 ** s[X_BRATIO] is the last period's estimate of beta / beta_n
    (:func:`beta_ratio_update`); until the fit has updated for ``EST_WARMUP`` (unsaturated
    periods only) the factor is 1: a few milliseconds of start-up data must not set the gain,
    or a low first reading raises the gain, the command saturates, the fit pauses and the low
    reading stays.
    """
    if c[C_ADAPT] > 0.0 and cs[CS_ETIME] >= EST_WARMUP:
        return 10.0 ** (-s[X_BRATIO])
    return 1.0


@njit(cache=True, error_model="numpy")
def _clip_finite(x: float, lim: float) -> float:
    """``x`` clipped to +-``lim``; a non-finite ``x`` gives 0 (the base command of the split)."""
    if not math.isfinite(x):
        return 0.0
    if x > lim:
        return lim
    if x < -lim:
        return -lim
    return x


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

    An adaptive Design 1 (``c[C_ADAPT]``, ``design1_adaptive``) multiplies its linearizing
    command by :func:`adaptive_gain` (1 / the online beta / beta_n estimate) in every space;
    ``u_base`` is then the adaptive command.

    The sum is clipped to +-``umax`` (the plant's spool limit).  A zero action gives exactly
    the base controller's command in both spaces.  With Design 1, ``X_RMODEL`` gets the model's
    force rate of the applied command, ``beta_n h u - alpha_n g`` [N/s] (h, g of this period).
    """
    if kind == 0:
        base = 0.0
        res = action * umax
        u = base + res
    elif space == 1 and kind == 1:
        dv = scale * action
        ka = adaptive_gain(s, c, cs)
        dvt = dv
        if c[C_JUMP] > 0.0 or c[C_FFN] > 0.0:
            pdv = preview_dv(s, r, pn, c, cs, dt)
            if pdv != 0.0:
                dvt = dv + pdv
        if ka != 1.0:
            tot = design1_law_kv(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                                 pn, c, cs, dt, dvt, ka)
        else:
            tot = design1_law_dv(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                                 pn, c, cs, dt, dvt)
        base = tot
        if dv != 0.0:
            base = _clip_finite(cs[CS_URAW] - ka * dv / (c[C_BETA_N] * cs[CS_H]), c[C_UMAX])
        res = tot - base
        u = tot
    elif space == 2 and kind == 1:
        kr = math.exp(math.log(scale) * action) if action != 0.0 else 1.0
        ka = adaptive_gain(s, c, cs)
        kg = kr * ka
        pdv = preview_dv(s, r, pn, c, cs, dt) if c[C_JUMP] > 0.0 or c[C_FFN] > 0.0 else 0.0
        tot = design1_law_kv(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[X_FD], s[X_DFD],
                             pn, c, cs, dt, pdv, kg)
        base = tot
        if kr != 1.0:
            base = _clip_finite(cs[CS_URAW] / kr, c[C_UMAX])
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
    # what Design 1's model predicts the applied command does to the force (0 without a model):
    # on a plant with beta = beta_n, alpha = alpha_n the force rate; the ratio of the measured
    # rate to it identifies beta / beta_n on any geometry (env.base_obs = "model_rate")
    s[X_RMODEL] = c[C_BETA_N] * cs[CS_H] * u - c[C_ALPHA_N] * cs[CS_G] if kind == 1 else 0.0
    if kind == 1:
        beta_ratio_update(s, c, cs, u, dt, pn)
    return u


@njit(cache=True, error_model="numpy")
def rate_limits(s: np.ndarray, c: np.ndarray, cs: np.ndarray, pn: np.ndarray) -> None:
    """How fast the force can move: ``s[X_RUP]``, ``s[X_RDN]`` [N/s] (``env.rate_limits``).

    Called right after :func:`control_command` (Design 1 only), and only where something
    reads it: in the jitted loop in the last control period of an agent step of an env with
    ``env.rate_limits`` (``closed_loop.step_row``), in the hardware loop every period when its
    env asks for it; it is not part of the control law.

    The model's force rate at full stroke, dF/dt = theta beta_n h_n(d) d u_max - alpha_n g,
    toward more force (d = +1) and, as a magnitude, toward less (d = -1), with h_n (eq. 10,
    floored at h_min) from the measured pressures and position on the controller's nominal
    plant, g of this period, and theta = 10 ** s[X_BRATIO] the online estimate of beta / beta_n.
    """
    s[X_RUP], s[X_RDN] = full_stroke_rates(s, c, cs, pn)


@njit(cache=True, error_model="numpy")
def full_stroke_rates(s: np.ndarray, c: np.ndarray, cs: np.ndarray, pn: np.ndarray) -> tuple[float, float]:
    """(up, down) [N/s]: the corrected model's force rates at full stroke of :func:`rate_limits`."""
    th = 10.0 ** s[X_BRATIO]
    hmin = c[C_HMIN]
    hup = max(K.force_h(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], 1.0, pn), hmin)
    hdn = max(K.force_h(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], -1.0, pn), hmin)
    q = th * c[C_BETA_N] * c[C_UMAX]
    ag = c[C_ALPHA_N] * cs[CS_G]
    return q * hup - ag, q * hdn + ag


@njit(cache=True, error_model="numpy")
def preview_dv(s: np.ndarray, r: np.ndarray, pn: np.ndarray, c: np.ndarray, cs: np.ndarray,
               dt: float) -> float:
    """The preview terms' addition to Design 1's virtual input v [N/s] for this control period.

    Two terms, each on when its slots say so (``design1_preview``: the jump rule;
    ``design1_preview_ff``: both; :mod:`pneumatic_env.preview`), from the reference ahead, the
    controller's nominal model ``pn`` and the loop's own estimate only:

    * ``c[C_JUMP]``: with a jump J of the reference within ``c[C_JHOR]`` (larger than
      ``c[C_JMIN]``), ``c[C_PUSH] * a`` with a from
      :func:`pneumatic_env.preview.push_toward_jump` on the corrected model's full-stroke
      rate toward the jump (:func:`full_stroke_rates`, g of the last period), the model
      valve's lag and the measured error, held over one control period ``dt``;
    * ``c[C_FFN]`` taps: the ZPETC feedforward on the reference's rate,
      ``sum_j w_j dF_d/dt(t + (j0 + j) dt) - dF_d/dt(t)`` (Design 1's v already holds
      dF_d/dt(t)).
    """
    dv = 0.0
    t = s[K.S_T]
    if c[C_JUMP] > 0.0:
        jump, tj = next_jump_cached(r, t, c[C_JHOR], c[C_JMIN], cs[CS_JUMP0:CS_JUMP0 + 5])
        if jump != 0.0:
            up, dn = full_stroke_rates(s, c, cs, pn)
            full = up if jump > 0.0 else dn
            dv += c[C_PUSH] * push_toward_jump(jump, tj, s[X_DFD], full, valve_lag(pn), s[X_ERR], dt)
    nff = int(c[C_FFN])
    if nff > 0:
        j0 = c[C_FFJ0]
        w = 0.0
        for j in range(nff):
            _, d = ref_eval(r, t + (j0 + j) * dt)
            w += c[C_FF0 + j] * d
        dv += w - s[X_DFD]
    return dv


@njit(cache=True, error_model="numpy")
def beta_ratio_update(s: np.ndarray, c: np.ndarray, cs: np.ndarray, u: float, dt: float,
                      pn: np.ndarray) -> None:
    """One control period of the online estimate of beta / beta_n; writes ``s[X_BRATIO]``.

    Design 1's model says the valve moves the force at q = beta_n h u_s [N/s] (h of this
    period, u_s the applied command ``u`` through the *nominal* valve's dynamics, ``pn``'s
    order, bandwidth and damping: the spool lags the command, and a fit on the command itself
    reads beta low whenever the command moves faster than the valve); the plant's
    dF/dt + alpha_n g is (beta / beta_n) q plus the alpha mismatch.  Both sides go through the
    same first-order filter (bandwidth ``EST_OMEGA``; the measured side as the
    state-variable-filter derivative of the measured force), then a least-squares fit with
    exponential forgetting (``EST_TAU``) and a prior of 1 with weight ``EST_LAMBDA``:

        theta = (<y q> + lambda) / (<q q> + lambda),   s[X_BRATIO] = log10(theta)

    The fit pauses for ``EST_HOLDOFF`` after every saturated command (a saturated valve says
    nothing about beta h, the spool is still catching up and the filters still carry it).  While the command rests (a
    force hold) both averages decay alike, so the estimate keeps the value of the last
    excitation instead of forgetting it within a short history.  Nothing of it feeds back into
    the command unless the controller is adaptive (:func:`adaptive_gain`).
    """
    fm = s[X_FM]
    # the nominal valve: the spool the model expects for this command
    order = int(pn[K.P_VORD])
    if order == 0:
        us = u
    else:
        if cs[CS_EINIT] == 0.0:
            cs[CS_US] = u
            cs[CS_USR] = 0.0
        dsp, dspr = K.valve_rates(u, cs[CS_US], cs[CS_USR], pn)  # the kernel's valve, semi-implicit Euler
        if order == 1:
            cs[CS_US] += dt * dsp
        else:
            cs[CS_USR] += dt * dspr
            cs[CS_US] += dt * cs[CS_USR]
        us = cs[CS_US]
    q = c[C_BETA_N] * cs[CS_H] * us
    ag = c[C_ALPHA_N] * cs[CS_G]
    if cs[CS_EINIT] == 0.0:
        cs[CS_EINIT] = 1.0
        cs[CS_FF] = fm
        cs[CS_GF] = ag
        cs[CS_QF] = q
    k = EST_OMEGA * dt
    z = EST_OMEGA * (fm - cs[CS_FF])  # filtered dF_m/dt
    cs[CS_FF] += k * (fm - cs[CS_FF])
    cs[CS_GF] += k * (ag - cs[CS_GF])
    cs[CS_QF] += k * (q - cs[CS_QF])
    y = z + cs[CS_GF]
    if cs[CS_SAT] > 0.0:
        cs[CS_EHOLD] = EST_HOLDOFF
    if cs[CS_EHOLD] > 0.0:
        cs[CS_EHOLD] -= dt
    else:
        cs[CS_ETIME] += dt
        f = dt / EST_TAU
        cs[CS_SYQ] += f * (y * cs[CS_QF] - cs[CS_SYQ])
        cs[CS_SQQ] += f * (cs[CS_QF] * cs[CS_QF] - cs[CS_SQQ])
    th = (cs[CS_SYQ] + EST_LAMBDA) / (cs[CS_SQQ] + EST_LAMBDA)
    if not math.isfinite(th) or th < EST_MIN:
        th = EST_MIN
    elif th > EST_MAX:
        th = EST_MAX
    s[X_BRATIO] = math.log10(th)


def residual_space_code(space: str, scale: float, kind: int = 1) -> int:
    """Check a residual space name and its authority ``scale``; return the code of cfg[G_RSPACE].

    ``"spool"``: ``scale`` a fraction of u_max in [0, 2]; ``"v"``: ``scale`` [N/s] in
    [0, 1e6]; ``"gain"``: ``scale`` [-] the largest gain factor, in [1, 100]; ``"v"`` and
    ``"gain"`` only on Design 1 (``kind`` 1: Design 2 has no virtual input, no model).
    """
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
