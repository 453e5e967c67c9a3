"""``pneumatic-force train``: train a residual policy on top of Design 1 with stable-baselines3.

    pneumatic-force train --config configs/train/residual_ppo.yaml [--output DIR]
                          [--resume DIR/checkpoints/rl_model_400000_steps.zip]
                          [--total-timesteps N] [--seed N] [--no-progress]
    pneumatic-force train --config ... --seeds 0,1,2 [--engine local|ray] [--address ADDR]
                          (one run folder per seed and an aggregate: agents.seeds)

A training config (``configs/train/<name>.yaml``) is checked key by key by
:mod:`agents.config` (the schema; an unknown key or a wrong type raises
:class:`~pneumatic_env.exceptions.ConfigError` naming it)::

    name: residual_ppo          # run name (default: the file's stem)
    algo: ppo                   # ppo | sac
    total_timesteps: 4000000    # agent steps (1 ms each by default)
    seed: 0                     # model seed; training env i is seeded seed + i
    n_envs: 8                   # parallel environments
    vec_env: native             # dummy (one process) | subproc (one process per env) |
                                # native (pneumatic_env.residual.ResidualForceVectorEnv: one jitted kernel)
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
    reward: {kind: abs, scale: 10.0, action_rate_penalty: 0.5}   # or kind: env | vs_base
                                # (vs_base: the gain over a shadow rollout of the base)
    init_from: null             # a saved policy PPO starts from (agents.finetune; --init-from)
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
``log_std``), so training starts from Design 1's behaviour, or from a saved policy
(``init_from``).  The first validation is the zero residual's (the base's), so the kept
``best_policy/`` is never worse than the base by the selection rule; the run ends with a line
giving the kept policy's score against the base.

This module is the trainer (a library: torch and stable-baselines3 imported at the top; set
``OMP_WAIT_POLICY`` before importing it, as :mod:`agents.train_cli` does); the command line is
:mod:`agents.train_cli`, the config schema :mod:`agents.config` (its names are re-exported here).

size: about 525 lines, not split: the training wrapper (features, history, the rewards and the
base's shadow), the run (model, callbacks, outputs) and the summary lines of one command.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
import yaml
from matplotlib.figure import Figure
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnvWrapper, VecNormalize

from agents import checkpoints as ckpt
from agents.callbacks import ValidationCallback
from agents.config import (  # noqa: F401  (re-exported: the schema's home is agents.config)
    CheckpointSection,
    EnvSection,
    LoggingSection,
    NormalizeSection,
    PolicySection,
    RewardSection,
    TrainConfig,
    ValidationSection,
    base_record,
    config_from_mapping,
    env_kwargs_of,
    load_train_config,
)
from agents.export import export_sb3
from agents.finetune import check_init_policy, freeze_obs_stats, init_model, load_init_policy
from agents.history import History
from agents.policy import feature_map, make_residual_env, save_policy
from agents.sb3_vec import make_sb3_vec_env
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import save_figure
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceVectorEnv
from pneumatic_env.signals import OBS_FORCE_ERROR, OBS_PREV_ACTION, observation_layout

__all__ = [
    "TrainConfig",
    "load_train_config",
    "train",
    "env_kwargs_of",
    "plot_training_curve",
]


# ---- env, model -------------------------------------------------------------------------
class _NoInfo(gym.Wrapper):
    # the vec env deep-copies every step's info dict (22 entries): a third of the
    # rollout time at 1 ms steps, and training reads none of it
    def step(self, action: Any) -> Any:
        obs, r, term, trunc, _ = self.env.step(action)
        return obs, r, term, trunc, {}


def _raw_vec_env(cfg: TrainConfig, env_kwargs: dict[str, Any], monitor: bool = True) -> Any:
    """The raw residual envs of ``vec_env`` (``monitor``: SB3's episode statistics)."""
    def factory() -> Any:
        env = _NoInfo(make_residual_env(env_kwargs, cfg.env.max_episode_steps))
        return Monitor(env) if monitor else env

    if cfg.vec_env == "native":
        return make_sb3_vec_env(ResidualForceVectorEnv, num_envs=cfg.n_envs, monitor=monitor, step_info=False,
                                max_episode_steps=cfg.env.max_episode_steps, **env_kwargs)
    if cfg.vec_env == "subproc":
        return SubprocVecEnv([factory] * cfg.n_envs, start_method="fork")
    return DummyVecEnv([factory] * cfg.n_envs)


def _make_vec_env(cfg: TrainConfig, env_kwargs: dict[str, Any]) -> Any:
    """Build the training VecEnv: raw residual envs (``vec_env``), then the training wrapper.

    ``reward.kind: vs_base`` adds a second set of the same envs, the base's shadow (zero
    residual, same seeds: the same plants, references and sensor noise).
    """
    raw = _raw_vec_env(cfg, env_kwargs)
    shadow = _raw_vec_env(cfg, env_kwargs, monitor=False) if cfg.reward.kind == "vs_base" else None
    probe = make_residual_env(env_kwargs).unwrapped.config
    return _TrainingWrapper(raw, int(env_kwargs.get("preview_steps", 0)), cfg.reward, float(probe.force_scale),
                            (cfg.policy.history_frames, cfg.policy.history_stride), observation_layout(probe, True).n_extra,
                            cfg.policy.preview_features == "increments", shadow)


class _TrainingWrapper(VecEnvWrapper):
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
    ``"vs_base"``: ``(|e_base| - |e|) / reward.scale - action_rate_penalty * (a - a_prev)^2``
    with e_base the error of ``shadow``, the same envs (same seeds, so the same plants,
    references and noise) stepped with a zero residual: the base controller alone.  The
    reward is then what the residual gains over its base, step by step.
    """

    def __init__(self, venv: Any, preview_steps: int, reward: RewardSection, force_scale: float,
                 history: tuple[int, int] = (1, 1), extra: int = 0, increments: bool = False,
                 shadow: Any = None) -> None:
        self.shadow = shadow
        n = int(venv.observation_space.shape[0])
        # extra: entries after the preview (1: the online beta estimate, env.beta_estimate);
        # increments: the policy's preview_features (agents.policy.feature_map)
        self.matrix = feature_map(n, preview_steps, extra, increments).astype(np.float32)
        bound = float(np.abs(self.matrix).sum(axis=1).max() * np.max(venv.observation_space.high))
        self.history = History(venv.num_envs, n, *history)
        w = self.history.width
        super().__init__(venv, observation_space=gym.spaces.Box(-bound, bound, (w,), np.float32))
        self.reward_cfg = reward
        self.force_scale = force_scale
        self._prev_a = np.zeros(venv.num_envs)
        self._actions = np.zeros(venv.num_envs)

    def seed(self, seed: int | None = None) -> Any:
        if self.shadow is not None:
            self.shadow.seed(seed)
        return self.venv.seed(seed)

    def close(self) -> None:
        if self.shadow is not None:
            self.shadow.close()
        self.venv.close()

    def reset(self) -> Any:
        obs = self.venv.reset()
        if self.shadow is not None:
            self.shadow.reset()
        self._prev_a = obs[:, OBS_PREV_ACTION].astype(np.float64)
        return self.history.reset(obs @ self.matrix.T).astype(np.float32)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs), -1.0, 1.0)
        self.venv.step_async(actions)
        if self.shadow is not None:
            self.shadow.step_async(np.zeros_like(np.asarray(actions)))

    def _abs_error(self, obs: np.ndarray, done: np.ndarray, infos: Any) -> np.ndarray:
        """|e| [N] at the end of the step (a finished episode's from its terminal observation)."""
        e = np.abs(obs[:, OBS_FORCE_ERROR].astype(np.float64)) * self.force_scale
        for i, info in enumerate(infos):
            if done[i] and "terminal_observation" in info:
                e[i] = abs(float(info["terminal_observation"][3])) * self.force_scale
        return e

    def step_wait(self) -> Any:
        obs, rew, done, infos = self.venv.step_wait()
        if self.reward_cfg.kind in ("abs", "vs_base"):
            e = self._abs_error(obs, done, infos)
            if self.shadow is not None:
                b_obs, _, b_done, b_infos = self.shadow.step_wait()
                e = e - self._abs_error(b_obs, b_done, b_infos)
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


def _zero_init(model: Any, cfg: TrainConfig) -> None:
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
    start_pol = load_init_policy(cfg.init_from) if cfg.init_from else None
    venv = _make_vec_env(cfg, env_kwargs)
    if start_pol is not None:
        check_init_policy(start_pol, cfg, env_kwargs, int(venv.venv.observation_space.shape[0]))
    gamma = float(cfg.algo_kwargs.get("gamma", 0.99))
    if resume is not None and state is not None:
        if state.get("normalized", True):
            venv = ckpt.load_vecnormalize(ckpt.vecnormalize_path(resume), venv)
        model = _build_model(cfg, venv, None)
        ckpt.restore(model, resume, state)
        if start_pol is not None:
            freeze_obs_stats(venv)
    else:
        venv = VecNormalize(venv, norm_obs=cfg.normalize.obs, norm_reward=cfg.normalize.reward,
                            clip_obs=cfg.normalize.clip_obs, clip_reward=cfg.normalize.clip_reward, gamma=gamma)
        model = _build_model(cfg, venv, None)
        if start_pol is not None:
            init_model(model, venv, start_pol, cfg)
    model.set_logger(configure(str(out), _logger_formats(cfg.logging.formats)))
    meta = {"name": cfg.name, "algo": cfg.algo, "train_config": cfg.to_dict(), "base": base_record(cfg)}
    if start_pol is not None:
        meta["init_from"] = {"policy": cfg.init_from, "algo": start_pol.meta.get("algo"),
                             "validation": start_pol.meta.get("validation")}

    def export(m: Any) -> Any:
        pol = export_sb3(m, m.get_vec_normalize_env(), env_kwargs, meta,
                         (cfg.policy.history_frames, cfg.policy.history_stride),
                         increments=cfg.policy.preview_features == "increments")
        if start_pol is not None and start_pol.gate is not None:
            pol.gate = start_pol.gate  # the starting policy's gate: its box holds (frozen statistics)
        return pol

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
    start = model.num_timesteps if resume is not None else 0
    remaining = cfg.total_timesteps - start
    note = rounding_note(cfg, remaining)
    if note and verbose:
        print(note, flush=True)
    t0 = time.time()
    show_bar = cfg.logging.progress_bar if progress_bar is None else progress_bar
    val_cb.progress = bool(show_bar) and verbose > 0
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=CallbackList([ck_cb, val_cb]),
                    progress_bar=show_bar, reset_num_timesteps=resume is None)
    wall = time.time() - t0
    final = val_cb.final(progress=bool(show_bar) and verbose > 0) if val_cb.d1 is not None else {}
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
        "kept": val_cb.kept(), "rounding": note or None,
        "output_dir": str(out), "resumed_from": str(resume) if resume else None,
    }
    with ckpt.atomic_write(out / "summary.json", "w") as f:
        f.write(json.dumps(summary, indent=2, default=float) + "\n")
    model.logger.close()  # flush and close progress.csv / TensorBoard before plotting from them
    if verbose:
        print(kept_line(val_cb.kept(), out / "best_policy"), flush=True)
    try:
        plot_training_curve(out, out / "training_curve.png")
    except Exception as exc:  # a plot must not lose a finished training
        print(f"training curve not plotted: {exc}")
    venv.close()
    return summary


