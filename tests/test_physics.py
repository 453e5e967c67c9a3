"""Physics of the plant kernel, checked against values derived by hand (docs/model.md secs. 2-4).

Every expected value here is computed in the test from the model equations, not through the
kernel's own helpers, so a wrong constant or a sign error in ``pneumatic_env.kernel`` shows up.
Units are SI throughout (m, m/s, Pa, s, kg/s).
"""

from __future__ import annotations

import decimal
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pneumatic_env import kernel as K
from pneumatic_env.params import PlantParams

ROOT = Path(__file__).resolve().parent.parent
DT = 1e-4  # control period [s]
UMAX = 0.002  # spool stroke [m]

# ---------------------------------------------------------------------------------------
# helpers


def plant(**kw: object) -> tuple[PlantParams, np.ndarray]:
    """Build a plant (paper defaults) and its packed parameter vector."""
    pp = PlantParams(**kw)  # type: ignore[arg-type]
    return pp, pp.to_array()


def blocked(**kw: object) -> tuple[PlantParams, np.ndarray]:
    """Piston held still at ``motion_center`` (imposed motion of zero amplitude)."""
    base: dict[str, object] = {"load_mode": "motion", "motion_amplitude": 0.0, "motion_center": 0.25}
    base.update(kw)
    return plant(**base)


def start(p: np.ndarray) -> np.ndarray:
    """Return the initial state row (noise-free first sample)."""
    s = np.zeros(K.N_STATE)
    K.reset_state(s, p, 0.0, 0.0, 0.0)
    return s


def run(p: np.ndarray, commands: np.ndarray, s: np.ndarray | None = None) -> np.ndarray:
    """Apply one spool command [m] per control period; return the state after each period.

    Row 0 is the initial state, row k the state after k periods.
    """
    s = start(p) if s is None else s
    out = np.empty((len(commands) + 1, K.N_STATE))
    out[0] = s
    for k, u in enumerate(commands):
        K.rk4_period(s, float(u), p)
        out[k + 1] = s
    return out


def hand_constants(zeta: float) -> tuple[float, float, float]:
    """C1, C2, p_cr written out from docs/model.md secs. 2 and 10 (corrected exponents)."""
    c1 = math.sqrt(zeta * (2.0 / (zeta + 1.0)) ** ((zeta + 1.0) / (zeta - 1.0)))
    c2 = math.sqrt(2.0 * zeta / (zeta - 1.0))
    pcr = (2.0 / (zeta + 1.0)) ** (zeta / (zeta - 1.0))
    return c1, c2, pcr


def hand_fbar(pr: float, zeta: float) -> float:
    """Reduced flow function of the down/up pressure ratio, written out by hand.

    Evaluated in 50-digit decimal arithmetic: near pr -> 1 the float form
    ``1 - pr**((zeta-1)/zeta)`` cancels (an absolute error up to C2 sqrt(eps) ~ 4e-8), so a
    float reference could not judge the kernel there.
    """
    c1, c2, pcr = hand_constants(zeta)
    if pr <= pcr:
        return c1
    with decimal.localcontext() as ctx:
        ctx.prec = 50
        p, z = decimal.Decimal(pr), decimal.Decimal(zeta)
        ln_p = p.ln()
        inner = 1 - ((z - 1) / z * ln_p).exp()
        val = decimal.Decimal(c2) * (ln_p / z).exp() * inner.sqrt()
    return float(val)


# ---------------------------------------------------------------------------------------
# flow function


