"""Named signals: observation names/units and dt on every env; the info table in docs/model.md."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_env  # noqa: F401  (registers the ids)
from pneumatic_env.env import INFO_KEYS
from pneumatic_env.hardware.env import HARDWARE_INFO_KEYS
from pneumatic_env.signals import INFO_DOC, info_table, to_physical

ROOT = Path(__file__).resolve().parent.parent


def _hardware_env(base=None):
    from tests.test_hardware import fake_env

    return fake_env(base=base)[0]


@pytest.mark.parametrize("make", [
    lambda: gym.make("PneumaticForce-v0"),
    lambda: gym.make("PneumaticForce-v0", frame_skip=10, preview_steps=3, max_episode_steps=100),
    lambda: gym.make("PneumaticForceResidual-v0"),
    lambda: _hardware_env(),
    lambda: _hardware_env("design1"),
], ids=["sim", "sim-preview", "residual", "hardware", "hardware-residual"])
def test_names_match_the_observation_and_dt_is_the_agent_period(make) -> None:
    env = make()
    try:
        u = env.unwrapped
        assert len(u.observation_names) == env.observation_space.shape[0] == len(u.observation_units)
        assert len(set(u.observation_names)) == len(u.observation_names)
        assert u.dt == pytest.approx(u.config.frame_skip * u.config.plant.control_period)
        obs, _ = env.reset(seed=0)
        for _ in range(5):
            obs, *_, info = env.step(np.full(1, 0.05, np.float32))
        phys = dict(zip(u.observation_names, to_physical(obs, u.observation_spec), strict=True))
        for key in ("force_measured", "force_ref", "force_error", "p_left_measured", "p_right_measured",
                    "x_measured", "v_filtered", "u_base"):
            if key in phys:
                assert phys[key] == pytest.approx(info[key], rel=1e-5, abs=1e-6 * max(1.0, abs(info[key])))
        assert phys["previous_action"] == pytest.approx(0.05, abs=1e-7)
    finally:
        env.close()


def test_vector_envs_share_the_single_env_names() -> None:
    single = gym.make("PneumaticForceResidual-v0")
    vec = gym.make_vec("PneumaticForceResidual-v0", num_envs=2, vectorization_mode="vector_entry_point")
    sim = gym.make_vec("PneumaticForce-v0", num_envs=2, vectorization_mode="vector_entry_point")
    try:
        assert vec.unwrapped.observation_names == single.unwrapped.observation_names
        assert vec.unwrapped.dt == pytest.approx(1e-3) and sim.unwrapped.dt == pytest.approx(1e-4)
        assert len(sim.unwrapped.observation_names) == sim.single_observation_space.shape[0]
    finally:
        for e in (single, vec, sim):
            e.close()


def test_every_info_key_is_documented_and_docs_carry_the_table() -> None:
    assert set(HARDWARE_INFO_KEYS) | set(INFO_KEYS) | {"plant", "reference"} <= set(INFO_DOC)
    text = (ROOT / "docs" / "model.md").read_text()
    assert info_table() in text, "regenerate: python -c 'from pneumatic_env.signals import info_table; print(info_table())'"
