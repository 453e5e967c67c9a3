"""The plant: numba-jitted, framework free, no random numbers drawn here.

Everything is plain float64 arrays and scalars (SI units):

* ``p``: packed :class:`~pneumatic_env.params.PlantParams` (``PlantParams.to_array()``);
* ``s``: one plant's state row, layout ``S_*`` below (continuous states first, then time,
  sensor states and the last computed physical values reported in ``info``);
* noise comes in as standard-normal samples drawn by the caller (the env's ``np_random``).

Model (docs/model.md secs. 2-4): two chambers with volume variation, the choked/subsonic valve
flow function with flow reversal (the paper's linear orifice area, or an optional piecewise
characteristic with overlap and leakage), polytropic ``alpha(t)`` and lumped ``beta(t)``; LuGre
friction with a Stribeck curve; end stops as one-sided spring-dampers; load motion cases;
spool dynamics (0th, 1st or 2nd order) with a hard spool stop at +-u_max; sensors with
noise, DAQ quantization and a filtered differentiated position.  Integration: classic RK4,
``substeps`` per control period, command held (zero-order hold) over the period.

size: about 510 lines, not split: the state layout, the flow function, friction, end stops,
spool and sensors are the one plant the RK4 integrates, and numba inlines them best in one module.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import N_PARAMS, PARAM_FIELDS

__all__ = [
    "N_STATE",
    "N_CONT",
    "flow",
    "fbar",
    "edge_area",
    "valve_terms",
    "derivatives",
    "valve_rates",
    "rk4_period",
    "measure",
    "force_h",
    "force_g",
    "reset_state",
]

# ---------------------------------------------------------------------------------------
# parameter indices (compile-time constants for numba)
_I = {name: i for i, name in enumerate(PARAM_FIELDS)}
P_L = _I["stroke"]
P_SL = _I["area_left"]
P_SR = _I["area_right"]
P_VDL = _I["dead_volume_left"]
P_VDR = _I["dead_volume_right"]
P_PS = _I["supply_pressure"]
P_PE = _I["exhaust_pressure"]
P_ZETA = _I["zeta"]
P_ALPHA = _I["alpha"]
P_BETA = _I["beta"]
P_AVAR = _I["alpha_variation"]
P_BVAR = _I["beta_variation"]
P_VFREQ = _I["variation_frequency"]
P_APH = _I["alpha_phase"]
P_BPH = _I["beta_phase"]
P_UMAX = _I["spool_max"]
P_W = _I["port_width"]
P_VORD = _I["valve_order"]
P_VF = _I["valve_frequency"]
P_VZ = _I["valve_damping"]
P_VCHAR = _I["valve_characteristic"]
P_VOVL = _I["valve_overlap"]
P_VLEAK = _I["valve_leakage_area"]
P_VHALF = _I["valve_area_half"]
P_M = _I["mass"]
P_FS = _I["static_friction"]
P_FC = _I["coulomb_friction"]
P_S2 = _I["viscous_friction"]
P_S0 = _I["lugre_stiffness"]
P_S1 = _I["lugre_damping"]
P_VS = _I["stribeck_velocity"]
P_KSTOP = _I["stop_stiffness"]
P_CSTOP = _I["stop_damping"]
P_LMODE = _I["load_mode"]
P_LF0 = _I["load_force_offset"]
P_LFA = _I["load_force_amplitude"]
P_LFF = _I["load_force_frequency"]
P_KSP = _I["spring_stiffness"]
P_CSP = _I["spring_damping"]
P_XSP = _I["spring_position"]
P_MC = _I["motion_center"]
P_MA = _I["motion_amplitude"]
P_MF = _I["motion_frequency"]
P_X0 = _I["initial_position"]
P_PL0 = _I["initial_pressure_left"]
P_PR0 = _I["initial_pressure_right"]
P_NP = _I["pressure_noise"]
P_NX = _I["position_noise"]
P_QP = _I["pressure_quantum"]
P_QX = _I["position_quantum"]
P_FV = _I["velocity_filter_frequency"]
P_DT = _I["control_period"]
P_NSUB = _I["substeps"]
P_C1 = N_PARAMS - 4
P_C2 = N_PARAMS - 3
P_PCR = N_PARAMS - 2
P_SQRT_RT = N_PARAMS - 1

# ---------------------------------------------------------------------------------------
# state layout
S_X = 0  # piston position [m]
S_V = 1  # piston velocity [m/s]
S_PL = 2  # left chamber absolute pressure [Pa]
S_PR = 3  # right chamber absolute pressure [Pa]
S_Z = 4  # LuGre bristle deflection [m]
S_SP = 5  # spool position [m]
S_SPR = 6  # spool velocity [m/s]
N_CONT = 7
S_T = 7  # time [s]
S_XM_PREV = 8  # previous measured position [m]
S_VF = 9  # filtered velocity estimate [m/s]
S_PLM = 10  # measured left pressure [Pa]
S_PRM = 11  # measured right pressure [Pa]
S_XM = 12  # measured position [m]
S_ALPHA_T = 13  # alpha(t) at the last sample [-]
S_BETA_T = 14  # beta(t) at the last sample [-]
S_UCMD = 15  # spool command applied over the last period [m]
S_FLOAD = 16  # external load force at the last sample [N]
S_FFR = 17  # friction force at the last sample [N]
S_FSTOP = 18  # end-stop force at the last sample [N]
S_NSTOP = 19  # number of samples spent in end-stop contact [-]
N_STATE = 20

_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def fbar(pr: float, p: np.ndarray) -> float:
    """Dimensionless reduced flow function of the pressure ratio ``pr`` (down/up), [-]."""
    if pr < 0.0:
        pr = 0.0
    elif pr > 1.0:
        pr = 1.0
    if pr <= p[P_PCR]:
        return p[P_C1]
    # pr^(1/zeta) and 1 - pr^((zeta-1)/zeta) from one log; expm1 keeps the second accurate
    # as pr -> 1, where the flow (and the sqrt) go to zero
    z = p[P_ZETA]
    lp = math.log(pr)
    inner = -math.expm1(lp * (z - 1.0) / z)
    if inner < 0.0:
        inner = 0.0
    return p[P_C2] * math.exp(lp / z) * math.sqrt(inner)


@njit(cache=True, error_model="numpy")
def flow(pi: float, po: float, p: np.ndarray) -> float:
    """Signed flow function f_i [Pa] of a chamber at ``pi`` against a port at ``po``.

    Positive into the chamber (``pi <= po``); negative out of it, including back-flow into
    the supply when the chamber is compressed above it.
    """
    if pi < 0.0:
        pi = 0.0
    if pi <= po:
        return po * fbar(pi / po, p)
    return -pi * fbar(po / pi, p)


@njit(cache=True, error_model="numpy")
def alpha_beta(t: float, p: np.ndarray) -> tuple[float, float]:
    """alpha(t) in [1, zeta] and beta(t) > 0 (bounded sinusoidal variation about the mean)."""
    a = p[P_ALPHA]
    b = p[P_BETA]
    if p[P_AVAR] != 0.0 or p[P_BVAR] != 0.0:  # skip two sines per evaluation when constant
        w = _TWO_PI * p[P_VFREQ] * t
        a += p[P_AVAR] * math.sin(w + p[P_APH])
        b += p[P_BVAR] * math.sin(w + p[P_BPH])
    if a < 1.0:
        a = 1.0
    elif a > p[P_ZETA]:
        a = p[P_ZETA]
    if b < 1e-3:
        b = 1e-3
    return a, b


@njit(cache=True, error_model="numpy")
def volumes(x: float, p: np.ndarray) -> tuple[float, float]:
    """Chamber volumes V_l, V_r [m^3] (kept above 10 % of the dead volume in a stop)."""
    vl = p[P_VDL] + p[P_SL] * x
    vr = p[P_VDR] + p[P_SR] * (p[P_L] - x)
    if vl < 0.1 * p[P_VDL]:
        vl = 0.1 * p[P_VDL]
    if vr < 0.1 * p[P_VDR]:
        vr = 0.1 * p[P_VDR]
    return vl, vr


@njit(cache=True, error_model="numpy")
def chamber_flows(pl: float, pr: float, direction: float, p: np.ndarray) -> tuple[float, float]:
    """Flow functions (f_l, f_r) [Pa] for the spool direction (>= 0: left to supply)."""
    if direction >= 0.0:
        return flow(pl, p[P_PS], p), flow(pr, p[P_PE], p)
    return flow(pl, p[P_PE], p), flow(pr, p[P_PS], p)


@njit(cache=True, error_model="numpy")
def edge_area(opening: float, p: np.ndarray) -> float:
    """Effective orifice area [m^2] of one metering edge of the piecewise characteristic.

    ``opening`` [m] is how far the spool has moved past the edge's overlap (<= 0: closed).
    Closed, the edge leaks through ``valve_leakage_area``; it then grows linearly to
    ``valve_area_half * W u_max`` at half of its opening stroke ``s_f = u_max - valve_overlap``
    and linearly again to the full area ``W u_max`` at ``s_f`` (the spool at its stop), so the
    full-stroke area is the linear valve's (docs/model.md sec. 2).
    """
    a_leak = p[P_VLEAK]
    if opening <= 0.0:
        return a_leak
    a_full = p[P_W] * p[P_UMAX]
    s_full = p[P_UMAX] - p[P_VOVL]
    if opening >= s_full:
        return a_full
    s_half = 0.5 * s_full
    a_half = p[P_VHALF] * a_full
    if opening <= s_half:
        return a_leak + (a_half - a_leak) * (opening / s_half)
    return a_half + (a_full - a_half) * ((opening - s_half) / (s_full - s_half))


@njit(cache=True, error_model="numpy")
def valve_terms(pl: float, pr: float, spool: float, beta: float, p: np.ndarray) -> tuple[float, float]:
    """The valve's terms of the pressure equations, beta sqrt(R T_a) sum_e A_e f_e [Pa m^3/s]
    into the left and right chambers (divide by the chamber volume for dP/dt).

    ``linear`` (the paper's valve): one open edge per chamber, area W |u_s|, the port chosen
    by the spool's direction (:func:`chamber_flows`).  ``piecewise``: every chamber has a
    supply edge and an exhaust edge, each of area :func:`edge_area` of its own opening: for
    the left chamber u_s - overlap (supply) and -u_s - overlap (exhaust), mirrored for the
    right one; with an underlap (or leakage) both edges of a chamber pass air near centre.
    """
    if int(p[P_VCHAR]) == 0:
        fl, fr = chamber_flows(pl, pr, spool, p)
        k = beta * p[P_SQRT_RT] * p[P_W] * abs(spool)
        return k * fl, k * fr
    ovl = p[P_VOVL]
    a_plus = edge_area(spool - ovl, p)    # left to supply, right to exhaust
    a_minus = edge_area(-spool - ovl, p)  # left to exhaust, right to supply
    ps = p[P_PS]
    pe = p[P_PE]
    k = beta * p[P_SQRT_RT]
    ql = a_plus * flow(pl, ps, p) + a_minus * flow(pl, pe, p)
    qr = a_minus * flow(pr, ps, p) + a_plus * flow(pr, pe, p)
    return k * ql, k * qr


@njit(cache=True, error_model="numpy")
def force_h(pl: float, pr: float, x: float, direction: float, p: np.ndarray) -> float:
    """h of eq. 10 [N/(s m)] for the given spool direction, so that dF/dt = -alpha g + beta h u."""
    vl, vr = volumes(x, p)
    fl, fr = chamber_flows(pl, pr, direction, p)
    k = p[P_SQRT_RT] * p[P_W]
    # h_i u = k |u| f_i / V_i  =>  h u = S_l h_l u - S_r h_r u ; divide by u = sgn * |u|
    hu_over_absu = p[P_SL] * k * fl / vl - p[P_SR] * k * fr / vr
    if direction >= 0.0:
        return hu_over_absu
    return -hu_over_absu


@njit(cache=True, error_model="numpy")
def force_g(pl: float, pr: float, x: float, v: float, p: np.ndarray) -> float:
    """g of eq. 9 [N/s]: S_l P_l dV_l/dt / V_l - S_r P_r dV_r/dt / V_r."""
    vl, vr = volumes(x, p)
    return p[P_SL] * pl * p[P_SL] * v / vl + p[P_SR] * pr * p[P_SR] * v / vr


@njit(cache=True, error_model="numpy")
def load_motion(t: float, p: np.ndarray) -> tuple[float, float, float]:
    """Imposed position [m], velocity [m/s], acceleration [m/s^2] (load_mode 'motion')."""
    w = _TWO_PI * p[P_MF]
    a = p[P_MA]
    return p[P_MC] + a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t)


@njit(cache=True, error_model="numpy")
def _forces_s(x: float, v: float, z: float, t: float, p: np.ndarray) -> tuple[float, float, float, float]:
    """(friction force, dz/dt, load force, end-stop force) [N, m/s, N, N]."""
    fc = p[P_FC]
    vs = p[P_VS]
    phi = fc + (p[P_FS] - fc) * math.exp(-(v / vs) * (v / vs))
    dz = v - p[P_S0] * abs(v) * z / phi
    ffr = p[P_S0] * z + p[P_S1] * dz + p[P_S2] * v
    mode = int(p[P_LMODE])
    fload = 0.0
    if mode == 1:
        fload = p[P_LF0] + p[P_LFA] * math.sin(_TWO_PI * p[P_LFF] * t)
    elif mode == 2:
        fload = p[P_KSP] * (x - p[P_XSP]) + p[P_CSP] * v
    elif mode == 3:
        if x > p[P_XSP]:
            fload = p[P_KSP] * (x - p[P_XSP]) + p[P_CSP] * v
            if fload < 0.0:
                fload = 0.0
    fstop = 0.0
    if x < 0.0:
        fstop = -p[P_KSTOP] * x - p[P_CSTOP] * v
        if fstop < 0.0:
            fstop = 0.0
    elif x > p[P_L]:
        fstop = -p[P_KSTOP] * (x - p[P_L]) - p[P_CSTOP] * v
        if fstop > 0.0:
            fstop = 0.0
    return ffr, dz, fload, fstop


@njit(cache=True, error_model="numpy")
def _forces(y: np.ndarray, t: float, p: np.ndarray) -> tuple[float, float, float, float]:
    """:func:`_forces_s` of a state vector ``y``."""
    return _forces_s(y[S_X], y[S_V], y[S_Z], t, p)


@njit(cache=True, error_model="numpy")
def _rhs(x: float, v: float, pl: float, pr: float, z: float, sp: float, spr: float, t: float,
         u_cmd: float, p: np.ndarray) -> tuple[float, float, float, float, float, float, float]:
    """Right-hand side of the 7 continuous states, as scalars (no allocation in the hot loop).

    Returns (dx, dv, dP_l, dP_r, dz, dspool, dspool_rate) in SI units per second.
    """
    mode = int(p[P_LMODE])
    # mechanics
    ffr, dz, fload, fstop = _forces_s(x, v, z, t, p)
    if mode == 4:
        _, vm, am = load_motion(t, p)
        dx = vm
        dv = am
        v = vm
    else:
        force = p[P_SL] * pl - p[P_SR] * pr
        dx = v
        dv = (force - ffr - fload + fstop) / p[P_M]
    # valve spool
    umax = p[P_UMAX]
    dsp = 0.0
    dspr = 0.0
    if int(p[P_VORD]) == 0:
        spool = u_cmd
    else:
        spool = sp
        dsp, dspr = valve_rates(u_cmd, spool, spr, p)
    if spool > umax:
        spool = umax
    elif spool < -umax:
        spool = -umax
    # pressures
    alpha, beta = alpha_beta(t, p)
    vl, vr = volumes(x, p)
    tl, tr = valve_terms(pl, pr, spool, beta, p)
    dpl = -alpha * pl * p[P_SL] * v / vl + tl / vl
    dpr = alpha * pr * p[P_SR] * v / vr + tr / vr
    return dx, dv, dpl, dpr, dz, dsp, dspr


@njit(cache=True, error_model="numpy")
def valve_rates(u_cmd: float, spool: float, spool_rate: float, p: np.ndarray) -> tuple[float, float]:
    """(d spool/dt [m/s], d spool_rate/dt [m/s^2]) of the valve of ``p`` (order 1 or 2; eq. of
    docs/model.md): first order wn (u - x), second order wn^2 (u - x) - 2 zeta wn x'.  Also the
    nominal valve of the loop's online estimate (:func:`pneumatic_env.laws.beta_ratio_update`).
    """
    wn = _TWO_PI * p[P_VF]
    if int(p[P_VORD]) == 1:
        return wn * (u_cmd - spool), 0.0
    return spool_rate, wn * wn * (u_cmd - spool) - 2.0 * p[P_VZ] * wn * spool_rate


@njit(cache=True, error_model="numpy")
def spool_stop(sp: float, spr: float, u_cmd: float, umax: float, order: int) -> tuple[float, float]:
    """The spool after an integration step: (spool [m], spool rate [m/s]).  An ideal valve
    (order 0) follows the command at once; otherwise the spool stops at its mechanical limits
    +-umax, its rate zeroed where it pushes outward.
    """
    if order == 0:
        return u_cmd, 0.0
    if sp > umax:
        return umax, (0.0 if spr > 0.0 else spr)
    if sp < -umax:
        return -umax, (0.0 if spr < 0.0 else spr)
    return sp, spr


@njit(cache=True, error_model="numpy")
def derivatives(y: np.ndarray, t: float, u_cmd: float, p: np.ndarray, dy: np.ndarray) -> None:
    """Right-hand side of the continuous states ``y[:N_CONT]`` into ``dy`` (SI per second)."""
    d = _rhs(y[S_X], y[S_V], y[S_PL], y[S_PR], y[S_Z], y[S_SP], y[S_SPR], t, u_cmd, p)
    for i in range(N_CONT):
        dy[i] = d[i]


@njit(cache=True, error_model="numpy")
def rk4_period(s: np.ndarray, u_cmd: float, p: np.ndarray) -> None:
    """Advance the continuous states of row ``s`` by one control period, command held.

    ``u_cmd`` is the spool command [m], already clipped to +-u_max by the caller.  Classic
    RK4 with ``substeps`` steps; the state lives in scalars inside the loop.
    """
    n = int(p[P_NSUB])
    h = p[P_DT] / n
    hh = 0.5 * h
    h6 = h / 6.0
    t = s[S_T]
    x, v, pl, pr, z, sp, spr = s[S_X], s[S_V], s[S_PL], s[S_PR], s[S_Z], s[S_SP], s[S_SPR]
    umax = p[P_UMAX]
    order = int(p[P_VORD])
    mode = int(p[P_LMODE])
    for _ in range(n):
        a = _rhs(x, v, pl, pr, z, sp, spr, t, u_cmd, p)
        b = _rhs(x + hh * a[0], v + hh * a[1], pl + hh * a[2], pr + hh * a[3], z + hh * a[4],
                 sp + hh * a[5], spr + hh * a[6], t + hh, u_cmd, p)
        c = _rhs(x + hh * b[0], v + hh * b[1], pl + hh * b[2], pr + hh * b[3], z + hh * b[4],
                 sp + hh * b[5], spr + hh * b[6], t + hh, u_cmd, p)
        d = _rhs(x + h * c[0], v + h * c[1], pl + h * c[2], pr + h * c[3], z + h * c[4],
                 sp + h * c[5], spr + h * c[6], t + h, u_cmd, p)
        x += h6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0])
        v += h6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1])
        pl += h6 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2])
        pr += h6 * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3])
        z += h6 * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4])
        sp += h6 * (a[5] + 2.0 * b[5] + 2.0 * c[5] + d[5])
        spr += h6 * (a[6] + 2.0 * b[6] + 2.0 * c[6] + d[6])
        t += h
        sp, spr = spool_stop(sp, spr, u_cmd, umax, order)  # the spool hits its mechanical stop
        if mode == 4:
            x, v, _ = load_motion(t, p)
        # an RK stage may overshoot below vacuum in a stiff corner; pressure is >= 0
        if pl < 0.0:
            pl = 0.0
        if pr < 0.0:
            pr = 0.0
    s[S_X], s[S_V], s[S_PL], s[S_PR], s[S_Z], s[S_SP], s[S_SPR] = x, v, pl, pr, z, sp, spr
    s[S_T] = t
    s[S_UCMD] = u_cmd
    ffr, _, fload, fstop = _forces_s(x, v, z, t, p)
    s[S_FFR] = ffr
    s[S_FLOAD] = fload
    s[S_FSTOP] = fstop
    if fstop != 0.0:
        s[S_NSTOP] += 1.0
    al, be = alpha_beta(t, p)
    s[S_ALPHA_T] = al
    s[S_BETA_T] = be


@njit(cache=True, error_model="numpy")
def _quantize(val: float, q: float) -> float:
    # a non-finite value stays non-finite (floor(nan) would read as -2.8e20 Pa)
    if q > 0.0 and math.isfinite(val):
        return q * math.floor(val / q + 0.5)
    return val


@njit(cache=True, error_model="numpy")
def measure(s: np.ndarray, p: np.ndarray, n_pl: float, n_pr: float, n_x: float, first: bool) -> None:
    """Sample the sensors: noisy, quantized pressures and position, filtered velocity.

    ``n_*`` are standard-normal samples.  ``first`` initialises the differentiator.
    """
    s[S_PLM] = _quantize(s[S_PL] + p[P_NP] * n_pl, p[P_QP])
    s[S_PRM] = _quantize(s[S_PR] + p[P_NP] * n_pr, p[P_QP])
    xm = _quantize(s[S_X] + p[P_NX] * n_x, p[P_QX])
    dt = p[P_DT]
    if first:
        s[S_XM_PREV] = xm
        s[S_VF] = s[S_V]
    else:
        vraw = (xm - s[S_XM]) / dt
        a = 1.0 - math.exp(-_TWO_PI * p[P_FV] * dt)
        s[S_VF] += a * (vraw - s[S_VF])
        s[S_XM_PREV] = s[S_XM]
    s[S_XM] = xm


@njit(cache=True, error_model="numpy")
def reset_state(s: np.ndarray, p: np.ndarray, n_pl: float, n_pr: float, n_x: float) -> None:
    """Initial state from the parameters (piston at rest, valve centred) and a first sample."""
    for i in range(N_STATE):
        s[i] = 0.0
    s[S_X] = p[P_X0]
    if int(p[P_LMODE]) == 4:
        xm, vm, _ = load_motion(0.0, p)
        s[S_X] = xm
        s[S_V] = vm
    s[S_PL] = p[P_PL0]
    s[S_PR] = p[P_PR0]
    a, b = alpha_beta(0.0, p)
    s[S_ALPHA_T] = a
    s[S_BETA_T] = b
    measure(s, p, n_pl, n_pr, n_x, True)


@njit(cache=True, error_model="numpy")
def mass_flows(s: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """Mass flows into the left and right chambers [kg/s] at the current state."""
    spool = s[S_SP] if int(p[P_VORD]) > 0 else s[S_UCMD]
    umax = p[P_UMAX]
    spool = min(max(spool, -umax), umax)
    # mdot = C_d W |u| P fbar / sqrt(R T); with beta = alpha C_d sqrt(tau) that is
    # beta / alpha * W |u| f / sqrt(R T_a)
    alpha, beta = alpha_beta(s[S_T], p)
    if int(p[P_VCHAR]) == 0:
        fl, fr = chamber_flows(s[S_PL], s[S_PR], spool, p)
        k = beta / alpha * p[P_W] * abs(spool) / p[P_SQRT_RT]
        return k * fl, k * fr
    # the piecewise valve: the pressure terms / (alpha R T_a) (dP/dt = alpha R T_a mdot / V)
    tl, tr = valve_terms(s[S_PL], s[S_PR], spool, beta, p)
    d = alpha * p[P_SQRT_RT] * p[P_SQRT_RT]
    return tl / d, tr / d
