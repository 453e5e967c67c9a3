"""Checkpoints and run folders of ``pneumatic-force train``: no pickle, atomic, never mixed.

What a checkpoint is (``<run>/checkpoints/rl_model_<N>_steps.*``, N agent steps):

* ``.zip``: the stable-baselines3 model file (as ``model.save`` writes it, usable by SB3);
* ``.vecnormalize.npz``: the ``VecNormalize`` running statistics (plain arrays);
* ``.replay.npz``: SAC only, the replay buffer (plain arrays);
* ``.json``: the run state (agent steps, update count) and the training config that made it.
  It is written last, so a checkpoint without it is incomplete and is never resumed from.

Every file is written to a temporary name in the same folder and renamed into place
(:func:`atomic_write`), so a run killed mid-save leaves the previous checkpoint intact and no
truncated newest one.

**What resuming trusts.** :func:`restore` rebuilds the model from the training config (the
network, the optimiser, the VecNormalize wrapper) and reads from the checkpoint only data:
JSON, ``numpy.load(..., allow_pickle=False)`` arrays, and the zip's ``*.pth`` tensors through
``torch.load(weights_only=True)`` (torch's restricted unpickler, which builds tensors and
plain containers only). The zip's ``data`` entry, where SB3 keeps cloudpickled objects
(schedules, spaces, the policy class), is never read. The remaining trust boundary is
therefore torch's ``weights_only`` loader and the zip/npz parsers: a crafted file can still
fail to load or hold bad numbers (they are checked: shapes, finiteness), but it runs no code
of its own. Files of an older version of this package (``*.pkl`` VecNormalize statistics)
are refused, not unpickled.

Run folders: :func:`prepare_run_folder` refuses to start a new run in a folder that already
holds one (unless ``overwrite``, which removes only the files the trainer writes), and
refuses to resume into a folder whose newest state is later than the checkpoint (that would
mix two branches of training in ``eval.csv`` and ``best_policy/``).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pneumatic_env import outdir
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.textfile import read_format_json

__all__ = [
    "STATE_FORMAT",
    "RUN_FILES",
    "atomic_write",
    "save_vecnormalize",
    "load_vecnormalize",
    "save_checkpoint",
    "restore",
    "read_state",
    "check_compatible",
    "prepare_run_folder",
    "make_checkpoint_callback",
    "RESUME_HELP",
]

STATE_FORMAT = "pneumatic-force-train-state"
#: config sections that define the network and its inputs: a resume must not change them
NETWORK_KEYS = ("algo", "policy", "env", "normalize")
#: env keys a resume may change: the plant preset trained on and the episode length
#: (fine-tuning on another plant distribution, e.g. residual_ppo -> residual_ppo_stops)
RESUMABLE_ENV_KEYS = ("config", "max_episode_steps")
#: what the trainer writes into a run folder (``--overwrite`` removes these, nothing else)
RUN_FILES = ("checkpoints", "policy", "best_policy", "eval.csv", "eval_refs.csv", "progress.csv",
             "model.zip", "model.json", "model.vecnormalize.npz", "vecnormalize.pkl", "summary.json",
             "train_config.yaml", "training_curve.png", "log.txt", "progress.json")
#: the files themselves, as globs (``--overwrite`` removes these; a user's file inside
#: ``checkpoints/``, ``policy/`` or ``best_policy/`` stays)
RUN_PATTERNS = ("checkpoints/rl_model_*_steps.*", "policy/policy.json", "policy/policy.npz",
                "best_policy/policy.json", "best_policy/policy.npz", "eval.csv", "eval_refs.csv", "progress.csv",
                "progress.until_*.csv", "model.zip", "model.json", "model.vecnormalize.npz", "model.replay.npz",
                "vecnormalize.pkl", "summary.json", "train_config.yaml", "training_curve.png", "log.txt",
                "progress.json", "events.out.tfevents.*")
RESUME_HELP = ("continue from a checkpoint (checkpoints/rl_model_N_steps.zip of a run; its .json, "
               ".vecnormalize.npz and, for SAC, .replay.npz beside it). The model is rebuilt from "
               "--config and must have the same algo/policy/normalize sections and env (except "
               "env.config and env.max_episode_steps, for fine-tuning); only tensors "
               "(torch weights_only), numpy arrays and JSON are read from the files, never pickle; "
               "still, resume only from files you or this tool wrote")
_CK = re.compile(r"^(?P<stem>.*_(?P<steps>\d+)_steps)\.zip$")


# ---- atomic writes: the one helper of every command (pneumatic_env.outdir) ----------------
def atomic_write(path: str | Path, mode: str = "wb") -> Any:
    """:func:`pneumatic_env.outdir.atomic_write` (binary by default): temporary file, fsync, rename."""
    return outdir.atomic_write(path, mode)


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    with atomic_write(path, "w") as f:
        f.write(json.dumps(data, indent=2, default=float) + "\n")


def _save_npz(path: Path, arrays: Mapping[str, Any]) -> None:
    with atomic_write(path) as f:
        np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})


def _load_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception as exc:  # BadZipFile, ValueError (an object array), OSError, EOFError
        raise ConfigError(f"{path}: cannot read it as plain numpy arrays: {exc}") from exc


# ---- VecNormalize --------------------------------------------------------------------------
def save_vecnormalize(venv: Any, path: str | Path) -> Path:
    """Write a ``VecNormalize``'s statistics and settings to ``path`` (.npz, no pickle)."""
    p = Path(path)
    _save_npz(p, {
        "obs_mean": venv.obs_rms.mean, "obs_var": venv.obs_rms.var, "obs_count": venv.obs_rms.count,
        "ret_mean": venv.ret_rms.mean, "ret_var": venv.ret_rms.var, "ret_count": venv.ret_rms.count,
        "returns": venv.returns, "clip_obs": venv.clip_obs, "clip_reward": venv.clip_reward,
        "gamma": venv.gamma, "epsilon": venv.epsilon, "norm_obs": venv.norm_obs,
        "norm_reward": venv.norm_reward,
    })
    return p


