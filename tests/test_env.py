"""PneumaticForce-v0: API conformance, determinism, bad input, registration, randomization.

The env under test is :class:`pneumatic_env.env.PneumaticForceEnv`; the plant physics have
their own tests in ``test_physics.py``.
"""

from __future__ import annotations

import math
import os
import pickle
import random
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import pneumatic_env  # noqa: F401  (registers the ids)
from pneumatic_env import kernel as K
from pneumatic_env.config import load_config
from pneumatic_env.env import INFO_KEYS, PneumaticForceEnv
from pneumatic_env.exceptions import ActionError, ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference

ROOT = Path(__file__).resolve().parent.parent

#: a randomized config written inline (ranges inside Table 2 and the assumptions of docs/model.md sec. 10)
RANDOM_CFG: dict[str, Any] = {
    "plant": {},
    "randomize": {
        "alpha": [1.0, 1.3997],
        "beta": [0.3, 1.1],
        "mass": [0.3, 1.0],
        "static_friction": [45.0, 75.0],
        "coulomb_friction": [30.0, 45.0],
        "dead_volume_left": [1.0e-5, 3.0e-5],
        "initial_position": [0.15, 0.35],
        "load_mode": ["free", "spring", "force"],
        "pressure_noise": [500.0, 2000.0],
    },
    "reference": {"kinds": ["sine", "triangle", "tooth"], "amplitude": [60.0, 100.0],
                  "frequency": [0.5, 3.0], "random_phase": True},
    "env": {"frame_skip": 2, "preview_steps": 3},
}


def rollout(env: gym.Env, seed: int, n: int = 300, action_seed: int = 0,
            options: dict[str, Any] | None = None) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """Observations, rewards and infos of ``n`` steps with seeded random actions in [-1.2, 1.2]."""
    obs, info = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(action_seed)
    obs_l, rew_l, infos = [obs], [], [info]
    for _ in range(n):
        a = rng.uniform(-1.2, 1.2, 1).astype(np.float32)
        obs, r, _, _, info = env.step(a)
        obs_l.append(obs)
        rew_l.append(r)
        infos.append(info)
    return np.array(obs_l), np.array(rew_l), infos


# ---------------------------------------------------------------------------------------
# API checkers


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
@pytest.mark.parametrize("config", [None, "random"])
def test_gymnasium_check_env(render_mode: str | None, config: str | None) -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make("PneumaticForce-v0", render_mode=render_mode,
                   config=RANDOM_CFG if config else None)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=render_mode is None)


def test_sb3_check_env() -> None:
    from stable_baselines3.common.env_checker import check_env

    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, warn=True)


def test_spaces() -> None:
    env = gym.make("PneumaticForce-v0", preview_steps=4)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.observation_space.shape == (14,)
    assert env.observation_space.dtype == np.float32


def test_observations_in_space_and_finite_under_random_plants() -> None:
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    for seed in range(3):
        obs, _, infos = rollout(env, seed, n=400, action_seed=seed)
        assert np.all(np.isfinite(obs))
        assert all(env.observation_space.contains(o) for o in obs)
        assert all(math.isfinite(i["p_left"]) and math.isfinite(i["x"]) for i in infos)


def test_info_keys_and_reward_known_answer() -> None:
    """Info carries every INFO_KEYS entry; at frame_skip 1, r = -(F_meas - F_d)^2 / (10 N)^2."""
    env = gym.make("PneumaticForce-v0")
    _, rew, infos = rollout(env, 0, n=50)
    for info in infos:
        assert set(INFO_KEYS) <= set(info)
    err = np.array([i["force_error"] for i in infos[1:]])
    np.testing.assert_allclose(rew, -(err**2) / 100.0, rtol=1e-12)
    for i in infos[1:]:
        assert i["force_error"] == pytest.approx(i["force_measured"] - i["force_ref"], abs=1e-9)
        assert i["force_true"] == pytest.approx(4.9e-4 * (i["p_left"] - i["p_right"]), rel=1e-12)


def test_action_rate_penalty() -> None:
    env = gym.make("PneumaticForce-v0", action_rate_penalty=2.0)
    env.reset(seed=0)
    _, r1, *_ , i1 = env.step(np.array([0.5], np.float32))
    assert r1 == pytest.approx(-i1["force_error"] ** 2 / 100 - 2.0 * 0.25, rel=1e-6)


