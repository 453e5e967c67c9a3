"""The training-config schema of ``pneumatic-force train`` (read by :mod:`agents.train`).

A training config (``configs/train/<name>.yaml``, or a path) is checked key by key here (an
unknown key or a wrong type raises :class:`~pneumatic_env.exceptions.ConfigError` naming it);
the keys, their defaults and meaning are listed in :mod:`agents.train`'s docstring and in
``docs/training.md``.  :func:`load_train_config` reads a file, :func:`config_from_mapping` a
mapping, :func:`env_kwargs_of` gives the residual env's keyword arguments of a config (what
the policy file stores).  Reading a config imports stable-baselines3 only to check
``algo_kwargs`` against the algorithm's signature (no torch model is built).

YAML is read with YAML 1.2 floats (:func:`load_yaml`: ``3e-4`` and ``5.0e4`` are numbers,
which PyYAML's YAML 1.1 reading keeps as strings).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stable_baselines3 import PPO, SAC

from agents.history import check_history
from agents.policy import config_block, make_residual_env
from pneumatic_env.config import load_config
from pneumatic_env.env import make_config
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import check_name, check_relative_path
from pneumatic_env.references import Reference
from pneumatic_env.residual import AGENT_PERIOD
from pneumatic_env.resources import config_dir
from pneumatic_env.seeds import VALIDATION_NOISE_SEED0, VALIDATION_PLANT_SEED
from pneumatic_env.textfile import BoundedLoader, read_yaml

__all__ = [
    "EnvSection", "NormalizeSection", "RewardSection", "PolicySection", "ValidationSection",
    "CheckpointSection", "LoggingSection", "TrainConfig", "config_from_mapping", "load_train_config",
    "load_yaml", "env_config", "env_kwargs_of", "base_gains_of", "base_record",
]


# ---- YAML with YAML 1.2 floats ("3e-4", "5.0e4" are numbers, not strings) ------------------
class _Loader(BoundedLoader):
    """The bounded safe loader (:class:`pneumatic_env.textfile.BoundedLoader`) with YAML 1.2 floats."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def load_yaml(path: Path) -> Any:
    """Read a training or sweep YAML file with YAML 1.2 floats; a ConfigError if it is not YAML."""
    return read_yaml(path, "config", _Loader)


# ---- the config ---------------------------------------------------------------------------
@dataclass(frozen=True)
class EnvSection:
    """The residual env of the training (see the module docstring)."""

    config: str = "wide"
    base: str = "design1"
    base_gains: dict[str, Any] | str = field(default_factory=dict)  # or "tuned" / "tuned_adaptive"
    base_follows_preset: bool = False
    residual_space: str = "spool"
    residual_scale: float = 1.0
    agent_period: float = AGENT_PERIOD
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
    """Training reward: ``env`` (the env's own), ``abs`` (-|e|/scale - penalty * da^2) or
    ``vs_base`` ((|e_base| - |e|)/scale - penalty * da^2, e_base the base's own error on the same
    plant and noise, from a shadow rollout of the base).
    """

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
    preview_features: str = "difference"  # or "increments" (agents.policy.feature_map)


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
    init_from: str | None = None  # a policy folder or shipped name: PPO starts from it (agents.finetune)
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
            "policy.activation": ("tanh", "relu", "elu"), "reward.kind": ("env", "abs", "vs_base")}
_POSITIVE = {"total_timesteps", "n_envs", "torch_threads", "env.residual_scale", "env.agent_period",
             "env.max_episode_steps", "normalize.clip_obs", "normalize.clip_reward",
             "validation.every_steps", "validation.n_plants", "validation.duration",
             "checkpoint.every_steps", "reward.scale"}
_RESERVED_ALGO_KWARGS = {"policy", "env", "seed", "policy_kwargs", "tensorboard_log", "verbose", "device",
                         "_init_setup_model"}


#: algo_kwargs ranges (lo, hi, lo included, hi included, integer): outside them SB3 trains on NaN
#: losses or fails deep inside (a discount above 1 makes returns diverge; a zero batch divides by zero)
_ALGO_RANGES: dict[str, tuple[float, float, bool, bool, bool]] = {
    "learning_rate": (0.0, 1.0, False, True, False), "gamma": (0.0, 1.0, False, True, False),
    "gae_lambda": (0.0, 1.0, True, True, False), "clip_range": (0.0, 10.0, False, True, False),
    "clip_range_vf": (0.0, 1e6, False, True, False), "ent_coef": (0.0, 1e3, True, True, False),
    "vf_coef": (0.0, 1e3, True, True, False), "max_grad_norm": (0.0, 1e6, False, True, False),
    "target_kl": (0.0, 1e3, False, True, False), "tau": (0.0, 1.0, False, True, False),
    "n_steps": (2, 10**7, True, True, True), "batch_size": (2, 10**7, True, True, True),
    "n_epochs": (1, 10**4, True, True, True), "buffer_size": (1, 10**8, True, True, True),
    "learning_starts": (0, 10**9, True, True, True), "target_update_interval": (1, 10**9, True, True, True),
    "sde_sample_freq": (-1, 10**9, True, True, True),
}


