"""Gymnasium wrappers that give plain stable-baselines3 the CLI trainer's setting.

``pneumatic-force train`` does two things on top of the residual env that a user calling
``PPO("MlpPolicy", env)`` directly would otherwise miss:

* the **training reward** (``reward:`` of a training config): ``kind: abs`` is
  ``-|e| / scale - action_rate_penalty * (a - a_prev)^2`` with e [N] the measured force error
  at the end of the step, instead of the env's ``-mean(e^2) / (10 N)^2``;
* the **policy's feature map** (:func:`agents.policy.feature_map`): reference-preview samples
  minus the current reference, which :func:`agents.export.export_sb3` stores in the exported
  policy.

:class:`TrainingReward` and :class:`agents.policy.FeatureObservation` are those two as
single-env wrappers; :func:`make_training_env` builds the whole training env of a config::

    from stable_baselines3 import PPO
    from agents.wrappers import make_training_env

    env = make_training_env("residual_ppo")     # configs/train/residual_ppo.yaml's env + reward + features
    model = PPO("MlpPolicy", env)

Both wrappers act on whatever the wrapped env returns (any observation length, any
preview/history option of the residual env), reading only the documented observation layout
(index 3: force error / force_scale; index 9: previous action).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from pneumatic_env.exceptions import ConfigError
from pneumatic_env.signals import OBS_FORCE_ERROR, OBS_PREV_ACTION

__all__ = ["TrainingReward", "make_training_env", "training_env_kwargs"]


class TrainingReward(gym.Wrapper):
    """The CLI trainer's reward on a single env (``reward:`` section of a training config).

    ``kind="env"``: the env's own reward, unchanged.  ``kind="abs"``: ``-|e| / scale -
    action_rate_penalty * (a - a_prev)^2`` with e [N] = observation[3] * force_scale (the
    measured force error at the end of the step), ``scale`` [N] > 0, a the clipped action and
    a_prev the previous one (the observation's previous action after a reset).  The env's
    reward stays in ``info["env_reward"]``.  Must wrap the raw env (before a feature map).
    """

    def __init__(self, env: gym.Env, kind: str = "abs", scale: float = 10.0,
                 action_rate_penalty: float = 0.0) -> None:
        super().__init__(env)
        if kind not in ("env", "abs"):
            raise ConfigError(f"TrainingReward kind={kind!r}: must be 'env' or 'abs'")
        if not (np.isfinite(scale) and scale > 0):
            raise ConfigError(f"TrainingReward scale={scale!r}: must be a finite number of newtons > 0")
        if not (np.isfinite(action_rate_penalty) and action_rate_penalty >= 0):
            raise ConfigError(f"TrainingReward action_rate_penalty={action_rate_penalty!r}: must be >= 0")
        shape = env.observation_space.shape
        if shape is None or len(shape) != 1 or shape[0] <= OBS_PREV_ACTION:
            raise ConfigError(f"TrainingReward: needs the residual env's flat observation, got shape {shape}")
        self.kind, self.scale, self.action_rate_penalty = kind, float(scale), float(action_rate_penalty)
        self.force_scale = float(env.unwrapped.config.force_scale)
        self._prev_a = 0.0

    def reset(self, **kwargs: Any) -> Any:
        """Reset; a_prev is the observation's previous action."""
        obs, info = self.env.reset(**kwargs)
        self._prev_a = float(obs[OBS_PREV_ACTION])
        return obs, info

    def step(self, action: Any) -> Any:
        """Step the env and replace its reward by the training reward."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        a = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        if self.kind == "abs":
            e = abs(float(obs[OBS_FORCE_ERROR])) * self.force_scale
            da = a - self._prev_a
            info = dict(info)
            info["env_reward"] = float(reward)
            reward = float(-e / self.scale - self.action_rate_penalty * da * da)
        self._prev_a = a
        return obs, reward, terminated, truncated, info


def training_env_kwargs(config: str | Path) -> tuple[dict[str, Any], Any]:
    """``(env_kwargs, TrainConfig)`` of a training config (name in ``configs/train/`` or a path)."""
    from agents.config import env_kwargs_of, load_train_config

    cfg = load_train_config(config)
    return env_kwargs_of(cfg), cfg


def make_training_env(config: str | Path = "residual_ppo", features: bool = True,
                      reward: bool = True) -> gym.Env:
    """The single training env of a training config, as ``pneumatic-force train`` builds it.

    The residual env with the config's env preset, base controller, residual scale, agent
    period [s], preview and episode length, wrapped in :class:`TrainingReward` (``reward``)
    and :class:`agents.policy.FeatureObservation` (``features``).  What the CLI adds on top
    (``VecNormalize``, ``n_envs`` copies, the zero-initialised last layer) is SB3's own
    business: wrap ``DummyVecEnv([lambda: make_training_env(...)] * n)`` in ``VecNormalize``
    for the normalisation.
    """
    from agents.policy import FeatureObservation, make_residual_env

    kw, cfg = training_env_kwargs(config)
    env = make_residual_env(kw, cfg.env.max_episode_steps)
    if reward:
        env = TrainingReward(env, cfg.reward.kind, cfg.reward.scale, cfg.reward.action_rate_penalty)
    if features:
        env = FeatureObservation(env, int(kw.get("preview_steps", 0)), cfg.policy.preview_features == "increments")
    return env