def load_vecnormalize(path: str | Path, venv: Any) -> Any:
    """Wrap ``venv`` in a ``VecNormalize`` with the statistics of ``path`` (checked).

    Raises :class:`ConfigError` for a missing key, a shape that does not fit ``venv``'s
    observation, a non-finite or negative variance.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    p = Path(path)
    a = _load_npz(p)
    need = ("obs_mean", "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count", "clip_obs",
            "clip_reward", "gamma", "epsilon", "norm_obs", "norm_reward")
    missing = [k for k in need if k not in a]
    if missing:
        raise ConfigError(f"{p}: not VecNormalize statistics of this tool (missing {missing})")
    shape = tuple(venv.observation_space.shape)
    if a["obs_mean"].shape != shape or a["obs_var"].shape != shape:
        raise ConfigError(f"{p}: observation statistics of shape {a['obs_mean'].shape}, the env's "
                          f"observation is {shape}")
    for k in need:
        if a[k].dtype.kind not in "fiub" or not np.all(np.isfinite(a[k])):
            raise ConfigError(f"{p}: {k} holds non-finite or non-numeric values")
    if np.any(a["obs_var"] < 0) or np.any(a["ret_var"] < 0):
        raise ConfigError(f"{p}: a negative variance")
    # statistics with which the exported policy would divide by zero or return NaN
    for k, ok, want in (("epsilon", a["epsilon"] > 0, "> 0"), ("obs_count", a["obs_count"] > 0, "> 0"),
                        ("ret_count", a["ret_count"] > 0, "> 0"), ("clip_obs", a["clip_obs"] > 0, "> 0"),
                        ("clip_reward", a["clip_reward"] > 0, "> 0"),
                        ("gamma", (a["gamma"] > 0) & (a["gamma"] <= 1), "in (0, 1]")):
        if not np.all(ok):
            raise ConfigError(f"{p}: {k}={a[k]!r} must be {want} (the normalisation would return NaN or inf)")
    vn = VecNormalize(venv, norm_obs=bool(a["norm_obs"]), norm_reward=bool(a["norm_reward"]),
                      clip_obs=float(a["clip_obs"]), clip_reward=float(a["clip_reward"]),
                      gamma=float(a["gamma"]), epsilon=float(a["epsilon"]))
    vn.obs_rms.mean, vn.obs_rms.var = a["obs_mean"].astype(np.float64), a["obs_var"].astype(np.float64)
    vn.obs_rms.count = float(a["obs_count"])
    vn.ret_rms.mean, vn.ret_rms.var = a["ret_mean"].astype(np.float64), a["ret_var"].astype(np.float64)
    vn.ret_rms.count = float(a["ret_count"])
    if "returns" in a and a["returns"].shape == vn.returns.shape:
        vn.returns = a["returns"].astype(np.float64)
    vn.training = True
    return vn


# ---- replay buffer (SAC) -------------------------------------------------------------------
_RB_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def _save_replay(buffer: Any, path: Path) -> None:
    arrays = {k: getattr(buffer, k) for k in _RB_ARRAYS if getattr(buffer, k, None) is not None}
    _save_npz(path, {**arrays, "pos": buffer.pos, "full": buffer.full})


def _load_replay(buffer: Any, path: Path) -> None:
    a = _load_npz(path)
    for k in _RB_ARRAYS:
        cur = getattr(buffer, k, None)
        if cur is None:
            continue
        if k not in a or a[k].shape != cur.shape:
            raise ConfigError(f"{path}: replay buffer array {k} missing or of another shape "
                              f"({a[k].shape if k in a else None} vs {cur.shape})")
        setattr(buffer, k, a[k].astype(cur.dtype))
    buffer.pos, buffer.full = int(a["pos"]), bool(a["full"])


# ---- checkpoints ---------------------------------------------------------------------------
def _stem(path: Path) -> Path:
    return path.with_suffix("") if path.suffix == ".zip" else path


def save_checkpoint(model: Any, zip_path: str | Path, config: Mapping[str, Any],
                    replay: bool = False) -> Path:
    """Save ``model`` (+ VecNormalize, + replay buffer) at ``zip_path``, atomically; see the module.

    The run-state ``.json`` is written last: it marks the checkpoint complete.
    """
    zp = Path(zip_path)
    stem = _stem(zp)
    with atomic_write(zp) as f:
        model.save(f)
    vn = model.get_vec_normalize_env()
    if vn is not None:
        save_vecnormalize(vn, stem.with_name(stem.name + ".vecnormalize.npz"))
    if replay and getattr(model, "replay_buffer", None) is not None:
        _save_replay(model.replay_buffer, stem.with_name(stem.name + ".replay.npz"))
    _write_json(stem.with_name(stem.name + ".json"), {
        "format": STATE_FORMAT, "format_version": 1, "num_timesteps": int(model.num_timesteps),
        "n_updates": int(getattr(model, "_n_updates", 0)), "episode_num": int(getattr(model, "_episode_num", 0)),
        "normalized": vn is not None, "train_config": dict(config),
    })
    return zp


def read_state(zip_path: str | Path) -> dict[str, Any]:
    """Read a checkpoint's run state (.json beside the zip); refuse old or incomplete ones."""
    zp = Path(zip_path)
    if not zp.is_file():
        raise ConfigError(f"--resume {zp}: no such checkpoint")
    stem = _stem(zp)
    sj = stem.with_name(stem.name + ".json")
    if not sj.is_file():
        old = list(zp.parent.glob("*vecnormalize*.pkl")) + [zp.with_name("vecnormalize.pkl")]
        if any(p.exists() for p in old):
            raise ConfigError(f"--resume {zp}: written by an older version of this tool (VecNormalize in "
                              "a pickle .pkl); refused, since unpickling a file can run code from it. "
                              "Start a new run, or export its policy with agents.export.export_sb3")
        raise ConfigError(f"--resume {zp}: no run state {sj.name} beside it (an incomplete checkpoint, "
                          "e.g. a save that was killed; resume from the previous one)")
    state = read_format_json(sj, STATE_FORMAT, f"--resume {zp}: run state")
    if not isinstance(state.get("num_timesteps"), int) or state["num_timesteps"] < 0:
        raise ConfigError(f"--resume {zp}: {sj.name} has no valid num_timesteps")
    return state


