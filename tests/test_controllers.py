"""Tests of the paper's controllers (pneumatic_env/controllers/design1.py, pneumatic_env/controllers/design2.py).

The laws are the jitted ``design1_law`` / ``design2_law`` of ``pneumatic_env.closed_loop``;
closed-loop runs go through ``pneumatic_env.rollout`` (the whole loop jitted) or through the
Gymnasium env stepped from Python with :class:`~pneumatic_env.controllers.design1.ControllerState`.

Error metrics: peak and rms of F_measured - F_d [N] for t >= 1 s of a 3 s run, unless a test
says otherwise.  Figures quoted in comments were measured with these exact runs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as KN
from pneumatic_env.controllers.design1 import PAPER_K, ControllerState, Design1, lyapunov_p
from pneumatic_env.controllers.design2 import PAPER_KI, PAPER_KP, Design2
from pneumatic_env.controllers.factory import ZeroController
from pneumatic_env.env import PneumaticForceEnv
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.rollout import force_metrics, simulate, simulate_batch

NOMINAL = PlantParams()
#: No valve lag, no sensor noise, no quantization (the "nominal plant" of the controller tests).
IDEAL = PlantParams(valve_order=0, pressure_noise=0.0, position_noise=0.0,
                    pressure_quantum=0.0, position_quantum=0.0)
UMAX = NOMINAL.spool_max
#: Largest force the cylinder can exert: S (P_s - P_e) = 248.43 N.
F_MAX = NOMINAL.area_left * (NOMINAL.supply_pressure - NOMINAL.exhaust_pressure)
COL = {name: i for i, name in enumerate(CL.LOG_COLUMNS)}


def sine(amplitude: float = 90.0, frequency: float = 1.0) -> Reference:
    """Return the paper's sine reference [N, Hz]."""
    return Reference(kind="sine", amplitude=float(amplitude), frequency=float(frequency))


def settling_time(run_log: np.ndarray, t0: float, band: float) -> float:
    """Time [s] after ``t0`` from which |F_measured - F_d| stays within ``band`` [N].

    The run's remaining length if it never does.
    """
    t = run_log[:, COL["t"]]
    e = run_log[:, COL["force_measured"]] - run_log[:, COL["force_ref"]]
    out = np.nonzero((t >= t0) & (np.abs(e) > band))[0]
    if out.size == 0:
        return 0.0
    return float(t[out[-1]] - t0)


# ------------------------------------------------------------------------------ tracking
def test_design1_ideal_plant_tracks_90N_1Hz_sine() -> None:
    """Nominal plant, no noise and no valve lag: rms error < 1 N (measured 0.105 N)."""
    run = simulate(IDEAL, sine(90.0, 1.0), Design1(), duration=3.0, seed=0, noise=False)
    assert np.isfinite(run.log).all()
    peak, rms = run.metrics(1.0)
    assert rms < 1.0, (peak, rms)
    assert np.max(np.abs(run.column("command"))) <= UMAX


@pytest.fixture(scope="module")
def mismatch_logs() -> dict[tuple[float, float], np.ndarray]:
    """Nominal Design 1 on the default plant with (alpha, beta) at the corners of Table 2."""
    corners = [(a, b) for a in (1.0, 1.3997) for b in (0.075, 1.3297)]
    plants = [NOMINAL.replace(alpha=a, beta=b) for a, b in corners]
    logs = simulate_batch(plants, [sine()] * 4, [Design1()] * 4, duration=3.0, seeds=[0] * 4)
    return dict(zip(corners, logs, strict=True))


@pytest.mark.parametrize("alpha", [1.0, 1.3997])
@pytest.mark.parametrize("beta", [0.075, 1.3297])
def test_design1_parameter_mismatch_stays_bounded(mismatch_logs: dict, alpha: float,
                                                  beta: float) -> None:
    """Plant alpha, beta at the corners of Table 2, controller on the nominal alpha_n, beta_n.

    Bounds: no NaN, the spool within +-u_max, |F| within the physical S (P_s - P_e), and the
    rms error < 5 N where the valve is stronger than nominal (beta = 1.3297, measured
    2.2-2.7 N), < 40 N where it has 1/9 of the nominal flow (beta = 0.075: the command
    saturates and the 565 N/s slope of the sine cannot be followed, measured 31 N; the open
    loop with the valve closed gives 63.6 N).
    """
    log = mismatch_logs[(alpha, beta)]
    assert np.isfinite(log).all()
    assert np.max(np.abs(log[:, COL["command"]])) <= UMAX
    assert np.max(np.abs(log[:, COL["force_true"]])) <= F_MAX + 1.0
    _, rms = force_metrics(log, 1.0)
    assert rms < (5.0 if beta > 1.0 else 40.0), rms


