"""``train --init-from``: PPO starts from a saved policy (its weights and statistics), with a reward
measured against the base's own error, and keeps at least the starting policy's score.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecNormalize

from agents.config import env_kwargs_of
from agents.finetune import check_init_policy, init_model, load_init_policy
from agents.policy import load_policy
from agents.train import _build_model, _make_vec_env, load_train_config, train
from pneumatic_env.exceptions import ConfigError

TINY = Path(__file__).resolve().parent.parent / "configs" / "train" / "tiny.yaml"


def test_init_model_reproduces_the_starting_policy(tiny_training_run: Path) -> None:
    from agents.export import export_sb3

    cfg = load_train_config(TINY)
    start = load_init_policy(str(tiny_training_run / "policy"))
    kw = env_kwargs_of(cfg)
    venv = VecNormalize(_make_vec_env(cfg, kw))
    model = _build_model(cfg, venv, None)
    init_model(model, venv, start, cfg)
    pol = export_sb3(model, venv, kw)
    obs = np.random.default_rng(0).normal(0, 0.3, (32, start.n_obs))
    np.testing.assert_allclose(pol.predict(obs), start.predict(obs), atol=1e-5)
    assert not np.allclose(start.predict(obs), 0.0)  # a policy that acts: the test can fail
    before = venv.obs_rms.mean.copy()
    venv.reset()
    np.testing.assert_array_equal(venv.obs_rms.mean, before)  # frozen statistics
    venv.close()


def test_init_policy_must_fit_the_config(tiny_training_run: Path) -> None:
    cfg = load_train_config(TINY)
    start = load_policy(tiny_training_run / "policy")
    kw = env_kwargs_of(cfg)
    with pytest.raises(ConfigError, match="net_arch"):
        check_init_policy(start, dataclasses.replace(cfg, policy=dataclasses.replace(cfg.policy, net_arch=[8])), kw, 13)
    with pytest.raises(ConfigError, match="residual_scale"):
        check_init_policy(start, cfg, {**kw, "residual_scale": 2.0}, 13)
    with pytest.raises(ConfigError, match="ppo"):
        check_init_policy(start, dataclasses.replace(cfg, algo="sac"), kw, 13)
    with pytest.raises(ConfigError, match="--init-from"):
        load_init_policy("no_such_policy")


def test_finetune_keeps_at_least_the_starting_policys_score(tiny_training_run: Path, tmp_path: Path) -> None:
    """A tiny vs-base fine-tune from the tiny run's policy: step 0 validates it, the kept one is never worse."""
    cfg = dataclasses.replace(load_train_config(TINY), total_timesteps=128, init_from=str(tiny_training_run / "policy"),
                              reward=dataclasses.replace(load_train_config(TINY).reward, kind="vs_base"))
    summary = train(cfg, tmp_path / "ft", progress_bar=False, verbose=0)
    rows = np.genfromtxt(tmp_path / "ft" / "eval.csv", delimiter=",", names=True)
    assert rows["timesteps"][0] == 0 and rows["zero_residual"][0] == 1  # the base
    assert rows["timesteps"][1] == 0 and rows["zero_residual"][1] == 0  # the starting policy
    start_val = json.loads((tiny_training_run / "policy" / "policy.json").read_text())["validation"]
    assert rows["rms"][1] == pytest.approx(start_val["rms"], rel=1e-4)  # it is the starting policy
    assert summary["kept"]["rms"] <= rows["rms"][1] + 1e-12
    meta = json.loads((tmp_path / "ft" / "policy" / "policy.json").read_text())
    assert meta["init_from"]["policy"] == str(tiny_training_run / "policy")
    assert meta["train_config"]["reward"]["kind"] == "vs_base"


def test_vs_base_reward_is_zero_for_a_zero_residual() -> None:
    """The shadow base runs the same plants and noise: a zero residual earns exactly 0 reward."""
    cfg = load_train_config(TINY)
    cfg = dataclasses.replace(cfg, reward=dataclasses.replace(cfg.reward, kind="vs_base", action_rate_penalty=0.0))
    venv = _make_vec_env(cfg, env_kwargs_of(cfg))
    venv.seed(5)
    venv.reset()
    total = 0.0
    for _ in range(150):  # past an episode end (100 steps): the shadow stays in step
        venv.step_async(np.zeros((cfg.n_envs, 1), np.float32))
        _, rew, _, _ = venv.step_wait()
        total += float(np.abs(rew).sum())
    assert total == 0.0
    venv.step_async(np.full((cfg.n_envs, 1), 0.8, np.float32))
    _, rew, _, _ = venv.step_wait()
    assert np.any(rew != 0.0)
    venv.close()
