"""A residual policy distilled from a privileged teacher (DAgger).

Two kinds of teacher (``DistillSettings.teacher``, :data:`TEACHERS`):

* ``beta`` and ``exact``, in the ``gain`` residual space: the model correction below;
* ``anticipate``, in the ``v`` space (:func:`_anticipate`, the shipped
  ``policies/residual_anticipate``): with a jump of the reference ahead, push the force toward
  the new level at full authority from lag + |J| / (2 R) before it (R: the true plant's
  full-stroke force rate), so that the error is split around the jump; nothing otherwise.
* ``mpc``, in the ``v`` space (:mod:`agents.mpc`): a privileged sampling MPC that rolls a
  few residual sequences (zero and the anticipation rule among them) over the next 30 ms of
  the true plant and applies the best; ``mpc_horizon``, ``mpc_every`` [agent steps].

The gain teachers.  In the ``gain`` residual space (:func:`pneumatic_env.closed_loop.control_command`) the action
``a`` multiplies Design 1's linearizing command by ``kg = scale ** a``: Design 1 with its
model's beta_n replaced by beta_n / kg.  On a plant whose true lumped flow coefficient is
beta(t) the action

    a*(t) = log(beta_n / beta(t)) / log(scale)          (clipped to [-1, 1])

restores the exact feedback linearization.  A *teacher* that reads the simulator's beta(t)
(state slot ``S_BETA_T``) can act so; a real rig cannot.  The *student* (for every teacher) is
the policy that ships: an MLP that sees only what the rig measures (the residual env's observation, through
the same feature map and observation history as every other residual policy) and learns to
output a*.  Training (for every teacher) is supervised regression with dataset aggregation (DAgger, Ross et al.
2011):

1. round 0: the teacher's action (plus Gaussian noise ``noise`` [-]) drives ``n_envs`` plants
   drawn from the training preset for ``episodes`` episodes of ``max_episode_steps`` agent
   steps; every step records (stacked features, a*);
2. the student is fitted to all data so far (mean squared error in a, Adam);
3. rounds 1..``rounds``: the *student* drives (plus noise), so the data covers the states its
   own estimation errors lead to; the teacher labels them; refit on the aggregate.

The plants come from the training seeds (``seed + i``, below
:data:`pneumatic_env.seeds.TRAINING_SEED_LIMIT`), never from the validation, tuning or test
streams.  The result is an ordinary policy folder (:func:`agents.policy.save_policy`), so
``load_policy``, the benchmark's ``--policy``, the vector env and the hardware env run it like
any PPO policy.  ``pneumatic-force distill --config configs/train/residual_gain.yaml``
(``docs/residual.md``) reads the env, history and network of a training config.

Why not PPO alone: on the same recipe PPO's validation rms stayed at Design 1's level after
3 M steps (``docs/residual.md``): the reward says only *that* the error is large, the teacher
says *which* gain would have removed it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numba import njit
from tqdm.auto import tqdm

from agents.anticipation import N_SCAN, _anticipate, _anticipate_scanned, anticipate_row  # noqa: F401
from agents.config import base_record, env_kwargs_of, load_train_config
from agents.gate import DEFAULT_MARGIN, DEFAULT_QUANTILE, Gate, gate_from_samples
from agents.history import History
from agents.policy import OBS_PREVIEW0, OBS_REF, LoadedPolicy, feature_map, save_policy
from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as K
from pneumatic_env import laws as L
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import prepare_output_dir, write_json
from pneumatic_env.preview import push_toward_jump, valve_lag  # noqa: F401  (the rule's home; re-exported)
from pneumatic_env.residual import ResidualForceVectorEnv
from pneumatic_env.seeds import TRAINING_SEED_LIMIT

__all__ = ["DistillSettings", "teacher_action", "collect", "fit", "distill", "calibrate_gate"]


@dataclass(frozen=True)
class DistillSettings:
    """DAgger settings (module docstring): counts, noise [-] on a, fit schedule."""

    rounds: int = 4
    episodes: int = 3
    n_envs: int = 64
    noise: float = 0.1
    epochs: int = 6
    batch_size: int = 2048
    learning_rate: float = 1e-3
    keep_every: int = 2  # record every k-th agent step (neighbouring steps are nearly equal)
    seed: int = 0
    steps: int | None = None  # agent steps per episode; None: the config's env.max_episode_steps
    teacher: str = "beta"  # gain space: "beta" (a* from beta(t)), "exact" (beta h); v space: "anticipate", "mpc"
    gate_quantile: float | None = DEFAULT_QUANTILE  # the gate's dead zone (agents.gate); None: no gate
    mpc_horizon: int = 30  # the mpc teacher's horizon and planning interval [agent steps] (agents.mpc.MpcSettings)
    mpc_every: int = 5
    fit_passes: str = "aggregate"  # "aggregate": epochs x all the data so far per fit; "round": x the newest round's

    def __post_init__(self) -> None:
        for name in ("rounds", "episodes", "n_envs", "epochs", "batch_size", "keep_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < (0 if name == "rounds" else 1):
                raise ConfigError(f"distill {name}={v!r}: must be an integer >= {0 if name == 'rounds' else 1}")
        if self.steps is not None and (isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 1):
            raise ConfigError(f"distill steps={self.steps!r}: must be an integer >= 1 or None")
        if not (math.isfinite(self.noise) and 0.0 <= self.noise <= 1.0):
            raise ConfigError(f"distill noise={self.noise!r}: must be in [0, 1] (std of a)")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ConfigError(f"distill learning_rate={self.learning_rate!r}: must be > 0")
        if self.gate_quantile is not None and not (isinstance(self.gate_quantile, int | float)
                                                   and 0.0 < self.gate_quantile <= 1.0):
            raise ConfigError(f"distill gate_quantile={self.gate_quantile!r}: must be in (0, 1] or None")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"distill --seed={self.seed!r}: must be an integer >= 0 (plants seed + i are drawn "
                              "from numpy's SeedSequence, which takes no negative seed)")
        if self.fit_passes not in FIT_PASSES:
            raise ConfigError(f"distill fit_passes={self.fit_passes!r}: must be one of {list(FIT_PASSES)}")
        if self.teacher not in TEACHERS:
            raise ConfigError(f"distill teacher={self.teacher!r}: must be one of {list(TEACHERS)}")
        for name in ("mpc_horizon", "mpc_every"):  # the rest is checked by agents.mpc.MpcSettings
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"distill {name}={v!r}: must be an integer >= 1 (agent steps)")
        if self.mpc_every > self.mpc_horizon:
            raise ConfigError(f"distill mpc_every={self.mpc_every} must be <= mpc_horizon={self.mpc_horizon}")

    def mpc_settings(self) -> Any:
        """The mpc teacher's :class:`agents.mpc.MpcSettings` (its other fields at their defaults)."""
        from agents.mpc import MpcSettings

        return MpcSettings(horizon=self.mpc_horizon, every=self.mpc_every,
                           block=min(MpcSettings.block, self.mpc_horizon // 2))


#: the teachers (module docstring) and the residual space each one acts in
TEACHERS = {"beta": "gain", "exact": "gain", "anticipate": "v", "mpc": "v"}
#: how many samples one round's fit passes over (:func:`fit`'s ``passes``): ``epochs`` times the newest
#: round's sample count (drawn from the whole aggregate), or ``epochs`` times the aggregate's
FIT_PASSES = ("round", "aggregate")
#: what ``distill`` writes into its folder (``--overwrite`` removes these, nothing else)
DISTILL_OUTPUTS = ("policy.json", "policy.npz", "distill.json")


@njit(cache=True)
def _exact_gain(S: np.ndarray, P: np.ndarray, C: np.ndarray, CS: np.ndarray, out: np.ndarray) -> None:
    """log of beta_n h_n / (beta(t) h) per row: the factor that makes the model's flow gain the plant's.

    h_n: Design 1's model h at the measured state (``CS_H``, floored by h_min), h: the true
    plant's at the true state, both for the direction of the last raw command.
    """
    for i in range(S.shape[0]):
        d = 1.0 if CS[i, CL.CS_URAW] >= 0.0 else -1.0
        h = K.force_h(S[i, K.S_PL], S[i, K.S_PR], S[i, K.S_X], d, P[i])
        hn = CS[i, CL.CS_H]
        if h > 1e-9 and hn > 0.0:
            out[i] = math.log(C[i, CL.C_BETA_N] * hn / (S[i, K.S_BETA_T] * h))
        else:
            out[i] = math.log(C[i, CL.C_BETA_N] / S[i, K.S_BETA_T])



def teacher_action(venv: Any, teacher: str = "beta", scan: np.ndarray | None = None) -> np.ndarray:
    """a* of every sub-env of a residual vector env, shape (N,), in [-1, 1].

    ``"anticipate"`` (v space): :func:`_anticipate` over the env's ``jump_preview`` horizon
    (if set, else its reference preview's), so the student can see every jump it acts on.
    With ``scan`` (an (N, :data:`agents.anticipation.N_SCAN`) array, zeros after each reset of
    the env, then passed at every step) the same rule finds the next jump incrementally
    (:func:`agents.anticipation._anticipate_scanned`), which :func:`collect` does.
    ``"mpc"`` (v space): the first action of :mod:`agents.mpc`'s plan from each sub-env's
    present state, with the default settings and no warm start (:func:`collect` keeps an
    :class:`agents.mpc.MpcTeacher` with its plans instead).

    ``"beta"``: log(beta_n / beta(t)) / log(scale).  ``"exact"``: log(beta_n h_n / (beta(t)
    h)) / log(scale), the whole flow-gain mismatch (beta, dead volumes, the model's state).
    On an adaptive base (``design1_adaptive``) the action is the correction on top of its
    own online factor: log(ka) is subtracted.
    """
    if teacher == "mpc":
        from agents.mpc import MpcTeacher

        return MpcTeacher(venv).act(venv, fresh=True)
    if teacher == "anticipate":
        out = np.empty(venv.num_envs)
        cfg = venv.config
        horizon = cfg.jump_preview if cfg.jump_preview > 0 else cfg.preview_steps * cfg.preview_dt
        if scan is None:
            _anticipate(venv._s, venv._p, venv._r, horizon, float(venv.agent_period), out, cfg.jump_min)
        else:
            _anticipate_scanned(venv._s, venv._p, venv._r, horizon, float(venv.agent_period), out, cfg.jump_min, scan)
        return out
    if teacher == "exact":
        lg = np.empty(venv.num_envs)
        _exact_gain(venv._s, venv._p, venv._c, venv._cs, lg)
    else:
        lg = np.log(venv._c[:, CL.C_BETA_N] / venv._s[:, K.S_BETA_T])
    _minus_log_adaptive(venv._s, venv._c, venv._cs, lg)
    return np.clip(lg / math.log(venv.residual_scale), -1.0, 1.0)


@njit(cache=True)
def _minus_log_adaptive(S: np.ndarray, C: np.ndarray, CS: np.ndarray, out: np.ndarray) -> None:
    """out[i] -= log(ka_i): the base's own factor (:func:`pneumatic_env.laws.adaptive_gain`, 1 if not adaptive)."""
    for i in range(S.shape[0]):
        out[i] -= math.log(L.adaptive_gain(S[i], C[i], CS[i]))


class _Student:
    """The MLP (torch) and its input normalisation; ``predict`` on stacked features."""

    def __init__(self, n_in: int, hidden: list[int], activation: str, seed: int) -> None:
        torch.manual_seed(seed)
        act = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}[activation]
        layers: list[Any] = []
        w = n_in
        for h in hidden:
            layers += [torch.nn.Linear(w, h), act()]
            w = h
        layers.append(torch.nn.Linear(w, 1))
        self.net = torch.nn.Sequential(*layers)
        self.mean = np.zeros(n_in)
        self.var = np.ones(n_in)
        # (reference index, preview indices) per history frame: the preview features are scaled
        # by the reference's own spread (see fit)
        self.preview_groups: list[tuple[int, np.ndarray]] = []
        self.unit_scaled = np.zeros(0, dtype=int)  # features already in [0, 1]: mean 0, variance 1
        self.clip = 10.0
        self.eps = 1e-8

    def normalise(self, x: np.ndarray) -> np.ndarray:
        return np.clip((x - self.mean) / np.sqrt(self.var + self.eps), -self.clip, self.clip).astype(np.float32)

    def predict(self, x: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            out = self.net(torch.from_numpy(self.normalise(x))).numpy()[:, 0]
        return np.clip(out.astype(np.float64), -1.0, 1.0)


def collect(venv: Any, fmap: np.ndarray, frames: int, stride: int, steps: int, episodes: int,
            student: _Student | None, noise: float, rng: np.random.Generator, keep_every: int,
            progress: Any = None, teacher: str = "beta",
            mpc: Any = None) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """Run ``episodes`` episodes; return (stacked features, a*, stats) of every ``keep_every``-th step.

    The behaviour action is the teacher's a* (``student`` None) or the student's prediction,
    plus N(0, ``noise``^2), clipped to [-1, 1].  ``stats``: the rms force error [N] of the
    behaviour and the rms of (behaviour - a*) [-].  The ``mpc`` teacher (an
    :class:`agents.mpc.MpcTeacher` on ``venv``) is asked only where its action is used: every
    step when it drives (its plan, re-planned every ``every`` steps), at the recorded steps
    when the student does (a fresh plan from the student's state); its deviation statistic
    covers the steps it was asked at.
    """
    n = venv.num_envs
    if teacher == "mpc" and mpc is None:
        from agents.mpc import MpcTeacher

        mpc = MpcTeacher(venv)
    hist = History(n, fmap.shape[0], frames, stride)
    xs, ys = [], []
    se = cnt = dev = dcnt = 0.0
    for _ in range(episodes):
        obs, _ = venv.reset()
        scan = np.zeros((n, N_SCAN)) if teacher == "anticipate" else None  # the teacher's jump scan, per episode
        x = hist.reset(obs.astype(np.float64) @ fmap.T)
        for k in range(steps):
            keep = k % keep_every == 0
            if mpc is None:
                target = teacher_action(venv, teacher, scan)
            elif student is None or keep:
                target = mpc.act(venv, fresh=student is not None or k == 0)
            else:
                target = None
            act = target if student is None else student.predict(x)
            if noise > 0:
                act = act + noise * rng.standard_normal(n)
            act = np.clip(act, -1.0, 1.0)
            if keep:
                xs.append(x.astype(np.float32))
                ys.append(target.astype(np.float32))
            if target is not None:
                dev += float(np.sum((act - target) ** 2))
                dcnt += n
            if mpc is not None:
                mpc.applied(act)
            obs, _, term, trunc, info = venv.step(act.astype(np.float32)[:, None])
            e = info["force_true"] - info["force_ref"] if "force_ref" in info else None
            if e is not None:
                se += float(np.sum(np.asarray(e) ** 2))
            cnt += n
            if np.any(term) or np.any(trunc):
                raise ConfigError("distill: an episode ended early (divergence?); shorten max_episode_steps")
            x = hist.push(obs.astype(np.float64) @ fmap.T)
            if progress is not None:
                progress.update(n)
    stats = {"behaviour_rms_error_N": math.sqrt(se / cnt) if se else float("nan"),
             "behaviour_vs_teacher_rms": math.sqrt(dev / dcnt)}
    return np.concatenate(xs), np.concatenate(ys), stats


def fit(student: _Student, x: np.ndarray, y: np.ndarray, epochs: int, batch_size: int, lr: float,
        rng: np.random.Generator, passes: int | None = None) -> float:
    """Fit the student to (x, y) by mean squared error; set its normalisation from x; return the last epoch's loss.

    ``passes``: how many samples the fit draws in all, as ``epochs`` passes over that many
    (default ``len(y)``: ``epochs`` epochs of the whole data).  The minibatches are drawn
    without replacement from successive random permutations of all of (x, y); the returned
    loss is the mean over the last ``len(y)`` samples drawn (the last epoch's worth).
    :func:`distill` passes the newest round's sample count with ``fit_passes="round"`` (a
    third of the fitting over the recipe's 5 rounds, but a worse student: fit and behaviour
    errors in ``docs/research/performance.md``); the default ``"aggregate"`` passes none.

    Every feature is standardised by its own mean and variance over the data, except the
    reference preview's: those are centred on 0 and scaled by the spread of the reference
    itself (``student.preview_groups``; the next jump's size ``env.jump_preview`` too), and the
    next jump's time to go / horizon, already in [0, 1], is left as it is
    (``student.unit_scaled``).  Such an entry is mostly 0 (or 1) with rare other values, so
    its own variance is tiny and every jump above a few tens of N would sit at the clip (10
    standard deviations): the student could not tell a 60 N step from a 300 N drop.
    """
    student.mean = x.mean(axis=0).astype(np.float64)
    student.var = x.var(axis=0).astype(np.float64)
    for ref, prev in student.preview_groups:
        student.mean[prev] = 0.0
        student.var[prev] = student.var[ref]
    student.mean[student.unit_scaled] = 0.0
    student.var[student.unit_scaled] = 1.0
    xn = torch.from_numpy(student.normalise(x))
    yt = torch.from_numpy(y.astype(np.float32))[:, None]
    n = len(y)
    m = n if passes is None else max(1, min(int(passes), n))
    n_batches = epochs * math.ceil(m / batch_size)
    opt = torch.optim.Adam(student.net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, n_batches))
    last = math.ceil(n / batch_size)  # the minibatches of the last epoch's worth of samples
    tot = cnt = 0.0
    perm, pos = torch.from_numpy(rng.permutation(n)), 0
    for b in range(n_batches):
        if pos >= n:
            perm, pos = torch.from_numpy(rng.permutation(n)), 0
        idx = perm[pos:pos + batch_size]
        pos += batch_size
        pred = torch.clamp(student.net(xn[idx]), -1.0, 1.0)
        loss = torch.mean((pred - yt[idx]) ** 2)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if b >= n_batches - last:
            tot += float(loss.detach()) * len(idx)
            cnt += len(idx)
    return tot / cnt


def _export(student: _Student, fmap: np.ndarray, env_kwargs: dict[str, Any], frames: int, stride: int,
            activation: str, meta: dict[str, Any]) -> Any:

    layers = []
    for m in student.net:
        if hasattr(m, "weight"):
            layers.append((m.weight.detach().numpy().astype(np.float64), m.bias.detach().numpy().astype(np.float64)))
    return LoadedPolicy(env_kwargs=dict(env_kwargs), feature_matrix=fmap, obs_mean=student.mean, obs_var=student.var,
                        clip_obs=student.clip, epsilon=student.eps, layers=layers, activation=activation,
                        squash="clip", log_std=np.array([-3.0]), meta=meta, history_frames=frames,
                        history_stride=stride)


def distill(config: str | Path, output: str | Path, settings: DistillSettings = DistillSettings(),
            progress: bool = True, overwrite: bool = False, auto_fresh: bool = False) -> dict[str, Any]:
    """Distill the teacher into a policy for the training config ``config``; write it to ``output``.

    ``config``: a training config (name in ``configs/train/`` or a path) whose ``env`` block
    uses ``residual_space: gain`` on Design 1; its ``policy`` block gives the network
    (``net_arch``, ``activation``) and the history (``history_frames``, ``history_stride``).
    Writes ``output/policy.json`` + ``policy.npz`` (the last round's student) and
    ``output/distill.json`` (settings, per-round statistics, wall time); returns the summary.
    ``output`` follows the output-folder rule of :func:`pneumatic_env.outdir.prepare_output_dir`
    (new or empty, or ``overwrite`` for this command's files; ``auto_fresh`` for the default).
    """
    cfg = load_train_config(config)
    s = settings
    space = TEACHERS[s.teacher]
    if cfg.env.residual_space != space or cfg.env.base != "design1":
        raise ConfigError(f"{config}: the {s.teacher!r} teacher needs env.residual_space {space!r} on base design1 "
                          f"(got {cfg.env.residual_space!r} on {cfg.env.base!r}); the gain teachers (beta, exact) "
                          "act in the gain space, the anticipation teacher in the v space")
    if s.seed + s.n_envs > TRAINING_SEED_LIMIT:
        raise ConfigError(f"distill seed {s.seed} + n_envs {s.n_envs} must stay below the training-seed limit "
                          f"{TRAINING_SEED_LIMIT} (pneumatic_env.seeds)")
    out = prepare_output_dir(output, overwrite, DISTILL_OUTPUTS, auto_fresh=auto_fresh)
    kw = env_kwargs_of(cfg)
    steps = int(cfg.env.max_episode_steps) if s.steps is None else s.steps
    frames, stride = cfg.policy.history_frames, cfg.policy.history_stride
    venv = ResidualForceVectorEnv(num_envs=s.n_envs, max_episode_steps=None, **kw)
    venv.reset(seed=[s.seed + i for i in range(s.n_envs)])
    fmap = feature_map(int(venv.single_observation_space.shape[0]), int(kw.get("preview_steps", 0)),
                       CL.extra_entries(venv.config), cfg.policy.preview_features == "increments")
    student = _Student(fmap.shape[0] * frames, list(cfg.policy.net_arch), cfg.policy.activation, s.seed)
    n_feat, n_prev = fmap.shape[0], int(kw.get("preview_steps", 0))
    jump = venv.config.jump_preview > 0  # the last two entries: the next jump J / force_scale, its time / horizon
    own = np.concatenate([OBS_PREVIEW0 + np.arange(n_prev), [n_feat - 2] if jump else []]).astype(int)
    if own.size:
        student.preview_groups = [(f * n_feat + OBS_REF, f * n_feat + own) for f in range(frames)]
    if jump:
        student.unit_scaled = np.array([f * n_feat + n_feat - 1 for f in range(frames)])
    rng = np.random.default_rng(s.seed)
    torch_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.torch_threads)  # the config's (one: small batches, the kernel on the cores)
    mpc = None
    if s.teacher == "mpc":
        from agents.mpc import MpcTeacher

        mpc = MpcTeacher(venv, s.mpc_settings())
    t0 = time.time()
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    rounds = []
    total = (s.rounds + 1) * s.episodes * steps * s.n_envs  # agent steps (one per plant and period)
    with tqdm(total=total, desc="distill: agent steps", unit="step", disable=not progress, dynamic_ncols=True) as bar:
        for r in range(s.rounds + 1):
            x, y, stats = collect(venv, fmap, frames, stride, steps, s.episodes, None if r == 0 else student,
                                  s.noise, rng, s.keep_every, bar, s.teacher, mpc)
            xs.append(x)
            ys.append(y)
            X, Y = np.concatenate(xs), np.concatenate(ys)
            loss = fit(student, X, Y, s.epochs, s.batch_size, s.learning_rate, rng,
                       passes=len(y) if s.fit_passes == "round" else None)
            rounds.append({"round": r, "driver": "teacher" if r == 0 else "student", "samples": int(len(Y)),
                           "fit_mse": loss, "fit_rms_a": math.sqrt(loss), **stats})
            bar.set_postfix_str(f"round {r}: fit rms(a) {math.sqrt(loss):.3f}")
    venv.close()
    torch.set_num_threads(torch_threads)
    wall = time.time() - t0
    name = Path(str(config))
    meta = {"algo": "distill", "trained_by": f"agents.distill (DAgger from the {s.teacher} teacher)",
            "train_config": name.name if name.is_absolute() else str(config),  # no machine path in the file
            "distill": s.__dict__, "rounds": rounds, "base": base_record(cfg)}
    pol = _export(student, fmap, kw, frames, stride, cfg.policy.activation, meta)
    if s.gate_quantile is not None:  # the gate from the aggregate data (agents.gate)
        X, Y = np.concatenate(xs), np.concatenate(ys)
        z = (X.astype(np.float64) - student.mean) / np.sqrt(student.var + student.eps)
        pol.gate = gate_from_samples(z, student.predict(X), Y, s.gate_quantile,
                                     info={"source": "the distillation's aggregate data", "teacher": s.teacher})
    save_policy(pol, out)
    summary = {"output": str(out), "wall_time_s": wall, "agent_steps": total,
               "agent_steps_per_s": total / wall, "rounds": rounds, "settings": s.__dict__}
    write_json(out / "distill.json", {k: v for k, v in summary.items() if k != "output"}, default=None)
    return summary


