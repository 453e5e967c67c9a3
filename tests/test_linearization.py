"""pneumatic_env.linearization: the linear model against the nonlinear kernel's derivatives."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from pneumatic_env import kernel as K
from pneumatic_env.config import load_config
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.linearization import (
    balance_pressure,
    linear_model,
    linearize,
    operating_point,
)
from pneumatic_env.params import PlantParams

PLANT = load_config("paper_rig").plant


def _f(plant: PlantParams, y: np.ndarray, u: float = 0.0) -> np.ndarray:
    dy = np.zeros(K.N_CONT)
    K.derivatives(y, 0.0, u, plant.to_array(), dy)
    return dy


def _random_points(n: int, seed: int) -> list:
    rng = np.random.default_rng(seed)
    pts = []
    while len(pts) < n:
        x = rng.uniform(0.02, 0.48)
        pl, pr = rng.uniform(1.5e5, 5.8e5, 2)
        v0 = float(rng.choice([0.0, 0.05, -0.1]))
        try:
            pts.append(operating_point(PLANT, x0=x, v0=v0, p_left=pl, p_right=pr))
        except ConfigError:  # friction cannot hold that force at rest: not an equilibrium
            continue
    return pts


def test_smooth_directions_predict_the_kernel_at_random_points() -> None:
    """A dy = f(y0 + dy) - f(y0) for random small perturbations (v too where v0 != 0)."""
    rng = np.random.default_rng(1)
    for op in _random_points(12, 0):
        lm = linear_model(PLANT, op)
        assert lm.fd_error < 1e-6
        y0 = op.state()
        scales = np.array([0.5, 1.0, 6e5, 6e5, 5e-4, 2e-3, 1.0])
        for _ in range(3):
            d = rng.standard_normal(K.N_CONT) * scales * 1e-7
            if op.v == 0.0:
                d[K.S_V] = 0.0  # v and the spool have a kink at 0: tested one-sidedly below
            d[K.S_SP] = 0.0
            exact = _f(PLANT, y0 + d) - _f(PLANT, y0)
            pred = lm.A @ d
            assert np.allclose(pred, exact, rtol=1e-4, atol=1e-9 * np.max(np.abs(exact)) + 1e-12)


def test_spool_kink_one_sided_and_mean() -> None:
    """At u = 0 the valve's one-sided slopes are the kernel's, 'mean' is their average."""
    for op in _random_points(6, 2):
        y0 = op.state()
        cols = {}
        for side, sgn in (("positive", 1.0), ("negative", -1.0)):
            lm = linear_model(PLANT, op, valve_side=side)
            j = lm.states.index("spool")
            h = sgn * 1e-9
            y = y0.copy()
            y[K.S_SP] += h
            exact = (_f(PLANT, y) - _f(PLANT, y0)) / h
            assert np.allclose(lm.A[:, j], exact, rtol=1e-6, atol=1e-3)
            cols[side] = lm.A[:, j]
        mean = linear_model(PLANT, op).A[:, j]
        assert np.allclose(mean, 0.5 * (cols["positive"] + cols["negative"]), rtol=1e-9)


def test_velocity_kink_of_lugre_is_the_mean_slope() -> None:
    """dz/dt = v - sigma_0 |v| z / phi: one-sided slopes 1 -+ sigma_0 z / phi, mean 1."""
    op = operating_point(PLANT, force=30.0)
    assert op.z != 0
    lm = linear_model(PLANT, op)
    iz, iv = lm.states.index("z"), lm.states.index("v")
    assert lm.A[iz, iv] == pytest.approx(1.0, rel=1e-6)
    y0 = op.state()
    y = y0.copy()
    y[K.S_V] = 1e-9
    fwd = (_f(PLANT, y) - _f(PLANT, y0))[K.S_Z] / 1e-9
    phi = PLANT.static_friction  # at v = 0
    assert fwd == pytest.approx(1.0 - PLANT.lugre_stiffness * op.z / phi, rel=1e-5)


def test_analytic_entries() -> None:
    op = operating_point(PLANT, x0=0.2, force=20.0)
    lm = linear_model(PLANT, op, valve_side="positive")
    A, s = lm.A, lm.states.index
    p = PLANT
    vl = p.dead_volume_left + p.area_left * op.x
    assert A[s("p_left"), s("v")] == pytest.approx(-p.alpha * op.p_left * p.area_left / vl, rel=1e-6)
    assert A[s("v"), s("p_left")] == pytest.approx(p.area_left / p.mass, rel=1e-6)
    assert A[s("v"), s("z")] == pytest.approx(-p.lugre_stiffness / p.mass, rel=1e-6)
    assert A[s("v"), s("v")] == pytest.approx(-(p.lugre_damping + p.viscous_friction) / p.mass, rel=1e-6)
    # valve: beta sqrt(R T) W f(P_l, P_s) / V_l for u > 0
    pa = p.to_array()
    k = p.beta * math.sqrt(p.gas_constant * p.ambient_temperature) * p.port_width
    assert A[s("p_left"), s("spool")] == pytest.approx(k * K.flow(op.p_left, p.supply_pressure, pa) / vl, rel=1e-6)
    wn = 2 * math.pi * p.valve_frequency
    assert lm.B[s("spool_rate"), 0] == pytest.approx(wn * wn, rel=1e-6)


def test_balance_pressure_makes_the_valve_smooth() -> None:
    pb = balance_pressure(PLANT)
    pa = PLANT.to_array()
    assert K.flow(pb, PLANT.supply_pressure, pa) == pytest.approx(-K.flow(pb, PLANT.exhaust_pressure, pa), rel=1e-9)
    op = operating_point(PLANT)
    assert op.p_left == pytest.approx(pb) and op.p_right == pytest.approx(pb)
    pos = linear_model(PLANT, op, valve_side="positive").A
    neg = linear_model(PLANT, op, valve_side="negative").A
    assert np.allclose(pos, neg, rtol=1e-6)


def test_operating_point_for_a_force_and_its_refusals() -> None:
    op = operating_point(PLANT, force=25.0, p_mean=3e5)
    assert op.force(PLANT) == pytest.approx(25.0)
    assert 0.5 * (op.p_left + op.p_right) == pytest.approx(3e5)
    assert PLANT.lugre_stiffness * op.z == pytest.approx(25.0)  # friction holds the piston
    assert np.allclose(linear_model(PLANT, op).drift, 0.0, atol=1e-6)  # an equilibrium
    with pytest.raises(ConfigError, match="static friction"):
        operating_point(PLANT, force=200.0)
    with pytest.raises(ConfigError, match="stop"):
        operating_point(PLANT, x0=0.0)
    with pytest.raises(ConfigError, match="both"):
        operating_point(PLANT, p_left=3e5)
    with pytest.raises(ConfigError, match="finite"):
        operating_point(PLANT, force=float("nan"))
    with pytest.raises(ConfigError, match="valve_side"):
        linear_model(PLANT, valve_side="up")


def test_blocked_piston_and_ideal_valve_drop_states() -> None:
    blocked = PLANT.replace(load_mode="motion", motion_amplitude=0.0, valve_order=0)
    lm = linear_model(blocked)
    assert lm.states == ("p_left", "p_right")
    # force rate per metre of spool: beta h (eq. 10) at the operating point
    op = lm.op
    h = K.force_h(op.p_left, op.p_right, op.x, 1.0, blocked.to_array())
    g = lm.frequency_response(np.array([1.0]))[0] * 2j * math.pi
    assert g.real == pytest.approx(blocked.beta * h, rel=1e-6)
    with pytest.raises(ConfigError, match="blocked"):
        linear_model(PLANT.replace(load_mode="motion", motion_amplitude=0.01))


def test_linearize_returns_a_named_statespace() -> None:
    control = pytest.importorskip("control")
    sys_ = linearize(PLANT, x0=0.25, force=10.0)
    assert isinstance(sys_, control.StateSpace)
    import pneumatic_env

    assert pneumatic_env.linearize is linearize  # the package-level name
    assert sys_.input_labels == ["spool_command"]
    assert sys_.output_labels == ["force", "p_left", "p_right", "x", "v"]
    assert sys_.state_labels == ["x", "v", "p_left", "p_right", "z", "spool", "spool_rate"]
    assert sys_.units["force"] == "N" and sys_.units["spool_command"] == "m"
    f = np.array([0.5, 5.0, 50.0])
    ours = sys_.linear_model.frequency_response(f)
    theirs = np.array([sys_(2j * math.pi * fk)[0, 0] for fk in f])
    assert np.allclose(ours, theirs, rtol=1e-8)
    # the reduced force model has the same response
    red = sys_.linear_model.restricted(("force", "v"))
    assert "x" not in red.states and "p_sum" not in red.states
    assert np.allclose(red.frequency_response(f), ours, rtol=1e-8)


def test_core_imports_without_python_control() -> None:
    code = (
        "import sys; sys.modules['control'] = None\n"
        "import pneumatic_env, pneumatic_env.env, pneumatic_env.linearization, evaluation.freqresp, "
        "baselines.linear_control, evaluation.step_response\n"
        "from pneumatic_env.linearization import linearize\n"
        "from pneumatic_env.params import PlantParams\n"
        "try:\n    linearize(PlantParams())\nexcept ImportError as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "[control]" in out.stdout
