"""The distilled gain-space residual (agents.distill): teacher, data, export, refusals.

Guards: the teacher's action is log(beta_n / beta(t)) / log(scale) of every sub-env; a tiny
DAgger run writes a policy folder that ``load_policy`` reads back and that runs in the
gain space; bad settings, a non-gain config, an occupied output folder and plant seeds beyond
the training range are refused before any compute.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from agents.distill import DistillSettings, distill, teacher_action
from agents.policy import load_policy
from agents.residual import ResidualForceVectorEnv
from pneumatic_env.exceptions import ConfigError

ROOT = Path(__file__).resolve().parent.parent
GAIN = ROOT / "configs" / "train" / "residual_gain.yaml"


def test_teacher_action_is_the_exact_model_correction() -> None:
    venv = ResidualForceVectorEnv(num_envs=3, config="wide_full", residual_space="gain", residual_scale=10.0)
    venv.reset(seed=[1, 2, 3])
    venv.step(np.zeros((3, 1), dtype=np.float32))
    betas = np.array([p.beta for p in venv.plants])
    a = teacher_action(venv)
    # beta(t) varies by at most beta_variation (<= 0.1 in wide_full) about the plant's beta
    expect = np.clip(np.log10(0.7023 / betas), -1, 1)
    assert np.all(np.abs(a - expect) <= math.log10(1.1) + 1e-9)
    assert np.all(np.abs(a) <= 1.0)
    venv.close()


def test_tiny_distillation_writes_a_loadable_gain_policy(tmp_path: Path) -> None:
    out = tmp_path / "pol"
    s = DistillSettings(rounds=1, episodes=1, n_envs=4, epochs=1, steps=60, batch_size=64)
    summary = distill(GAIN, out, s, progress=False)
    assert [r["driver"] for r in summary["rounds"]] == ["teacher", "student"]
    assert summary["rounds"][1]["samples"] == 2 * 4 * 30
    pol = load_policy(out)
    assert pol.env_kwargs["residual_space"] == "gain" and pol.history_frames == 16
    env = pol.make_env()
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(5):
        act = pol.predict(obs)
        assert act.shape == (1,) and -1.0 <= act[0] <= 1.0
        obs, *_ = env.step(act.astype(np.float32))
    env.close()
    assert json.loads((out / "distill.json").read_text())["agent_steps"] == 2 * 60 * 4


def test_distill_refuses_bad_input_before_compute(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="residual_space 'gain'"):
        distill(ROOT / "configs" / "train" / "residual_v.yaml", tmp_path / "a", DistillSettings(steps=5), progress=False)
    occupied = tmp_path / "b"
    occupied.mkdir()
    (occupied / "keep.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not empty"):
        distill(GAIN, occupied, DistillSettings(steps=5), progress=False)
    assert (occupied / "keep.txt").read_text() == "mine"
    with pytest.raises(ConfigError, match="training-seed limit"):
        distill(GAIN, tmp_path / "c", DistillSettings(seed=690, n_envs=64), progress=False)
    for bad in ({"rounds": -1}, {"noise": 2.0}, {"epochs": 0}, {"steps": 0}, {"learning_rate": float("nan")}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            DistillSettings(**bad)


def test_shipped_residual_gain_loads_and_runs_on_sim_and_vector_envs() -> None:
    """Regression: the shipped policy loads, acts in the gain space, and the vector env agrees."""
    pol = load_policy(ROOT / "policies" / "residual_gain")
    assert pol.env_kwargs["residual_space"] == "gain" and pol.meta["algo"] == "distill"
    env = pol.make_env()
    venv = pol.make_vector_env(1, max_episode_steps=None)
    obs, _ = env.reset(seed=4)
    obs_v, _ = venv.reset(seed=4)
    assert np.array_equal(obs_v[0], obs)
    pol.reset()
    acts = []
    for _ in range(30):
        a = pol.predict(obs[None, :])[0].astype(np.float32)
        acts.append(float(a[0]))
        obs, _, term, trunc, info = env.step(a)
        obs_v, *_ = venv.step(a[None, :])
        assert np.array_equal(obs_v[0], obs) and not term
    assert np.all(np.isfinite(acts)) and max(abs(x) for x in acts) > 0.0  # it acts, within [-1, 1]
    env.close()
    venv.close()
