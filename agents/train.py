"""``pneumatic-force train``: train a residual policy on top of Design 1 with stable-baselines3.

    pneumatic-force train --config configs/train/residual_ppo.yaml [--output DIR]
                          [--resume DIR/checkpoints/rl_model_400000_steps.zip]
                          [--total-timesteps N] [--seed N] [--no-progress]
    pneumatic-force train --config ... --seeds 0,1,2 [--engine local|ray] [--address ADDR]
                          (one run folder per seed and an aggregate: agents.seeds)

A training config (``configs/train/<name>.yaml``) is checked key by key (an unknown key or
a wrong type raises :class:`~pneumatic_env.exceptions.ConfigError` naming it)::

    name: residual_ppo          # run name (default: the file's stem)
    algo: ppo                   # ppo | sac
    total_timesteps: 4000000    # agent steps (1 ms each by default)
    seed: 0                     # model seed; training env i is seeded seed + i
    n_envs: 8                   # parallel environments
    vec_env: native             # dummy (one process) | subproc (one process per env) |
                                # native (agents.residual_vector: one jitted kernel for all)
    torch_threads: 1
    lr_schedule: constant       # constant | linear (learning_rate -> 0 over the run)
    output_dir: runs/residual_ppo   # default runs/<name> (outside the package)
    env:
      config: wide              # env preset (configs/<name>.yaml) or a path
      base: design1             # design1 | design2
      base_gains: {}            # other gains of the base controller, e.g. {K: [K_1, K_2]}
                                # (Design1/Design2 fields; stored in the policy file)
      residual_space: spool     # spool (added to the spool command) | v (added to Design 1's
                                # virtual input before the feedback linearization) | gain
                                # (Design 1's linearizing command times residual_scale ** a)
      residual_scale: 1.0       # residual authority: fraction of u_max [-] (spool), N/s (v) or
                                # the largest gain factor [-] (gain)
      agent_period: 0.001       # [s], a multiple of the 100 us control period
      max_episode_steps: 2000
      overrides: {preview_steps: 8, preview_dt: 0.005}   # EnvConfig / PlantParams fields
    normalize: {obs: true, reward: true, clip_obs: 10.0, clip_reward: 10.0}
    reward: {kind: abs, scale: 10.0, action_rate_penalty: 0.5}   # or kind: env
    policy: {net_arch: [64, 64], activation: tanh, log_std_init: -2.0, zero_init: true,
             history_frames: 1, history_stride: 1}   # observation history (agents.history)
    algo_kwargs: {learning_rate: 3.0e-4, n_steps: 512, ...}   # PPO(...) / SAC(...) arguments
    validation: {every_steps: 200000, n_plants: 6, plant_seed: 777, noise_seed0: 900000,
                 duration: 3.0, t_start: 1.0, selection: mean,   # or worst_row
                 references: [{kind: sine, amplitude: 90, frequency: 1}, ...]}
    checkpoint: {every_steps: 500000}
    logging: {formats: [csv, tensorboard], progress_bar: true}

Outputs in the run folder: ``checkpoints/`` (SB3 zips + VecNormalize statistics as .npz +
run state as .json, for ``--resume``; see :mod:`agents.checkpoints`), ``progress.csv`` and
``tb/`` (SB3 logger: CSV and TensorBoard), ``eval.csv`` (validation metrics), ``policy/``
(the final policy in the numpy format of :mod:`agents.policy`), ``best_policy/`` (lowest
validation rms), ``model.zip`` + ``model.vecnormalize.npz`` + ``model.json`` (final SB3
state), ``train_config.yaml`` (the resolved config), ``training_curve.png`` and
``summary.json`` (steps, wall-clock time). A folder that already holds a run is refused
(``--overwrite`` replaces it); every file is written atomically (temporary name + rename).

The actor starts at a zero output (last layer's weights and bias zeroed; for PPO a small
``log_std``), so training starts from Design 1's behaviour.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import math
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from pneumatic_env.exceptions import ConfigError
from pneumatic_env.seeds import VALIDATION_NOISE_SEED0, VALIDATION_PLANT_SEED

__all__ = [
    "TrainConfig",
    "load_train_config",
    "train",
    "add_arguments",
    "main",
    "env_kwargs_of",
    "plot_training_curve",
    "read_env_preset",
]


# ---- YAML with YAML 1.2 floats ("3e-4", "5.0e4" are numbers, not strings) ------------------
class _Loader(yaml.SafeLoader):
    pass


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def _load_yaml(path: Path) -> Any:
    try:
        return yaml.load(path.read_text(), Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc


# ---- the config ---------------------------------------------------------------------------
@dataclass(frozen=True)
class EnvSection:
    """The residual env of the training (see the module docstring)."""

    config: str = "wide"
    base: str = "design1"
    base_gains: dict[str, Any] = field(default_factory=dict)
    residual_space: str = "spool"
    residual_scale: float = 1.0
    agent_period: float = 1e-3
    max_episode_steps: int = 2000
    overrides: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class NormalizeSection:
    """``VecNormalize`` settings (observation and reward running normalisation)."""

    obs: bool = True
    reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0


@dataclass(frozen=True)
class RewardSection:
    """Training reward: ``env`` (the env's own) or ``abs`` (-|e|/scale - penalty * da^2)."""

    kind: str = "env"
    scale: float = 10.0
    action_rate_penalty: float = 0.0


@dataclass(frozen=True)
class PolicySection:
    """Actor/critic MLP: hidden sizes, activation, initial log std, zero-initialised output."""

    net_arch: list[int] = field(default_factory=lambda: [64, 64])
    activation: str = "tanh"
    log_std_init: float = -2.0
    zero_init: bool = True
    history_frames: int = 1
    history_stride: int = 1


@dataclass(frozen=True)
class ValidationSection:
    """The fixed validation set: plants from ``plant_seed``, noise seeds ``noise_seed0 + i``.

    ``selection``: how ``best_policy/`` is chosen, ``mean`` (lowest mean rms among the
    evaluations whose every reference keeps its mean peak at or below Design 1's) or
    ``worst_row`` (lowest worst-row score, see :class:`agents.callbacks.ValidationCallback`).
    """

    every_steps: int = 200_000
    n_plants: int = 6
    plant_seed: int = VALIDATION_PLANT_SEED  # pneumatic_env.seeds: disjoint from training/tuning/test
    noise_seed0: int = VALIDATION_NOISE_SEED0
    duration: float = 3.0
    t_start: float = 1.0
    selection: str = "mean"
    references: list[dict[str, Any]] = field(default_factory=lambda: [
        {"kind": "sine", "amplitude": 90.0, "frequency": 1.0},
        {"kind": "sine", "amplitude": 90.0, "frequency": 3.0},
        {"kind": "triangle", "amplitude": 90.0, "frequency": 1.0},
        {"kind": "tooth", "amplitude": 90.0, "frequency": 1.0},
    ])


@dataclass(frozen=True)
class CheckpointSection:
    """Save an SB3 checkpoint every ``every_steps`` agent steps."""

    every_steps: int = 500_000


@dataclass(frozen=True)
class LoggingSection:
    """SB3 logger formats and the progress bar."""

    formats: list[str] = field(default_factory=lambda: ["csv", "tensorboard"])
    progress_bar: bool = True


@dataclass(frozen=True)
class TrainConfig:
    """A validated training config (sections as in the module docstring)."""

    name: str = "residual"
    algo: str = "ppo"
    total_timesteps: int = 1_000_000
    seed: int = 0
    n_envs: int = 8
    vec_env: str = "dummy"
    torch_threads: int = 1
    device: str = "cpu"
    lr_schedule: str = "constant"
    output_dir: str | None = None
    env: EnvSection = field(default_factory=EnvSection)
    normalize: NormalizeSection = field(default_factory=NormalizeSection)
    reward: RewardSection = field(default_factory=RewardSection)
    policy: PolicySection = field(default_factory=PolicySection)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    validation: ValidationSection = field(default_factory=ValidationSection)
    checkpoint: CheckpointSection = field(default_factory=CheckpointSection)
    logging: LoggingSection = field(default_factory=LoggingSection)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (for YAML/JSON)."""
        return dataclasses.asdict(self)


_SECTIONS = {"env": EnvSection, "normalize": NormalizeSection, "reward": RewardSection, "policy": PolicySection,
             "validation": ValidationSection, "checkpoint": CheckpointSection, "logging": LoggingSection}
_CHOICES = {"lr_schedule": ("constant", "linear"), "algo": ("ppo", "sac"), "vec_env": ("dummy", "subproc", "native"), "env.base": ("design1", "design2"),
            "env.residual_space": ("spool", "v", "gain"), "validation.selection": ("mean", "worst_row"),
            "policy.activation": ("tanh", "relu", "elu"), "reward.kind": ("env", "abs")}
_POSITIVE = {"total_timesteps", "n_envs", "torch_threads", "env.residual_scale", "env.agent_period",
             "env.max_episode_steps", "normalize.clip_obs", "normalize.clip_reward",
             "validation.every_steps", "validation.n_plants", "validation.duration",
             "checkpoint.every_steps", "reward.scale"}
_RESERVED_ALGO_KWARGS = {"policy", "env", "seed", "policy_kwargs", "tensorboard_log", "verbose", "device",
                         "_init_setup_model"}


def _type_ok(value: Any, typ: Any) -> bool:
    if typ is bool:
        return isinstance(value, bool)
    if typ is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if typ is float:
        return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if typ is str:
        return isinstance(value, str)
    return True


def _check_fields(cls: type, data: Any, where: str) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: must be a mapping, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(data) - set(fields)
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}; allowed {sorted(fields)}")
    hints = {k: v for k, v in inspect.get_annotations(cls, eval_str=True).items()}
    out: dict[str, Any] = {}
    for key, val in data.items():
        name = f"{where}.{key}" if where != "config" else key
        typ = hints[key]
        base = typ if typ in (bool, int, float, str) else None
        if typ == (str | None):
            if val is not None and not isinstance(val, str):
                raise ConfigError(f"{name}={val!r}: must be a string")
        elif base is not None and not _type_ok(val, base):
            raise ConfigError(f"{name}={val!r}: must be {'a number' if base is float else 'an ' + base.__name__ if base is int else 'a ' + base.__name__}")
        if base is float:
            val = float(val)
        if name in _CHOICES and val not in _CHOICES[name]:
            raise ConfigError(f"{name}={val!r}: must be one of {list(_CHOICES[name])}")
        if name in _POSITIVE and not val > 0:
            raise ConfigError(f"{name}={val!r}: must be > 0")
        out[key] = val
    return out


def config_from_mapping(data: Any, name: str = "residual") -> TrainConfig:
    """Build a :class:`TrainConfig` from parsed YAML, every key and type checked."""
    top = _check_fields(TrainConfig, data if data is not None else {}, "config")
    kw: dict[str, Any] = {"name": name, **{k: v for k, v in top.items() if k not in _SECTIONS}}
    for sec, cls in _SECTIONS.items():
        if sec in top:
            kw[sec] = cls(**_check_fields(cls, top[sec], sec))
    cfg = TrainConfig(**kw)
    _check_details(cfg)
    return cfg


def _check_details(cfg: TrainConfig) -> None:
    if not isinstance(cfg.env.overrides, dict):
        raise ConfigError("env.overrides: must be a mapping of EnvConfig / PlantParams fields")
    arch = cfg.policy.net_arch
    if not isinstance(arch, list) or not arch or not all(_type_ok(h, int) and h > 0 for h in arch):
        raise ConfigError(f"policy.net_arch={arch!r}: must be a non-empty list of positive integers")
    if not isinstance(cfg.algo_kwargs, dict):
        raise ConfigError("algo_kwargs: must be a mapping of PPO/SAC arguments")
    from stable_baselines3 import PPO, SAC

    algo_cls = PPO if cfg.algo == "ppo" else SAC
    params = inspect.signature(algo_cls.__init__).parameters
    for key, val in cfg.algo_kwargs.items():
        if key in _RESERVED_ALGO_KWARGS:
            raise ConfigError(f"algo_kwargs.{key}: set by the trainer, not configurable here")
        if key not in params:
            raise ConfigError(f"algo_kwargs.{key}: not an argument of {algo_cls.__name__} "
                              f"(allowed: {sorted(set(params) - _RESERVED_ALGO_KWARGS - {'self'})})")
        default = params[key].default
        is_num = isinstance(val, int | float) and not isinstance(val, bool)
        if isinstance(default, bool) and not isinstance(val, bool):
            raise ConfigError(f"algo_kwargs.{key}={val!r}: must be true or false")
        if isinstance(default, int | float) and not isinstance(default, bool) and not is_num \
                and not (key == "train_freq" and isinstance(val, list)):
            raise ConfigError(f"algo_kwargs.{key}={val!r}: must be a number")
    from agents.history import check_history

    try:
        check_history(cfg.policy.history_frames, cfg.policy.history_stride)
    except ConfigError as exc:
        raise ConfigError(f"policy.history_frames/history_stride: {exc}") from exc
    if not cfg.reward.action_rate_penalty >= 0:
        raise ConfigError(f"reward.action_rate_penalty={cfg.reward.action_rate_penalty}: must be >= 0")
    v = cfg.validation
    if not isinstance(v.references, list) or not v.references:
        raise ConfigError("validation.references: a non-empty list of reference mappings")
    if not 0 <= v.t_start < v.duration:
        raise ConfigError(f"validation.t_start={v.t_start}: must be in [0, duration={v.duration})")
    for fmt in cfg.logging.formats if isinstance(cfg.logging.formats, list) else [None]:
        if fmt not in ("csv", "tensorboard", "stdout", "log", "json"):
            raise ConfigError(f"logging.formats: {fmt!r} is not an SB3 logger format")
    from pneumatic_env.references import Reference

    for i, r in enumerate(v.references):
        if not isinstance(r, dict):
            raise ConfigError(f"validation.references[{i}]: must be a mapping of Reference fields")
        try:
            Reference(**r)
        except TypeError as exc:
            raise ConfigError(f"validation.references[{i}]: {exc}") from exc


def load_train_config(path: str | Path) -> TrainConfig:
    """Read and validate a training config file (name defaults to the file's stem)."""
    p = Path(path)
    if not p.is_file():  # a name: configs/train/<name>.yaml (also inside an installed wheel)
        from pneumatic_env.resources import config_dir

        cand = config_dir() / "train" / f"{path}.yaml"
        if not cand.is_file():
            avail = sorted(q.stem for q in (config_dir() / "train").glob("*.yaml"))
            raise ConfigError(f"training config {str(path)!r}: no such file or name (configs/train/: {avail})")
        p = cand
    data = _load_yaml(p)
    try:
        return config_from_mapping(data, name=(data or {}).get("name", p.stem) if isinstance(data, dict) else p.stem)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from exc


# ---- env, model -------------------------------------------------------------------------
def read_env_preset(name_or_path: str | Path) -> Any:
    """Read an env preset (``configs/<name>.yaml`` or a path) into an EnvConfig."""
    from pneumatic_env.config import load_config

    return load_config(name_or_path)


def _env_config(cfg: TrainConfig) -> Any:
    from pneumatic_env.env import make_config

    return make_config(read_env_preset(cfg.env.config), **cfg.env.overrides)


def env_kwargs_of(cfg: TrainConfig) -> dict[str, Any]:
    """Return the :class:`~agents.residual.ResidualForceEnv` keyword arguments of a config.

    The env config is fully resolved into a block, so the saved policy is self-contained.
    """
    from agents.policy import config_block

    env_cfg = _env_config(cfg)
    if not isinstance(cfg.env.base_gains, dict):
        raise ConfigError("env.base_gains: must be a mapping of Design1/Design2 gain fields")
    base: Any = {"kind": cfg.env.base, **cfg.env.base_gains} if cfg.env.base_gains else cfg.env.base
    kw = {"config": config_block(env_cfg), "base": base, "residual_scale": cfg.env.residual_scale,
          "agent_period": cfg.env.agent_period, "preview_steps": env_cfg.preview_steps,
          "preview_dt": env_cfg.preview_dt}
    if cfg.env.residual_space != "spool":  # policy files without the key are spool-space ones
        kw["residual_space"] = cfg.env.residual_space
    from agents.policy import make_residual_env

    try:
        make_residual_env(kw).close()  # refuse a bad env now, not inside a subprocess
    except ConfigError as exc:
        raise ConfigError(f"env: {exc}") from exc
    return kw


def _make_vec_env(cfg: TrainConfig, env_kwargs: dict[str, Any]) -> Any:
    """Build the training VecEnv: raw residual envs (``vec_env``), then the training wrapper."""
    import gymnasium as gym
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from agents.policy import make_residual_env

    class _NoInfo(gym.Wrapper):
        # the vec env deep-copies every step's info dict (22 entries): a third of the
        # rollout time at 1 ms steps, and training reads none of it
        def step(self, action: Any) -> Any:
            obs, r, term, trunc, _ = self.env.step(action)
            return obs, r, term, trunc, {}

    def factory() -> Any:
        return Monitor(_NoInfo(make_residual_env(env_kwargs, cfg.env.max_episode_steps)))

    if cfg.vec_env == "native":
        from agents.residual_vector import ResidualForceVectorEnv
        from agents.sb3_vec import make_sb3_vec_env

        raw = make_sb3_vec_env(ResidualForceVectorEnv, num_envs=cfg.n_envs, monitor=True, step_info=False,
                               max_episode_steps=cfg.env.max_episode_steps, **env_kwargs)
    elif cfg.vec_env == "subproc":
        raw = SubprocVecEnv([factory] * cfg.n_envs, start_method="fork")
    else:
        raw = DummyVecEnv([factory] * cfg.n_envs)
    force_scale = float(make_residual_env(env_kwargs).unwrapped.config.force_scale)
    return _TrainingWrapper(raw, int(env_kwargs.get("preview_steps", 0)), cfg.reward, force_scale,
                            (cfg.policy.history_frames, cfg.policy.history_stride))


def _training_wrapper_class() -> type:
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.vec_env import VecEnvWrapper

    from agents.history import History
    from agents.policy import feature_map

    class TrainingWrapper(VecEnvWrapper):
        """Feature map of :mod:`agents.policy` on the batch, and the training reward.

        ``reward.kind == "env"``: the env's reward (-(e/10 N)^2 averaged over the step, minus
        its action-rate penalty).  ``"abs"``: ``-|e| / reward.scale - reward.action_rate_penalty
        * (a - a_prev)^2`` with e [N] the measured force error at the end of the step (from
        the raw observation), a robust loss under which the rare large transients of a
        tooth's drop do not drown the ~1 N errors of smooth references.  Monitor statistics
        (``rollout/ep_rew_mean``) stay the env's reward.  ``history`` (frames, stride): the
        observation history of :mod:`agents.history`, stacked after the feature map (a
        finished sub-env's ``terminal_observation`` is stacked on its old history, its new
        episode starts a fresh one), exactly as :class:`agents.policy.LoadedPolicy` does.
        """

        def __init__(self, venv: Any, preview_steps: int, reward: RewardSection, force_scale: float,
                     history: tuple[int, int] = (1, 1)) -> None:
            n = int(venv.observation_space.shape[0])
            self.matrix = feature_map(n, preview_steps).astype(np.float32)
            bound = float(np.abs(self.matrix).sum(axis=1).max() * np.max(venv.observation_space.high))
            self.history = History(venv.num_envs, n, *history)
            w = self.history.width
            super().__init__(venv, observation_space=gym.spaces.Box(-bound, bound, (w,), np.float32))
            self.reward_cfg = reward
            self.force_scale = force_scale
            self._prev_a = np.zeros(venv.num_envs)
            self._actions = np.zeros(venv.num_envs)

        def reset(self) -> Any:
            obs = self.venv.reset()
            self._prev_a = obs[:, 9].astype(np.float64)
            return self.history.reset(obs @ self.matrix.T).astype(np.float32)

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs), -1.0, 1.0)
            self.venv.step_async(actions)

        def step_wait(self) -> Any:
            obs, rew, done, infos = self.venv.step_wait()
            if self.reward_cfg.kind == "abs":
                e = np.abs(obs[:, 3].astype(np.float64)) * self.force_scale
                for i, info in enumerate(infos):
                    if done[i] and "terminal_observation" in info:
                        e[i] = abs(float(info["terminal_observation"][3])) * self.force_scale
                da = self._actions - self._prev_a
                rew = (-e / self.reward_cfg.scale - self.reward_cfg.action_rate_penalty * da * da).astype(np.float32)
            self._prev_a = np.where(done, 0.0, self._actions)
            feats = obs @ self.matrix.T
            if self.history.frames == 1:
                for info in infos:
                    if "terminal_observation" in info:
                        info["terminal_observation"] = self.matrix @ info["terminal_observation"]
                return feats, rew, done, infos
            ends = [i for i, info in enumerate(infos) if "terminal_observation" in info]
            x = feats.astype(np.float64)
            for i in ends:  # a finished episode's last observation goes on its own history
                x[i] = self.matrix @ infos[i]["terminal_observation"]
            stacked = self.history.push(x)
            for i in ends:
                infos[i]["terminal_observation"] = stacked[i].astype(np.float32)
            if ends:
                mask = np.zeros(self.num_envs, dtype=bool)
                mask[ends] = True
                stacked = self.history.reset(feats, mask)
            return stacked.astype(np.float32), rew, done, infos

    return TrainingWrapper