TABLE3 = [(a, 1.0) for a in (75.0, 80.0, 85.0, 90.0, 95.0, 100.0)]
TABLE4 = [(90.0, f) for f in (0.5, 1.5, 2.0, 2.5, 3.0)]  # 1.0 Hz is in TABLE3
SCENARIOS = TABLE3 + TABLE4


@pytest.fixture(scope="module")
def table_metrics() -> dict[tuple[float, float], tuple[tuple[float, float], tuple[float, float]]]:
    """{(amplitude, frequency): ((peak1, rms1), (peak2, rms2))} on the default plant."""
    n = len(SCENARIOS)
    refs = [sine(a, f) for a, f in SCENARIOS]
    ctrls: list[object] = [Design1()] * n + [Design2()] * n
    seeds = list(range(n)) * 2  # both designs see the same sensor noise
    logs = simulate_batch([NOMINAL] * (2 * n), refs + refs, ctrls, duration=3.0, seeds=seeds)
    assert np.isfinite(logs).all()
    return {sc: (force_metrics(logs[i], 1.0), force_metrics(logs[n + i], 1.0))
            for i, sc in enumerate(SCENARIOS)}


@pytest.mark.parametrize(("amplitude", "frequency"), SCENARIOS)
def test_design1_beats_design2_on_paper_tables(table_metrics: dict, amplitude: float,
                                              frequency: float) -> None:
    """Tables 3 and 4: Design 1 has the lower peak and rms error on every scenario.

    The paper's rms ratio Design 2 / Design 1 is 3.4 to 7.1; here it must be at least 2.
    """
    (p1, r1), (p2, r2) = table_metrics[(amplitude, frequency)]
    assert p1 < p2, (p1, p2)
    assert r1 < r2, (r1, r2)
    assert r2 > 2.0 * r1, (r1, r2)


# ------------------------------------------------------------------- zero / closed valve
@pytest.mark.parametrize("design", [Design1(), Design2()], ids=["design1", "design2"])
def test_zero_reference_keeps_force_small(design: object) -> None:
    """F_d = 0: the force stays small and the command near zero-mean.

    The true force stays within 1 N (measured 0.16 / 0.09 N); the measured error is the
    sensor noise (S sqrt(2) 1 kPa = 0.69 N rms).
    """
    run = simulate(NOMINAL, sine(0.0, 1.0), design, duration=3.0, seed=0)
    late = run.column("t") >= 1.0
    assert np.max(np.abs(run.column("force_true")[late])) < 1.0
    _, rms = run.metrics(1.0)
    assert rms < 1.0
    u = run.column("command")[late]
    assert abs(float(np.mean(u))) < 1e-3 * UMAX
    assert np.max(np.abs(u)) < 0.2 * UMAX


def test_closed_valve_at_rest_pressures_constant() -> None:
    """ZeroController (valve centred, no flow), balanced chambers: nothing moves."""
    run = simulate(NOMINAL, sine(), ZeroController(), duration=1.0, seed=0)
    for name, start in (("p_left", NOMINAL.initial_pressure_left),
                        ("p_right", NOMINAL.initial_pressure_right),
                        ("x", NOMINAL.initial_position)):
        col = run.column(name)
        assert np.max(np.abs(col - start)) <= 1e-9 * abs(start), name


def test_closed_valve_moving_piston_keeps_polytrope() -> None:
    """Valve closed, unbalanced chambers: the piston moves and P V^alpha stays constant.

    Each chamber's mass is trapped, so dP/dt = -alpha P dV/dt / V with no flow term.
    """
    plant = NOMINAL.replace(initial_pressure_left=500e3, initial_pressure_right=200e3,
                            initial_position=0.1)
    run = simulate(plant, sine(), ZeroController(), duration=1.0, seed=0)
    x = run.column("x")
    assert np.ptp(x) > 0.01  # it did move
    vl = plant.dead_volume_left + plant.area_left * x
    vr = plant.dead_volume_right + plant.area_right * (plant.stroke - x)
    for p, v in ((run.column("p_left"), vl), (run.column("p_right"), vr)):
        inv = p * v**plant.alpha
        assert np.ptp(inv) / inv[0] < 1e-9


