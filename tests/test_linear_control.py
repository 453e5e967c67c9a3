"""baselines.linear_control: controllers as LTI objects, margins, closed loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.linear_control import (
    closed_loop_response,
    closed_loop_tf,
    controller_tf,
    linear_design,
    loop_margins,
    loop_response,
    loop_tf,
    margins_report,
    zoh_factor,
)
from pneumatic_env import kernel as K
from pneumatic_env.config import load_config
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.linearization import linear_model

PLANT = load_config("paper_rig").plant


def test_design2_phase_margin_known_answer_on_an_integrating_plant() -> None:
    """Blocked piston, ideal valve: G_F = b/s exactly, L = (K_p s + K_i) b / s^2 times the hold.

    |L(j w_c)| = 1 gives w_c^2 = b^2 K_p^2 / 2 + sqrt(b^4 K_p^4 / 4 + b^2 K_i^2), and the
    phase margin is atan(K_p w_c / K_i) - w_c T / 2 (the hold's delay).
    """
    plant = PLANT.replace(load_mode="motion", motion_amplitude=0.0, valve_order=0)
    lm = linear_model(plant)
    op = lm.op
    b = plant.beta * K.force_h(op.p_left, op.p_right, op.x, 1.0, plant.to_array())
    d2 = Design2(nominal=plant)
    kp, ki = d2.kp, d2.ki
    wc = math.sqrt(b * b * kp * kp / 2 + math.sqrt(b**4 * kp**4 / 4 + b * b * ki * ki))
    pm = math.degrees(math.atan(kp * wc / ki) - wc * plant.control_period / 2)
    m = loop_margins(linear_design(d2, lm), lm)
    assert m["gain_crossover_hz"] == pytest.approx(wc / (2 * math.pi), rel=1e-3)
    assert m["phase_margin_deg"] == pytest.approx(pm, abs=0.05)


@pytest.mark.parametrize("design", [Design1(nominal=PLANT), Design2(nominal=PLANT)], ids=["design1", "design2"])
def test_margins_agree_with_python_control(design) -> None:
    control = pytest.importorskip("control")
    lm = linear_model(PLANT)
    ld = linear_design(design, lm)
    ours = loop_margins(ld, lm)
    gm, pm, _, wpc, wgc = control.stability_margins(loop_tf(ld, lm))[:5]
    assert 20 * math.log10(gm) == pytest.approx(ours["gain_margin_db"], abs=0.05)
    assert pm == pytest.approx(ours["phase_margin_deg"], abs=0.05)
    assert wgc / (2 * math.pi) == pytest.approx(ours["gain_crossover_hz"], rel=1e-3)
    assert wpc / (2 * math.pi) == pytest.approx(ours["phase_crossover_hz"], rel=1e-3)
    # the closed loop object and the numpy response are one model
    f = np.array([0.3, 3.0, 30.0, 90.0])
    T = closed_loop_tf(ld, lm)
    ss_resp = np.array([T(2j * math.pi * fk) for fk in f]).ravel()
    np_resp = closed_loop_response(ld, lm, f)
    assert np.allclose(np.abs(ss_resp), np.abs(np_resp), rtol=2e-3)  # Pade vs exact hold
    assert np.allclose(np.angle(ss_resp), np.angle(np_resp), atol=2e-3)
    assert np.all(np.real(T.poles()) < 0)  # stable, no marginal leftover modes
    # L is in the negative-feedback convention: feedback(L, 1) has the closed loop's poles
    fb = np.sort_complex(control.feedback(loop_tf(ld, lm), 1).poles())
    assert np.allclose(fb, np.sort_complex(T.poles()), rtol=1e-6)
    # T = fwd / (1 + L): at low frequency the integral action gives unity gain
    assert abs(np_resp[0]) == pytest.approx(1.0, abs=0.02)


def test_design1_linear_core_gains() -> None:
    lm = linear_model(PLANT)
    d1 = Design1(nominal=PLANT)
    ld = linear_design(d1, lm)
    op = lm.op
    pn = PLANT.to_array()
    h = 0.5 * (K.force_h(op.p_left, op.p_right, op.x, 1.0, pn) + K.force_h(op.p_left, op.p_right, op.x, -1.0, pn))
    bh = d1.beta_n * h
    assert ld.kp == pytest.approx(d1.K[1] / bh) and ld.ki == pytest.approx(d1.K[0] / bh)
    assert ld.kff == pytest.approx(1 / bh)
    # around the loop the PI core is (beta / beta_n) (K_2 s + K_1) / s^2 well below the valve
    f = np.array([0.5])
    loop = loop_response(ld, lm, f)[0]
    s = 2j * math.pi * f[0]
    assert loop == pytest.approx(PLANT.beta / d1.beta_n * (d1.K[1] * s + d1.K[0]) / s**2, rel=0.05)


def test_controller_tf_and_report() -> None:
    control = pytest.importorskip("control")
    ld = linear_design(Design2(nominal=PLANT), linear_model(PLANT))
    c = controller_tf(ld)
    assert isinstance(c, control.TransferFunction)
    assert c(2j * math.pi * 1.0) == pytest.approx(ld.kp + ld.ki / (2j * math.pi), rel=1e-9)
    rep = margins_report(PLANT, {"design1": {"synthesised": {"K": [155.1, 64.2]}}})
    assert set(rep) == {"design1 paper K", "design2 paper", "design1 synthesised K"}
    assert all(r["phase_margin_deg"] > 30 for r in rep.values())


def test_zoh_factor() -> None:
    z = zoh_factor(np.array([50.0]), 1e-4)[0]
    assert np.degrees(np.angle(z)) == pytest.approx(-0.9, abs=1e-6)
    assert abs(z) == pytest.approx(1.0, abs=1e-4)