def _TrainingWrapper(venv: Any, preview_steps: int, reward: RewardSection, force_scale: float,  # noqa: N802
                     history: tuple[int, int] = (1, 1)) -> Any:
    return _training_wrapper_class()(venv, preview_steps, reward, force_scale, history)


def _zero_init(model: Any, cfg: TrainConfig) -> None:
    import torch

    with torch.no_grad():
        if cfg.algo == "ppo":
            model.policy.action_net.weight.zero_()
            model.policy.action_net.bias.zero_()
        else:
            actor = model.policy.actor
            actor.mu.weight.zero_()
            actor.mu.bias.zero_()
            actor.log_std.weight.zero_()
            actor.log_std.bias.fill_(cfg.policy.log_std_init)


def _build_model(cfg: TrainConfig, venv: Any, tb_dir: str | None) -> Any:
    import torch.nn as nn
    from stable_baselines3 import PPO, SAC

    act = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}[cfg.policy.activation]
    pk: dict[str, Any] = {"net_arch": list(cfg.policy.net_arch), "activation_fn": act}
    if cfg.algo == "ppo":
        pk["log_std_init"] = cfg.policy.log_std_init
        cls = PPO
    else:
        cls = SAC
    kwargs = dict(cfg.algo_kwargs)
    if cfg.lr_schedule == "linear":
        lr0 = float(kwargs.get("learning_rate", 3e-4))
        kwargs["learning_rate"] = _Linear(lr0)
    try:
        model = cls("MlpPolicy", venv, seed=cfg.seed, policy_kwargs=pk, tensorboard_log=tb_dir, verbose=0,
                    device=cfg.device, **kwargs)
    except (TypeError, ValueError, AssertionError) as exc:
        raise ConfigError(f"algo_kwargs: {cls.__name__} refused them: {exc}") from exc
    if cfg.policy.zero_init:
        _zero_init(model, cfg)
    return model