# -------------------------------------------------------------- saturation, anti-windup
@pytest.mark.parametrize("design", [Design1(), Design2()], ids=["design1", "design2"])
def test_unreachable_step_saturates_within_limits(design: object) -> None:
    """A 400 N step (beyond S (P_s - P_e) = 248 N) saturates the command, never beyond u_max.

    The command reaches +u_max and stays near it; the force reaches the physical limit and
    stays finite.  (Design 1 sits at u_max; Design 2's proportional part alone is 1.7 mm at
    the final -152 N error, its held integral keeps it at the limit or just under.)
    """
    run = simulate(NOMINAL, Reference(kind="step", amplitude=400.0, t_step=0.0), design,
                   duration=0.5, seed=0)
    u = run.column("command")
    assert np.isfinite(run.log).all()
    assert np.max(np.abs(u)) <= UMAX
    assert np.any(u == UMAX)
    assert np.mean(u[len(u) // 2:]) > 0.9 * UMAX
    f = run.column("force_true")
    assert F_MAX - 5.0 < f[-1] <= F_MAX + 1.0


def _env_loop(design: object, reference: Reference, n: int, plant: PlantParams = NOMINAL,
              noise_seed: int = 0) -> tuple[ControllerState, list[dict], np.ndarray]:
    """Drive PneumaticForce-v0 (frame_skip=1) with ``design.controller()`` for ``n`` periods.

    Returns the controller, the infos fed to it (the first is reset's) and the integrator
    cs[CS_I] after each command [N s].
    """
    env = PneumaticForceEnv("paper_rig")
    _, info = env.reset(seed=0, options={"plant": plant, "reference": reference,
                                         "noise_seed": noise_seed})
    ctrl = design.controller()  # type: ignore[attr-defined]
    infos, integ = [], np.empty(n)
    for i in range(n):
        infos.append(info)
        action = ctrl.action(info)
        _, _, _, _, info = env.step(action)
        integ[i] = ctrl.cs[CL.CS_I]
    infos.append(info)
    return ctrl, infos, integ


def test_antiwindup_holds_integrator_while_saturated() -> None:
    """Unreachable 400 N step for 0.3 s, Design 1 from Python on the env: AW holds cs[CS_I].

    With anti-windup the error integral stays at ~0 (every command is saturated against an
    error of the same sign); without it, it is exactly the running sum of e dt and winds up
    past -30 N s.
    """
    ref = Reference(kind="step", amplitude=400.0, t_step=0.0)
    n = 3000
    _, _, integ_aw = _env_loop(Design1(anti_windup=True), ref, n)
    _, infos, integ_raw = _env_loop(Design1(anti_windup=False), ref, n)
    assert np.max(np.abs(integ_aw)) < 0.1
    err = np.array([i["force_measured"] - i["force_ref"] for i in infos[:n]])
    np.testing.assert_allclose(integ_raw, np.cumsum(err) * NOMINAL.control_period,
                               rtol=1e-9, atol=1e-12)
    assert integ_raw[-1] < -30.0


@pytest.fixture(scope="module")
def step_down_logs() -> dict[tuple[str, bool], np.ndarray]:
    """F_d = 400 N (unreachable) for 0.5 s, then 0 N, 1.5 s in all; both designs, AW on/off."""
    ref = Reference(kind="step", offset=400.0, amplitude=-400.0, t_step=0.5)
    keys = [(name, aw) for name in ("design1", "design2") for aw in (True, False)]
    ctrls = [(Design1 if name == "design1" else Design2)(anti_windup=aw) for name, aw in keys]
    logs = simulate_batch([NOMINAL] * 4, [ref] * 4, ctrls, duration=1.5, seeds=[0] * 4)
    return dict(zip(keys, logs, strict=True))


@pytest.mark.parametrize("name", ["design1", "design2"])
def test_antiwindup_recovers_faster_after_saturation(step_down_logs: dict, name: str) -> None:
    """After the unreachable step returns to 0 N, anti-windup gives the lower rms error.

    Over the remaining 1 s, measured Design 1: 23.9 vs 101 N, Design 2: 24.3 vs 30.0 N.
    """
    on, off = step_down_logs[(name, True)], step_down_logs[(name, False)]
    for log in (on, off):
        assert np.max(np.abs(log[:, COL["command"]])) <= UMAX
    _, rms_on = force_metrics(on, 0.5)
    _, rms_off = force_metrics(off, 0.5)
    assert rms_on < 0.9 * rms_off, (rms_on, rms_off)


def test_design1_antiwindup_settles_quickly(step_down_logs: dict) -> None:
    """Design 1 with anti-windup is within 10 N of the new 0 N reference 0.1 s after the step.

    Measured 0.035 s; the wound-up integrator needs more than 0.5 s.
    """
    t_on = settling_time(step_down_logs[("design1", True)], 0.5, 10.0)
    t_off = settling_time(step_down_logs[("design1", False)], 0.5, 10.0)
    assert t_on < 0.1, t_on
    assert t_off > 0.5, t_off


def test_conditional_integration_rule() -> None:
    """Known answers through Design 2's ControllerState (S = 4.9e-4 m^2, dt = 100 us).

    The integrator holds only when the command is saturated *and* the error pushes it
    further into the limit (u e < 0); otherwise it integrates, which unwinds it.
    """
    dt = NOMINAL.control_period
    s = NOMINAL.area_left
    pl = pr = 300e3  # F = 0 N

    ctrl = Design2().controller()
    u = ctrl.command(pl, pr, 0.25, 0.0, 10.0, 0.0)  # e = -10 N, unsaturated
    assert u == pytest.approx(PAPER_KP * 10.0)
    assert ctrl.cs[CL.CS_I] == pytest.approx(-10.0 * dt)
    assert ctrl.cs[CL.CS_SAT] == 0.0
    u2 = ctrl.command(pl, pr, 0.25, 0.0, 10.0, 0.0)  # uses the integral before this period
    assert u2 == pytest.approx(PAPER_KP * 10.0 + PAPER_KI * 10.0 * dt)

    # e = -1000 N: u = 11.17 mm > u_max, pushing further -> hold
    ctrl.reset()
    u = ctrl.command(pl, pr, 0.25, 0.0, 1000.0, 0.0)
    assert u == UMAX and ctrl.cs[CL.CS_SAT] == 1.0
    assert ctrl.cs[CL.CS_URAW] == pytest.approx(PAPER_KP * 1000.0)
    assert ctrl.cs[CL.CS_I] == 0.0
    # mirror image at -u_max
    u = ctrl.command(pl, pr, 0.25, 0.0, -1000.0, 0.0)
    assert u == -UMAX and ctrl.cs[CL.CS_I] == 0.0

    # saturated at +u_max by a wound-up integral while e > 0: integrate (unwind)
    ctrl.reset()
    ctrl.cs[CL.CS_I] = -1000.0  # K_i I = -3.2 mm -> u = +3.2 mm - K_p e
    u = ctrl.command(pl + 10.0 / s, pr, 0.25, 0.0, 0.0, 0.0)  # F = e = +10 N
    assert u == UMAX
    assert ctrl.cs[CL.CS_I] == pytest.approx(-1000.0 + 10.0 * dt)

    # without anti-windup the saturated, same-sign error is integrated too
    raw = Design2(anti_windup=False).controller()
    assert raw.command(pl, pr, 0.25, 0.0, 1000.0, 0.0) == UMAX
    assert raw.cs[CL.CS_I] == pytest.approx(-1000.0 * dt)


# ------------------------------------------------------------------ h -> 0, stroke ends
@pytest.mark.parametrize("x", [0.0, NOMINAL.stroke, -1e-3, NOMINAL.stroke + 1e-3],
                         ids=["x=0", "x=L", "below-stroke", "beyond-stroke"])
@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["push", "pull"])
@pytest.mark.parametrize("v", [0.0, 0.3])
def test_design1_h_zero_at_stroke_ends_saturates_finitely(x: float, sign: float,
                                                          v: float) -> None:
    """At and past the stroke ends with h = 0 the command saturates at sign * u_max, finite.

    The chamber being filled is at supply and the other at exhaust, so h = 0 for the
    direction the demand asks: the floor h_min takes over; nothing is NaN or infinite.
    """
    ps, pe = NOMINAL.supply_pressure, NOMINAL.exhaust_pressure
    pl, pr = (ps, pe) if sign > 0 else (pe, ps)
    h = KN.force_h(pl, pr, x, sign, NOMINAL.to_array())
    assert abs(h) < 1e-6
    ctrl = Design1().controller()
    u = ctrl.command(pl, pr, x, v, sign * 400.0, 0.0)
    assert u == sign * UMAX
    assert np.isfinite(ctrl.cs).all()
    assert ctrl.cs[CL.CS_H] == Design1().h_min
    assert ctrl.cs[CL.CS_SAT] == 1.0


def test_design1_measured_pressure_past_supply_is_finite() -> None:
    """A measured P_l > P_s (noise) gives h < 0; the command stays finite and saturated.

    f_l < 0 (back-flow) makes h < 0; the floor keeps the command in the demand's direction.
    """
    ps, pe = NOMINAL.supply_pressure, NOMINAL.exhaust_pressure
    ctrl = Design1().controller()
    u = ctrl.command(ps + 3e3, pe - 2e3, 0.0, 0.3, 400.0, 1000.0)
    assert u == UMAX and np.isfinite(ctrl.cs).all()


@pytest.mark.parametrize(("x0", "fd"), [(0.0, -200.0), (NOMINAL.stroke, 200.0),
                                        (0.25, 245.0), (0.25, -245.0)],
                         ids=["left-stop", "right-stop", "near-max", "near-min"])
def test_design1_holds_force_at_stroke_end_and_near_limit(x0: float, fd: float) -> None:
    """Closed loop in the end stops and at 98.6 % of S (P_s - P_e): finite, rms < 2 N.

    Near the force limit h -> 0 as the chambers approach supply/exhaust.  The rms error over
    0.5-1.5 s was measured 1.19, 1.20, 0.72, 0.73 N.
    """
    plant = NOMINAL.replace(initial_position=x0)
    run = simulate(plant, Reference(kind="step", amplitude=fd, t_step=0.0), Design1(),
                   duration=1.5, seed=0)
    assert np.isfinite(run.log).all()
    _, rms = run.metrics(0.5)
    assert rms < 2.0, rms


# --------------------------------------------------------------------- law known answers
def _fbar(p: float, zeta: float) -> float:
    """docs/model.md sec. 2 (eq. 5), written out again for the test."""
    pcr = (2 / (zeta + 1)) ** (zeta / (zeta - 1))
    p = min(max(p, 0.0), 1.0)
    if p <= pcr:
        return math.sqrt(zeta * (2 / (zeta + 1)) ** ((zeta + 1) / (zeta - 1)))
    return math.sqrt(2 * zeta / (zeta - 1)) * p ** (1 / zeta) * math.sqrt(1 - p ** ((zeta - 1) / zeta))


def _f(pi: float, po: float, zeta: float) -> float:
    return po * _fbar(pi / po, zeta) if pi <= po else -pi * _fbar(po / pi, zeta)


def _design1_by_hand(d: Design1, pl: float, pr: float, x: float, v: float, fd: float,
                     dfd: float, integ: float) -> tuple[float, float, float]:
    """(u [m], h [N/(s m)], v [N/s]) of eqs. 11, 16, 17 of docs/model.md sec. 11, without the kernel."""
    n = d.nominal
    s, ps, pe, zeta = n.area_left, n.supply_pressure, n.exhaust_pressure, n.zeta
    vl = n.dead_volume_left + s * x
    vr = n.dead_volume_right + s * (n.stroke - x)
    e = s * pl - s * pr - fd
    g = s * pl * (s * v) / vl - s * pr * (-s * v) / vr
    xv = np.array([integ, e])
    v1 = dfd - float(np.dot(d.K, xv))
    vnd = -d.kappa * (g * g + dfd * dfd + d.theta**2) * float(d.p_inv[1] @ xv)
    vv = v1 + vnd
    num = vv + d.alpha_n * g
    k = math.sqrt(n.gas_constant * n.ambient_temperature) * n.port_width
    if num >= 0:  # left to supply, right to exhaust
        h = s * k * _f(pl, ps, zeta) / vl - s * k * _f(pr, pe, zeta) / vr
    else:
        h = -(s * k * _f(pl, pe, zeta) / vl - s * k * _f(pr, ps, zeta) / vr)
    u = num / (d.beta_n * max(h, d.h_min))
    return float(np.clip(u, -n.spool_max, n.spool_max)), h, vv


@pytest.mark.parametrize(
    ("pl", "pr", "x", "v", "fd", "dfd", "integ"),
    [
        (400e3, 300e3, 0.20, 0.05, 50.0, 100.0, 0.01),  # F = 49 N, slightly low: fill left
        (400e3, 300e3, 0.20, 0.05, 48.0, -100.0, -0.01),  # slightly high: fill right
        (250e3, 450e3, 0.45, -0.2, -97.0, 400.0, 0.02),
        (354.5e3, 354.5e3, 0.25, 0.0, 0.0, 565.0, 0.0),  # the sine's start
    ],
)
def test_design1_law_known_answer(pl: float, pr: float, x: float, v: float, fd: float,
                                  dfd: float, integ: float) -> None:
    """The jitted law equals docs/model.md sec. 11 (eqs. 11, 16, 17) written out independently.

    Including the choice of h for the direction the command takes.
    """
    d = Design1()
    ctrl = d.controller()
    ctrl.cs[CL.CS_I] = integ
    u = ctrl.command(pl, pr, x, v, fd, dfd)
    u_ref, h_ref, v_ref = _design1_by_hand(d, pl, pr, x, v, fd, dfd, integ)
    assert abs(u_ref) < UMAX  # the cases are unsaturated, so u checks the division
    assert u == pytest.approx(u_ref, rel=1e-9)
    assert ctrl.cs[CL.CS_H] == pytest.approx(h_ref, rel=1e-9)
    assert ctrl.cs[CL.CS_V] == pytest.approx(v_ref, rel=1e-9, abs=1e-9)
    assert h_ref > 0


def test_design1_kappa_and_p() -> None:
    """Design 1's kappa and default P follow the documented rules.

    kappa = kappa_rel K_2 / ((P^-1)_22 rate_ref^2); the default P solves
    (A - B K) P + P (A - B K)^T = -c I (eq. 18 with Q = I at beta~ = 1, in the LMI's
    variable P, so V = X^T P^-1 X), scaled to trace 1; kappa_rel = 0 switches v_nd off.
    """
    d = Design1()
    assert d.K == PAPER_K
    p = np.asarray(d.P)
    acl = np.array([[0.0, 1.0], [-PAPER_K[0], -PAPER_K[1]]])
    lhs = acl @ p + p @ acl.T
    np.testing.assert_allclose(lhs / lhs[0, 0], np.eye(2), atol=1e-12)  # = -c I, c > 0
    assert lhs[0, 0] < 0 and np.trace(p) == pytest.approx(1.0)
    np.testing.assert_allclose(lyapunov_p(PAPER_K), p)
    expected = d.kappa_rel * PAPER_K[1] / (np.linalg.inv(p)[1, 1] * d.rate_ref**2)
    assert d.kappa == pytest.approx(expected)
    assert d.kappa > 0
    assert Design1(kappa_rel=0.0).kappa == 0.0
    # the damping term acts: same inputs, different v with and without it
    args = (400e3, 300e3, 0.2, 0.05, 50.0, 100.0)
    a, b = Design1().controller(), Design1(kappa_rel=0.0).controller()
    a.command(*args)
    b.command(*args)
    assert a.cs[CL.CS_V] != b.cs[CL.CS_V]


def test_jitted_laws_match_python_functions() -> None:
    """``design1_law``/``design2_law`` jitted vs their ``.py_func`` on random inputs."""
    rng = np.random.default_rng(3)
    for d in (Design1(), Design2(), Design1(anti_windup=False)):
        pn, c = d.arrays()
        for _ in range(200):
            pl, pr = rng.uniform(90e3, 620e3, 2)
            x = rng.uniform(-0.01, 0.51)
            v = rng.normal(0, 0.3)
            fd = rng.uniform(-300, 300)
            dfd = rng.normal(0, 1000)
            cs0 = np.zeros(CL.N_CSTATE)
            cs0[CL.CS_I] = rng.normal(0, 1.0)
            cs1 = cs0.copy()
            if d.kind == 1:
                u0 = CL.design1_law(pl, pr, x, v, fd, dfd, pn, c, cs0, 1e-4)
                u1 = CL.design1_law.py_func(pl, pr, x, v, fd, dfd, pn, c, cs1, 1e-4)
            else:
                u0 = CL.design2_law(pl, pr, fd, pn, c, cs0, 1e-4)
                u1 = CL.design2_law.py_func(pl, pr, fd, pn, c, cs1, 1e-4)
            assert u0 == pytest.approx(u1, rel=1e-12, abs=1e-18)
            np.testing.assert_allclose(cs0, cs1, rtol=1e-12, atol=1e-15)


# ------------------------------------------------------------------------ bad parameters
@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"K": (-1.0, 74.9)}, "K"),
        ({"K": (177.8,)}, "K"),
        ({"K": (float("nan"), 74.9)}, "K"),
        ({"K": (177.8, 0.0)}, "K"),
        ({"P": ((1.0, 0.2), (0.0, 1.0))}, "P"),
        ({"P": ((1.0, 0.0), (0.0, -1.0))}, "P"),
        ({"P": ((1.0, 0.0, 0.0),)}, "P"),
        ({"kappa_rel": -0.1}, "kappa_rel"),
        ({"rate_ref": -1.0}, "rate_ref"),
        ({"h_min": -1.0}, "h_min"),
        ({"alpha_n": 0.9}, "alpha_n"),
        ({"alpha_n": 1.5}, "alpha_n"),
        ({"beta_n": 0.0}, "beta_n"),
        ({"beta_n": -0.7}, "beta_n"),
    ],
)
def test_design1_bad_parameters_raise_config_error(kwargs: dict, word: str) -> None:
    """Each bad Design 1 parameter is refused with a ConfigError naming it."""
    with pytest.raises(ConfigError, match=word):
        Design1(**kwargs)