def test_flow_constants_match_model_md() -> None:
    """docs/model.md sec. 10 quotes C1 = 0.68468, C2 = 2.64646, p_cr = 0.52833 for zeta = 1.3997."""
    c1, c2, pcr = hand_constants(1.3997)
    assert c1 == pytest.approx(0.68468, abs=1e-5)
    assert c2 == pytest.approx(2.64646, abs=1e-5)
    assert pcr == pytest.approx(0.52833, abs=1e-5)
    _, p = plant()
    assert K.fbar(0.1, p) == pytest.approx(c1, rel=1e-12)
    # continuity at the critical ratio: the subsonic branch equals C1 there
    sub = c2 * pcr ** (1 / 1.3997) * math.sqrt(1 - pcr ** (0.3997 / 1.3997))
    assert sub == pytest.approx(c1, rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(pr=st.floats(0.0, 1.0), zeta=st.floats(1.05, 1.67))
@example(pr=0.9999999999999999, zeta=1.5)
@example(pr=1.0 - 1e-12, zeta=1.3997)
@example(pr=0.5283, zeta=1.3997)
def test_fbar_matches_hand_formula(pr: float, zeta: float) -> None:
    _, p = plant(zeta=zeta, alpha=1.0)
    # absolute 1e-12 on a function of size ~0.7: near pr -> 1 the hand formula's 1 - pr^k
    # cancels, so a relative tolerance would test the reference's rounding, not the kernel
    assert K.fbar(pr, p) == pytest.approx(hand_fbar(pr, zeta), rel=1e-12, abs=1e-12)


def test_fbar_zero_at_equal_pressures() -> None:
    _, p = plant()
    assert K.fbar(1.0, p) == 0.0
    assert K.flow(400e3, 400e3, p) == 0.0


# ---------------------------------------------------------------------------------------
# closed valve, blocked piston, zero opening


@pytest.mark.parametrize("valve_order", [0, 1, 2])
def test_closed_valve_blocked_piston_holds_pressure(valve_order: int) -> None:
    """Zero command from rest with the piston held: no flow, no volume change, pressures constant."""
    _, p = blocked(valve_order=valve_order, initial_pressure_left=450e3, initial_pressure_right=180e3)
    hist = run(p, np.zeros(10_000))  # 1 s
    for col, p0 in ((K.S_PL, 450e3), (K.S_PR, 180e3)):
        assert np.max(np.abs(hist[:, col] - p0)) <= 1e-9 * p0
    assert np.all(hist[:, K.S_SP] == 0.0)


@settings(max_examples=30, deadline=None)
@given(pl=st.floats(101e3, 608e3), pr=st.floats(101e3, 608e3), x=st.floats(0.01, 0.49))
def test_closed_valve_blocked_piston_holds_any_pressure(pl: float, pr: float, x: float) -> None:
    _, p = blocked(valve_order=0, motion_center=x, initial_position=x,
                   initial_pressure_left=pl, initial_pressure_right=pr)
    hist = run(p, np.zeros(200))
    assert np.max(np.abs(hist[:, K.S_PL] - pl)) <= 1e-9 * pl
    assert np.max(np.abs(hist[:, K.S_PR] - pr)) <= 1e-9 * pr


def test_closed_valve_moving_piston_is_polytropic() -> None:
    """Closed valve, imposed motion: dP/P = -alpha dV/V, so P V^alpha is constant (hand-derived)."""
    pp, p = plant(valve_order=0, load_mode="motion", motion_center=0.25, motion_amplitude=0.15,
                  motion_frequency=2.0, alpha=1.25)
    hist = run(p, np.zeros(10_000))
    x = hist[:, K.S_X]
    vl = pp.dead_volume_left + pp.area_left * x
    vr = pp.dead_volume_right + pp.area_right * (pp.stroke - x)
    ql = hist[:, K.S_PL] * vl**1.25
    qr = hist[:, K.S_PR] * vr**1.25
    assert np.ptp(x) > 0.29  # the volumes really changed (left volume by a factor ~5)
    assert np.max(np.abs(ql / ql[0] - 1)) < 1e-7
    assert np.max(np.abs(qr / qr[0] - 1)) < 1e-7


@settings(max_examples=100, deadline=None)
@given(pl=st.floats(0.0, 2e6), pr=st.floats(0.0, 2e6), x=st.floats(-0.001, 0.501),
       order=st.sampled_from([0, 1, 2]))
def test_zero_opening_zero_mass_flow(pl: float, pr: float, x: float, order: int) -> None:
    _, p = plant(valve_order=order)
    s = start(p)
    s[K.S_PL], s[K.S_PR], s[K.S_X] = pl, pr, x
    s[K.S_SP] = 0.0
    s[K.S_UCMD] = 0.0
    assert K.mass_flows(s, p) == (0.0, 0.0)
    # and the pressure derivatives carry no flow term: only the (zero) volume term at v = 0
    dy = np.zeros(K.N_CONT)
    _, pb = blocked(valve_order=order, motion_center=min(max(x, 0.0), 0.5))
    K.derivatives(s[: K.N_CONT], 0.0, 0.0, pb, dy)
    assert dy[K.S_PL] == 0.0 and dy[K.S_PR] == 0.0


# ---------------------------------------------------------------------------------------
# choked fill


@pytest.mark.parametrize("side", ["left", "right"])
def test_choked_fill_initial_rate(side: str) -> None:
    """Chamber at P_e filling from P_s through the full opening, piston blocked, ideal valve.

    Choked (P_e/P_s = 0.166 < p_cr) so the rate is constant until P reaches p_cr P_s:
    dP/dt = beta sqrt(R T_a) W u_max P_s C1 / V (docs/model.md sec. 2 (eq. 3) with f = P_s C1).
    The other chamber sits at P_e, vented to P_e: no flow, constant.
    """
    pp, p = blocked(valve_order=0, initial_pressure_left=101e3, initial_pressure_right=101e3)
    beta, r_gas, t_a, w, ps = 0.7023, 287.0, 295.0, 0.005, 608e3
    c1, _, _ = hand_constants(1.3997)
    v = 1.5e-5 + 4.9e-4 * 0.25  # dead volume + S x, both sides at mid stroke [m^3]
    rate = beta * math.sqrt(r_gas * t_a) * w * UMAX * ps * c1 / v  # [Pa/s]
    assert rate == pytest.approx(6.1868e6, rel=1e-4)  # the number, for a reader
    u = UMAX if side == "left" else -UMAX
    filled, vented = (K.S_PL, K.S_PR) if side == "left" else (K.S_PR, K.S_PL)
    hist = run(p, np.full(5, u))
    assert (hist[1, filled] - 101e3) / DT == pytest.approx(rate, rel=1e-9)
    assert hist[5, filled] - 101e3 == pytest.approx(5 * DT * rate, rel=1e-9)
    assert np.all(hist[:, vented] == 101e3)
    # mass flow into the filled chamber consistent with the pressure rate, taking T = T_a:
    # dP/dt = alpha R T_a mdot / V at v = 0
    mdot = K.mass_flows(hist[1], p)[0 if side == "left" else 1]
    assert pp.alpha * r_gas * t_a * mdot / v == pytest.approx(rate, rel=1e-9)


@pytest.mark.parametrize("order", [1, 2])
def test_valve_step_response_and_fill_through_the_moving_spool(order: int) -> None:
    """Command step to u_c = u_max / 2 at t = 0, piston blocked, left chamber at P_e (choked).

    Spool, by hand: order 1, u_s = u_c (1 - e^(-w t)); order 2 (damping z), the standard
    step response u_s = u_c [1 - e^(-z w t) (cos w_d t + z / sqrt(1 - z^2) sin w_d t)],
    w_d = w sqrt(1 - z^2), w = 2 pi 100 Hz.  Choked inflow is proportional to the opening,
    so P_l(t) - P_e = c * integral of u_s, c = beta sqrt(R T_a) W P_s C1 / V_l, with
    integral = u_c [t - (1 - e^(-w t)) / w]                                       (order 1)
    integral = u_c [t - 2z/w + e^(-z w t) (2z/w cos w_d t + (2z^2 - 1)/w_d sin w_d t)] (order 2)
    """
    _, p = blocked(valve_order=order, initial_pressure_left=101e3, initial_pressure_right=101e3)
    uc = 0.5 * UMAX
    hist = run(p, np.full(200, uc))  # 20 ms: P_l stays below p_cr P_s, still choked
    t = hist[:, K.S_T]
    w = 2 * math.pi * 100.0
    if order == 1:
        spool = uc * (1 - np.exp(-w * t))
        integral = uc * (t - (1 - np.exp(-w * t)) / w)
    else:
        z = 0.7
        wd = w * math.sqrt(1 - z * z)
        e = np.exp(-z * w * t)
        spool = uc * (1 - e * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t)))
        integral = uc * (t - 2 * z / w + e * (2 * z / w * np.cos(wd * t) + (2 * z * z - 1) / wd * np.sin(wd * t)))
    np.testing.assert_allclose(hist[:, K.S_SP], spool, rtol=1e-7, atol=1e-12)
    c1, _, pcr = hand_constants(1.3997)
    c = 0.7023 * math.sqrt(287.0 * 295.0) * 0.005 * 608e3 * c1 / (1.5e-5 + 4.9e-4 * 0.25)
    assert hist[-1, K.S_PL] < pcr * 608e3
    # RK4 at 50 us (w h = 0.031): at most 1e-5 Pa off in the first periods, where the rise
    # itself is below 10 Pa; hence rtol 1e-6 with a 1e-4 Pa floor
    np.testing.assert_allclose(hist[:, K.S_PL] - 101e3, c * integral, rtol=1e-6, atol=1e-4)
    np.testing.assert_array_equal(hist[:, K.S_PR], 101e3)


