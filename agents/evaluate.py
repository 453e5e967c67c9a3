"""Evaluate a residual policy beside Design 1 on the paper suite, on identical noise.

* :func:`policy_logs` runs a policy on many (plant, reference, noise seed) rows and returns
  the per-control-period logs (100 us, columns ``pneumatic_env.closed_loop.LOG_COLUMNS``),
  exactly comparable with :func:`pneumatic_env.rollout.simulate_batch` for the same seeds (the
  residual env's ``noise_seed`` reset option draws the same sensor noise stream).
* :data:`PAPER_SUITE` is the reference set of the paper: Table 3 (sine 1 Hz, 75..100 N),
  Table 4 (sine 90 N, 0.5..3 Hz) and the triangle and tooth of Figs. 7-8 (90 N, 1 Hz: the
  paper gives no values for these two; a project choice).
* :func:`suite_table` draws ``n_plants`` plants from a randomization preset (by default
  ``configs/wide.yaml``) with a held-out seed, runs Design 1 alone and Design 1 + the
  residual policy on every (reference, plant) pair and tabulates the mean peak and rms
  force errors [N] (measured force, window ``t >= t_start``, as the benchmark).

Seeds: plants come from ``numpy.random.default_rng(plant_seed)`` (one stream, plant i the
i-th draw of :func:`pneumatic_env.env.sample_plant`); the sensor noise of plant i is
``noise_seed0 + i`` for every reference.  Training uses other streams (its env seeds), see
``docs/residual.md``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numba import njit, prange

from agents.policy import make_residual_env
from evaluation.scenarios import PAPER_SUITE  # (table, label, reference) rows, defined there once
from pneumatic_env import closed_loop as CL
from pneumatic_env.config import follow_indices, load_config
from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.env import make_config, sample_plant
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.rollout import force_metrics, simulate_batch
from pneumatic_env.seeds import TEST_SEED

__all__ = [
    "PAPER_SUITE",
    "TEST_PLANT_SEED",
    "TEST_NOISE_SEED0",
    "policy_logs",
    "design1_logs",
    "draw_plants",
    "metrics_from_logs",
    "SuiteRow",
    "SuiteResult",
    "suite_table",
]

#: held-out seeds of the shipped evaluation (training never draws from these streams)
TEST_PLANT_SEED = TEST_SEED  # pneumatic_env.seeds.TEST_SEED (20 240 917)
TEST_NOISE_SEED0 = 7_000_000


class _Policy(Protocol):
    env_kwargs: dict[str, Any]

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray: ...


def policy_logs(policy: _Policy, plants: Sequence[PlantParams], references: Sequence[Reference],
                seeds: Sequence[int], duration: float = 3.0, deterministic: bool = True,
                nominal: PlantParams | None = None, follow: Sequence[str] = (),
                rule: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None
                ) -> np.ndarray:
    """Run ``policy`` on many rows; return the logs (N, n, len(LOG_COLUMNS)) at 100 us.

    ``policy`` is a :class:`~agents.policy.LoadedPolicy`; row i is (plants[i], references[i],
    seeds[i]), run for ``duration`` [s].
    One residual env per row, stepped in lockstep so that the policy runs once per agent
    period on the whole batch.  ``seeds[i]`` is the sensor-noise seed (identical noise to
    ``pneumatic_env.rollout.simulate_batch(..., seeds=seeds)``).  ``nominal``: the base
    controller's model (default: the policy's training preset's plant); give the preset's own
    nominal plant when the rows come from another rig.  A policy with an observation history
    is reset before the run.  ``follow``: plant fields the base controller's model takes from
    each row's plant (a preset's ``env.nominal_follows``).  ``rule``: instead of the policy's
    ``predict``, a function of the rows' state, plant, reference and base-model arrays (S, P,
    R, PN) that returns the actions, e.g. a privileged teacher or a hand-written rule
    (``scripts/anticipation.py``); the policy then only gives the env.
    """
    m = len(plants)
    if not (len(references) == len(seeds) == m) or m == 0:
        raise ConfigError("policy_logs: plants, references and seeds must be non-empty and of one length")
    envs = [make_residual_env(policy.env_kwargs, nominal=nominal) for _ in range(m)]
    if hasattr(policy, "reset"):
        policy.reset()
    period = float(policy.env_kwargs.get("agent_period", 1e-3))
    n_steps = int(round(duration / period))
    if n_steps < 1 or abs(n_steps * period - duration) > 1e-9:
        raise ConfigError(f"duration={duration} s must be a positive multiple of the agent period {period} s")
    for env, pl, rf, sd in zip(envs, plants, references, seeds, strict=True):
        env.reset(options={"noise_seed": int(sd), "plant": pl, "reference": rf})
    # The envs' own arrays, stacked, stepped by one jitted call per agent step (the same
    # closed_loop.step_row as env.step, so the logs equal env.step + trace_log bit for bit).
    u = [env.unwrapped for env in envs]
    S, P, R, PN, C, CS, CFG = (np.stack([getattr(e, k) for e in u]) for k in
                               ("_s", "_p", "_r", "_pn", "_c", "_cs", "_cfg"))
    if follow:
        fi = follow_indices(tuple(follow))
        PN[:, fi] = P[:, fi]
    NOISE = np.stack([e._noise for e in u])
    OBS = np.stack([e._obs for e in u])
    n = int(CFG[0, CL.G_N])
    if np.any(CFG[:, CL.G_N] != n):
        raise ConfigError("policy_logs: every row must have the same frame_skip")
    LOG = np.zeros((m, n_steps * n, CL.N_LOG))
    A = np.zeros(m)
    for k in range(n_steps):
        act = np.asarray(policy.predict(OBS, deterministic=deterministic) if rule is None else rule(S, P, R, PN),
                         dtype=np.float32).reshape(m)
        A[:] = np.clip(act.astype(np.float64), -1.0, 1.0)
        if not np.all(np.isfinite(A)):
            raise ConfigError("policy_logs: the policy returned a non-finite action")
        for i in np.flatnonzero(CFG[:, CL.G_K0] + n > NOISE.shape[1]):  # as PneumaticForceEnv._refill_noise
            k0 = int(CFG[i, CL.G_K0])
            left = NOISE.shape[1] - k0
            NOISE[i, :left] = NOISE[i, k0:]
            NOISE[i, left:] = u[i]._noise_rng.standard_normal((NOISE.shape[1] - left, 3))
            CFG[i, CL.G_K0] = 0
        _step_logged(S, P, R, NOISE, A, PN, C, CS, CFG, OBS, LOG, k * n)
    for env in envs:
        env.close()
    return LOG


@njit(cache=True, parallel=True, error_model="numpy")
def _step_logged(S: np.ndarray, P: np.ndarray, R: np.ndarray, NOISE: np.ndarray, A: np.ndarray,
                 PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray,
                 LOG: np.ndarray, j0: int) -> None:
    """One agent step of every row, its control periods logged into LOG[i, j0:j0 + n]."""
    n = int(CFG[0, CL.G_N])
    for i in prange(S.shape[0]):
        CL.step_row(S[i], P[i], R[i], NOISE[i], A[i], PN[i], C[i], CS[i], CFG[i], OBS[i], LOG[i, j0:j0 + n])


def design1_logs(plants: Sequence[PlantParams], references: Sequence[Reference], seeds: Sequence[int],
                 duration: float = 3.0, base: Any = "design1", nominal: PlantParams | None = None) -> np.ndarray:
    """Run the base controller alone on the same rows (``pneumatic_env.rollout.simulate_batch``)."""
    ctrl = make_controller(base, nominal)
    return simulate_batch(list(plants), list(references), [ctrl] * len(plants), duration, list(seeds))


def metrics_from_logs(logs: np.ndarray, t_start: float = 1.0) -> np.ndarray:
    """(N, 2) array of (peak, rms) measured force error [N] over ``t >= t_start`` [s]."""
    return np.array([force_metrics(log, t_start) for log in logs])


def _resolve(config: Any) -> Any:
    """EnvConfig from a preset name/path, a config block or an EnvConfig."""
    if isinstance(config, str):
        return load_config(config)
    return make_config(config)


def draw_plants(config: Any = "wide", n: int = 20, seed: int = TEST_PLANT_SEED) -> list[PlantParams]:
    """``n`` plants from the randomization ranges of ``config`` (preset, path, EnvConfig)."""
    cfg = _resolve(config)
    rng = np.random.default_rng(seed)
    return [sample_plant(cfg, rng) for _ in range(n)]


@dataclass(frozen=True)
class SuiteRow:
    """One reference of the suite: means over the plants [N] (and the spread of the rms)."""

    table: str
    label: str
    d1_peak: float
    d1_rms: float
    pol_peak: float
    pol_rms: float
    pol_rms_std: float
    d1_rms_std: float

    @property
    def rms_change(self) -> float:
        """Relative change of the mean rms error, policy vs Design 1 (-0.25 = 25% lower)."""
        return self.pol_rms / self.d1_rms - 1.0


@dataclass(frozen=True)
class SuiteResult:
    """The suite table plus how it was made."""

    rows: tuple[SuiteRow, ...]
    n_plants: int
    plant_seed: int
    noise_seed0: int
    duration: float
    t_start: float
    config: str
    raw: dict[str, np.ndarray]  # "design1", "policy": (n_refs, n_plants, 2) (peak, rms) [N]

    @property
    def mean_rms(self) -> tuple[float, float]:
        """Mean over rows of the mean rms error [N]: (Design 1, policy)."""
        return (float(np.mean([r.d1_rms for r in self.rows])), float(np.mean([r.pol_rms for r in self.rows])))

    @property
    def rms_reduction(self) -> float:
        """1 - mean rms(policy) / mean rms(Design 1) (0.25 = 25 % less rms error)."""
        d1, pol = self.mean_rms
        return 1.0 - pol / d1

    @property
    def peak_not_worse(self) -> bool:
        """True if no row's mean peak error is worse than Design 1's."""
        return all(r.pol_peak <= r.d1_peak for r in self.rows)

    def to_markdown(self) -> str:
        """Render the table in markdown (N, means over plants; +- one standard deviation of the rms)."""
        lines = [
            "| table | reference | D1 peak | policy peak | D1 rms | policy rms | rms change |",
            "|---|---|---:|---:|---:|---:|---:|",
        ]
        for r in self.rows:
            lines.append(
                f"| {r.table} | {r.label} | {r.d1_peak:.2f} | {r.pol_peak:.2f} | "
                f"{r.d1_rms:.2f} +- {r.d1_rms_std:.2f} | {r.pol_rms:.2f} +- {r.pol_rms_std:.2f} | "
                f"{100 * r.rms_change:+.1f}% |"
            )
        d1, pol = self.mean_rms
        sines = [r for r in self.rows if r.label.startswith("sine")]
        s_d1 = float(np.mean([r.d1_rms for r in sines])) if sines else float("nan")
        s_pol = float(np.mean([r.pol_rms for r in sines])) if sines else float("nan")
        lines.append(f"| all | mean of the rows | {np.mean([r.d1_peak for r in self.rows]):.2f} | "
                     f"{np.mean([r.pol_peak for r in self.rows]):.2f} | {d1:.2f} | {pol:.2f} | "
                     f"{100 * (pol / d1 - 1):+.1f}% |")
        if sines:
            lines.append(f"| sines | mean of the sine rows | {np.mean([r.d1_peak for r in sines]):.2f} | "
                         f"{np.mean([r.pol_peak for r in sines]):.2f} | {s_d1:.2f} | {s_pol:.2f} | "
                         f"{100 * (s_pol / s_d1 - 1):+.1f}% |")
        lines.append("")
        lines.append(f"{self.n_plants} plants from `{self.config}` drawn with seed {self.plant_seed}, noise "
                     f"seeds {self.noise_seed0}+i, {self.duration:g} s runs, errors over t >= {self.t_start:g} s "
                     f"(measured force, 100 us samples). Mean rms reduction: {100 * self.rms_reduction:.1f}%; "
                     f"no row's peak worse than Design 1: {self.peak_not_worse}.")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON)."""
        return {
            "rows": [dataclasses.asdict(r) for r in self.rows], "n_plants": self.n_plants,
            "plant_seed": self.plant_seed, "noise_seed0": self.noise_seed0, "duration": self.duration,
            "t_start": self.t_start, "config": self.config, "mean_rms": self.mean_rms,
            "rms_reduction": self.rms_reduction, "peak_not_worse": self.peak_not_worse,
        }


