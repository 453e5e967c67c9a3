"""Residual-policy tooling.

Zero residual = Design 1, tiny training end to end, determinism, resume, the policy file
format and its errors, config validation, the shipped policy.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from agents.evaluate import design1_logs, policy_logs
from agents.policy import LoadedPolicy, feature_map, load_policy, save_policy
from agents.train import (
    config_from_mapping,
    env_kwargs_of,
    load_train_config,
    train,
)
from evaluation.policy_table import suite_table
from evaluation.scenarios import PAPER_SUITE
from pneumatic_env.config import load_config
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError, PolicyLoadError

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "configs" / "train" / "tiny.yaml"


def _zero_policy(preview_steps: int = 3, residual_scale: float = 1.0, hidden: int = 0) -> LoadedPolicy:
    from agents.policy import config_block

    cfg = load_config("wide")
    n = 11 + preview_steps
    kw = {"config": config_block(cfg), "base": "design1", "residual_scale": residual_scale,
          "agent_period": 1e-3, "preview_steps": preview_steps, "preview_dt": 5e-3}
    rng = np.random.default_rng(0)
    layers = []
    width = n
    if hidden:
        layers.append((rng.standard_normal((hidden, n)), rng.standard_normal(hidden)))
        width = hidden
    layers.append((np.zeros((1, width)), np.zeros(1)))
    return LoadedPolicy(env_kwargs=kw, feature_matrix=feature_map(n, preview_steps), obs_mean=np.zeros(n),
                        obs_var=np.ones(n), clip_obs=10.0, epsilon=1e-8, layers=layers,
                        log_std=np.array([-1.0]))


def _DummyObsEnv(n: int):  # noqa: N802 (a VecEnv of the right observation size, for load_vecnormalize)
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    class _E(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (n,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

    return DummyVecEnv([_E])


@pytest.fixture(scope="module")
def tiny_run(tiny_training_run: Path) -> Path:
    return tiny_training_run  # one tiny training shared with tests/test_checkpoints.py (conftest)


# ---- zero residual -----------------------------------------------------------------------
def test_zero_residual_reproduces_design1_bit_for_bit() -> None:
    """A zero residual gives Design 1's trajectories exactly.

    Through the whole policy path (features, MLP, env), on the same plants, references and
    noise seeds.
    """
    pol = _zero_policy(hidden=8)
    plants = draw_plants("wide", 3, seed=11)
    refs = [PAPER_SUITE[0][2], PAPER_SUITE[9][2], PAPER_SUITE[-1][2]]
    seeds = [101, 102, 103]
    a = policy_logs(pol, plants, refs, seeds, duration=0.6)
    b = design1_logs(plants, refs, seeds, duration=0.6, nominal=load_config("wide").plant)
    assert a.shape == b.shape == (3, 6000, 9)
    assert np.array_equal(a, b)


def test_nonzero_residual_changes_the_trajectory() -> None:
    """The same comparison fails as soon as the residual is not zero (the test can fail)."""
    pol = _zero_policy()
    w, _ = pol.layers[-1]
    pol.layers[-1] = (w, np.array([0.05]))
    plants = draw_plants("wide", 1, seed=11)
    ref = [PAPER_SUITE[0][2]]
    a = policy_logs(pol, plants, ref, [5], duration=0.1)
    b = design1_logs(plants, ref, [5], duration=0.1, nominal=load_config("wide").plant)
    assert not np.allclose(a[..., 3], b[..., 3])


def test_suite_table_of_a_zero_residual_is_design1() -> None:
    res = suite_table(_zero_policy(), n_plants=2, duration=0.4, t_start=0.2, suite=PAPER_SUITE[:2])
    assert res.rms_reduction == 0.0 and res.peak_not_worse
    for row in res.rows:
        assert row.pol_rms == row.d1_rms and row.pol_peak == row.d1_peak
    assert "| Table 3 | sine 75 N 1 Hz |" in res.to_markdown()


# ---- the policy format -------------------------------------------------------------------
def test_save_load_roundtrip_and_batched_predict(tmp_path: Path) -> None:
    pol = _zero_policy(hidden=8)
    w, _ = pol.layers[-1]
    pol.layers[-1] = (np.random.default_rng(1).standard_normal(w.shape), np.array([0.1]))
    save_policy(pol, tmp_path / "p")
    back = load_policy(tmp_path / "p")
    for path in (tmp_path / "p" / "policy.json", tmp_path / "p" / "policy.npz"):
        assert load_policy(path).n_obs == pol.n_obs
    obs = np.random.default_rng(2).standard_normal((5, pol.n_obs)).astype(np.float32)
    a, b = pol.predict(obs), back.predict(obs)
    assert a.shape == (5, 1) and np.all(np.abs(a) <= 1.0)
    np.testing.assert_allclose(a, b, atol=1e-5)  # weights stored as float32
    assert back.predict(obs[0]).shape == (1,)
    assert back.env_kwargs["preview_steps"] == 3


def test_stochastic_predict_uses_log_std() -> None:
    pol = _zero_policy()
    obs = np.zeros((4000, pol.n_obs))
    a = pol.predict(obs, deterministic=False, rng=np.random.default_rng(0))
    assert abs(a.std() - np.exp(-1.0)) < 0.02
    assert np.all(pol.predict(obs) == 0.0)


def test_load_policy_errors(tmp_path: Path, tiny_run: Path) -> None:
    with pytest.raises(PolicyLoadError, match="no such policy"):
        load_policy(tmp_path / "nothing")
    (tmp_path / "g").mkdir()
    with pytest.raises(PolicyLoadError, match="missing policy.json"):
        load_policy(tmp_path / "g")
    (tmp_path / "g" / "policy.json").write_text("{not json")
    (tmp_path / "g" / "policy.npz").write_bytes(b"garbage")
    with pytest.raises(PolicyLoadError, match="not valid JSON"):
        load_policy(tmp_path / "g")
    (tmp_path / "g" / "policy.json").write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(PolicyLoadError, match="not a pneumatic-force-residual-policy"):
        load_policy(tmp_path / "g")
    with pytest.raises(PolicyLoadError, match="stable-baselines3 zip"):
        load_policy(tiny_run / "model.zip")
    good = json.loads((tiny_run / "policy" / "policy.json").read_text())
    (tmp_path / "g" / "policy.json").write_text(json.dumps(good))
    with pytest.raises(PolicyLoadError, match="cannot read the weights"):
        load_policy(tmp_path / "g")
    # a newer format version
    (tmp_path / "v").mkdir()
    (tmp_path / "v" / "policy.npz").write_bytes((tiny_run / "policy" / "policy.npz").read_bytes())
    (tmp_path / "v" / "policy.json").write_text(json.dumps({**good, "format_version": 99}))
    with pytest.raises(PolicyLoadError, match="format_version 99"):
        load_policy(tmp_path / "v")
    # incompatible: the env would give a different observation size
    kw = dict(good["env_kwargs"])
    kw["preview_steps"] = kw["preview_steps"] + 2
    (tmp_path / "v" / "policy.json").write_text(json.dumps({**good, "env_kwargs": kw}))
    with pytest.raises(PolicyLoadError, match="observation"):
        load_policy(tmp_path / "v")
    # an env the residual env refuses
    (tmp_path / "v" / "policy.json").write_text(json.dumps({**good, "env_kwargs": {**good["env_kwargs"], "agent_period": 1.5e-4}}))
    with pytest.raises(PolicyLoadError, match="refuses"):
        load_policy(tmp_path / "v")


# ---- training ----------------------------------------------------------------------------
def test_tiny_training_end_to_end(tiny_run: Path) -> None:
    """A few hundred steps: checkpoints, logs, curve, exported policy that reloads and runs."""
    for name in ("policy/policy.json", "policy/policy.npz", "best_policy/policy.json", "model.zip",
                 "model.vecnormalize.npz", "model.json", "eval.csv", "progress.csv", "training_curve.png",
                 "summary.json", "checkpoints/rl_model_128_steps.zip",
                 "checkpoints/rl_model_128_steps.vecnormalize.npz", "checkpoints/rl_model_128_steps.json"):
        assert (tiny_run / name).exists(), name
    assert list(tiny_run.glob("events.out.tfevents.*")), "no TensorBoard log"
    summary = json.loads((tiny_run / "summary.json").read_text())
    assert summary["timesteps"] == 256
    refs = (tiny_run / "eval_refs.csv").read_text().splitlines()
    assert refs[0] == "timesteps,reference,peak,d1_peak,rms,d1_rms" and refs[1].startswith("0,sine 90 N 1 Hz,")  # step 0: the zero residual
    assert refs[2].startswith("128,sine 90 N 1 Hz,")
    best = json.loads((tiny_run / "best_policy" / "policy.json").read_text())["validation"]
    assert isinstance(best["peak_ok"], bool) and best["per_reference"][0]["reference"] == "sine 90 N 1 Hz"
    pol = load_policy(tiny_run / "policy")
    assert pol.n_obs == 13 and pol.meta["algo"] == "ppo"
    plants = draw_plants(pol.env_kwargs["config"], 2, seed=5)
    refs = [PAPER_SUITE[0][2]] * 2
    logs = policy_logs(pol, plants, refs, [1, 2], duration=0.2)
    assert logs.shape == (2, 2000, 9) and np.all(np.isfinite(logs))
    # the exported numpy policy is the SB3 policy
    from stable_baselines3 import PPO

    from agents.checkpoints import load_vecnormalize

    model = PPO.load(str(tiny_run / "model.zip"), device="cpu")
    vn = load_vecnormalize(tiny_run / "model.vecnormalize.npz", model.get_env() or _DummyObsEnv(pol.n_obs))
    raw = np.random.default_rng(0).uniform(-0.5, 0.5, (16, pol.n_obs)).astype(np.float32)
    feats = raw @ pol.feature_matrix.T.astype(np.float32)
    sb3, _ = model.predict(vn.normalize_obs(feats), deterministic=True)
    np.testing.assert_allclose(pol.predict(raw), sb3, atol=1e-5)


def test_zero_init_starts_at_design1(tmp_path: Path) -> None:
    """Before any update the exported actor outputs exactly 0: training starts at Design 1."""
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.export import export_sb3
    from agents.train import _build_model, _make_vec_env

    for algo, extra in (("ppo", {"n_steps": 16, "batch_size": 16}), ("sac", {"learning_starts": 10, "buffer_size": 1000})):
        cfg = config_from_mapping({"algo": algo, "n_envs": 1, "policy": {"net_arch": [8]}, "algo_kwargs": extra,
                                   "env": {"overrides": {"preview_steps": 1}}})
        kw = env_kwargs_of(cfg)
        venv = VecNormalize(_make_vec_env(cfg, kw))
        pol = export_sb3(_build_model(cfg, venv, None), venv, kw)
        obs = np.random.default_rng(0).standard_normal((8, pol.n_obs))
        assert np.all(pol.predict(obs) == 0.0), algo
        venv.close()


@pytest.mark.parametrize("vec_env", ["dummy", "native"])
def test_training_is_deterministic_under_a_seed(tmp_path: Path, vec_env: str) -> None:
    cfg = dataclasses.replace(load_train_config(TINY), total_timesteps=128, vec_env=vec_env)
    a = np.load(Path(train(cfg, tmp_path / "a", progress_bar=False, verbose=0)["output_dir"]) / "policy" / "policy.npz")
    b = np.load(Path(train(cfg, tmp_path / "b", progress_bar=False, verbose=0)["output_dir"]) / "policy" / "policy.npz")
    assert a.files == b.files
    for k in a.files:
        assert np.array_equal(a[k], b[k]), k
    c = np.load(Path(train(dataclasses.replace(cfg, seed=4), tmp_path / "c", progress_bar=False,
                           verbose=0)["output_dir"]) / "policy" / "policy.npz")
    assert not all(np.array_equal(a[k], c[k]) for k in a.files)


def test_resume_from_checkpoint(tiny_run: Path, tmp_path: Path) -> None:
    import shutil

    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    cfg = dataclasses.replace(load_train_config(TINY), total_timesteps=384)
    summary = train(cfg, run, resume=run / "checkpoints" / "rl_model_256_steps.zip", progress_bar=False, verbose=0)
    assert summary["timesteps"] == 384
    ev = np.loadtxt(run / "eval.csv", delimiter=",", skiprows=1)
    assert ev[-1, 0] == 384
    with pytest.raises(ConfigError, match="no such checkpoint"):
        train(cfg, run, resume=run / "checkpoints" / "nope.zip", progress_bar=False, verbose=0)


def test_sac_tiny_run(tmp_path: Path) -> None:
    cfg = config_from_mapping({
        "algo": "sac", "total_timesteps": 200, "n_envs": 1, "seed": 1,
        "env": {"max_episode_steps": 100, "overrides": {"preview_steps": 1}},
        "policy": {"net_arch": [16]},
        "algo_kwargs": {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000},
        "validation": {"every_steps": 200, "n_plants": 1, "duration": 0.1, "t_start": 0.05,
                       "references": [{"kind": "sine", "amplitude": 90.0, "frequency": 1.0}]},
        "checkpoint": {"every_steps": 100}, "logging": {"formats": ["csv"], "progress_bar": False},
    }, name="sac_tiny")
    out = Path(train(cfg, tmp_path / "sac", progress_bar=False, verbose=0)["output_dir"])
    pol = load_policy(out / "policy")
    assert pol.squash == "tanh" and pol.log_std_head is not None
    a = pol.predict(np.zeros((3, pol.n_obs)), deterministic=False, rng=np.random.default_rng(0))
    assert a.shape == (3, 1) and np.all(np.abs(a) < 1.0)


# ---- config errors -----------------------------------------------------------------------
@pytest.mark.parametrize(("data", "match"), [
    ({"algo": "dqn"}, r"algo='dqn': must be one of \['ppo', 'sac'\]"),
    ({"total_timestep": 10}, r"unknown key\(s\) \['total_timestep'\]"),
    ({"total_timesteps": "many"}, r"total_timesteps='many': must be an int"),
    ({"total_timesteps": 1.5}, r"total_timesteps=1.5: must be an int"),
    ({"n_envs": 0}, r"n_envs=0: must be > 0"),
    ({"env": {"residual_scal": 1.0}}, r"env: unknown key\(s\) \['residual_scal'\]"),
    ({"env": {"residual_scale": "big"}}, r"env.residual_scale='big': must be a number"),
    ({"env": {"base": "design3"}}, r"env.base='design3'"),
    ({"env": []}, r"env: must be a mapping"),
    ({"policy": {"net_arch": [64, -1]}}, r"policy.net_arch"),
    ({"policy": {"zero_init": "yes"}}, r"policy.zero_init='yes': must be a bool"),
    ({"algo_kwargs": {"n_stepz": 5}}, r"algo_kwargs.n_stepz: not an argument of PPO"),
    ({"algo_kwargs": {"learning_rate": "fast"}}, r"algo_kwargs.learning_rate='fast': must be a number"),
    ({"algo_kwargs": {"seed": 3}}, r"algo_kwargs.seed: set by the trainer"),
    ({"validation": {"t_start": 5.0}}, r"validation.t_start=5.0"),
    ({"validation": {"references": [{"kind": "sine", "amp": 3}]}}, r"validation.references\[0\]"),
    ({"logging": {"formats": ["csv", "wandb"]}}, r"logging.formats: 'wandb'"),
    ({"lr_schedule": "cosine"}, r"lr_schedule='cosine'"),
    ({"reward": {"kind": "l3"}}, r"reward.kind='l3'"),
    ({"reward": {"action_rate_penalty": -1.0}}, r"reward.action_rate_penalty=-1.0"),
])
def test_config_errors_are_refused_clearly(data: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        config_from_mapping(data)


def test_config_file_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_train_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_train_config(bad)
    env_bad = tmp_path / "env_bad.yaml"
    env_bad.write_text("env: {config: no_such_preset}\n")
    with pytest.raises(ConfigError, match="no_such_preset"):
        env_kwargs_of(load_train_config(env_bad))
    ov = tmp_path / "ov.yaml"
    ov.write_text("env: {overrides: {preview_stepz: 3}}\n")
    with pytest.raises(ConfigError, match="preview_stepz"):
        env_kwargs_of(load_train_config(ov))
    # YAML 1.2 floats: 3.0e-4 and 3e-4 are numbers
    ok = tmp_path / "ok.yaml"
    ok.write_text("algo_kwargs: {learning_rate: 3e-4}\n")
    assert load_train_config(ok).algo_kwargs["learning_rate"] == 3e-4


def test_cli_reports_config_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from pneumatic_env.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: ppo\nn_env: 3\n")
    assert main(["train", "--config", str(bad)]) == 2
    assert "unknown key(s) ['n_env']" in capsys.readouterr().err


def test_shipped_configs_are_valid() -> None:
    for path in sorted((ROOT / "configs" / "train").glob("*.yaml")):
        cfg = load_train_config(path)
        env_kwargs_of(cfg)


# ---- the PPO policy kept for the record (history/policies/) --------------------------------------
SHIPPED = ROOT / "history" / "policies" / "residual_ppo"


def test_shipped_policy_loads_and_beats_design1_on_held_out_plants() -> None:
    """A short regression check of the committed policy (the full table is in its README)."""
    from pneumatic_env.seeds import SUITE_NOISE_SEED0, TEST_SEED

    pol = load_policy(SHIPPED)
    assert pol.meta["algo"] == "ppo" and pol.env_kwargs.get("residual_space") == "v"
    plants = draw_plants("wide", 4, seed=TEST_SEED)
    refs = [PAPER_SUITE[3][2]] * 4  # sine 90 N 1 Hz
    seeds = [SUITE_NOISE_SEED0 + i for i in range(4)]
    from agents.evaluate import metrics_from_logs

    m_pol = metrics_from_logs(policy_logs(pol, plants, refs, seeds, duration=2.0), t_start=1.0)
    m_d1 = metrics_from_logs(design1_logs(plants, refs, seeds, duration=2.0,
                                          nominal=load_config("wide").plant), t_start=1.0)
    assert m_pol[:, 1].mean() < 0.8 * m_d1[:, 1].mean()
    assert m_pol[:, 0].mean() < m_d1[:, 0].mean()


def test_shipped_policy_runs_on_the_emulated_hardware_env() -> None:
    """The policy runs unchanged on the hardware env's residual interface.

    Same observation layout and residual rule (``LoadedPolicy.hardware_env_kwargs``: base,
    residual space and scale); the stateful history is reset at the episode start.
    """
    import gymnasium as gym

    import pneumatic_env  # noqa: F401  (registers the ids)

    pol = load_policy(SHIPPED)
    kw = pol.env_kwargs
    # the documented recipe: hardware_env_kwargs(rig config) carries the agent period and the preview;
    # the emulated rig runs at 1 ms, so the 1 ms agent acts every control period (frame_skip 1)
    hw_kw = pol.hardware_env_kwargs("emulated")
    assert hw_kw["frame_skip"] == 1 and hw_kw["preview_steps"] == kw["preview_steps"]
    assert pol.hardware_env_kwargs({"control_period": 2e-4, "timer_spin": 5e-5})["frame_skip"] == 5
    with pytest.raises(PolicyLoadError, match="whole number"):
        pol.hardware_env_kwargs({"control_period": 3e-4, "timer_spin": 5e-5})
    env = gym.make("PneumaticForceHardware-v0", config="emulated", **hw_kw, safety={"watchdog_timeout": 1.0})
    try:
        assert env.observation_space.shape == (pol.n_obs,)
        assert env.unwrapped.config.frame_skip == 1
        obs, _ = env.reset(seed=0)
        pol.reset()
        for _ in range(20):
            a = pol.predict(obs[None, :])[0].astype(np.float32)
            obs, _, term, _, info = env.step(a)
            assert not term and info["fault"] == ""
            assert info["u_applied"] == pytest.approx(np.clip(info["u_base"] + info["u_residual"], -2e-3, 2e-3),
                                                      rel=1e-9, abs=1e-12)
    finally:
        env.close()
