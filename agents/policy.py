"""A trained residual policy in a small, self-describing, numpy-only format.

A saved policy is a folder (or the pair of files inside it)::

    <name>/policy.json   format version, what the env must be (``env_kwargs``), the network
                         architecture, the training algorithm, provenance (free-form)
    <name>/policy.npz    the arrays: feature map, observation normalisation, layer weights

Inference needs only numpy: no torch, no stable-baselines3 (the hardware PC need not carry
them).  The computation, for a batch of raw env observations ``obs`` of shape (B, n_obs):

1. features ``x = obs @ feature_map.T`` (a fixed linear map: the identity, except that each
   preview sample F_d(t + k dt) is replaced by its difference to the current reference, so
   the network sees the *change* ahead, see :func:`feature_map`);
1b. with an observation history (``history: {frames, stride}`` in policy.json, format 2),
   ``x`` is the stack of the last ``frames`` feature vectors ``stride`` agent steps apart,
   newest first (:class:`agents.history.History`).  Such a policy is *stateful*: one
   :meth:`LoadedPolicy.predict` call is one agent step of the batch; call
   :meth:`LoadedPolicy.reset` at every episode start (or pass ``episode_start``), and a
   change of batch size starts a fresh history by itself;
2. normalisation ``x = clip((x - obs_mean) / sqrt(obs_var + eps), -clip_obs, clip_obs)``
   (the frozen running statistics of stable-baselines3's ``VecNormalize``);
3. the actor MLP ``h = act(W_i h + b_i)`` then ``mu = W_out h + b_out``;
4. the action: ``clip(mu, -1, 1)`` (PPO: a Gaussian policy whose samples are clipped to the
   action space) or ``tanh(mu)`` (SAC: a squashed Gaussian).  ``deterministic=False`` adds
   the Gaussian exploration noise (PPO: the state-independent ``log_std``; SAC: the
   ``log_std`` head) before the clip/squash.

The action is the normalised residual in [-1, 1] of
:class:`pneumatic_env.residual.ResidualForceEnv`, in the residual space that ``env_kwargs`` names
(``residual_space``: ``"spool"``, the default of files without the key, adds
``residual_scale * u_max * a`` to the spool command; ``"v"`` adds ``residual_scale * a``
[N/s] to Design 1's virtual input before its feedback linearization; ``"gain"`` multiplies
Design 1's linearizing command by ``residual_scale ** a``, a correction of its model's beta_n).

:func:`agents.distill.distill` writes this format too (``meta.algo`` ``"distill"``): a student
MLP fitted to a privileged teacher's gain-space action (DAgger).

:func:`agents.export.export_sb3` writes this format from a stable-baselines3 PPO or SAC model (and its
``VecNormalize``); :func:`load_policy` reads it back and checks it.

size: about 510 lines, not split: the file format, the loader's checks of a file that may come
from someone else (one trust boundary, read in one place) and the numpy forward pass they guard.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.checkpoints import atomic_write
from agents.gate import Gate
from agents.history import History, check_history
from pneumatic_env.exceptions import ConfigError, PolicyLoadError
from pneumatic_env.outdir import check_name
from pneumatic_env.params import PlantParams
from pneumatic_env.position import PneumaticPositionEnv
from pneumatic_env.residual import ResidualForceEnv, ResidualForceVectorEnv, agent_period_of
from pneumatic_env.signals import OBS_BASE, OBS_FORCE_REF, OBSERVATION_FIELDS, ObservationLayout
from pneumatic_env.textfile import read_format_json

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "LoadedPolicy",
    "load_policy",
    "export_fix",
    "save_policy",
    "feature_map",
    "policy_layout",
    "FeatureObservation",
    "make_residual_env",
    "config_block",
]

FORMAT = "pneumatic-force-residual-policy"
FORMAT_VERSION = 2  # 2: optional observation history; version 1 files (no history) still load
_ACTIVATIONS = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0.0))),
    "identity": lambda x: x,
}
#: index of the reference F_d in the residual env's observation (pneumatic_env.signals)
OBS_REF = OBS_FORCE_REF
#: index of the residual env's first preview sample: right after its base slot
OBS_PREVIEW0 = OBS_BASE + 1
LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0  # SAC's clamp of its log_std head


def feature_map(n_obs: int, preview_steps: int, extra: int = 0, increments: bool = False) -> np.ndarray:
    """Return the fixed linear feature map (n_obs, n_obs) applied to a residual env observation.

    The identity, except the preview rows ``OBS_PREVIEW0 ..`` (the residual layout of
    :func:`pneumatic_env.signals.observation_layout`): preview sample minus the
    current reference (both / force_scale), so a reference about to change (a tooth drop, a
    triangle's turn) shows as a clear signal instead of a small difference of two large
    numbers.  ``increments`` (the training config's ``policy.preview_features: increments``):
    preview sample k minus sample k - 1 instead (the first one minus the current reference),
    so that a jump of the reference is one large entry at its time slot and a smooth
    reference gives small ones.  ``extra``: entries after the preview
    (:attr:`~pneumatic_env.signals.ObservationLayout.n_extra`), passed as they are.
    """
    if n_obs != OBS_PREVIEW0 + preview_steps + extra:
        raise PolicyLoadError(
            f"observation size {n_obs} does not match a residual env with {preview_steps} "
            f"preview samples and {extra} estimate entries (expected {OBS_PREVIEW0 + preview_steps + extra})"
        )
    a = np.eye(n_obs)
    for k in range(preview_steps):
        a[OBS_PREVIEW0 + k, OBS_PREVIEW0 + k - 1 if increments and k > 0 else OBS_REF] = -1.0
    return a


def policy_layout(env_kwargs: Mapping[str, Any]) -> ObservationLayout:
    """The observation layout of a policy's residual env (``env_kwargs``), as the env builds it."""
    env = make_residual_env(env_kwargs)
    try:
        return env.unwrapped.observation_layout
    finally:
        env.close()


def config_block(cfg: Any) -> dict[str, Any]:
    """Write an :class:`~pneumatic_env.config.EnvConfig` as a JSON-able ``default:`` block.

    The block (plant / randomize / reference / env) is what
    :func:`pneumatic_env.config.config_from_dict` reads back to an equal config.
    """
    env = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)
           if f.name not in ("plant", "randomize", "reference", "nominal")}
    ref = dataclasses.asdict(cfg.reference)
    out = {
        "plant": cfg.plant.to_dict(),
        "randomize": {k: list(v) for k, v in cfg.randomize.items()},
        "reference": {k: list(v) if isinstance(v, tuple) else v for k, v in ref.items()},
        "env": env,
    }
    if cfg.nominal:  # the controllers' model (a preset's nominal block), only when there is one
        out["nominal"] = dict(cfg.nominal)
    return out


