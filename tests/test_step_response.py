"""evaluation.step_response: step metrics (known answers) and simulated steps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evaluation.step_response import step_metrics, step_response
from evaluation.step_response import step_response as rollout_step_response
from pneumatic_env.cli import main as cli_main
from pneumatic_env.exceptions import ConfigError


def test_first_order_known_answer() -> None:
    """y = 1 - exp(-t/tau): rise time tau ln 9, settling (2 %) tau ln 50, no overshoot."""
    tau = 0.05
    t = np.linspace(0.0, 1.0, 200001)
    m = step_metrics(t, 1 - np.exp(-t / tau), 0.0, 1.0)
    assert m.rise_time == pytest.approx(tau * math.log(9), rel=1e-4)
    assert m.settling_time == pytest.approx(tau * math.log(50), rel=1e-4)
    assert m.overshoot_pct == 0.0
    assert m.final_error == pytest.approx(0.0, abs=1e-6)


def test_second_order_known_answer_with_offset_and_negative_step() -> None:
    """Underdamped: overshoot 100 exp(-pi zeta / sqrt(1 - zeta^2)) %, peak at pi / w_d."""
    zeta, wn = 0.4, 30.0
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.linspace(0.0, 2.0, 400001)
    unit = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    m = step_metrics(t + 0.1, 10.0 - 4.0 * unit, 10.0, 6.0, t_step=0.1)  # 10 N -> 6 N at 0.1 s
    assert m.overshoot_pct == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    assert m.peak == pytest.approx(6.0 - 4.0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-6)
    # settling: the envelope bound 4 / (zeta wn) is an upper bound on the 2 % time
    assert 0 < m.settling_time < 4 / (zeta * wn)


def test_refusals() -> None:
    t = np.linspace(0, 1, 10)
    with pytest.raises(ConfigError, match="non-zero"):
        step_metrics(t, t, 1.0, 1.0)
    with pytest.raises(ConfigError, match="increasing"):
        step_metrics(t[::-1], t, 0.0, 1.0)
    with pytest.raises(ConfigError, match="finite"):
        step_metrics(t, np.full(10, np.nan), 0.0, 1.0)
    with pytest.raises(ConfigError, match="controller"):
        step_response("pid")


def test_simulated_steps_agree_with_the_linearized_loops() -> None:
    control = pytest.importorskip("control")
    from baselines.linear_control import closed_loop_tf, linear_design
    from pneumatic_env.config import load_config
    from pneumatic_env.controllers.design2 import Design2
    from pneumatic_env.linearization import linear_model

    plant = load_config("paper_rig").plant
    res = rollout_step_response("design2", plant, 20.0, duration=0.4)
    lm = linear_model(plant, p_mean=plant.initial_pressure_left)
    sys_ = closed_loop_tf(linear_design(Design2(nominal=plant), lm), lm, feedforward=False)
    tt = np.linspace(0, 0.3, 3001)
    y = 20.0 * np.asarray(control.step_response(sys_, T=tt).outputs).ravel()
    lin = step_metrics(tt, y, 0.0, 20.0)
    assert res.metrics.rise_time == pytest.approx(lin.rise_time, rel=0.05)
    assert res.metrics.settling_time == pytest.approx(lin.settling_time, rel=0.1)
    d1 = step_response("design1", plant, 20.0, duration=0.3)
    assert d1.metrics.rise_time < res.metrics.rise_time  # Design 1 is the faster loop


def test_cli(tmp_path, capsys) -> None:
    rc = cli_main(["step", "--controller", "design1", "--duration", "0.2", "--output", str(tmp_path)])
    assert rc == 0
    assert (tmp_path / "step.png").stat().st_size > 0
    assert "design1" in (tmp_path / "step.csv").read_text()
    assert "rise [ms]" in capsys.readouterr().out
