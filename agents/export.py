"""Export a trained stable-baselines3 model to the framework-free policy of :mod:`agents.policy`.

:func:`export_sb3` reads a PPO or SAC ``MlpPolicy`` (its hidden layers, action head and, for
PPO, ``log_std``) and the ``VecNormalize`` statistics into a :class:`~agents.policy.LoadedPolicy`,
which :func:`agents.policy.save_policy` writes as numpy arrays + JSON.  The only module of the
policy path that needs torch and stable-baselines3; running a saved policy needs neither.

:func:`export_saved` does the same after the fact, from files on disk: an SB3 zip written by
``pneumatic-force train`` (``<run>/model.zip`` or a checkpoint ``rl_model_<N>_steps.zip``),
the ``.vecnormalize.npz`` statistics beside it and the training config (read from the run
state ``.json`` beside the zip, or given)::

    from agents.export import export_saved
    from agents.policy import save_policy
    save_policy(export_saved("runs/my_run/model.zip"), "runs/my_run/exported")
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import torch.nn as nn
from stable_baselines3 import PPO, SAC

from agents.policy import LoadedPolicy, feature_map, policy_layout
from pneumatic_env.exceptions import PolicyLoadError

__all__ = ["export_sb3", "export_saved"]



def _linear_layers(seq: Any) -> tuple[list[tuple[np.ndarray, np.ndarray]], str]:
    layers: list[tuple[np.ndarray, np.ndarray]] = []
    act = "identity"
    names = {nn.Tanh: "tanh", nn.ReLU: "relu", nn.ELU: "elu"}
    for m in seq.modules() if not isinstance(seq, nn.Linear) else [seq]:
        if isinstance(m, nn.Linear):
            layers.append((m.weight.detach().cpu().numpy().astype(np.float64),
                           m.bias.detach().cpu().numpy().astype(np.float64)))
        elif type(m) in names:
            if act not in ("identity", names[type(m)]):
                raise PolicyLoadError("mixed activations are not supported by the export")
            act = names[type(m)]
    return layers, act


def export_sb3(model: Any, vecnormalize: Any, env_kwargs: Mapping[str, Any],
               meta: Mapping[str, Any] | None = None, history: tuple[int, int] = (1, 1),
               increments: bool = False) -> LoadedPolicy:
    """Export a stable-baselines3 PPO/SAC model (MlpPolicy) to a :class:`LoadedPolicy`.

    ``vecnormalize``: the ``VecNormalize`` wrapper used in training (or ``None`` for no
    normalisation); ``env_kwargs``: what :class:`~pneumatic_env.residual.ResidualForceEnv` takes;
    ``history``: (frames, stride) of the observation history the model was trained on;
    ``increments``: its preview features (:func:`agents.policy.feature_map`).
    """
    frames, stride = history
    n_in = int(model.observation_space.shape[0])
    if n_in % frames:
        raise PolicyLoadError(f"model input of {n_in} features is not {frames} history frames")
    n_obs = n_in // frames
    if env_kwargs.get("task") == "position":  # no preview samples: the identity
        fmap = np.eye(n_obs)
    else:
        layout = policy_layout(env_kwargs)
        fmap = feature_map(n_obs, layout.n_preview, layout.n_extra, increments)
    if vecnormalize is not None and getattr(vecnormalize, "norm_obs", False):
        mean = np.asarray(vecnormalize.obs_rms.mean, dtype=np.float64)
        var = np.asarray(vecnormalize.obs_rms.var, dtype=np.float64)
        clip_obs, eps = float(vecnormalize.clip_obs), float(vecnormalize.epsilon)
    else:
        # no normalisation: the identity up to 5e-9 (a policy file needs epsilon > 0)
        mean, var, clip_obs, eps = np.zeros(n_in), np.ones(n_in), math.inf, 1e-8
    log_std = head = None
    if isinstance(model, PPO):
        pol = model.policy
        hidden, act = _linear_layers(pol.mlp_extractor.policy_net)
        out, _ = _linear_layers(pol.action_net)
        squash = "clip"
        log_std = pol.log_std.detach().cpu().numpy().astype(np.float64)
        algo = "ppo"
    elif isinstance(model, SAC):
        actor = model.policy.actor
        hidden, act = _linear_layers(actor.latent_pi)
        out, _ = _linear_layers(actor.mu)
        hs, _ = _linear_layers(actor.log_std)
        head = hs[0]
        squash = "tanh"
        algo = "sac"
    else:
        raise PolicyLoadError(f"cannot export a {type(model).__name__}: PPO or SAC only")
    m = dict(meta or {})
    m.setdefault("algo", algo)
    return LoadedPolicy(env_kwargs=dict(env_kwargs), feature_matrix=fmap, obs_mean=mean, obs_var=var,
                        clip_obs=clip_obs if math.isfinite(clip_obs) else 1e30, epsilon=eps,
                        layers=hidden + out, activation=act, squash=squash, log_std=log_std,
                        log_std_head=head, meta=m, history_frames=frames, history_stride=stride)


def export_saved(zip_path: str | Path, config: str | Path | None = None) -> LoadedPolicy:
    """Export a saved SB3 zip (+ its ``.vecnormalize.npz``) to a :class:`LoadedPolicy`.

    ``zip_path``: ``<run>/model.zip`` or a checkpoint zip of ``pneumatic-force train``.
    ``config``: the training config it was trained with (a name in ``configs/train/`` or a
    path, e.g. ``<run>/train_config.yaml``); by default the one in the run state ``.json``
    beside the zip. The config gives ``env_kwargs`` (the residual env the policy acts in:
    preset, base controller, residual space and scale, agent period, preview), the
    observation history and the preview features, all stored in the exported policy.
    The VecNormalize statistics are read as plain arrays (no pickle); a model trained without
    normalisation (no ``.npz`` beside it and ``normalized: false`` in its state) exports
    without. Raises :class:`PolicyLoadError` or :class:`~pneumatic_env.exceptions.ConfigError`
    naming the missing or bad file.
    """
    from agents import checkpoints as ckpt
    from agents.config import config_from_mapping, env_kwargs_of, load_train_config

    zp = Path(zip_path)
    if not zp.is_file():
        raise PolicyLoadError(f"{zp}: no such SB3 zip")
    state = ckpt.read_state(zp) if config is None else None
    if config is not None:
        cfg = load_train_config(config)
    else:
        tc = state.get("train_config") if state else None
        if not isinstance(tc, dict):
            raise PolicyLoadError(f"{zp}: its run state holds no training config; pass config=")
        cfg = config_from_mapping(tc, name=str(tc.get("name", zp.stem)))
    vn_path = ckpt.vecnormalize_path(zp)
    vn = None
    if vn_path.is_file():
        a = ckpt._load_npz(vn_path)
        try:
            vn = SimpleNamespace(norm_obs=bool(a["norm_obs"]), clip_obs=float(a["clip_obs"]),
                                 epsilon=float(a["epsilon"]),
                                 obs_rms=SimpleNamespace(mean=a["obs_mean"], var=a["obs_var"]))
        except KeyError as exc:
            raise PolicyLoadError(f"{vn_path}: not VecNormalize statistics of this tool (missing {exc})") from exc
    elif state is None or state.get("normalized", True):
        raise PolicyLoadError(f"{zp}: no VecNormalize statistics {vn_path.name} beside it (a model trained "
                              "with normalisation cannot be exported without them)")
    algo = {"ppo": PPO, "sac": SAC}[cfg.algo]
    model = algo.load(str(zp), device="cpu")
    meta = {"name": cfg.name, "algo": cfg.algo, "train_config": cfg.to_dict(), "exported_from": zp.name}
    return export_sb3(model, vn, env_kwargs_of(cfg), meta,
                      (cfg.policy.history_frames, cfg.policy.history_stride),
                      increments=cfg.policy.preview_features == "increments")
