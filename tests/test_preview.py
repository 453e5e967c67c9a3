"""The preview controllers: design1_preview (jump rule) and design1_preview_ff (+ ZPETC feedforward)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as sg

from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.controllers.nominal import nominal_model
from pneumatic_env.controllers.tuned import tuned_design1
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.preview import next_jump_cached, zpetc_taps
from pneumatic_env.references import Reference, next_jump
from pneumatic_env.rollout import simulate

PRESET = "paper_rig"


@pytest.fixture(scope="module")
def nom():
    return nominal_model(PRESET)


@pytest.fixture(scope="module")
def ctrls(nom):
    return {i: make_controller(i, nom, preset=PRESET)
            for i in ("design1_adaptive", "design1_preview", "design1_preview_ff")}


def test_preview_rows_are_design1_adaptive_with_the_presets_tuned_gains(nom, ctrls):
    base = tuned_design1(PRESET, nom, adaptive=True)
    for cid in ("design1_preview", "design1_preview_ff"):
        d = ctrls[cid]
        assert d.adaptive and d.jump_rule and d.K == base.K and d.kappa_rel == base.kappa_rel
        assert d.feedforward == (cid == "design1_preview_ff")


def test_preset_without_tuned_gains_has_no_preview_row():
    with pytest.raises(ConfigError, match="no tuned gains"):
        make_controller("design1_preview", nominal_model("wide"), preset="wide")


def test_tooth_peak_below_design1_adaptive(nom, ctrls):
    ref = Reference("tooth", 90.0, 1.0)
    pk = {i: simulate(nom.plant, ref, ctrls[i], 2.0, 0).metrics(1.0)[0] for i in ("design1_adaptive", "design1_preview")}
    # the 180 N drop met half-way: well below the drop itself, where the base's peak sits
    assert pk["design1_preview"] < 0.7 * pk["design1_adaptive"]
    assert pk["design1_adaptive"] > 170.0


def test_sine_bit_identical_to_design1_adaptive(nom, ctrls):
    ref = Reference("sine", 90.0, 2.0)
    a = simulate(nom.plant, ref, ctrls["design1_adaptive"], 1.5, 3).log
    b = simulate(nom.plant, ref, ctrls["design1_preview"], 1.5, 3).log
    assert np.array_equal(a, b)


def test_feedforward_removes_the_valve_lag_on_a_fast_sine(nom, ctrls):
    ref = Reference("sine", 90.0, 5.0)
    rms = {i: simulate(nom.plant, ref, ctrls[i], 2.0, 0, noise=False).metrics(1.0)[1]
           for i in ("design1_adaptive", "design1_preview_ff")}
    assert rms["design1_preview_ff"] < 0.7 * rms["design1_adaptive"]


@pytest.mark.parametrize("order,freq,zeta", [(2, 100.0, 0.7), (2, 40.0, 1.0), (1, 80.0, 0.0)])
def test_zpetc_taps_unit_gain_and_zero_phase(order, freq, zeta):
    T = 1e-4
    j0, w = zpetc_taps(order, freq, zeta, T)
    assert abs(w.sum() - 1.0) < 1e-9
    wn = 2 * np.pi * freq
    sys = ([wn], [1, wn]) if order == 1 else ([wn * wn], [1, 2 * zeta * wn, wn * wn])
    num, den, _ = sg.cont2discrete(sys, T, method="zoh")
    for f in (1.0, 5.0, 20.0):
        z = np.exp(1j * 2 * np.pi * f * T)
        valve = np.polyval(num.ravel(), z) / np.polyval(den, z)
        ff = sum(wk * z ** (j0 + k) for k, wk in enumerate(w))
        total = valve * ff
        assert abs(np.angle(total)) < 1e-6  # zero phase error
        assert abs(abs(total) - 1.0) < 0.05  # gain error of order (omega T)^2
        assert abs(np.angle(valve)) > 2e-3 * f  # the valve alone lags


def test_zpetc_taps_order0_and_bad_input():
    assert zpetc_taps(0, 100.0, 0.7, 1e-4)[1].tolist() == [1.0]
    with pytest.raises(ValueError):
        zpetc_taps(2, 0.0, 0.7, 1e-4)


@pytest.mark.parametrize("ref", [Reference("tooth", 90.0, 1.0), Reference("step", 60.0, t_step=0.5),
                                 Reference("square", 50.0, 3.0, phase=0.3)])
def test_next_jump_cached_matches_next_jump(ref):
    r = ref.to_array()
    st = np.zeros(5)
    found = 0
    for k in range(12000):
        t = k * 1e-4
        j1, tj1 = next_jump_cached(r, t, 0.04, 40.0, st)
        j0, tj0, _ = next_jump(r, t, 0.04, 40.0)
        assert j1 == pytest.approx(j0, abs=1e-9)
        assert tj1 == pytest.approx(tj0, abs=1e-9)
        found += j0 != 0.0
    assert found > 0


def test_preview_controller_has_no_step_by_step_face(ctrls):
    with pytest.raises(ConfigError, match="preview"):
        ctrls["design1_preview"].controller()