# ---------------------------------------------------------------------------------------
# flow reversal


@pytest.mark.parametrize("side", ["left", "right"])
def test_flow_reverses_above_supply(side: str) -> None:
    """A chamber above P_s connected to the supply loses air: outflow through the valve.

    Subsonic outflow (P_s / P = 0.833 > p_cr): f = -P fbar(P_s / P) and
    dP/dt = beta sqrt(R T_a) W u_max f / V, derived by hand below.
    """
    _, p = blocked(valve_order=0)
    s = start(p)
    p_hi = 1.2 * 608e3
    col = K.S_PL if side == "left" else K.S_PR
    s[col] = p_hi
    u = UMAX if side == "left" else -UMAX
    zeta = 1.3997
    f = -p_hi * hand_fbar(608e3 / p_hi, zeta)
    assert f < 0
    v = 1.5e-5 + 4.9e-4 * 0.25
    rate = 0.7023 * math.sqrt(287.0 * 295.0) * 0.005 * UMAX * f / v
    dy = np.zeros(K.N_CONT)
    K.derivatives(s[: K.N_CONT], 0.0, u, p, dy)
    assert dy[col] == pytest.approx(rate, rel=1e-12)
    hist = run(p, np.full(3, u), s)
    assert np.all(np.diff(hist[:, col]) < 0)
    assert K.mass_flows(hist[1], p)[0 if side == "left" else 1] < 0


def test_flow_reverses_when_compressed_above_supply() -> None:
    """Imposed motion squeezes the right chamber while it is open to supply (u < 0).

    Its pressure climbs above P_s by compression; from then on the mass flow into it must be
    negative (air pushed back into the supply line), and the outflow limits the excursion.
    """
    pp, p = plant(valve_order=0, load_mode="motion", motion_center=0.25, motion_amplitude=0.2,
                  motion_frequency=2.0, initial_pressure_right=608e3)
    hist = run(p, np.full(1250, -UMAX))  # first quarter period: x rises 0.25 -> 0.45 m
    pr = hist[:, K.S_PR]
    above = pr > pp.supply_pressure * (1 + 1e-9)
    assert above.sum() > 100
    mdot_r = np.array([K.mass_flows(row, p)[1] for row in hist[above]])
    assert np.all(mdot_r < 0)
    # while open to supply the pressure stays far below closed-valve polytropic compression
    x = hist[:, K.S_X]
    vr = pp.dead_volume_right + pp.area_right * (pp.stroke - x)
    closed = 608e3 * (vr[0] / vr) ** pp.alpha
    assert pr[-1] < 0.8 * closed[-1]