def test_time_limit_truncates_at_registered_length() -> None:
    env = gym.make("PneumaticForce-v0")
    env.reset(seed=0)
    a = np.zeros(1, np.float32)
    for k in range(1, 20001):  # noqa: B007 (k is the step count after the loop)
        _, _, term, trunc, info = env.step(a)
        assert not term
        if trunc:
            break
    assert k == 20000 and info["time"] == pytest.approx(2.0)


# ---------------------------------------------------------------------------------------
# determinism, seeding, pickle


def test_same_seed_same_rollout() -> None:
    a = rollout(gym.make("PneumaticForce-v0", config=RANDOM_CFG), seed=123)
    b = rollout(gym.make("PneumaticForce-v0", config=RANDOM_CFG), seed=123)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2][0]["plant"] == b[2][0]["plant"]
    c = rollout(gym.make("PneumaticForce-v0", config=RANDOM_CFG), seed=124)
    assert not np.array_equal(a[0], c[0])


def test_reseeding_repeats_and_unseeded_reset_continues() -> None:
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    _, i1 = env.reset(seed=7)
    _, i2 = env.reset()
    _, i3 = env.reset(seed=7)
    assert i1["plant"] == i3["plant"] and i1["reference"] == i3["reference"]
    assert i2["plant"] != i1["plant"]


def test_noise_seed_option_gives_identical_noise() -> None:
    """paper_rig has no randomization: with one noise_seed, any env seed gives the same run."""
    a = rollout(gym.make("PneumaticForce-v0"), seed=1, options={"noise_seed": 42}, n=100)
    b = rollout(gym.make("PneumaticForce-v0"), seed=2, options={"noise_seed": 42}, n=100)
    c = rollout(gym.make("PneumaticForce-v0"), seed=2, n=100)
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.array_equal(a[0], c[0])
    with pytest.raises(ConfigError, match="noise_seed"):
        gym.make("PneumaticForce-v0").reset(seed=0, options={"noise_seed": 1.5})


def test_pickle_round_trip() -> None:
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    env.reset(seed=5)
    for _ in range(30):
        env.step(np.array([0.3], np.float32))
    clone = pickle.loads(pickle.dumps(env))
    rng = np.random.default_rng(1)
    # run well past the 4096-row noise block so the refill from the pickled generator is used
    for _ in range(2500):
        a = rng.uniform(-1, 1, 1).astype(np.float32)
        o1, r1, _, _, i1 = env.step(a)
        o2, r2, _, _, i2 = clone.step(a)
        assert np.array_equal(o1, o2) and r1 == r2
    assert i1["p_left"] == i2["p_left"] and i1["time"] == i2["time"]
    # a pickled env resets to the same draw as the original
    assert env.reset(seed=9)[1]["plant"] == clone.reset(seed=9)[1]["plant"]


# ---------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises_and_keeps_state(bad: float) -> None:
    env = gym.make("PneumaticForce-v0")
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.array([0.4], np.float32))
    base = env.unwrapped
    before = base._s.copy()
    with pytest.raises(ActionError, match="not finite"):
        env.step(np.array([bad], np.float32))
    assert issubclass(ActionError, ValueError)
    np.testing.assert_array_equal(base._s, before)
    assert np.all(np.isfinite(base._s))
    obs, _, _, _, info = env.step(np.array([0.4], np.float32))  # still usable
    assert np.all(np.isfinite(obs)) and info["time"] == pytest.approx(11e-4)


