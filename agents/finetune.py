"""``pneumatic-force train --init-from POLICY``: PPO fine-tuning that starts from a saved policy.

The usual start is a distilled student (``pneumatic-force distill``, e.g. the shipped
``policies/residual_anticipate``): it already does what its teacher does, from measured
signals, and PPO is to improve it on the true closed-loop error.  :func:`init_model` copies the
policy file into the stable-baselines3 model before any update:

* the actor's hidden layers and output layer (``mlp_extractor.policy_net``, ``action_net``)
  take the file's weights; PPO's ``log_std`` starts at the config's ``policy.log_std_init``
  (the exploration), the critic starts fresh;
* ``VecNormalize``'s observation statistics (mean, variance, epsilon, clip) become the file's
  and stay frozen (:func:`freeze_obs_stats`): the network's inputs mean what they meant when
  it was fitted, and the gate's training box (:mod:`agents.gate`) still describes them.  The
  reward statistics are learnt as usual.

The exported policies of such a run (validation, ``best_policy/``, ``policy/``) carry the
starting policy's gate.  With the step-0 validation of :mod:`agents.callbacks` the starting
policy is itself a candidate for ``best_policy/``, so the kept policy never scores worse than
the student on the validation set.  The reward of the recipe (``reward.kind: vs_base``,
:class:`agents.train._TrainingWrapper`) is measured against the base's own error on the same
plant and noise, from a shadow rollout of the base.

Requirements, checked with a :class:`~pneumatic_env.exceptions.ConfigError` naming what
differs: PPO; the same network (hidden sizes, activation) and observation history as the
config; the same residual (space, scale, agent period) and observation width as the config's
env.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
import torch.nn as nn

from agents.config import TrainConfig
from agents.policy import LoadedPolicy
from pneumatic_env.exceptions import ConfigError, PolicyLoadError

__all__ = ["load_init_policy", "check_init_policy", "init_model", "freeze_obs_stats"]


def load_init_policy(path: str) -> LoadedPolicy:
    """Load ``--init-from`` (a policy folder or a shipped policy's name); errors name it."""
    from agents.policy import load_policy
    from pneumatic_env.resources import resolve_policy_path

    try:
        return load_policy(resolve_policy_path(path))
    except PolicyLoadError as exc:
        raise ConfigError(f"--init-from {path!r}: {exc}") from exc


def check_init_policy(pol: LoadedPolicy, cfg: TrainConfig, env_kwargs: dict[str, Any], n_obs: int) -> None:
    """Refuse a starting policy that does not fit the config (module docstring)."""
    where = "--init-from"
    if cfg.algo != "ppo":
        raise ConfigError(f"{where}: fine-tuning from a policy file is for algo ppo (got {cfg.algo!r})")
    if pol.squash != "clip":
        raise ConfigError(f"{where}: the policy squashes with {pol.squash!r} (SAC); PPO clips its action")
    hidden = [w.shape[0] for w, _ in pol.layers[:-1]]
    if hidden != list(cfg.policy.net_arch) or pol.activation != cfg.policy.activation:
        raise ConfigError(f"{where}: the policy's network is {hidden} {pol.activation}, the config's "
                          f"policy.net_arch {list(cfg.policy.net_arch)} {cfg.policy.activation}")
    if (pol.history_frames, pol.history_stride) != (cfg.policy.history_frames, cfg.policy.history_stride):
        raise ConfigError(f"{where}: the policy's history is {pol.history_frames} frames x {pol.history_stride}, "
                          f"the config's {cfg.policy.history_frames} x {cfg.policy.history_stride}")
    if pol.n_obs != n_obs:
        raise ConfigError(f"{where}: the policy reads {pol.n_obs} observations, the config's env gives {n_obs}")
    for key, default in (("residual_space", "spool"), ("residual_scale", None), ("agent_period", 1e-3)):
        a, b = pol.env_kwargs.get(key, default), env_kwargs.get(key, default)
        if a != b:
            raise ConfigError(f"{where}: the policy's {key} is {a!r}, the config's env gives {b!r}")


def init_model(model: Any, venv: Any, pol: LoadedPolicy, cfg: TrainConfig) -> None:
    """Copy ``pol``'s actor into the PPO ``model`` and its statistics into ``venv`` (VecNormalize)."""
    p = model.policy
    hidden = [m for m in p.mlp_extractor.policy_net.modules() if isinstance(m, nn.Linear)]
    if len(hidden) != len(pol.layers) - 1:
        raise ConfigError(f"--init-from: the model has {len(hidden)} hidden layers, the policy {len(pol.layers) - 1}")
    with torch.no_grad():
        for lin, (w, b) in zip([*hidden, p.action_net], pol.layers, strict=True):
            if tuple(lin.weight.shape) != w.shape:
                raise ConfigError(f"--init-from: layer of shape {w.shape}, the model's is {tuple(lin.weight.shape)}")
            lin.weight.copy_(torch.as_tensor(w, dtype=lin.weight.dtype))
            lin.bias.copy_(torch.as_tensor(b, dtype=lin.bias.dtype))
        p.log_std.fill_(cfg.policy.log_std_init)
    if not getattr(venv, "norm_obs", False):
        raise ConfigError("--init-from: needs normalize.obs true (the policy's statistics go into VecNormalize)")
    venv.obs_rms.mean = np.array(pol.obs_mean, dtype=np.float64)
    venv.obs_rms.var = np.array(pol.obs_var, dtype=np.float64)
    venv.obs_rms.count = 1e12  # weight of a frozen statistic (never updated: freeze_obs_stats)
    venv.epsilon, venv.clip_obs = float(pol.epsilon), float(pol.clip_obs)
    freeze_obs_stats(venv)


def freeze_obs_stats(venv: Any) -> None:
    """Stop ``VecNormalize`` from updating its observation statistics (rewards still are)."""
    venv.obs_rms.update = lambda arr: None