def check_compatible(state: Mapping[str, Any], config: Mapping[str, Any], where: str) -> None:
    """Refuse a resume whose config changes the network or its inputs (NETWORK_KEYS)."""
    old = state.get("train_config", {})
    config = json.loads(json.dumps(dict(config), default=str))  # tuples -> lists, as in the JSON
    diffs = []
    for key in NETWORK_KEYS:
        a, b = old.get(key), config.get(key)
        if key == "env" and isinstance(a, dict) and isinstance(b, dict):
            a = {k: v for k, v in a.items() if k not in RESUMABLE_ENV_KEYS}
            b = {k: v for k, v in b.items() if k not in RESUMABLE_ENV_KEYS}
        if a != b:
            diffs.append(f"{key}: checkpoint {json.dumps(a, default=str)} vs config {json.dumps(b, default=str)}")
    if diffs:
        raise ConfigError(f"--resume {where}: the config changes what the checkpoint was trained as "
                          f"({'; '.join(diffs)}); resume with the run's own config "
                          "(train_config.yaml in its folder) or start a new run")


def restore(model: Any, zip_path: str | Path, state: Mapping[str, Any]) -> None:
    """Load a checkpoint's tensors into ``model`` (built from the config) and its run state.

    Reads only the zip's ``*.pth`` entries (``torch.load(weights_only=True)``), never its
    cloudpickled ``data``; the SAC replay buffer from ``.replay.npz`` if present.
    """
    import torch
    from stable_baselines3.common.save_util import load_from_zip_file

    zp = Path(zip_path)
    try:
        _, params, variables = load_from_zip_file(str(zp), device=model.device, load_data=False)
        model.set_parameters(params, exact_match=True, device=model.device)
    except Exception as exc:  # a zip that is not SB3's, tensors of other shapes, a refused pickle
        raise ConfigError(f"--resume {zp}: its tensors do not load into the configured network: {exc}") from exc
    for name, value in (variables or {}).items():
        cur = getattr(model, name, None)
        if isinstance(cur, torch.Tensor) and isinstance(value, torch.Tensor) and cur.shape == value.shape:
            with torch.no_grad():
                cur.copy_(value)
    def tensors(obj: Any, where: str) -> Iterator[tuple[str, Any]]:  # nested: the optimizer's moments too
        if isinstance(obj, torch.Tensor):
            yield where, obj
        elif isinstance(obj, Mapping):
            for k, v in obj.items():
                yield from tensors(v, f"{where}.{k}")
        elif isinstance(obj, list | tuple):
            for i, v in enumerate(obj):
                yield from tensors(v, f"{where}[{i}]")
        elif isinstance(obj, float) and not math.isfinite(obj):
            yield where, torch.tensor(obj)

    for name, t in tensors(params, "params"):
        if (t.is_floating_point() or t.is_complex()) and not bool(torch.isfinite(t).all()):
            raise ConfigError(f"--resume {zp}: {name} holds non-finite numbers (NaN or inf)")
    model.num_timesteps = int(state["num_timesteps"])
    model._n_updates = int(state.get("n_updates", 0))
    model._episode_num = int(state.get("episode_num", 0))
    stem = _stem(zp)
    rb = stem.with_name(stem.name + ".replay.npz")
    if rb.exists() and getattr(model, "replay_buffer", None) is not None:
        _load_replay(model.replay_buffer, rb)