@pytest.mark.parametrize("shape", [(2,), (1, 1), (0,), (3, 2)])
def test_wrong_action_shape_raises_value_error(shape: tuple[int, ...]) -> None:
    env = gym.make("PneumaticForce-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.unwrapped.step(np.zeros(shape, np.float32))


def test_scalar_and_list_actions_accepted() -> None:
    env = PneumaticForceEnv()
    env.reset(seed=0)
    env.step(0.2)
    env.step([0.2])
    env.step(np.float64(0.2))


@pytest.mark.parametrize("value,clipped_to", [(1.7, 1.0), (-3.0, -1.0), (1.0, 1.0), (0.3, 0.3)])
def test_out_of_range_action_is_clipped_and_flagged(value: float, clipped_to: float) -> None:
    a = PneumaticForceEnv()
    b = PneumaticForceEnv()
    a.reset(seed=3)
    b.reset(seed=3)
    oa, ra, _, _, ia = a.step(np.array([value], np.float32))
    ob, rb, _, _, ib = b.step(np.array([clipped_to], np.float32))
    assert ia["action_clipped"] is (abs(value) > 1.0)
    assert ib["action_clipped"] is False
    np.testing.assert_array_equal(oa, ob)
    assert ra == rb
    assert ia["spool_command"] == pytest.approx(clipped_to * 0.002, rel=1e-6)
    assert oa[9] == pytest.approx(clipped_to, rel=1e-6)  # previous-action entry, as applied


def test_step_before_reset_is_refused_by_the_wrappers() -> None:
    env = gym.make("PneumaticForce-v0")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(1, np.float32))


# ---------------------------------------------------------------------------------------
# construction and registration


def test_make_without_arguments() -> None:
    env = gym.make("PneumaticForce-v0")
    obs, info = env.reset(seed=0)
    assert obs.shape == (10,)
    assert env.unwrapped.plant == load_config("paper_rig").plant
    assert info["reference"]["kind"] == "sine" and info["reference"]["amplitude"] == 90.0


def test_make_with_kwargs() -> None:
    env = gym.make("PneumaticForce-v0", frame_skip=10, mass=1.0, preview_steps=2,
                   max_episode_steps=50)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (12,)
    assert env.unwrapped.plant.mass == 1.0
    _, _, _, _, info = env.step(np.zeros(1, np.float32))
    assert info["time"] == pytest.approx(10e-4)
    with pytest.raises(ConfigError, match="not_a_parameter"):
        gym.make("PneumaticForce-v0", not_a_parameter=1)
    with pytest.raises(ConfigError, match="mass"):
        gym.make("PneumaticForce-v0", mass=-1.0)


def test_make_with_config_file(tmp_path: Path) -> None:
    path = tmp_path / "rig.yaml"
    path.write_text(yaml.safe_dump({"default": {
        "plant": {"mass": 0.9, "supply_pressure": 700000.0},
        "randomize": {"beta": [0.5, 0.6]},
        "reference": {"kinds": ["triangle"], "amplitude": 50.0, "frequency": 2.0},
        "env": {"frame_skip": 5},
    }}))
    env = gym.make("PneumaticForce-v0", config=str(path))
    _, info = env.reset(seed=0)
    assert info["plant"]["mass"] == 0.9 and info["plant"]["supply_pressure"] == 7e5
    assert 0.5 <= info["plant"]["beta"] <= 0.6
    assert info["reference"]["kind"] == "triangle" and info["reference"]["amplitude"] == 50.0
    assert env.step(np.zeros(1, np.float32))[4]["time"] == pytest.approx(5e-4)
    # a path object and a preset name work too; kwargs override the file
    env2 = gym.make("PneumaticForce-v0", config=path, mass=0.5)
    assert env2.unwrapped.plant.mass == 0.5 and env2.unwrapped.plant.supply_pressure == 7e5
    assert gym.make("PneumaticForce-v0", config="paper_rig").unwrapped.plant == load_config("paper_rig").plant


