"""The native vector envs against the single envs, step by step and bit for bit.

Sub-env ``i`` of a vector env reset with ``seed=s`` must be the single env (with its
``TimeLimit``) reset with ``seed=s + i``: same observations, rewards, truncations, info,
plant and reference draws, over several episodes (autoreset) and across the refills of the
sensor-noise block.  Also: Gymnasium's vector conventions (make_vec, SyncVectorEnv's info
layout, the three autoreset modes, partial reset), errors, and the stable-baselines3 adapter.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode

import pneumatic_env  # noqa: F401  (registers the ids)
from pneumatic_env.env import INFO_KEYS
from pneumatic_env.exceptions import ActionError, ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceVectorEnv
from pneumatic_env.vector import PneumaticForceVectorEnv

#: a randomized domain (plants, loads, references), so every sub-env differs
WIDE = {
    "randomize": {
        "alpha": [1.0, 1.3997], "beta": [0.3, 1.1], "alpha_variation": [0.0, 0.05],
        "beta_variation": [0.0, 0.1], "variation_frequency": [0.05, 0.5], "mass": [0.3, 1.0],
        "lugre_stiffness": [5.0e4, 2.0e5], "initial_position": [0.15, 0.35],
        "load_mode": ["free", "force", "spring", "contact"], "load_force_amplitude": [0.0, 20.0],
        "spring_stiffness": [200.0, 2000.0], "pressure_noise": [500.0, 2000.0],
    },
    "reference": {"kinds": ["sine", "triangle", "tooth", "random", "chirp"],
                  "amplitude": [60.0, 100.0], "frequency": [0.5, 3.0]},
}


def _actions(rng: np.random.Generator, n: int) -> np.ndarray:
    # some out of [-1, 1], to exercise clipping and info["action_clipped"]
    return rng.uniform(-1.2, 1.2, (n, 1)).astype(np.float32)


def _compare_side_by_side(venv: gym.vector.VectorEnv, singles: list[gym.Env], steps: int, seed: int,
                          options: dict | None = None, per_env_options: list[dict] | None = None) -> int:
    """Step ``venv`` and the single envs in lockstep (next-step autoreset); return #resets."""
    n = venv.num_envs
    obs, info = venv.reset(seed=seed, options=options)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=seed + i, options=None if per_env_options is None else per_env_options[i])
        np.testing.assert_array_equal(obs[i], o)
        for key in INFO_KEYS:
            assert info[key][i] == inf[key], key
        for field, val in inf["plant"].items():
            assert info["plant"][field][i] == val, field
        assert info["reference"]["kind"][i] == inf["reference"]["kind"]
    rng = np.random.default_rng(seed)
    done = np.zeros(n, dtype=bool)
    resets = 0
    for t in range(steps):
        a = _actions(rng, n)
        obs, rew, term, trunc, info = venv.step(a)
        assert obs.dtype == np.float32 and rew.dtype == np.float64
        for i, env in enumerate(singles):
            if done[i]:
                o, inf = env.reset()
                r, te, tr = 0.0, False, False
                resets += 1
                for field, val in inf["plant"].items():
                    assert info["plant"][field][i] == val, field
                assert info["_plant"][i]
            else:
                o, r, te, tr, inf = env.step(a[i])
            np.testing.assert_array_equal(obs[i], o, err_msg=f"step {t} env {i}")
            assert rew[i] == r, (t, i)
            assert term[i] == te and trunc[i] == tr, (t, i)
            for key in INFO_KEYS:
                assert info[key][i] == inf[key], (t, i, key)
                assert info["_" + key][i]
            done[i] = te or tr
    return resets