@pytest.mark.parametrize("kwargs", [{"kp": -1e-6}, {"ki": float("nan")}, {"kp": "1e-5"},
                                    {"ki": float("inf")}])
def test_design2_bad_parameters_raise_config_error(kwargs: dict) -> None:
    """Each bad Design 2 gain is refused with a ConfigError naming it."""
    with pytest.raises(ConfigError, match=next(iter(kwargs))):
        Design2(**kwargs)


def test_controller_state_refuses_non_finite_measurement() -> None:
    """A NaN measurement raises instead of producing a command."""
    ctrl = Design1().controller()
    with pytest.raises(ValueError, match="non-finite"):
        ctrl.command(float("nan"), 300e3, 0.25, 0.0, 0.0, 0.0)
    assert ctrl.cs[CL.CS_I] == 0.0


def test_paper_gains_are_the_defaults() -> None:
    """Design 1 K = [177.8, 74.9]; Design 2 K_p = 11.17e-6 m/N, K_i = 3.21e-6 m/(N s)."""
    assert Design1().K == (177.8, 74.9)
    assert (Design2().kp, Design2().ki) == (11.17e-6, 3.21e-6)


# ------------------------------------------------------- Python face vs the jitted loop
@pytest.mark.parametrize("design", [Design1(), Design2()], ids=["design1", "design2"])
def test_python_face_on_env_matches_jitted_rollout(design: object) -> None:
    """The Python face on the env reproduces the jitted rollout's force traces.

    ``ctrl.action(info)`` stepping PneumaticForce-v0 (frame_skip = 1) from Python gives the
    traces of ``pneumatic_env.rollout.simulate`` on the same plant, reference and noise seed, to
    float tolerance (the action is float32, hence not bit-identical commands).
    """
    n = 5000
    ref = sine(90.0, 1.0)
    _, infos, _ = _env_loop(design, ref, n, noise_seed=11)
    run = simulate(NOMINAL, ref, design, duration=n * NOMINAL.control_period, seed=11)
    steps = infos[1:]
    np.testing.assert_allclose([i["time"] for i in steps], run.column("t"), atol=1e-9)
    np.testing.assert_allclose([i["force_true"] for i in steps], run.column("force_true"),
                               rtol=0, atol=1e-6)
    np.testing.assert_allclose([i["force_measured"] for i in steps],
                               run.column("force_measured"), rtol=0, atol=1e-6)
    np.testing.assert_allclose([i["u_applied"] for i in steps], run.column("command"),
                               rtol=0, atol=1e-6 * UMAX)
    # and the loop is actually tracking (not two identical failures)
    assert force_metrics(run.log, 0.2)[1] < (2.0 if design.kind == 1 else 25.0)  # type: ignore[attr-defined]


