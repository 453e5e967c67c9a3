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


# ---- the observation layout: one definition (pneumatic_env.signals.OBSERVATION_SLOTS) --------
_OPTIONS = [{}, {"preview_steps": 3}, {"base_obs": "model_rate"},
            {"preview_steps": 2, "beta_estimate": True, "rate_limits": True, "jump_preview": 0.05}]


@pytest.mark.parametrize("options", _OPTIONS, ids=["plain", "preview", "model-rate", "all-extras"])
def test_the_residual_env_fills_every_entry_where_the_layout_says(options) -> None:
    """Each named entry, mapped back to SI, is the quantity the loop reports at that index."""
    from pneumatic_env import closed_loop as CL
    from pneumatic_env.references import next_jump, ref_eval
    from pneumatic_env.signals import OBS_BASE, OBS_FORCE_ERROR, OBS_FORCE_REF, OBS_PREV_ACTION

    env = gym.make("PneumaticForceResidual-v0", **options)
    try:
        u = env.unwrapped
        lay = u.observation_layout
        assert lay.size == env.observation_space.shape[0] and lay.names == u.observation_names
        env.reset(seed=1)
        for _ in range(30):
            obs, *_, info = env.step(np.full(1, 0.1, np.float32))
        phys = to_physical(obs, lay)
        cfg = u.config
        assert phys[OBS_FORCE_REF] == pytest.approx(info["force_ref"], rel=1e-5, abs=1e-4)
        assert phys[OBS_FORCE_ERROR] == pytest.approx(info["force_error"], rel=1e-5, abs=1e-4)
        assert obs[OBS_PREV_ACTION] == pytest.approx(0.1)
        if cfg.base_obs == "command":
            assert lay.index("u_base") == OBS_BASE
            assert phys[OBS_BASE] == pytest.approx(info["u_base"], rel=1e-5, abs=1e-9)
        else:
            assert lay.index("model_force_rate") == OBS_BASE
        r = u.reference.to_array()
        pre = lay.group("preview")
        assert pre.stop - pre.start == cfg.preview_steps
        for k, i in enumerate(range(pre.start, pre.stop), start=1):
            fd, _ = ref_eval(r, info["time"] + k * cfg.preview_dt)
            assert phys[i] == pytest.approx(fd, rel=1e-5, abs=1e-4)
        state = {"beta_ratio_estimate": CL.X_BRATIO, "force_rate_up_max": CL.X_RUP, "force_rate_down_max": CL.X_RDN}
        for name, slot in state.items():  # the loop's state row holds these (no info key)
            if name in lay.names:
                assert phys[lay.index(name)] == pytest.approx(u._s[slot], rel=1e-5, abs=1e-6)
        if cfg.jump_preview > 0:
            jump, tj, _ = next_jump(r, info["time"], cfg.jump_preview, cfg.jump_min)
            assert phys[lay.index("next_jump")] == pytest.approx(jump, rel=1e-5, abs=1e-4)
            assert phys[lay.index("next_jump_time")] == pytest.approx(tj, rel=1e-5, abs=1e-9)
            assert lay.group("jump").stop == lay.size
    finally:
        env.close()


@pytest.mark.parametrize("options", _OPTIONS, ids=["plain", "preview", "model-rate", "all-extras"])
def test_the_loops_size_agrees_with_the_layout(options) -> None:
    """closed_loop's obs_size / extra_entries (still read by the vector env, training and
    distillation) give the layout's size and its entries after the preview.
    """
    import dataclasses

    from pneumatic_env import closed_loop as CL
    from pneumatic_env.env import make_config
    from pneumatic_env.signals import observation_layout

    cfg = dataclasses.replace(make_config(None), **options)
    for base in (False, True):
        lay = observation_layout(cfg, base)
        assert CL.obs_size(cfg, base) == lay.size
        assert CL.extra_entries(cfg) == lay.n_extra


def test_the_policy_feature_map_reads_the_residual_layout() -> None:
    from agents.policy import OBS_PREVIEW0, OBS_REF, feature_map, policy_layout

    lay = policy_layout({"preview_steps": 3, "beta_estimate": True})
    assert OBS_PREVIEW0 == lay.group("preview").start and OBS_REF == lay.index("force_ref")
    fm = feature_map(lay.size, lay.n_preview, lay.n_extra)
    assert fm.shape == (lay.size, lay.size) and lay.n_extra == 1 and lay.sees_ahead
    with pytest.raises(Exception, match="does not match"):
        feature_map(lay.size + 1, lay.n_preview, lay.n_extra)


def test_the_layout_reads_only_the_observation_fields() -> None:
    """Every EnvConfig field the layout reads is in OBSERVATION_FIELDS (what a policy's
    hardware env copies), and every name there is an EnvConfig field.
    """
    import dataclasses

    from pneumatic_env.config import EnvConfig
    from pneumatic_env.env import make_config
    from pneumatic_env.signals import OBSERVATION_FIELDS, observation_layout

    cfg = dataclasses.replace(make_config(None), preview_steps=2, beta_estimate=True, rate_limits=True,
                              jump_preview=0.05)
    read: set[str] = set()

    class Spy:
        def __getattr__(self, name):
            read.add(name)
            return getattr(cfg, name)

    observation_layout(Spy(), True)
    assert read - {"plant"} <= set(OBSERVATION_FIELDS)
    assert set(OBSERVATION_FIELDS) <= {f.name for f in dataclasses.fields(EnvConfig)}


def test_docs_carry_the_observation_table() -> None:
    from pneumatic_env import env as E
    from pneumatic_env.config import EnvConfig
    from pneumatic_env.signals import observation_table

    text = (ROOT / "docs" / "model.md").read_text()
    table = observation_table(EnvConfig())
    assert table in text, ("regenerate: python -c 'from pneumatic_env.config import EnvConfig; from "
                           "pneumatic_env.signals import observation_table; print(observation_table(EnvConfig()))'")
    assert E.__doc__ is None or table in E.__doc__