def test_make_with_namespaced_id_without_prior_import() -> None:
    """``gymnasium.make('pneumatic_env:PneumaticForce-v0')`` imports the package itself."""
    code = (
        "import sys, gymnasium as gym, numpy as np\n"
        "assert 'pneumatic_env' not in sys.modules\n"
        "env = gym.make('pneumatic_env:PneumaticForce-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, term, trunc, info = env.step(np.zeros(1, np.float32))\n"
        "assert obs.shape == (10,) and info['time'] > 0\n"
        "print(type(env.unwrapped).__name__)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=str(Path.home()) if Path.home().exists() else "/", timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "PneumaticForceEnv"


def test_bad_render_mode() -> None:
    with pytest.raises(ConfigError, match="render_mode"):
        PneumaticForceEnv(render_mode="human")


# ---------------------------------------------------------------------------------------
# domain randomization


def test_randomization_draws_from_configured_ranges() -> None:
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    rand = env.unwrapped.config.randomize
    draws: dict[str, list] = {k: [] for k in rand}
    for seed in range(40):
        _, info = env.reset(seed=seed)
        plant = info["plant"]
        assert plant == env.unwrapped.plant.to_dict()
        for name, rg in rand.items():
            v = plant[name]
            draws[name].append(v)
            if name == "load_mode":
                assert v in rg
            else:
                assert rg[0] <= v <= rg[1], name
        # unrandomized fields keep the fixed plant's value
        assert plant["stroke"] == 0.5 and plant["supply_pressure"] == 608e3
        ref = info["reference"]
        assert ref["kind"] in ("sine", "triangle", "tooth") and 60 <= ref["amplitude"] <= 100
        # the reported plant is the simulated one: alpha(0) and x(0) in info agree
        assert info["alpha"] == pytest.approx(plant["alpha"])
        assert info["x"] == pytest.approx(plant["initial_position"])
    for name, vals in draws.items():
        assert len(set(vals)) > 1, f"{name} never varied"
    assert set(draws["load_mode"]) == {"free", "spring", "force"}


def test_randomization_uses_only_np_random(monkeypatch: pytest.MonkeyPatch) -> None:
    """Global RNGs are off limits: poison them, reseed them, the draw must not change."""
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    _, ref_info = env.reset(seed=99)
    ref_obs = rollout(env, 99, n=20)[0]

    def poisoned(*_a: Any, **_k: Any) -> None:
        raise AssertionError("global random number generator used")

    for name in ("random", "rand", "randn", "uniform", "normal", "standard_normal", "randint",
                 "choice", "integers", "shuffle", "permutation"):
        if hasattr(np.random, name):
            monkeypatch.setattr(np.random, name, poisoned)
    for name in ("random", "uniform", "choice", "randint", "gauss", "shuffle"):
        monkeypatch.setattr(random, name, poisoned)
    env2 = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    _, info = env2.reset(seed=99)
    assert info["plant"] == ref_info["plant"]
    np.testing.assert_array_equal(rollout(env2, 99, n=20)[0], ref_obs)


def test_reset_options_pin_fields_and_keep_the_stream() -> None:
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    _, free = env.reset(seed=4)
    _, pinned = env.reset(seed=4, options={"mass": 0.55, "load_mode": "spring", "alpha": 1.3})
    assert pinned["plant"]["mass"] == 0.55 and pinned["plant"]["load_mode"] == "spring"
    assert pinned["plant"]["alpha"] == 1.3 and env.unwrapped.plant.alpha == 1.3
    for name in ("beta", "static_friction", "initial_position", "pressure_noise"):
        assert pinned["plant"][name] == free["plant"][name]
    assert pinned["reference"] == free["reference"]
    # a non-randomized field can be pinned too
    _, info = env.reset(seed=4, options={"supply_pressure": 650e3})
    assert info["plant"]["supply_pressure"] == 650e3


def test_reset_options_plant_and_reference() -> None:
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    plant = PlantParams(mass=0.77, alpha=1.1)
    _, info = env.reset(seed=0, options={"plant": plant, "reference": {"kind": "step", "amplitude": 40.0}})
    assert env.unwrapped.plant == plant and info["plant"] == plant.to_dict()
    assert info["reference"]["kind"] == "step" and info["reference"]["amplitude"] == 40.0
    ref = Reference(kind="tooth", amplitude=30.0, frequency=2.0)
    _, info = env.reset(seed=0, options={"reference": ref})
    assert env.unwrapped.reference == ref


@pytest.mark.parametrize("options,match", [
    ({"no_such_key": 1}, "no_such_key"),
    ({"alpha": 2.0}, "alpha"),
    ({"plant": {"mass": 1.0}}, "PlantParams"),
    ({"reference": {"kind": "pulse"}}, "pulse"),
    ({"reference": {"bogus": 1}}, "bogus"),
    ({"reference": 3}, "Reference"),
])
def test_reset_options_refused(options: dict[str, Any], match: str) -> None:
    env = gym.make("PneumaticForce-v0", config=RANDOM_CFG)
    with pytest.raises(ConfigError, match=match):
        env.reset(seed=0, options=options)


# ---------------------------------------------------------------------------------------
# time variation of alpha(t), beta(t)


@settings(max_examples=150, deadline=None)
@given(alpha=st.floats(1.0, 1.3997), avar=st.floats(0.0, 0.5), beta=st.floats(0.075, 1.33),
       bvar=st.floats(0.0, 0.5), freq=st.floats(0.0, 5.0), aph=st.floats(-math.pi, math.pi),
       bph=st.floats(-math.pi, math.pi), t=st.floats(0.0, 100.0))
def test_alpha_beta_variation_bounded(alpha: float, avar: float, beta: float, bvar: float,
                                      freq: float, aph: float, bph: float, t: float) -> None:
    pp = PlantParams(alpha=alpha, alpha_variation=avar, beta=beta, beta_variation=bvar,
                     variation_frequency=freq, alpha_phase=aph, beta_phase=bph)
    a, b = K.alpha_beta(t, pp.to_array())
    assert 1.0 <= a <= pp.zeta
    assert abs(a - alpha) <= avar + 1e-12
    assert b >= 1e-3  # beta(t) > 0: floored at 1e-3
    if bvar <= beta - 1e-3:  # no floor possible: the swing is exactly bounded by bvar
        assert abs(b - beta) <= bvar + 1e-12
    # the unclipped sinusoid, written out, inside [1, zeta]
    raw = alpha + avar * math.sin(2 * math.pi * freq * t + aph)
    assert a == pytest.approx(min(max(raw, 1.0), pp.zeta), abs=1e-12)
    raw_b = beta + bvar * math.sin(2 * math.pi * freq * t + bph)
    assert b == pytest.approx(max(raw_b, 1e-3), abs=1e-12)


def test_alpha_beta_variation_in_the_env() -> None:
    """A 0.3 swing around alpha = 1.2 would leave [1, zeta]: alpha(t) is held inside."""
    env = gym.make("PneumaticForce-v0", alpha=1.2, alpha_variation=0.3, beta=0.7,
                   beta_variation=0.2, variation_frequency=2.0, frame_skip=50)
    env.reset(seed=0)
    al, be = [], []
    for _ in range(200):  # 1 s, two periods of the variation
        info = env.step(np.array([0.1], np.float32))[4]
        al.append(info["alpha"])
        be.append(info["beta"])
    al, be = np.array(al), np.array(be)
    assert al.min() >= 1.0 and al.max() <= 1.3997
    assert al.min() == 1.0 and al.max() == 1.3997  # both clips reached
    assert be.min() >= 0.5 - 1e-12 and be.max() <= 0.9 + 1e-12 and np.ptp(be) > 0.39
    # and the variation reaches the dynamics: a different trajectory than without it
    env0 = gym.make("PneumaticForce-v0", alpha=1.2, beta=0.7, frame_skip=50)
    env0.reset(seed=0)
    for _ in range(200):
        i0 = env0.step(np.array([0.1], np.float32))[4]
    assert abs(i0["p_left"] - info["p_left"]) > 100.0


# ---------------------------------------------------------------------------------------
# render


def test_render_rgb_array() -> None:
    env = gym.make("PneumaticForce-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(300):
        env.step(np.array([0.2], np.float32))
    img = env.render()
    assert isinstance(img, np.ndarray) and img.dtype == np.uint8
    assert img.ndim == 3 and img.shape[2] == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 5  # a picture, not a blank


def test_render_without_mode_warns_and_returns_none() -> None:
    env = PneumaticForceEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_trace_log_records_every_control_period() -> None:
    """set_trace_logging (shared with the position env): frame_skip rows per step, times 100 us apart."""
    from pneumatic_env import closed_loop as CL

    env = gym.make("PneumaticForce-v0", frame_skip=5).unwrapped
    with pytest.raises(RuntimeError, match="trace logging is off"):
        env.trace_log()
    env.set_trace_logging(True)
    env.reset(seed=0)
    assert env.trace_log().shape == (0, CL.N_LOG)
    for _ in range(3):
        env.step(np.full(1, 0.1, np.float32))
    log = env.trace_log()
    assert log.shape == (15, len(CL.LOG_COLUMNS))
    np.testing.assert_allclose(np.diff(log[:, 0]), env.plant.control_period, rtol=1e-9)
    env.reset(seed=1)
    assert env.trace_log().shape == (0, CL.N_LOG)  # a reset starts a new record
    env.close()