def vecnormalize_path(zip_path: str | Path) -> Path:
    """The ``.vecnormalize.npz`` beside a checkpoint zip."""
    stem = _stem(Path(zip_path))
    return stem.with_name(stem.name + ".vecnormalize.npz")


def make_checkpoint_callback(every_calls: int, folder: str | Path, config: Mapping[str, Any],
                             replay: bool = False, prefix: str = "rl_model") -> Any:
    """An SB3 callback saving :func:`save_checkpoint` every ``every_calls`` env steps (calls)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class AtomicCheckpointCallback(BaseCallback):
        """Atomic, pickle-free checkpoints (see :mod:`agents.checkpoints`)."""

        def _on_step(self) -> bool:
            if self.n_calls % max(int(every_calls), 1) == 0:
                save_checkpoint(self.model, Path(folder) / f"{prefix}_{self.num_timesteps}_steps.zip",
                                config, replay)
            return True

    return AtomicCheckpointCallback()


# ---- run folders ---------------------------------------------------------------------------
def _latest_steps(out: Path) -> int:
    """The newest agent step count recorded in a run folder (eval.csv, summary, checkpoints)."""
    steps = [0]
    ev = out / "eval.csv"
    if ev.exists():
        for line in ev.read_text().splitlines()[1:]:
            with contextlib.suppress(ValueError, IndexError):
                steps.append(int(float(line.split(",")[0])))
    sj = out / "summary.json"
    if sj.exists():
        with contextlib.suppress(OSError, ValueError, TypeError, AttributeError):
            steps.append(int(json.loads(sj.read_text()).get("timesteps", 0)))
    for p in (out / "checkpoints").glob("*_steps.json"):
        m = re.match(r"^.*_(\d+)_steps\.json$", p.name)
        if m:
            steps.append(int(m.group(1)))
    return max(steps)


def _holds_run(out: Path) -> list[str]:
    return sorted(n for n in RUN_FILES if (out / n).exists()) + sorted(p.name for p in out.glob("events.out.tfevents.*"))


def prepare_run_folder(out: str | Path, resume: str | Path | None = None, resume_steps: int = 0,
                       overwrite: bool = False, echo: Callable[[str], None] = print) -> Path:
    """Check (and create) the run folder before any compute; see the module docstring.

    A new run: ``out`` must be empty of run files (or ``overwrite``: they are removed, other
    files are kept). A resume into the checkpoint's own run: refused if the run went beyond
    the checkpoint (``resume_steps``); the old ``progress.csv`` is kept as
    ``progress.until_<N>.csv``. A resume into another folder: as a new run.
    Also checks that the folder is writable.
    """
    p = Path(out)
    same_run = resume is not None and Path(resume).resolve().parent.parent == p.resolve()
    if p.exists() and not p.is_dir():
        raise ConfigError(f"--output {p}: exists and is not a folder")
    if p.exists():
        found = _holds_run(p)
        if same_run and not overwrite:
            latest = _latest_steps(p)
            if latest > resume_steps:
                raise ConfigError(f"--resume {resume}: this run already went on to {latest} agent steps; "
                                  f"resuming its {resume_steps}-step checkpoint here would mix two runs in "
                                  "eval.csv and best_policy/. Resume into a new folder (--output NEW)")
        elif found and not overwrite:
            raise ConfigError(f"--output {p}: already holds a training run ({', '.join(found[:6])}); a new run "
                              "would mix with it. Choose another --output, continue it with --resume "
                              f"{p}/checkpoints/<checkpoint>.zip, or pass --overwrite to replace it")
        elif found and overwrite:
            if same_run:
                raise ConfigError("--overwrite with --resume into the checkpoint's own run folder would delete "
                                  "the checkpoint; resume into a new folder instead")
            outdir.prepare_output_dir(p, resume=True)  # the lock first: not while another run writes
            removed = outdir.set_aside_outputs(p, RUN_PATTERNS)
            echo(f"--overwrite: removed the previous run's files from {p} ({', '.join(removed[:8])}"
                 f"{', ...' if len(removed) > 8 else ''})")
    # the shared rule: writable, locked against a second command into the same folder, and a
    # new run only into an empty folder (or --overwrite, which removes only run files)
    outdir.prepare_output_dir(p, overwrite=overwrite, outputs=RUN_PATTERNS, resume=same_run)
    if same_run and (p / "progress.csv").exists():
        os.replace(p / "progress.csv", p / f"progress.until_{resume_steps}.csv")
    return p
