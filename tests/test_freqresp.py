"""evaluation.freqresp: stepped sines through the nonlinear plant."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from evaluation.freqresp import (
    closed_loop_response,
    estimate_response,
    open_loop_response,
    sine_coefficients,
)
from pneumatic_env.cli import main as cli_main
from pneumatic_env.config import load_config
from pneumatic_env.exceptions import ConfigError

PLANT = load_config("paper_rig").plant


def test_sine_fit_known_answer_and_coherence() -> None:
    t = np.arange(20000) * 1e-4
    f = 7.3
    u = 2.0 * np.cos(2 * np.pi * f * t)
    y = 5.0 + 3.0 * t + 0.5 * np.cos(2 * np.pi * f * t - 0.7)  # offset + drift + response
    U = sine_coefficients(t, u, f, 4)
    assert np.allclose(U, 2.0, atol=1e-9)
    H, coh, au, ay = estimate_response(t, u, t, y, f, 4)
    assert abs(H) == pytest.approx(0.25, rel=1e-9)
    assert np.angle(H) == pytest.approx(-0.7, abs=1e-9)
    assert coh == pytest.approx(1.0, abs=1e-12) and au == pytest.approx(2.0) and ay == pytest.approx(0.5)
    # a response that changes between segments lowers the coherence
    y2 = np.where(t < 1.0, 0.5, 0.1) * np.cos(2 * np.pi * f * t)
    _, coh2, _, _ = estimate_response(t, u, t, y2, f, 4)
    assert coh2 < 0.8
    with pytest.raises(ConfigError):
        sine_coefficients(t[:10], u[:10], f, 4)


def test_open_loop_small_amplitude_matches_the_linearization() -> None:
    fr = open_loop_response(PLANT, np.array([5.0, 40.0]), 2.0, noise=False, linear=True, segments=2,
                            settle_periods=1.0)
    d = fr.difference(50.0)
    assert d["max_gain_diff_db"] < 0.3 and d["max_phase_diff_deg"] < 2.0
    assert np.all(fr.coherence > 0.999)
    assert np.allclose(fr.output_amplitude, 2.0, rtol=0.05)  # the requested force amplitude


def test_closed_loop_design2_matches_its_linear_model_and_large_amplitude_differs() -> None:
    freqs = np.array([5.0, 30.0])
    small = closed_loop_response(PLANT, "design2", freqs, 2.0, noise=False, linear=True, segments=2,
                                 settle_periods=1.0)
    assert small.difference(50.0)["max_gain_diff_db"] < 0.3
    big = closed_loop_response(PLANT, "design2", freqs, 150.0, noise=False, linear=True, segments=2,
                               settle_periods=1.0)
    assert big.difference(50.0)["max_gain_diff_db"] > 1.0  # friction breaks away, flows saturate


def test_closed_loop_of_the_shipped_policy_runs() -> None:
    from pathlib import Path

    from agents.policy import load_policy

    pol = load_policy(Path(__file__).resolve().parent.parent / "history" / "policies" / "residual_ppo")
    fr = closed_loop_response(PLANT, "policy", np.array([10.0]), 5.0, noise=False, policy=pol,
                              segments=2, settle_periods=1.0)
    assert fr.loop == "policy" and 0.5 < abs(fr.response[0]) < 2.0 and fr.coherence[0] > 0.99
    with pytest.raises(ConfigError, match="linear"):
        closed_loop_response(PLANT, "policy", np.array([10.0]), policy=pol, linear=True, segments=2)


def test_bad_inputs() -> None:
    with pytest.raises(ConfigError, match="frequencies"):
        open_loop_response(PLANT, np.array([6000.0]))
    with pytest.raises(ConfigError, match="amplitude"):
        open_loop_response(PLANT, np.array([5.0]), -1.0)
    with pytest.raises(ConfigError, match="loop"):
        closed_loop_response(PLANT, "design3", np.array([5.0]))
    with pytest.raises(ConfigError, match="policy"):
        closed_loop_response(PLANT, "policy", np.array([5.0]))


def test_cli_writes_csv_png_json(tmp_path, capsys) -> None:
    out = tmp_path / "fr"
    rc = cli_main(["freqresp", "--loop", "open,design1", "--fmin", "20", "--fmax", "40", "--points", "2",
                   "--segments", "2", "--linear", "--no-noise", "--output", str(out)])
    assert rc == 0
    for name in ("bode_open.png", "bode_closed.png", "freqresp_open.csv", "freqresp_design1.csv", "freqresp.json"):
        assert (out / name).stat().st_size > 0
    rows = list(csv.DictReader((out / "freqresp_open.csv").open()))
    assert [float(r["frequency_hz"]) for r in rows] == pytest.approx([20.0, 40.0])
    for r in rows:
        assert math.isfinite(float(r["gain_db"])) and 0 <= float(r["coherence"]) <= 1
        assert abs(float(r["gain_db"]) - float(r["linear_gain_db"])) < 0.5
    summary = json.loads((out / "freqresp.json").read_text())
    assert "vs_linear" in summary["loops"]["design1"]
    assert "max |gain diff|" in capsys.readouterr().out
    assert cli_main(["freqresp", "--loop", "nope", "--output", str(out)]) == 2