def test_action_is_normalised_float32_and_reset_clears() -> None:
    """``action`` returns shape (1,) float32 = u / u_max in [-1, 1]; ``reset`` zeroes cs."""
    env = PneumaticForceEnv("paper_rig")
    _, info = env.reset(seed=0)
    ctrl = Design1().controller()
    info = dict(info, force_ref=400.0)  # a large demand
    a = ctrl.action(info)
    assert a.dtype == np.float32 and a.shape == (1,)
    assert a[0] == pytest.approx(1.0)
    assert env.action_space.contains(a)
    ctrl.cs[CL.CS_I] = 3.0
    ctrl.reset()
    assert not ctrl.cs.any()


def test_design1_from_synthesis_uses_the_lmi_gains_and_p() -> None:
    """K and P of an LMI result drive Design 1, and it still tracks the paper's sine."""
    from baselines.lmi import DRegion, synthesize_gains

    res = synthesize_gains(DRegion.paper())
    d1 = Design1.from_synthesis(res)
    assert d1.K == pytest.approx(tuple(res.K))
    np.testing.assert_allclose(np.asarray(d1.P), res.P, atol=1e-12)
    _, c = d1.arrays()
    pinv = np.linalg.inv(res.P)
    assert c[CL.C_PI11] == pytest.approx(pinv[1, 1]) and c[CL.C_PI10] == pytest.approx(pinv[1, 0])
    ideal = PlantParams(valve_order=0, pressure_noise=0.0, position_noise=0.0,
                        pressure_quantum=0.0, position_quantum=0.0)
    _, rms = simulate(ideal, Reference("sine", 90.0, 1.0), d1, 3.0, noise=False).metrics(1.0)
    assert rms < 1.0