def _check_algo_range(key: str, val: Any) -> None:
    if key not in _ALGO_RANGES or val is None or (key == "ent_coef" and isinstance(val, str)):
        return  # None: SB3's "off" (target_kl, clip_range_vf); ent_coef "auto" (SAC)
    lo, hi, lo_in, hi_in, integer = _ALGO_RANGES[key]
    num = isinstance(val, int | float) and not isinstance(val, bool) and math.isfinite(val)
    ok = num and (val >= lo if lo_in else val > lo) and (val <= hi if hi_in else val < hi)
    if integer and not (isinstance(val, int) and not isinstance(val, bool)):
        ok = False
    if not ok:
        raise ConfigError(f"algo_kwargs.{key}={val!r}: must be {'an integer' if integer else 'a number'} in "
                          f"{'[' if lo_in else '('}{lo:g}, {hi:g}{']' if hi_in else ')'}")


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
    check_name(kw["name"], "name")  # runs/<name>: a name, never a path out of runs/
    if kw.get("output_dir") is not None:
        check_relative_path(kw["output_dir"], "output_dir")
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
        _check_algo_range(key, val)
    if cfg.policy.preview_features not in ("difference", "increments"):
        raise ConfigError(f"policy.preview_features={cfg.policy.preview_features!r}: must be 'difference' "
                          "(preview minus the current reference) or 'increments' (each preview sample minus "
                          "the one before)")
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
        cand = config_dir() / "train" / f"{path}.yaml"
        if not cand.is_file():
            avail = sorted(q.stem for q in (config_dir() / "train").glob("*.yaml"))
            raise ConfigError(f"training config {str(path)!r}: no such file or name (configs/train/: {avail})")
        p = cand
    data = load_yaml(p)
    try:
        return config_from_mapping(data, name=(data or {}).get("name", p.stem) if isinstance(data, dict) else p.stem)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from exc


# ---- the env of a config ------------------------------------------------------------------
def env_config(cfg: TrainConfig) -> Any:
    """The EnvConfig of the training env: the preset ``env.config`` with ``env.overrides``."""
    return make_config(load_config(cfg.env.config), **cfg.env.overrides)


def base_gains_of(cfg: TrainConfig) -> tuple[dict[str, Any], str | None]:
    """The base controller's gains of a config and the tuned-gains file they came from.

    ``env.base_gains``: a mapping of Design1/Design2 fields (file None), or ``"tuned"`` /
    ``"tuned_adaptive"``: the training preset's ``configs/tuned/design1[_adaptive]_<preset>.yaml``
    (``pneumatic-force tune --preset P [--adaptive]``), ``adaptive: true`` for the second.
    """
    g = cfg.env.base_gains
    if isinstance(g, dict):
        return dict(g), None
    if g not in ("tuned", "tuned_adaptive") or cfg.env.base != "design1":
        raise ConfigError(f"env.base_gains={g!r}: must be a mapping of Design1/Design2 gain fields, or 'tuned' / "
                          "'tuned_adaptive' (the training preset's tuned Design 1 gains, base design1)")
    from pneumatic_env.controllers.tuned import load_tuned, tuned_path

    adaptive = g == "tuned_adaptive"
    data = load_tuned(cfg.env.config, adaptive)
    out = {k: (list(v) if isinstance(v, tuple) else v) for k, v in data["gains"].items()}
    if adaptive:
        out["adaptive"] = True
    return out, tuned_path(cfg.env.config, adaptive).name


def base_record(cfg: TrainConfig) -> dict[str, Any]:
    """What a policy file records of its base (``meta["base"]``): the controller, its gains, the
    tuned-gains file and the preset they came from, and whether it follows the preset it runs
    on (``env.base_follows_preset``: the benchmark then gives it that preset's tuned gains).
    """
    gains, file = base_gains_of(cfg)
    kind = cfg.env.base
    controller = kind if kind != "design1" or not gains else (
        "design1_adaptive" if gains.get("adaptive") else "design1_tuned")
    return {"controller": controller, "gains": gains, "tuned_file": f"configs/tuned/{file}" if file else None,
            "preset": str(cfg.env.config), "follows_preset": bool(cfg.env.base_follows_preset)}


def env_kwargs_of(cfg: TrainConfig) -> dict[str, Any]:
    """Return the :class:`~pneumatic_env.residual.ResidualForceEnv` keyword arguments of a config.

    The env config is fully resolved into a block, so the saved policy is self-contained.
    """
    env_cfg = env_config(cfg)
    gains, _ = base_gains_of(cfg)
    base: Any = {"kind": cfg.env.base, **gains} if gains else cfg.env.base
    kw = {"config": config_block(env_cfg), "base": base, "residual_scale": cfg.env.residual_scale,
          "agent_period": cfg.env.agent_period, "preview_steps": env_cfg.preview_steps,
          "preview_dt": env_cfg.preview_dt}
    if cfg.env.residual_space != "spool":  # policy files without the key are spool-space ones
        kw["residual_space"] = cfg.env.residual_space
    try:
        make_residual_env(kw).close()  # refuse a bad env now, not inside a subprocess
    except ConfigError as exc:
        raise ConfigError(f"env: {exc}") from exc
    return kw