def suite_table(policy: _Policy, n_plants: int = 20, config: Any = "wide",
                plant_seed: int = TEST_PLANT_SEED, noise_seed0: int = TEST_NOISE_SEED0,
                duration: float = 3.0, t_start: float = 1.0,
                suite: Sequence[tuple[str, str, Reference]] = PAPER_SUITE) -> SuiteResult:
    """Tabulate the paper suite for ``policy`` beside its base controller (Design 1) alone.

    Every (reference, plant) pair runs both ways on the same plant, reference and noise.
    ``config`` names the randomization preset the plants are drawn from; the base
    controller's nominal model is that config's fixed plant, for Design 1 alone and under the
    policy alike (as in the residual env).
    """
    if n_plants < 1:
        raise ConfigError(f"n_plants={n_plants}: must be >= 1")
    cfg = _resolve(config)
    plants = draw_plants(cfg, n_plants, plant_seed)
    P, R, S = [], [], []
    for _, _, ref in suite:
        for i, pl in enumerate(plants):
            P.append(pl)
            R.append(ref)
            S.append(noise_seed0 + i)
    base = policy.env_kwargs.get("base", "design1")
    m_d1 = metrics_from_logs(design1_logs(P, R, S, duration, base, cfg.plant), t_start)
    m_pol = metrics_from_logs(policy_logs(policy, P, R, S, duration, nominal=cfg.plant), t_start)
    shape = (len(suite), n_plants, 2)
    m_d1, m_pol = m_d1.reshape(shape), m_pol.reshape(shape)
    rows = tuple(
        SuiteRow(table=t, label=lab, d1_peak=float(m_d1[j, :, 0].mean()), d1_rms=float(m_d1[j, :, 1].mean()),
                 pol_peak=float(m_pol[j, :, 0].mean()), pol_rms=float(m_pol[j, :, 1].mean()),
                 pol_rms_std=float(m_pol[j, :, 1].std()), d1_rms_std=float(m_d1[j, :, 1].std()))
        for j, (t, lab, _) in enumerate(suite)
    )
    name = config if isinstance(config, str) else "custom config"
    return SuiteResult(rows, n_plants, plant_seed, noise_seed0, duration, t_start, str(name),
                       {"design1": m_d1, "policy": m_pol})