# ---- the one controller factory (pneumatic_env.controllers.factory) -----------------------------------
def test_factory_rules_for_the_model() -> None:
    """PlantParams: ids on that plant, instances kept; NominalModel: everything rebased on it."""
    from pneumatic_env.config import EnvConfig
    from pneumatic_env.controllers.factory import CONTROLLER_IDS, make_controller, make_controllers
    from pneumatic_env.controllers.nominal import nominal_from_config

    rig = PlantParams(stroke=0.4, supply_pressure=7e5)
    d1 = make_controller("design1", rig)
    assert isinstance(d1, Design1) and d1.nominal == rig and d1.K == PAPER_K
    assert (d1.alpha_n, d1.beta_n) == (1.1999, 0.7023)
    own = Design1(K=(300.0, 90.0))
    assert make_controller(own, rig) is own  # an instance carries its own model
    d2 = make_controller({"kind": "design2", "kp": 1e-5}, rig)
    assert isinstance(d2, Design2) and d2.kp == 1e-5 and d2.nominal == rig
    with pytest.raises(ConfigError, match="gains only"):
        make_controller({"kind": "design1", "beta_n": 0.9}, rig)
    nom = nominal_from_config(EnvConfig(plant=rig))
    re1 = make_controller(own, nom)
    assert re1.K == (300.0, 90.0) and re1.nominal == nom.plant  # gains kept, model swapped
    assert isinstance(make_controller("none", nom), ZeroController)
    with pytest.raises(ConfigError, match="design1_tuned"):
        make_controller("design1_tuned", nom)
    with pytest.raises(ConfigError, match="must be one of"):
        make_controller("design3", rig)
    both = make_controllers(["design2", "design1"], rig)
    assert list(both) == ["design2", "design1"] and both["design1"].nominal == nom.plant
    assert set(CONTROLLER_IDS) == {"design1", "design2", "design1_tuned", "design1_adaptive", "design1_preview",
                                   "design1_preview_ff", "none"}


def test_old_factory_names_are_the_factory() -> None:
    """pneumatic_env.residual and the hardware loop build the very controller the factory builds."""
    from pneumatic_env.controllers.factory import controller_state, make_controller
    from pneumatic_env.hardware.loop import make_base_controller as hw_make
    from pneumatic_env.residual import make_base_controller

    rig = PlantParams(mass=1.0)
    for spec in ("design1", "design2", {"kind": "design1", "K": [300.0, 90.0]}):
        a, b = make_base_controller(spec, rig).arrays(), make_controller(spec, rig).arrays()
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
        h, f = hw_make(spec, rig), controller_state(spec, rig)
        assert np.array_equal(h.c, f.c) and np.array_equal(h.pn, f.pn)
    assert hw_make(None, rig) is None
    with pytest.raises(ConfigError, match="must be 'design1'"):
        make_base_controller("none", rig)