# ---------------------------------------------------------------------------------------
# bounds under random commands and motions


@st.composite
def command_sequence(draw: st.DrawFn) -> np.ndarray:
    """Piecewise-constant spool commands [m] (some beyond +-u_max), 1..400 periods each."""
    n_seg = draw(st.integers(1, 8))
    parts = []
    for _ in range(n_seg):
        level = draw(st.floats(-1.0, 1.0)) * UMAX
        hold = draw(st.integers(1, 400))
        parts.append(np.full(hold, level))
    return np.concatenate(parts)


@st.composite
def random_plant(draw: st.DrawFn) -> PlantParams:
    mode = draw(st.sampled_from(["free", "motion", "force", "contact"]))
    zeta = 1.3997
    kw: dict[str, object] = {
        "alpha": draw(st.floats(1.0, zeta)),
        "beta": draw(st.floats(0.075, 1.3297)),
        "valve_order": draw(st.sampled_from([0, 1, 2])),
        "load_mode": mode,
        "initial_pressure_left": draw(st.floats(101e3, 608e3)),
        "initial_pressure_right": draw(st.floats(101e3, 608e3)),
        "mass": draw(st.floats(0.2, 3.0)),
    }
    if mode == "motion":
        c = draw(st.floats(0.02, 0.48))
        kw.update(motion_center=c, motion_amplitude=draw(st.floats(0.0, min(c, 0.5 - c))),
                  motion_frequency=draw(st.floats(0.1, 5.0)))
    elif mode == "force":
        kw.update(load_force_offset=draw(st.floats(-300.0, 300.0)),
                  load_force_amplitude=draw(st.floats(0.0, 200.0)),
                  load_force_frequency=draw(st.floats(0.1, 10.0)))
    elif mode == "contact":
        kw.update(spring_position=draw(st.floats(0.26, 0.45)),
                  spring_stiffness=draw(st.floats(1e3, 1e5)))
    else:
        kw["initial_position"] = draw(st.floats(0.0, 0.5))
    return PlantParams(**kw)  # type: ignore[arg-type]