class FeatureObservation(gym.ObservationWrapper):
    """Applies :func:`feature_map` to the residual env's observation (float32 Box)."""

    def __init__(self, env: gym.Env, preview_steps: int, increments: bool = False) -> None:
        super().__init__(env)
        n = int(env.observation_space.shape[0])
        layout = getattr(env.unwrapped, "observation_layout", None)
        extra = layout.n_extra if layout is not None else 0
        self.matrix = feature_map(n, preview_steps, extra, increments).astype(np.float32)
        bound = float(np.abs(self.matrix).sum(axis=1).max() * np.max(env.observation_space.high))
        self.observation_space = gym.spaces.Box(-bound, bound, (n,), np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """Feature vector of one observation."""
        return (self.matrix @ observation).astype(np.float32)


def make_residual_env(env_kwargs: Mapping[str, Any], max_episode_steps: int | None = None,
                      features: bool = False, nominal: Any = None) -> gym.Env:
    """Build a :class:`pneumatic_env.residual.ResidualForceEnv` from a policy's ``env_kwargs``.

    ``features=True`` wraps it in :class:`FeatureObservation` with the default preview
    features (``difference``; :meth:`LoadedPolicy.predict` expects the *raw* observation and
    applies the policy's own stored map itself).
    """
    kw = dict(env_kwargs)
    if kw.pop("task", "force") == "position":  # PneumaticPositionResidual-v0 (agents.position_residual)

        env: gym.Env = PneumaticPositionEnv(**kw)
    else:
        env = ResidualForceEnv(**kw, nominal=nominal)
    if max_episode_steps is not None:
        env = gym.wrappers.TimeLimit(env, max_episode_steps)
    if features:
        env = FeatureObservation(env, int(env_kwargs.get("preview_steps", 0)))
    return env


@dataclass
class LoadedPolicy:
    """A residual policy ready for numpy inference (see the module docstring).

    ``env_kwargs``: keyword arguments of :class:`pneumatic_env.residual.ResidualForceEnv` that
    reproduce the training env (``config`` is the full env config block, so the policy does
    not depend on a preset file that may change later); ``layers``: (W, b) per layer, the last
    one the mean-action head; ``activation``: hidden activation; ``squash``: ``"clip"``
    (PPO) or ``"tanh"`` (SAC); ``log_std``: PPO's state-independent log standard deviation
    of the action, or ``log_std_head`` (W, b) for SAC; ``meta``: the rest of policy.json.
    """

    env_kwargs: dict[str, Any]
    feature_matrix: np.ndarray
    obs_mean: np.ndarray
    obs_var: np.ndarray
    clip_obs: float
    epsilon: float
    layers: list[tuple[np.ndarray, np.ndarray]]
    activation: str = "tanh"
    squash: str = "clip"
    log_std: np.ndarray | None = None
    log_std_head: tuple[np.ndarray, np.ndarray] | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    history_frames: int = 1
    history_stride: int = 1
    gate: Gate | None = None

    def __post_init__(self) -> None:
        if self.activation not in _ACTIVATIONS:
            raise PolicyLoadError(f"activation {self.activation!r}: must be one of {sorted(_ACTIVATIONS)}")
        if self.squash not in ("clip", "tanh"):
            raise PolicyLoadError(f"squash {self.squash!r}: must be 'clip' or 'tanh'")
        n = self.feature_matrix.shape[1] if self.feature_matrix.ndim == 2 else -1
        if self.feature_matrix.ndim != 2 or self.obs_mean.ndim != 1 or self.obs_var.shape != self.obs_mean.shape:
            raise PolicyLoadError("feature map / normalisation statistics have inconsistent shapes")

        try:
            self.history_frames, self.history_stride = check_history(self.history_frames, self.history_stride)
        except Exception as exc:
            raise PolicyLoadError(str(exc)) from exc
        width = self.feature_matrix.shape[0] * self.history_frames
        if self.obs_mean.shape != (width,):
            raise PolicyLoadError(f"normalisation statistics of length {self.obs_mean.shape[0]}, expected "
                                  f"{width} ({self.feature_matrix.shape[0]} features x {self.history_frames} frames)")
        if not self.layers:
            raise PolicyLoadError("the policy has no layers")
        for i, (w, b) in enumerate(self.layers):
            if w.ndim != 2 or b.shape != (w.shape[0],) or w.shape[1] != width:
                raise PolicyLoadError(f"layer {i}: weight {w.shape} / bias {b.shape} do not chain "
                                      f"from width {width}")
            width = w.shape[0]
        if width != 1:
            raise PolicyLoadError(f"the last layer has {width} outputs; the residual action has 1")
        extra = [a for a in (self.log_std, *(self.log_std_head or ())) if a is not None]
        for arr in (self.feature_matrix, self.obs_mean, self.obs_var, *(a for lb in self.layers for a in lb), *extra):
            if np.iscomplexobj(arr) or not np.all(np.isfinite(arr)):
                raise PolicyLoadError("the policy holds non-finite or complex numbers (weights, statistics or log_std)")
        c, e = self.clip_obs, self.epsilon  # the normalisation divides by sqrt(var + epsilon), then clips
        if not (math.isfinite(c) and c > 0 and math.isfinite(e) and e >= 0 and np.all(self.obs_var + e > 0)):
            raise PolicyLoadError(f"clip_obs={c!r} (> 0), epsilon={e!r} (>= 0, obs_var + epsilon > 0): the policy "
                                  "would return NaN or a constant")
        if self.gate is not None:
            self.gate.check_width(self.obs_mean.shape[0])
        self.n_obs = n
        self.last_info: dict[str, np.ndarray] = {}
        self._scale = 1.0 / np.sqrt(self.obs_var + self.epsilon)
        self._act = _ACTIVATIONS[self.activation]
        self._history: Any = None

    @property
    def agent_period(self) -> float:
        """Agent period [s] the policy was trained at."""
        return agent_period_of(self.env_kwargs)

    @property
    def stateful(self) -> bool:
        """True for a policy with an observation history (call :meth:`reset` per episode)."""
        return self.history_frames > 1

    def _stack(self, x: np.ndarray, episode_start: np.ndarray | None) -> np.ndarray:
        if self.history_frames == 1:
            return x

        h = self._history
        if h is None or h.n_envs != x.shape[0]:
            h = self._history = History(x.shape[0], x.shape[1], self.history_frames, self.history_stride)
            return h.reset(x)
        out = h.push(x)
        if episode_start is not None:
            m = np.asarray(episode_start, dtype=bool).reshape(-1)
            if m.shape != (x.shape[0],):
                raise PolicyLoadError(f"episode_start of shape {np.shape(episode_start)}: expected ({x.shape[0]},)")
            if m.any():
                out = h.reset(x, m)
        return out

    def normalised(self, obs: np.ndarray, episode_start: np.ndarray | None = None) -> np.ndarray:
        """The network's input before the clip, (B, width): stacked features, normalised.

        One agent step of a stateful policy (it pushes the history), like :meth:`predict`;
        pass the result to ``predict(obs, z=...)`` to act on the same step.
        """
        x = self._stack(np.asarray(obs, dtype=np.float64) @ self.feature_matrix.T, episode_start)
        return (x - self.obs_mean) * self._scale

    def _mean_and_latent(self, obs: np.ndarray, episode_start: np.ndarray | None = None,
                         z: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        if z is None:
            z = self.normalised(obs, episode_start)
        x = np.clip(z, -self.clip_obs, self.clip_obs)
        for w, b in self.layers[:-1]:
            x = self._act(x @ w.T + b)
        w, b = self.layers[-1]
        return x @ w.T + b, x

    def predict(self, obs: np.ndarray, deterministic: bool = True,
                rng: np.random.Generator | None = None,
                episode_start: np.ndarray | None = None, z: np.ndarray | None = None,
                return_info: bool = False) -> Any:
        """Residual actions in [-1, 1], shape (B, 1), for raw observations (B, n_obs) or (n_obs,).

        ``deterministic=False`` samples the Gaussian exploration noise from ``rng``
        (default: a fresh ``numpy.random.default_rng()``).  With a history (:attr:`stateful`)
        every call is one agent step; ``episode_start`` (B,) bools restart the history of
        the rows whose episode begins with this observation.  ``z``: the step's
        :meth:`normalised` input, when already computed (the history is then not pushed again).

        With a :attr:`gate` (:mod:`agents.gate`) the action is exactly 0 out of distribution
        and in the dead zone.  The flags of the call, ``{"ood": (B,), "gated": (B,)}`` bools
        (all False without a gate), are in :attr:`last_info`; ``return_info=True`` returns
        ``(action, flags)``.
        """
        arr = np.asarray(obs, dtype=np.float64)
        single = arr.ndim == 1
        if single:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.n_obs:
            raise PolicyLoadError(f"observation shape {np.shape(obs)}: the policy expects (B, {self.n_obs})")
        if z is None:
            z = self.normalised(arr, episode_start)
        mu, latent = self._mean_and_latent(arr, z=z)
        if not deterministic:
            rng = rng or np.random.default_rng()
            if self.squash == "tanh" and self.log_std_head is not None:
                w, b = self.log_std_head
                log_std = np.clip(latent @ w.T + b, LOG_STD_MIN, LOG_STD_MAX)
            elif self.log_std is not None:
                log_std = np.broadcast_to(self.log_std, mu.shape)
            else:
                log_std = np.full(mu.shape, -np.inf)
            mu = mu + np.exp(log_std) * rng.standard_normal(mu.shape)
        out = np.tanh(mu) if self.squash == "tanh" else np.clip(mu, -1.0, 1.0)
        if self.gate is not None:
            out, info = self.gate.apply(out, z)
        else:
            info = {"ood": np.zeros(out.shape[0], dtype=bool), "gated": np.zeros(out.shape[0], dtype=bool)}
        self.last_info = info
        if single:
            out, info = out[0], {k: v[0] for k, v in info.items()}
        return (out, info) if return_info else out

    def make_env(self, max_episode_steps: int | None = None, nominal: Any = None) -> gym.Env:
        """Build a residual env matching the training one (raw observations).

        ``nominal`` (a PlantParams): the base controller's model, when the policy runs on a
        rig other than its training preset's nominal plant.
        """
        return make_residual_env(self.env_kwargs, max_episode_steps, nominal=nominal)

    def make_vector_env(self, num_envs: int, nominal: Any = None, **kwargs: Any) -> gym.vector.VectorEnv:
        """Build the native vector env of the policy's residual env (``num_envs`` plants).

        ``kwargs`` go to :class:`pneumatic_env.residual.ResidualForceVectorEnv`
        (``max_episode_steps``, ``autoreset_mode``, ...).
        """
        return ResidualForceVectorEnv(num_envs, nominal=nominal, **{**self.env_kwargs, **kwargs})

    def hardware_env_kwargs(self, config: Any = None) -> dict[str, Any]:
        """Keyword arguments of ``PneumaticForceHardware-v0`` that run the policy as trained.

        The residual rule (``base``, ``residual_scale``, ``residual_space``), the agent period
        as ``frame_skip`` = agent_period / *the rig's* control period, and every setting that
        shapes the observation (reference preview, scales, clip), so that
        ``gym.make("PneumaticForceHardware-v0", config=cfg, **pol.hardware_env_kwargs(cfg))``
        gives the observation the policy expects, one action per agent period.  ``config``:
        the rig's hardware config (name such as ``"emulated"``, YAML path, dict or
        HardwareConfig); ``None`` takes the hardware default's control period (1 ms).  The
        rig's config gives the plant, whose nominal model the base controller then uses.
        Raises PolicyLoadError when the agent period is not a whole number of the rig's
        control periods (the policy's history would then span other times than in training).
        """
        from pneumatic_env.hardware.config import HardwareConfig, make_hardware_config

        kw = self.env_kwargs
        out: dict[str, Any] = {"base": kw.get("base", "design1"), "residual_scale": float(kw["residual_scale"]),
                               "residual_space": kw.get("residual_space", "spool")}
        env_block = dict((kw.get("config") or {}).get("env") or {}) if isinstance(kw.get("config"), dict) else {}
        for name in OBSERVATION_FIELDS:  # what shapes the observation the policy reads
            if name in kw:
                out[name] = kw[name]
            elif name in env_block:
                out[name] = env_block[name]
        rig_dt = float(make_hardware_config(config).control_period if config is not None
                       else HardwareConfig.control_period)  # the dataclass default
        agent = float(kw.get("agent_period", PlantParams().control_period))
        skip = int(round(agent / rig_dt))
        if skip < 1 or abs(skip * rig_dt - agent) > 1e-9 * agent:
            raise PolicyLoadError(f"the policy acts every {agent} s, not a whole number of the rig's control "
                                  f"period {rig_dt} s: run the rig at a period that divides {agent} s")
        out["frame_skip"] = skip
        return out

    def reset(self) -> None:
        """Forget the observation history: the next :meth:`predict` starts a new episode."""
        self._history = None

    def zeroed(self) -> LoadedPolicy:
        """The zero residual of this policy: its output layer zeroed, everything else kept.

        Its action is exactly 0 for every observation, so its env is the base controller bit
        for bit: the candidate every training validates first (agents.callbacks).
        """
        w, b = self.layers[-1]
        layers = [*self.layers[:-1], (np.zeros_like(w), np.zeros_like(b))]
        return dataclasses.replace(self, layers=layers, meta=dict(self.meta))

    def is_zero(self) -> bool:
        """True when the mean action is 0 for every observation (a zeroed output layer)."""
        w, b = self.layers[-1]
        return not np.any(w) and not np.any(b)


# ------------------------------------------------------------------------------------------
def _paths(path: str | Path) -> tuple[Path, Path]:
    p = Path(path)
    if p.is_dir():
        return p / "policy.json", p / "policy.npz"
    return p.with_suffix(".json"), p.with_suffix(".npz")


def save_policy(policy: LoadedPolicy, path: str | Path) -> Path:
    """Write ``policy`` to the folder ``path`` (policy.json + policy.npz); return the folder."""
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {
        "feature_matrix": policy.feature_matrix, "obs_mean": policy.obs_mean, "obs_var": policy.obs_var,
    }
    for i, (w, b) in enumerate(policy.layers):
        arrays[f"w{i}"] = w
        arrays[f"b{i}"] = b
    if policy.log_std is not None:
        arrays["log_std"] = np.asarray(policy.log_std)
    if policy.log_std_head is not None:
        arrays["log_std_w"], arrays["log_std_b"] = policy.log_std_head
    if policy.gate is not None and policy.gate.low is not None:
        arrays["gate_low"], arrays["gate_high"] = policy.gate.low, policy.gate.high

    with atomic_write(folder / "policy.npz") as f:  # a kill mid-save keeps the previous policy
        np.savez_compressed(f, **{k: np.asarray(v, dtype=np.float32) for k, v in arrays.items()})
    meta = dict(policy.meta)
    if policy.history_frames > 1:
        meta["history"] = {"frames": policy.history_frames, "stride": policy.history_stride}
    meta.pop("gate", None)
    if policy.gate is not None:
        meta["gate"] = policy.gate.to_meta()
    meta.update({
        "format": FORMAT, "format_version": FORMAT_VERSION, "env_kwargs": policy.env_kwargs,
        "n_layers": len(policy.layers), "activation": policy.activation, "squash": policy.squash,
        "clip_obs": policy.clip_obs, "epsilon": policy.epsilon,
    })
    with atomic_write(folder / "policy.json", "w") as f:
        f.write(json.dumps(meta, indent=2, default=_json_default) + "\n")
    return folder


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def export_fix(zip_path: str | Path) -> str:
    """The Python line that exports the SB3 zip ``zip_path`` of a train run (see :func:`agents.export.export_saved`)."""
    out = str(Path(zip_path).with_suffix("")) + "_policy"
    return (f"from agents.export import export_saved; from agents.policy import save_policy; "
            f"save_policy(export_saved({str(zip_path)!r}), {out!r})")


def load_policy(path: str | Path) -> LoadedPolicy:
    """Read a saved policy (its folder, or its policy.json / policy.npz path).

    Raises :class:`~pneumatic_env.exceptions.PolicyLoadError` naming the problem for a
    missing file, a file that is not this format (e.g. a stable-baselines3 zip), a newer
    format version, inconsistent shapes or an env description the residual env refuses.
    """
    if not Path(path).exists():
        raise PolicyLoadError(f"{path}: no such policy (a saved policy is a folder with policy.json "
                              "and policy.npz)")
    jpath, npath = _paths(path)
    if Path(path).suffix == ".zip":
        raise PolicyLoadError(f"{path}: a stable-baselines3 zip, not an exported policy (pneumatic-force train "
                              "exports its policy into <output>/policy/). Export a saved zip of a train run "
                              f"(with the .vecnormalize.npz and .json beside it) in Python: {export_fix(path)}  "
                              "(docs/residual.md, 'Exporting a saved SB3 model')")
    for p in (jpath, npath):
        if not p.exists():
            raise PolicyLoadError(f"{path}: missing {p.name} (a saved policy is a folder with policy.json and policy.npz)")
    meta = read_format_json(jpath, FORMAT, "policy file", PolicyLoadError)
    version = meta.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION or version < 1:
        raise PolicyLoadError(f"{jpath}: format_version {version!r} is not supported (this code reads <= {FORMAT_VERSION})")
    try:
        with np.load(npath, allow_pickle=False) as z:
            raw = {k: z[k] for k in z.files}
    except Exception as exc:  # zipfile.BadZipFile, ValueError, OSError, EOFError ...
        raise PolicyLoadError(f"{npath}: cannot read the weights: {exc}") from exc
    odd = sorted(k for k, a in raw.items() if a.dtype.kind not in "fiu")  # complex would lose its imaginary part
    if odd:
        raise PolicyLoadError(f"{npath}: arrays {odd} are not real numbers ({', '.join(str(raw[k].dtype) for k in odd)})")
    arrs = {k: np.asarray(a, dtype=np.float64) for k, a in raw.items()}
    try:
        n_layers = int(meta["n_layers"])
        layers = [(arrs[f"w{i}"], arrs[f"b{i}"]) for i in range(n_layers)]
        head = (arrs["log_std_w"], arrs["log_std_b"]) if "log_std_w" in arrs else None
        hist = meta.get("history") or {}
        if not isinstance(hist, dict):
            raise PolicyLoadError(f"{jpath}: 'history' must be a mapping {{frames, stride}}")
        pol = LoadedPolicy(
            env_kwargs=dict(meta["env_kwargs"]),
            feature_matrix=arrs["feature_matrix"], obs_mean=arrs["obs_mean"], obs_var=arrs["obs_var"],
            clip_obs=float(meta["clip_obs"]), epsilon=float(meta["epsilon"]), layers=layers,
            activation=str(meta["activation"]), squash=str(meta["squash"]),
            log_std=arrs.get("log_std"), log_std_head=head,
            meta={k: v for k, v in meta.items() if k not in ("env_kwargs", "gate")},
            history_frames=hist.get("frames", 1), history_stride=hist.get("stride", 1),
            gate=Gate.from_meta(meta["gate"], arrs) if meta.get("gate") is not None else None,
        )
    except KeyError as exc:
        raise PolicyLoadError(f"{path}: incomplete policy, missing {exc}") from exc
    except (TypeError, ValueError) as exc:
        if isinstance(exc, PolicyLoadError):
            raise
        raise PolicyLoadError(f"{path}: malformed policy: {exc}") from exc
    if isinstance(pol.env_kwargs.get("config"), str):  # a file picks a preset: a shipped name, never a path
        _named(pol.env_kwargs["config"], jpath)
    _check_env_fit(pol, path)
    return pol


def _named(name: str, jpath: Path) -> None:
    try:
        check_name(name, "env_kwargs.config")
    except ConfigError as exc:
        raise PolicyLoadError(f"{jpath}: {exc} (a policy names a shipped preset or carries its config block)") from exc


def _check_env_fit(pol: LoadedPolicy, path: str | Path) -> None:
    """Build the env once to check that the policy's input size fits its observation."""
    try:
        env = pol.make_env()
    except (ConfigError, TypeError) as exc:
        raise PolicyLoadError(f"{path}: the residual env refuses the policy's env_kwargs: {exc}") from exc
    n = int(env.observation_space.shape[0])
    env.close()
    if n != pol.n_obs:
        raise PolicyLoadError(f"{path}: the policy takes {pol.n_obs} observations, its env gives {n}")