class _Linear:
    """Learning rate falling linearly from ``lr0`` to 0 over the run (SB3 progress 1 -> 0)."""

    def __init__(self, lr0: float) -> None:
        self.lr0 = lr0

    def __call__(self, progress_remaining: float) -> float:
        return self.lr0 * progress_remaining


def _logger_formats(formats: list[str]) -> list[str]:
    """SB3 logger formats; without the optional ``tensorboard`` package, CSV only (with a note)."""
    import importlib.util

    fmts = list(formats)
    if "tensorboard" in fmts and importlib.util.find_spec("tensorboard") is None:
        fmts = [f for f in fmts if f != "tensorboard"] or ["csv"]
        if "csv" not in fmts:
            fmts.append("csv")
        print("note: tensorboard is not installed, so this run logs to progress.csv only "
              "(for TensorBoard logs: pip install 'pneumatic-force[tensorboard]')")
    return fmts


# ---- training ---------------------------------------------------------------------------
def train(cfg: TrainConfig, output_dir: str | Path | None = None, resume: str | Path | None = None,
          progress_bar: bool | None = None, verbose: int = 1, overwrite: bool = False) -> dict[str, Any]:
    """Train (or resume) per ``cfg``; return the summary (also in ``summary.json``).

    The run folder is checked before any compute (:func:`agents.checkpoints.prepare_run_folder`:
    a folder holding another run is refused unless ``overwrite``); ``resume`` must come with
    the config the checkpoint was trained with (network, env, normalisation).
    """
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecNormalize

    from agents import checkpoints as ckpt
    from agents.callbacks import ValidationCallback
    from agents.evaluate import draw_plants
    from agents.policy import export_sb3, save_policy
    from pneumatic_env.references import Reference

    torch.set_num_threads(cfg.torch_threads)
    out = Path(output_dir or cfg.output_dir or Path("runs") / cfg.name)
    state = None
    if resume is not None:
        state = ckpt.read_state(resume)
        ckpt.check_compatible(state, cfg.to_dict(), str(resume))
    out = ckpt.prepare_run_folder(out, resume, state["num_timesteps"] if state else 0, overwrite)
    env_kwargs = env_kwargs_of(cfg)
    with ckpt.atomic_write(out / "train_config.yaml", "w") as f:
        f.write(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    venv = _make_vec_env(cfg, env_kwargs)
    gamma = float(cfg.algo_kwargs.get("gamma", 0.99))
    if resume is not None and state is not None:
        if state.get("normalized", True):
            venv = ckpt.load_vecnormalize(ckpt.vecnormalize_path(resume), venv)
        model = _build_model(cfg, venv, None)
        ckpt.restore(model, resume, state)
    else:
        venv = VecNormalize(venv, norm_obs=cfg.normalize.obs, norm_reward=cfg.normalize.reward,
                            clip_obs=cfg.normalize.clip_obs, clip_reward=cfg.normalize.clip_reward, gamma=gamma)
        model = _build_model(cfg, venv, None)
    model.set_logger(configure(str(out), _logger_formats(cfg.logging.formats)))
    meta = {"name": cfg.name, "algo": cfg.algo, "train_config": cfg.to_dict()}

    def export(m: Any) -> Any:
        return export_sb3(m, m.get_vec_normalize_env(), env_kwargs, meta,
                          (cfg.policy.history_frames, cfg.policy.history_stride))

    v = cfg.validation
    val_plants = draw_plants(env_kwargs["config"], v.n_plants, v.plant_seed)
    refs = [Reference(**r) for r in v.references]
    rows_p, rows_r, rows_s = [], [], []
    for ref in refs:
        for i, pl in enumerate(val_plants):
            rows_p.append(pl)
            rows_r.append(ref)
            rows_s.append(v.noise_seed0 + i)
    labels = [f"{r.kind} {r.amplitude:g} N {r.frequency:g} Hz" + (f" offset {r.offset:g} N" if r.offset else "")
              for r in rows_r]
    val_cb = ValidationCallback(v.every_steps, rows_p, rows_r, rows_s, v.duration, v.t_start, env_kwargs,
                                export, out, verbose=verbose, groups=labels, selection=v.selection)
    ck_cb = ckpt.make_checkpoint_callback(max(cfg.checkpoint.every_steps // cfg.n_envs, 1), out / "checkpoints",
                                          cfg.to_dict(), replay=cfg.algo == "sac")
    remaining = cfg.total_timesteps - (model.num_timesteps if resume is not None else 0)
    t0 = time.time()
    show_bar = cfg.logging.progress_bar if progress_bar is None else progress_bar
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=CallbackList([ck_cb, val_cb]),
                    progress_bar=show_bar, reset_num_timesteps=resume is None)
    wall = time.time() - t0
    final = val_cb.evaluate() if val_cb.d1 is not None else {}
    ckpt.save_checkpoint(model, out / "model.zip", cfg.to_dict())
    pol = export(model)
    pol.meta["validation"] = {k: final.get(k) for k in ("rms", "peak", "d1_rms", "d1_peak")}
    pol.meta["timesteps"] = int(model.num_timesteps)
    save_policy(pol, out / "policy")
    prev = {}
    if (out / "summary.json").exists():
        prev = json.loads((out / "summary.json").read_text())
    summary = {
        "name": cfg.name, "algo": cfg.algo, "timesteps": int(model.num_timesteps),
        "wall_time_s": wall + float(prev.get("wall_time_s", 0.0) if resume is not None else 0.0),
        "steps_per_s": (remaining / wall) if wall > 0 and remaining > 0 else float("nan"),
        "final_validation": final, "best_validation_rms": float(val_cb.best_rms),
        "output_dir": str(out), "resumed_from": str(resume) if resume else None,
    }
    with ckpt.atomic_write(out / "summary.json", "w") as f:
        f.write(json.dumps(summary, indent=2, default=float) + "\n")
    model.logger.close()  # flush and close progress.csv / TensorBoard before plotting from them
    try:
        plot_training_curve(out, out / "training_curve.png")
    except Exception as exc:  # a plot must not lose a finished training
        print(f"training curve not plotted: {exc}")
    venv.close()
    return summary


def _read_csv_columns(path: Path) -> dict[str, list[float]]:
    """Columns of a CSV file as floats (empty cells and non-numbers -> nan)."""
    import csv

    cols: dict[str, list[float]] = {}
    with path.open(newline="") as fh:
        for row in csv.DictReader(fh):
            for k, v in row.items():
                try:
                    x = float(v) if v not in (None, "") else float("nan")
                except ValueError:
                    x = float("nan")
                cols.setdefault(k, []).append(x)
    return cols


def plot_training_curve(run_dir: str | Path, png: str | Path) -> Path:
    """Plot validation rms/peak error vs steps (Design 1 dashed) and the episode reward."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = Path(run_dir)
    ev = _read_csv_columns(run / "eval.csv")
    ep_s = None
    tc = run / "train_config.yaml"
    if tc.exists():
        env = (yaml.safe_load(tc.read_text()) or {}).get("env") or {}
        if "max_episode_steps" in env and "agent_period" in env:
            ep_s = float(env["max_episode_steps"]) * float(env["agent_period"])
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    ax.plot(ev["timesteps"], ev["rms"], "o-", label="Design 1 + residual")
    ax.axhline(ev["d1_rms"][0], ls="--", c="k", label="Design 1")
    ax.set(xlabel="agent steps", ylabel="validation rms error [N]", title="rms force error")
    ax.legend()
    ax = axes[1]
    ax.plot(ev["timesteps"], ev["peak"], "o-")
    ax.axhline(ev["d1_peak"][0], ls="--", c="k")
    ax.set(xlabel="agent steps", ylabel="validation peak error [N]", title="peak force error")
    ax = axes[2]
    prog = run / "progress.csv"
    pts: list[tuple[float, float]] = []
    if prog.exists() and prog.stat().st_size > 0:
        pr = _read_csv_columns(prog)
        xs, ys = pr.get("time/total_timesteps", []), pr.get("rollout/ep_rew_mean", [])
        pts = [(x, y) for x, y in zip(xs, ys, strict=False) if not (math.isnan(x) or math.isnan(y))]
    if pts:
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-" if len(pts) < 20 else "-")
    else:  # a short run: no episode finished before the last log
        ax.text(0.5, 0.5, "no episode finished yet" + (f"\n(episodes last {ep_s:g} s)" if ep_s else ""),
                ha="center", va="center", transform=ax.transAxes, color="0.4")
    title = "training episodes" + (f" ({ep_s:g} s)" if ep_s else "")
    ax.set(xlabel="agent steps", ylabel="mean episode reward [-]", title=title)
    for a in axes:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)
    return Path(png)


# ---- CLI --------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pneumatic-force train``."""
    parser.add_argument("--config", required=True,
                        help="training config: a YAML path or a name in configs/train/ (residual_ppo)")
    parser.add_argument("-o", "--output", "--out", dest="output", default=None,
                        help="run folder (default: output_dir of the config, else runs/<name>)")
    from agents.checkpoints import RESUME_HELP

    parser.add_argument("--resume", default=None, metavar="CHECKPOINT", help=RESUME_HELP)
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the run in --output (removes only the files training writes); "
                             "without it a folder holding a run is refused")
    parser.add_argument("--total-timesteps", type=int, default=None, help="override total_timesteps")
    parser.add_argument("--seed", type=int, default=None, help="override seed")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--seeds", default=None, metavar="S0,S1,...",
                        help="train once per seed into <output>/seed_<S>/ and aggregate them (agents.seeds)")
    from pneumatic_env.engines import add_engine_arguments

    add_engine_arguments(parser, "seed (with --seeds)")