def rollout_steps(cfg: TrainConfig) -> int:
    """Agent steps the algorithm collects between two checks of ``total_timesteps``.

    PPO: one rollout, ``n_envs x n_steps``; SAC: ``n_envs x train_freq`` (in steps).  Training
    stops at the first whole multiple at or above the requested count.
    """
    if cfg.algo == "ppo":
        return cfg.n_envs * int(cfg.algo_kwargs.get("n_steps", 2048))
    freq = cfg.algo_kwargs.get("train_freq", 1)
    if isinstance(freq, list | tuple):
        freq = freq[0] if len(freq) == 2 and str(freq[1]).startswith("step") else 1
    return cfg.n_envs * max(int(freq), 1)


def rounding_note(cfg: TrainConfig, remaining: int) -> str:
    """A one-line notice when ``remaining`` agent steps round up to whole rollouts ("" if not)."""
    if remaining <= 0:
        return ""
    chunk = rollout_steps(cfg)
    done = -(-remaining // chunk) * chunk
    if done == remaining:
        return ""
    how = (f"one rollout = n_envs {cfg.n_envs} x n_steps {int(cfg.algo_kwargs.get('n_steps', 2048))}"
           if cfg.algo == "ppo" else f"n_envs {cfg.n_envs} x train_freq")
    return (f"note: {remaining} agent steps requested; training runs whole rollouts ({how} = {chunk} steps), "
            f"so it runs {done} (set total_timesteps to a multiple of {chunk} to avoid this)")


def kept_line(kept: dict[str, Any] | None, where: Path) -> str:
    """The closing line of a run: what ``best_policy/`` holds, against the base controller."""
    if not kept:
        return f"kept policy: none validated ({where} not written)"
    rms, base = float(kept["rms"]), float(kept["d1_rms"])
    change = f"{100 * (rms / base - 1):+.1f} %" if base > 0 else "n/a"
    head = (f"kept policy ({where}): the zero residual, i.e. the base controller itself: no checkpoint "
            "beat it on the validation set") if kept.get("zero_residual") else \
        f"kept policy ({where}): step {int(kept['timesteps'])} ({kept.get('source', 'model')})"
    return (f"{head}; validation rms {rms:.3f} N vs base {base:.3f} N ({change}), peak "
            f"{float(kept['peak']):.2f} N vs {float(kept['d1_peak']):.2f} N, worst-row score "
            f"{float(kept['worst_row']):.3f} (selection: {kept.get('selection', 'mean')})")


def _read_csv_columns(path: Path) -> dict[str, list[float]]:
    """Columns of a CSV file as floats (empty cells and non-numbers -> nan)."""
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
    """Plot validation rms/peak error vs steps (the base, the zero residual, dashed) and the episode reward."""
    run = Path(run_dir)
    ev = _read_csv_columns(run / "eval.csv")
    ep_s = None
    tc = run / "train_config.yaml"
    if tc.exists():
        env = (yaml.safe_load(tc.read_text()) or {}).get("env") or {}
        if "max_episode_steps" in env and "agent_period" in env:
            ep_s = float(env["max_episode_steps"]) * float(env["agent_period"])
    fig = Figure(figsize=(13, 3.8))  # no pyplot: no global figure state, any backend
    axes = fig.subplots(1, 3)
    ax = axes[0]
    ax.plot(ev["timesteps"], ev["rms"], "o-", label="Design 1 + residual")
    ax.axhline(ev["d1_rms"][0], ls="--", c="k", label="base (zero residual)")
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
    save_figure(fig, png, dpi=90)
    return Path(png)