def calibrate_gate(policy: Any, n_envs: int = 32, episodes: int = 2, seed: int = 500, teacher: str | None = "anticipate",
              quantile: float = DEFAULT_QUANTILE, margin: float = DEFAULT_MARGIN, steps: int | None = None,
              progress: bool = False) -> Gate:
    """Calibrate the gate (:mod:`agents.gate`) of a loaded policy on its own training draws.

    ``n_envs`` plants of the policy's training env (its ``env_kwargs``: preset block, base,
    residual), training seeds ``seed + i`` (below ``pneumatic_env.seeds.TRAINING_SEED_LIMIT``),
    ``episodes`` episodes of ``steps`` agent steps (default: 3 s) driven by the policy itself
    (ungated), each step labelled by ``teacher`` (``agents.distill.teacher_action``; None: no
    dead zone).  Returns the :class:`Gate` (assign it to ``policy.gate`` and save).
    """
    if seed < 0 or seed + n_envs > TRAINING_SEED_LIMIT:
        raise ConfigError(f"gate calibration seeds {seed}..{seed + n_envs - 1}: must lie in [0, {TRAINING_SEED_LIMIT})")
    kw = dict(policy.env_kwargs)
    venv = ResidualForceVectorEnv(num_envs=n_envs, max_episode_steps=None, **kw)
    n = int(steps if steps is not None else round(3.0 / policy.agent_period))
    saved, policy.gate = policy.gate, None
    zs, acts, labels = [], [], []
    try:
        with tqdm(total=episodes * n * n_envs, desc="gate calibration", unit="step", disable=not progress) as bar:
            for ep in range(episodes):
                obs, _ = venv.reset(seed=[seed + i for i in range(n_envs)] if ep == 0 else None)
                policy.reset()
                for _ in range(n):
                    z = policy.normalised(obs.astype(np.float64))
                    a = policy.predict(obs.astype(np.float64), z=z)
                    if teacher is not None:
                        labels.append(teacher_action(venv, teacher).astype(np.float32))
                    zs.append(z.astype(np.float32))
                    acts.append(a[:, 0].astype(np.float32))
                    obs, *_ = venv.step(a.astype(np.float32))
                    bar.update(n_envs)
    finally:
        policy.gate = saved
        venv.close()
    info = {"n_envs": n_envs, "episodes": episodes, "seed": seed, "teacher": teacher, "steps": n}
    return gate_from_samples(np.concatenate(zs), np.concatenate(acts),
                             np.concatenate(labels) if teacher is not None else None, quantile, margin, info)