def _passive_omp() -> None:
    # numba's parallel loops (the validation's Design 1 runs) leave OpenMP worker threads
    # spinning, which halves torch's speed on 2 cores; passive waiting must be chosen before
    # the OpenMP runtime loads (measured: 4.0k -> 7.5k agent steps/s)
    import os
    import sys

    if "torch" not in sys.modules:
        os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def main(args: argparse.Namespace) -> int:
    """Entry point of ``pneumatic-force train``."""
    _passive_omp()
    cfg = load_train_config(args.config)
    changes: dict[str, Any] = {}
    if args.total_timesteps is not None:
        if args.total_timesteps <= 0:
            raise ConfigError(f"--total-timesteps={args.total_timesteps}: must be > 0")
        changes["total_timesteps"] = args.total_timesteps
    if args.seed is not None:
        changes["seed"] = args.seed
    if changes:
        cfg = dataclasses.replace(cfg, **changes)
    if getattr(args, "seeds", None) is not None or getattr(args, "engine", "local") != "local" \
            or getattr(args, "address", None) is not None:
        from agents.seeds import main_seeds

        return main_seeds(cfg, args)
    summary = train(cfg, args.output, args.resume, progress_bar=False if args.no_progress else None,
                    overwrite=getattr(args, "overwrite", False))
    print(json.dumps({k: summary[k] for k in ("name", "timesteps", "wall_time_s", "output_dir")}, default=float))
    return 0