def test_make_vec_builds_the_native_env() -> None:
    """make_vec with vector_entry_point gives the native env, kwargs and TimeLimit passed."""
    venv = gym.make_vec("PneumaticForce-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(venv, PneumaticForceVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.max_episode_steps == 20000  # the registered TimeLimit
    assert venv.observation_space.shape == (4, 10) and venv.action_space.shape == (4, 1)
    obs, _ = venv.reset(seed=0)
    assert venv.observation_space.contains(obs)
    obs, *_ = venv.step(venv.action_space.sample())
    assert venv.observation_space.contains(obs)
    # kwargs reach the entry point
    venv = gym.make_vec("PneumaticForce-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        max_episode_steps=7, preview_steps=3, mass=0.9)
    assert venv.max_episode_steps == 7 and venv.single_observation_space.shape == (13,)
    venv.reset(seed=0)
    assert all(p.mass == 0.9 for p in venv.plants)


def test_matches_single_envs_over_episodes_and_noise_refills() -> None:
    """Sub-env i == gym.make single env seeded seed+i, across resets and noise refills."""
    # frame_skip 5: the 4096-row noise block is refilled after 819 steps, the episode is 900
    kw = {"config": WIDE, "frame_skip": 5, "max_episode_steps": 900}
    venv = PneumaticForceVectorEnv(num_envs=3, **kw)
    singles = [gym.make("PneumaticForce-v0", **kw) for _ in range(3)]
    resets = _compare_side_by_side(venv, singles, 1900, seed=11)
    assert resets == 6
    # the plants really differ between sub-envs
    assert len({p.mass for p in venv.plants}) == 3


def test_matches_sync_vector_env_info_layout() -> None:
    """Same numbers and the same info dict (keys, masks, nested plant dicts) as SyncVectorEnv."""
    kw = {"config": WIDE, "max_episode_steps": 25}
    native = gym.make_vec("PneumaticForce-v0", num_envs=3, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec("PneumaticForce-v0", num_envs=3, vectorization_mode="sync", **kw)

    def same(a: dict, b: dict) -> None:
        assert set(a) == set(b)
        for k in a:
            if isinstance(a[k], dict):
                same(a[k], b[k])
            else:
                va, vb = np.asarray(a[k]), np.asarray(b[k])
                assert va.shape == vb.shape, k
                mask = np.asarray(a.get("_" + k, np.ones(va.shape[0], bool)))
                assert list(va[mask]) == list(vb[mask]), k

    o1, i1 = native.reset(seed=5)
    o2, i2 = sync.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    same(i1, i2)
    rng = np.random.default_rng(0)
    for _ in range(60):
        a = _actions(rng, 3)
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        same(r1[4], r2[4])


def test_residual_vector_matches_residual_env() -> None:
    """The residual vector env == ResidualForceEnv per sub-env, with per-env options."""
    # agent period 1 ms = 10 control periods: noise refill after 409 agent steps, episode 450
    kw = {"config": WIDE, "max_episode_steps": 450}
    venv = ResidualForceVectorEnv(num_envs=3, **kw)
    assert venv.single_observation_space.shape == (11,)
    assert venv.config.frame_skip == 10
    singles = [gym.make("PneumaticForceResidual-v0", **kw) for _ in range(3)]
    opts = {"noise_seed": [5, 6, 7], "mass": 0.7}
    per_env = [{"noise_seed": 5 + i, "mass": 0.7} for i in range(3)]
    resets = _compare_side_by_side(venv, singles, 1000, seed=3, options=opts, per_env_options=per_env)
    assert resets == 6


def test_residual_vector_design2_and_scale() -> None:
    """Design 2 base, other scale and agent period; bad arguments refused."""
    kw = {"base": "design2", "residual_scale": 0.5, "agent_period": 5e-4, "max_episode_steps": 30}
    venv = ResidualForceVectorEnv(num_envs=2, **kw)
    assert venv.config.frame_skip == 5
    singles = [gym.make("PneumaticForceResidual-v0", **kw) for _ in range(2)]
    _compare_side_by_side(venv, singles, 70, seed=1)
    with pytest.raises(ConfigError, match="agent_period"):
        ResidualForceVectorEnv(num_envs=2, agent_period=1.5e-4)
    with pytest.raises(ConfigError, match="residual_scale"):
        ResidualForceVectorEnv(num_envs=2, residual_scale=3.0)


def test_residual_make_vec_when_registered() -> None:
    """make_vec on PneumaticForceResidual-v0 once pneumatic_env.residual exports the class."""
    import pneumatic_env.residual as residual

    if not hasattr(residual, "ResidualForceVectorEnv"):
        pytest.skip("pneumatic_env.residual does not export ResidualForceVectorEnv yet")
    venv = gym.make_vec("PneumaticForceResidual-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(venv, ResidualForceVectorEnv) and venv.max_episode_steps == 2000


def test_seed_list_none_and_per_env_options() -> None:
    """Seed lists, seed=None continuing the streams, per-env plant/reference options."""
    venv = PneumaticForceVectorEnv(num_envs=2, config=WIDE, max_episode_steps=5)
    single = gym.make("PneumaticForce-v0", config=WIDE, max_episode_steps=5)
    obs, _ = venv.reset(seed=[42, 9])
    np.testing.assert_array_equal(obs[1], single.reset(seed=9)[0])
    assert venv.np_random_seeds == [42, 9]
    # seed=None keeps each sub-env's generator, like Env.reset(seed=None)
    obs, _ = venv.reset()
    np.testing.assert_array_equal(obs[1], single.reset()[0])
    plant = PlantParams(mass=0.42)
    ref = Reference(kind="triangle", amplitude=50.0, frequency=2.0)
    _, info = venv.reset(seed=0, options={"plant": [plant, None], "reference": [ref, {"kind": "step"}]})
    assert venv.plants[0].mass == 0.42 and venv.references[0] == ref
    assert venv.references[1].kind == "step" and info["reference"]["kind"][1] == "step"
    single.reset(seed=1)  # sub-env 1 drew its plant from its own stream as usual
    assert venv.plants[1] == single.unwrapped.plant


def test_next_step_autoreset_semantics() -> None:
    """Gymnasium's next-step autoreset: truncate, then reset with reward 0."""
    venv = PneumaticForceVectorEnv(num_envs=2, max_episode_steps=3)
    first, _ = venv.reset(seed=0)
    for _ in range(2):
        _, _, _, trunc, _ = venv.step(np.zeros((2, 1)))
        assert not trunc.any()
    obs3, rew, term, trunc, _ = venv.step(np.zeros((2, 1)))
    assert trunc.all() and not term.any() and (rew < 0).all()
    # the next step ignores the actions (even NaN), resets, reward 0, flags clear
    obs, rew, term, trunc, info = venv.step(np.full((2, 1), np.nan))
    assert not trunc.any() and not term.any() and (rew == 0).all()
    assert (venv.elapsed_steps == 0).all() and info["_plant"].all()
    assert not np.array_equal(obs, obs3)
    obs, rew, *_ = venv.step(np.zeros((2, 1)))
    assert (venv.elapsed_steps == 1).all()


def test_same_step_autoreset_matches_next_step() -> None:
    """Same-step mode: final_obs/final_info equal the next-step env's last step."""
    kw = {"num_envs": 2, "config": WIDE, "max_episode_steps": 4}
    nxt = PneumaticForceVectorEnv(**kw)
    same = PneumaticForceVectorEnv(autoreset_mode="same_step", **kw)
    assert same.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    nxt.reset(seed=2)
    same.reset(seed=2)
    a = np.full((2, 1), 0.3)
    for _ in range(3):
        np.testing.assert_array_equal(nxt.step(a)[0], same.step(a)[0])
    last, r1, _, tr1, info1 = nxt.step(a)
    obs, r2, _, tr2, info2 = same.step(a)
    assert tr1.all() and tr2.all()
    np.testing.assert_array_equal(r1, r2)
    assert info2["_final_obs"].all()
    for i in range(2):
        np.testing.assert_array_equal(info2["final_obs"][i], last[i])
        assert info2["final_info"]["time"][i] == info1["time"][i]
    reset_obs, *_ = nxt.step(a)  # next-step mode resets now
    np.testing.assert_array_equal(obs, reset_obs)
    assert info2["_plant"].all() and (info2["time"] == 0).all()
    # without step info, same-step mode still hands over the final observations (SB3 needs them)
    lean = PneumaticForceVectorEnv(autoreset_mode="same_step", step_info=False, **kw)
    lean.reset(seed=2)
    for _ in range(3):
        assert lean.step(a)[4] == {}
    _, _, _, trunc, info = lean.step(a)
    assert trunc.all() and set(info) == {"final_obs", "_final_obs", "final_info", "_final_info"}
    np.testing.assert_array_equal(np.stack(info["final_obs"]), last)


def test_disabled_autoreset_and_reset_mask() -> None:
    """Disabled autoreset needs a partial reset; reset_mask resets only its sub-envs."""
    venv = PneumaticForceVectorEnv(num_envs=3, max_episode_steps=2, autoreset_mode="disabled")
    venv.reset(seed=0)
    venv.step(np.zeros((3, 1)))
    before, *_ = venv.step(np.zeros((3, 1)))
    with pytest.raises(ResetNeeded, match="reset_mask"):
        venv.step(np.zeros((3, 1)))
    mask = np.array([True, False, True])
    obs, info = venv.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(info["_time"], mask)
    np.testing.assert_array_equal(obs[1], before[1])  # untouched
    assert list(venv.elapsed_steps) == [0, 2, 0]
    with pytest.raises(ResetNeeded):
        venv.step(np.zeros((3, 1)))  # sub-env 1 is still finished
    venv.reset(options={"reset_mask": ~mask})
    venv.step(np.zeros((3, 1)))


def test_parallel_and_serial_kernels_agree_and_info_optional() -> None:
    """Parallel and serial kernels and step_info=False give identical numbers."""
    kw = {"num_envs": 16, "config": WIDE, "max_episode_steps": 20}
    envs = [PneumaticForceVectorEnv(parallel=True, **kw), PneumaticForceVectorEnv(parallel=False, **kw),
            PneumaticForceVectorEnv(step_info=False, **kw)]
    outs = [e.reset(seed=4)[0] for e in envs]
    rng = np.random.default_rng(1)
    n_clipped = 0
    for _ in range(45):
        a = _actions(rng, 16)
        res = [e.step(a) for e in envs]
        for r in res[1:]:
            for x, y in zip(res[0][:4], r[:4], strict=True):
                np.testing.assert_array_equal(x, y)
        assert res[2][4] == {}
        n_clipped += int(res[0][4]["action_clipped"].sum())
    assert n_clipped > 0
    assert outs[0].shape == (16, 10)


def test_errors_are_clear() -> None:
    """Bad actions, arguments and options raise typed errors and leave the state alone."""
    venv = PneumaticForceVectorEnv(num_envs=2)
    with pytest.raises(ResetNeeded):
        venv.step(np.zeros((2, 1)))
    venv.reset(seed=0)
    s_before = venv._s.copy()
    with pytest.raises(ActionError, match="shape"):
        venv.step(np.zeros((3, 1)))
    with pytest.raises(ActionError, match=r"sub-env\(s\) \[1\]"):
        venv.step(np.array([[0.0], [np.inf]]))
    with pytest.raises(ActionError):
        venv.step([["a"], ["b"]])
    np.testing.assert_array_equal(venv._s, s_before)  # nothing advanced
    venv.step(np.array([0.5, -0.5]))  # (N,) is accepted too
    with pytest.raises(ConfigError, match="num_envs"):
        PneumaticForceVectorEnv(num_envs=0)
    with pytest.raises(ConfigError, match="max_episode_steps"):
        PneumaticForceVectorEnv(num_envs=1, max_episode_steps=0)
    with pytest.raises(ConfigError, match="autoreset_mode"):
        PneumaticForceVectorEnv(num_envs=1, autoreset_mode="sometimes")
    with pytest.raises(ConfigError, match="render"):
        PneumaticForceVectorEnv(num_envs=1, render_mode="rgb_array")
    with pytest.raises(ConfigError, match="unknown"):
        PneumaticForceVectorEnv(num_envs=1, masss=1.0)
    with pytest.raises(ConfigError, match="unknown key"):
        venv.reset(options={"nosie_seed": 1})
    with pytest.raises(ConfigError, match="one value per sub-env"):
        venv.reset(options={"noise_seed": [1, 2, 3]})
    with pytest.raises(ConfigError, match="noise_seed"):
        venv.reset(options={"noise_seed": 1.5})
    with pytest.raises(ConfigError, match="reset_mask"):
        venv.reset(options={"reset_mask": [True, False]})
    with pytest.raises(ConfigError, match="one seed per sub-env"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ConfigError, match="reference"):
        venv.reset(options={"reference": 3})


def test_sb3_adapter_terminal_observation_and_learning() -> None:
    """SB3 adapter: terminal_observation, TimeLimit.truncated, VecMonitor, PPO learns."""
    from stable_baselines3 import PPO

    from agents.sb3_vec import SB3VecEnvAdapter, make_sb3_vec_env

    with pytest.raises(ConfigError, match="same_step"):
        SB3VecEnvAdapter(PneumaticForceVectorEnv(num_envs=2))
    venv = make_sb3_vec_env("PneumaticForce-v0", num_envs=3, seed=0, max_episode_steps=5,
                            info_keys=("force_error",))
    ref = PneumaticForceVectorEnv(num_envs=3, max_episode_steps=5)  # next-step twin
    obs = venv.reset()
    np.testing.assert_array_equal(obs, ref.reset(seed=0)[0])
    a = np.full((3, 1), 0.2, dtype=np.float32)
    for _ in range(4):
        obs, rew, dones, infos = venv.step(a)
        assert not dones.any() and rew.dtype == np.float32 and "force_error" in infos[0]
        ref.step(a)
    obs, rew, dones, infos = venv.step(a)
    last, *_ = ref.step(a)
    assert dones.all()
    for i in range(3):
        np.testing.assert_array_equal(infos[i]["terminal_observation"], last[i])
        assert infos[i]["TimeLimit.truncated"] is True
        assert infos[i]["episode"]["l"] == 5  # VecMonitor
    np.testing.assert_array_equal(obs, ref.step(a)[0])  # already reset
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=48, n_epochs=1,
                policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
    model.learn(96)
    assert model.num_timesteps >= 96


def test_sb3_adapter_with_residual_class() -> None:
    """The adapter over the residual vector class, and the VecEnv attribute API."""
    from agents.sb3_vec import make_sb3_vec_env

    venv = make_sb3_vec_env(ResidualForceVectorEnv, num_envs=2, seed=1, monitor=False)
    obs = venv.reset()
    assert obs.shape == (2, 11)
    assert venv.get_attr("render_mode") == [None, None]
    assert venv.env_is_wrapped(gym.Wrapper) == [False, False]
    assert venv.env_method("__repr__", indices=[0])[0].startswith("ResidualForceVectorEnv")