def _bounds(pp: PlantParams, hist: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Q, lower, upper) of the polytropic invariant Q = P V^alpha for one chamber.

    Derivation (by hand from docs/model.md secs. 2 and 10, alpha constant in time): with
    dP/dt = -alpha P V'/V + k |u| f / V (k = beta sqrt(R T_a) W > 0),
    dQ/dt = V^alpha (dP/dt + alpha P V'/V) = V^(alpha-1) k |u| f.  The flow
    term f is positive only while P < P_o <= P_s, i.e. while Q < P_s V^alpha, and negative only
    while P > P_o >= P_e.  Starting from P(0) in [P_e, P_s], Q therefore stays in
    [P_e min_past(V)^alpha, P_s max_past(V)^alpha]: P can exceed P_s only by compression, and
    at most by the polytropic compression ratio of the volumes seen so far.
    """
    x = hist[:, K.S_X]
    if side == "left":
        vol = pp.dead_volume_left + pp.area_left * x
        pres = hist[:, K.S_PL]
    else:
        vol = pp.dead_volume_right + pp.area_right * (pp.stroke - x)
        pres = hist[:, K.S_PR]
    a = pp.alpha
    q = pres * vol**a
    upper = pp.supply_pressure * np.maximum.accumulate(vol) ** a
    lower = pp.exhaust_pressure * np.minimum.accumulate(vol) ** a
    return q, lower, upper


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pp=random_plant(), cmds=command_sequence())
def test_pressures_within_physical_bounds(pp: PlantParams, cmds: np.ndarray) -> None:
    """Under random commands and motions: finite, >= 0, inside the polytropic bounds."""
    p = pp.to_array()
    hist = run(p, np.clip(cmds, -UMAX, UMAX))
    assert np.all(np.isfinite(hist[:, : K.N_CONT]))
    assert np.all(hist[:, [K.S_PL, K.S_PR]] >= 0.0)
    for side in ("left", "right"):
        q, lo, hi = _bounds(pp, hist, side)
        # 1e-3 relative: V is sampled once per period, its true extrema between samples
        # differ by at most |v| dt S, and RK4 truncation is far smaller
        assert np.all(q <= hi * (1 + 1e-3)), f"{side} above the compression bound"
        assert np.all(q >= lo * (1 - 1e-3)), f"{side} below the expansion bound"


#: bang-bang first so that the piston reaches both stops at speed, then a random sequence
_BANG = np.concatenate([np.full(3000, UMAX), np.full(6500, -UMAX)])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cmds=command_sequence(), load=st.floats(-300.0, 300.0), order=st.sampled_from([0, 2]))
def test_stroke_is_never_left(cmds: np.ndarray, load: float, order: int) -> None:
    """The paper's rig (0.326 kg) slammed by full commands and a pushing load of up to 300 N.

    x stays in [-1 mm, L + 1 mm]: the end stops (1e6 N/m, 2e3 N s/m) let it in by at most
    about 0.5 mm (measured worst case of the bang-bang start with a 300 N load).
    """
    pp, p = plant(load_mode="force", load_force_offset=load, load_force_amplitude=0.0,
                  valve_order=order)
    hist = run(p, np.concatenate([_BANG, np.clip(cmds, -UMAX, UMAX)]))
    x = hist[:, K.S_X]
    assert x.min() >= -1e-3 and x.max() <= pp.stroke + 1e-3
    assert np.all(np.isfinite(hist[:, : K.N_CONT]))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cmds=command_sequence(), mass=st.floats(0.1, 5.0), load=st.floats(-500.0, 500.0))
def test_stop_penetration_within_energy_bound(cmds: np.ndarray, mass: float, load: float) -> None:
    """Any mass and load: the penetration delta into a stop obeys the work-energy bound.

    By hand: entering the stop at speed v0 against the stop force k|x| + c|v| (damping only
    removes energy) while the other forces push with at most F_o,
    1/2 k delta^2 <= 1/2 m v0^2 + F_o delta, so
    delta <= (F_o + sqrt(F_o^2 + k m v0^2)) / k, with v0 <= max |v| and F_o the largest
    pneumatic + load force plus the largest friction force seen on the trajectory.
    """
    pp, p = plant(load_mode="force", load_force_offset=load, load_force_amplitude=0.0, mass=mass)
    hist = run(p, np.concatenate([_BANG, np.clip(cmds, -UMAX, UMAX)]))
    force = pp.area_left * hist[:, K.S_PL] - pp.area_right * hist[:, K.S_PR]
    f_o = np.abs(force - load).max() + np.abs(hist[:, K.S_FFR]).max()
    v0 = np.abs(hist[:, K.S_V]).max()
    k = pp.stop_stiffness
    delta = (f_o + math.sqrt(f_o**2 + k * mass * v0**2)) / k
    x = hist[:, K.S_X]
    assert -x.min() <= delta * 1.01 and x.max() - pp.stroke <= delta * 1.01


def test_stops_are_reached_at_speed() -> None:
    """The stroke test above is not vacuous: the bang-bang command hits both stops hard."""
    _, p = plant()
    hist = run(p, _BANG)
    assert hist[:, K.S_X].max() > 0.5 and hist[:, K.S_X].min() < 0.0
    assert np.abs(hist[:, K.S_V]).max() > 1.0  # m/s
    assert hist[-1, K.S_NSTOP] > 100


# ---------------------------------------------------------------------------------------
# sensors


def _sampled(p: np.ndarray, n: int, noise: np.ndarray) -> np.ndarray:
    """States after each of ``n`` closed-valve periods, sensors sampled with ``noise`` rows."""
    s = np.zeros(K.N_STATE)
    K.reset_state(s, p, noise[0, 0], noise[0, 1], noise[0, 2])
    out = np.empty((n + 1, K.N_STATE))
    out[0] = s
    for k in range(1, n + 1):
        K.rk4_period(s, 0.0, p)
        K.measure(s, p, noise[k, 0], noise[k, 1], noise[k, 2], False)
        out[k] = s
    return out


def test_sensor_noise_and_quantization() -> None:
    """Measured = quantum * round((true + sigma n) / quantum).

    So: multiples of the quantum, and an error of mean 0 and variance sigma^2 + quantum^2 / 12
    (held piston, closed valve).
    """
    pp, p = blocked(pressure_noise=1000.0, position_noise=2e-5)
    n = 20_000
    noise = np.random.default_rng(0).standard_normal((n + 1, 3))
    h = _sampled(p, n, noise)
    for col, true_col, sigma, q in ((K.S_PLM, K.S_PL, 1000.0, pp.pressure_quantum),
                                    (K.S_PRM, K.S_PR, 1000.0, pp.pressure_quantum),
                                    (K.S_XM, K.S_X, 2e-5, pp.position_quantum)):
        m = h[:, col]
        np.testing.assert_allclose(m / q, np.round(m / q), atol=1e-6)
        err = m - h[:, true_col]
        sd = math.sqrt(sigma**2 + q**2 / 12)
        assert abs(err.mean()) < 4 * sd / math.sqrt(n)
        assert err.std() == pytest.approx(sd, rel=0.03)  # 3 % ~ 4 sigma of the estimate
    # noise-free and unquantized: the sensors read the true values exactly
    _, p0 = blocked(pressure_noise=0.0, position_noise=0.0, pressure_quantum=0.0, position_quantum=0.0)
    h0 = _sampled(p0, 10, noise)
    np.testing.assert_array_equal(h0[:, K.S_PLM], h0[:, K.S_PL])
    np.testing.assert_array_equal(h0[:, K.S_XM], h0[:, K.S_X])


def test_velocity_filter_is_first_order_on_the_position_difference() -> None:
    """The filter is v_f[k] = v_f[k-1] + a ((x_m[k] - x_m[k-1]) / dt - v_f[k-1]).

    With a = 1 - exp(-2 pi f_v dt); on a 2 Hz imposed sine the 50 Hz filter lags by
    atan(2/50) and keeps the amplitude.
    """
    pp, p = plant(load_mode="motion", motion_amplitude=0.1, motion_frequency=2.0, valve_order=0,
                  pressure_noise=0.0, position_noise=0.0, pressure_quantum=0.0, position_quantum=0.0)
    n = 10_000
    h = _sampled(p, n, np.zeros((n + 1, 3)))
    a = 1 - math.exp(-2 * math.pi * 50.0 * DT)
    vf = np.empty(n + 1)
    vf[0] = h[0, K.S_V]
    for k in range(1, n + 1):
        vf[k] = vf[k - 1] + a * ((h[k, K.S_XM] - h[k - 1, K.S_XM]) / DT - vf[k - 1])
    np.testing.assert_allclose(h[:, K.S_VF], vf, rtol=1e-9, atol=1e-12)
    # steady state (after 0.5 s): amplitude a w / sqrt(1 + (f/f_v)^2), phase lag atan(f/f_v)
    t = h[:, K.S_T]
    sel = t > 0.5
    w = 2 * math.pi * 2.0
    lag = math.atan(2.0 / 50.0)
    want = 0.1 * w / math.sqrt(1 + (2.0 / 50.0) ** 2) * np.cos(w * t[sel] - lag)
    assert np.max(np.abs(h[sel, K.S_VF] - want)) < 0.01 * 0.1 * w  # 1 % of the peak speed


# ---------------------------------------------------------------------------------------
# integration step size

#: tolerances for halving the RK4 step over a 1 s run (stated, see docstring)
STEP_TOL_PRESSURE = 100.0  # Pa
STEP_TOL_POSITION = 2e-5  # m


def _step_commands() -> dict[str, np.ndarray]:
    t = np.arange(10_000) * DT
    return {
        # smooth: slow sine + a 37 Hz ripple + a step at 0.5 s; stick-slip and one stop impact
        "mixed": np.clip(UMAX * (0.3 * np.sin(2 * np.pi * 2 * t) + 0.05 * np.sin(2 * np.pi * 37 * t)
                                 + np.where(t > 0.5, 0.4, 0.0)), -UMAX, UMAX),
        # bang-bang at 1.5 Hz, 60 % opening: repeated impacts on both end stops at ~1 m/s
        "square": 0.6 * UMAX * np.sign(np.sin(2 * np.pi * 1.5 * t)),
    }


@pytest.mark.parametrize("case", ["mixed", "square"])
def test_step_size(case: str) -> None:
    """Halving the default RK4 step (substeps 2 -> 4, 50 us -> 25 us) changes a 1 s run little.

    Tolerances: 100 Pa on either pressure (0.02 % of P_s, 1/10 of the 1 kPa sensor noise)
    and 20 um on the position (the position sensor's 1 sigma noise, 1.3 DAQ quanta).
    Measured (numba 0.68, default plant, valve order 2): 2 -> 4 substeps: mixed 7.6 Pa /
    61 Pa, 6.6 um; square 13.5 Pa / 55 Pa, 11 um (4 -> 8: about a sixth of that).  The
    end-stop contact (its damping force switches on at x = 0) and the flow function's
    square root at equal pressures make the error first order around those events.
    """
    u = _step_commands()[case]
    runs = {}
    n0 = PlantParams().substeps
    for n in (n0, 2 * n0):
        _, p = plant(substeps=n)
        runs[n] = run(p, u)
    d = np.abs(runs[n0] - runs[2 * n0]).max(axis=0)
    assert d[K.S_PL] < STEP_TOL_PRESSURE and d[K.S_PR] < STEP_TOL_PRESSURE
    assert d[K.S_X] < STEP_TOL_POSITION
    assert runs[2 * n0][:, K.S_X].max() > 0.5  # an impact happened in both cases
    print(f"{case}: max |dP_l| {d[K.S_PL]:.3g} Pa, |dP_r| {d[K.S_PR]:.3g} Pa, |dx| {d[K.S_X]:.3g} m")


def test_substeps_split_the_control_period() -> None:
    """One control period of 100 us advances time by exactly 100 us for any substep count."""
    for n in (1, 3, 4, 8):
        _, p = plant(substeps=n)
        hist = run(p, np.zeros(10))
        assert hist[-1, K.S_T] == pytest.approx(10 * DT, rel=1e-12)


# ---------------------------------------------------------------------------------------
# jitted kernel vs its pure-Python version

_PARITY_SCRIPT = r"""
import json, sys
import numpy as np
from pneumatic_env.env import PneumaticForceEnv
cfg = {"plant": {}, "randomize": {"alpha": [1.0, 1.3997], "beta": [0.3, 1.1], "mass": [0.3, 1.0],
       "alpha_variation": [0.0, 0.05], "load_mode": ["free", "spring", "force"],
       "load_force_amplitude": [0.0, 20.0]},
       "reference": {"kinds": ["sine", "tooth"], "amplitude": [60, 100], "frequency": [0.5, 3]},
       "env": {"frame_skip": 5, "preview_steps": 2}}
env = PneumaticForceEnv(config=cfg)
obs, info = env.reset(seed=11)
rng = np.random.default_rng(5)
rows = [obs.tolist()]
states = []
rewards = []
for k in range(400):
    a = rng.uniform(-1.1, 1.1, size=1).astype(np.float32)
    obs, r, term, trunc, info = env.step(a)
    rows.append(obs.tolist())
    rewards.append(r)
    states.append([info[k] for k in ("p_left", "p_right", "x", "v", "spool", "alpha", "beta")])
json.dump({"obs": rows, "rewards": rewards, "states": states}, sys.stdout)
"""


def _run_parity(disable_jit: bool) -> dict[str, list]:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env["NUMBA_DISABLE_JIT"] = "1" if disable_jit else "0"
    out = subprocess.run([sys.executable, "-c", _PARITY_SCRIPT], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=300, check=False)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_jit_matches_pure_python() -> None:
    """The same 0.2 s episode, jitted and with NUMBA_DISABLE_JIT=1 (pure Python everywhere)."""
    jit = _run_parity(False)
    pure = _run_parity(True)
    np.testing.assert_allclose(np.array(jit["states"]), np.array(pure["states"]), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(np.array(jit["rewards"]), np.array(pure["rewards"]), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.array(jit["obs"]), np.array(pure["obs"]), rtol=1e-6, atol=1e-6)
    assert np.ptp(np.array(jit["states"])[:, 0]) > 1e3  # the episode did something (Pa)


# ---------------------------------------------------------------------------------------
# the optional piecewise valve characteristic (docs/model.md sec. 2)

OVL = 2e-4  # overlap [m], 10 % of u_max
LEAK = 5e-9  # leakage area [m^2], 0.05 % of W u_max


def test_characteristic_is_off_by_default() -> None:
    pp = PlantParams()
    assert pp.valve_characteristic == "linear"
    assert pp.to_array()[K.P_VCHAR] == 0.0


def test_spool_inside_the_overlap_holds_pressure() -> None:
    """A spool resting inside the overlap (and no leakage) passes no air: a closed valve."""
    _, p = blocked(valve_order=0, valve_characteristic="piecewise", valve_overlap=OVL,
                   initial_pressure_left=450e3, initial_pressure_right=180e3)
    hist = run(p, np.full(5_000, 0.9 * OVL))
    assert np.all(hist[:, K.S_PL] == 450e3) and np.all(hist[:, K.S_PR] == 180e3)
    # just past the overlap the edges open: the left chamber fills, the right one vents
    hist = run(p, np.full(500, 1.2 * OVL))
    assert hist[-1, K.S_PL] > 450e3 + 1e3 and hist[-1, K.S_PR] < 180e3 - 1e3


@pytest.mark.parametrize("pl", [101e3, 300e3, 550e3])
def test_leakage_at_centre_gives_the_hand_computed_rate(pl: float) -> None:
    """Valve centred inside its overlap: each chamber leaks from the supply and to the exhaust
    through A_leak: dP/dt = beta sqrt(R T_a) A_leak (P_s fbar(P/P_s) - P fbar(P_e/P)) / V.
    """
    pp, p = blocked(valve_order=0, valve_characteristic="piecewise", valve_overlap=OVL, valve_leakage_area=LEAK)
    s = start(p)
    s[K.S_PL], s[K.S_PR] = pl, 200e3
    dy = np.zeros(K.N_CONT)
    K.derivatives(s[: K.N_CONT], 0.0, 0.0, p, dy)
    beta, rt, ps, pe = 0.7023, math.sqrt(287.0 * 295.0), 608e3, 101e3
    v = 1.5e-5 + 4.9e-4 * 0.25

    def f(pi: float, po: float) -> float:  # signed flow function, positive into the chamber
        return po * hand_fbar(pi / po, 1.3997) if pi <= po else -pi * hand_fbar(po / pi, 1.3997)

    for col, pi in ((K.S_PL, pl), (K.S_PR, 200e3)):
        rate = beta * rt * LEAK * (f(pi, ps) + f(pi, pe)) / v
        assert dy[col] == pytest.approx(rate, rel=1e-9, abs=1e-9)
    if pl == 101e3:  # at the exhaust pressure only the choked inflow from the supply remains
        assert dy[K.S_PL] == pytest.approx(beta * rt * LEAK * ps * hand_constants(1.3997)[0] / v, rel=1e-12)


def test_edge_area_is_the_piecewise_line() -> None:
    pp, p = plant(valve_characteristic="piecewise", valve_overlap=OVL, valve_leakage_area=LEAK,
                  valve_area_half=0.7)
    full = 0.005 * UMAX
    sf = UMAX - OVL
    assert K.edge_area(-1e-3, p) == LEAK and K.edge_area(0.0, p) == LEAK
    assert K.edge_area(0.25 * sf, p) == pytest.approx(LEAK + 0.5 * (0.7 * full - LEAK), rel=1e-12)
    assert K.edge_area(0.5 * sf, p) == pytest.approx(0.7 * full, rel=1e-12)
    assert K.edge_area(0.75 * sf, p) == pytest.approx(0.85 * full, rel=1e-12)
    assert K.edge_area(sf, p) == full and K.edge_area(2 * sf, p) == full


@settings(max_examples=50, deadline=None)
@given(pl=st.floats(101e3, 700e3), pr=st.floats(101e3, 700e3), u=st.floats(-UMAX, UMAX))
def test_characteristic_configured_linear_equals_the_linear_valve(pl: float, pr: float, u: float) -> None:
    _, pa = plant()
    _, pb = plant(valve_characteristic="piecewise", valve_overlap=0.0, valve_leakage_area=0.0, valve_area_half=0.5)
    a = K.valve_terms(pl, pr, u, 0.7, pa)
    b = K.valve_terms(pl, pr, u, 0.7, pb)
    for x, y in zip(a, b, strict=True):
        assert y == pytest.approx(x, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_characteristic_at_full_opening_equals_the_linear_valve(sign: float) -> None:
    """At the spool stop the open edges have the linear valve's area W u_max whatever the
    overlap and the area curve; the closed edges add their leakage.
    """
    pl, pr = 250e3, 420e3
    _, pa = plant()
    _, pb = plant(valve_characteristic="piecewise", valve_overlap=OVL, valve_leakage_area=LEAK, valve_area_half=0.8)
    lin = K.valve_terms(pl, pr, sign * UMAX, 0.7, pa)
    pie = K.valve_terms(pl, pr, sign * UMAX, 0.7, pb)
    k = 0.7 * math.sqrt(287.0 * 295.0) * LEAK
    # the closed edges: left to the exhaust and right to the supply (sign > 0), mirrored
    leak_l = k * K.flow(pl, 101e3 if sign > 0 else 608e3, pb)
    leak_r = k * K.flow(pr, 608e3 if sign > 0 else 101e3, pb)
    assert pie[0] == pytest.approx(lin[0] + leak_l, rel=1e-12)
    assert pie[1] == pytest.approx(lin[1] + leak_r, rel=1e-12)


def test_characteristic_mass_flow_matches_the_pressure_rate() -> None:
    """dP/dt = alpha R T_a mdot / V at rest holds for the piecewise valve too."""
    pp, p = blocked(valve_order=0, valve_characteristic="piecewise", valve_overlap=-1e-4, valve_leakage_area=LEAK,
                    valve_area_half=0.6, initial_pressure_left=200e3, initial_pressure_right=400e3)
    hist = run(p, np.full(1, 3e-4))
    s = hist[0].copy()
    s[K.S_UCMD] = 3e-4
    dy = np.zeros(K.N_CONT)
    K.derivatives(s[: K.N_CONT], 0.0, 3e-4, p, dy)
    v = 1.5e-5 + 4.9e-4 * 0.25
    md = K.mass_flows(s, p)
    assert pp.alpha * 287.0 * 295.0 * md[0] / v == pytest.approx(dy[K.S_PL], rel=1e-9)
    assert pp.alpha * 287.0 * 295.0 * md[1] / v == pytest.approx(dy[K.S_PR], rel=1e-9)


def test_underlap_connects_both_ports_at_centre() -> None:
    """With an underlap a centred spool passes air through both edges of each chamber: a chamber at
    the exhaust pressure fills (choked from the supply), one at the supply pressure vents.
    """
    _, p = blocked(valve_order=0, valve_characteristic="piecewise", valve_overlap=-1e-4,
                   initial_pressure_left=101e3, initial_pressure_right=608e3)
    hist = run(p, np.zeros(200))
    assert hist[-1, K.S_PL] > 101e3 + 1e3 and hist[-1, K.S_PR] < 608e3 - 1e3


@pytest.mark.parametrize("kw, words", [
    ({"valve_characteristic": "cubic"}, "valve_characteristic='cubic'"),
    ({"valve_overlap": 1.5e-3}, "valve_overlap=0.0015"),
    ({"valve_leakage_area": 2e-6}, "valve_leakage_area=2e-06"),
    ({"valve_leakage_area": -1e-9}, "valve_leakage_area=-1e-09"),
    ({"valve_area_half": 1.0}, "valve_area_half=1.0"),
    ({"valve_area_half": 0.0}, "valve_area_half=0.0"),
])
def test_characteristic_out_of_range_is_refused_naming_it(kw: dict, words: str) -> None:
    from pneumatic_env.exceptions import ConfigError

    with pytest.raises(ConfigError, match=re.escape(words)):
        PlantParams(**kw)


def test_characteristic_in_a_preset_is_validated_on_load(tmp_path: Path) -> None:
    from pneumatic_env.config import load_config
    from pneumatic_env.exceptions import ConfigError

    good = tmp_path / "good.yaml"
    good.write_text("default:\n  plant:\n    valve_characteristic: piecewise\n    valve_overlap: 1.0e-4\n"
                    "    valve_leakage_area: 1.0e-9\n    valve_area_half: 0.6\n")
    cfg = load_config(good)
    assert cfg.plant.valve_characteristic == "piecewise" and cfg.plant.valve_overlap == 1e-4
    bad = tmp_path / "bad.yaml"
    bad.write_text("default:\n  plant:\n    valve_characteristic: piecewise\n    valve_area_half: 1.7\n")
    with pytest.raises(ConfigError, match=r"valve_area_half=1\.7"):
        load_config(bad)
