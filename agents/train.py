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

This module is the trainer (a library: torch and stable-baselines3 imported at the top; set
``OMP_WAIT_POLICY`` before importing it, as :mod:`agents.train_cli` does); the command line is
:mod:`agents.train_cli`, the config schema :mod:`agents.config` (its names are re-exported here).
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
    config_from_mapping,
    env_kwargs_of,
    load_train_config,
)
from agents.export import export_sb3
from agents.history import History
from agents.policy import feature_map, make_residual_env, save_policy
from agents.sb3_vec import make_sb3_vec_env
from pneumatic_env import closed_loop as CL
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import save_figure
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceVectorEnv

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


def _make_vec_env(cfg: TrainConfig, env_kwargs: dict[str, Any]) -> Any:
    """Build the training VecEnv: raw residual envs (``vec_env``), then the training wrapper."""
    def factory() -> Any:
        return Monitor(_NoInfo(make_residual_env(env_kwargs, cfg.env.max_episode_steps)))

    if cfg.vec_env == "native":
        raw = make_sb3_vec_env(ResidualForceVectorEnv, num_envs=cfg.n_envs, monitor=True, step_info=False,
                               max_episode_steps=cfg.env.max_episode_steps, **env_kwargs)
    elif cfg.vec_env == "subproc":
        raw = SubprocVecEnv([factory] * cfg.n_envs, start_method="fork")
    else:
        raw = DummyVecEnv([factory] * cfg.n_envs)
    probe = make_residual_env(env_kwargs).unwrapped.config
    return _TrainingWrapper(raw, int(env_kwargs.get("preview_steps", 0)), cfg.reward, float(probe.force_scale),
                            (cfg.policy.history_frames, cfg.policy.history_stride), CL.extra_entries(probe),
                            cfg.policy.preview_features == "increments")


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
    """

    def __init__(self, venv: Any, preview_steps: int, reward: RewardSection, force_scale: float,
                 history: tuple[int, int] = (1, 1), extra: int = 0, increments: bool = False) -> None:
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
                          (cfg.policy.history_frames, cfg.policy.history_stride),
                          increments=cfg.policy.preview_features == "increments")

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
    save_figure(fig, png, dpi=90)
    return Path(png)
