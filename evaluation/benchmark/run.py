"""The benchmark's batch runner: every (controller, scenario, plant) row, statistics on the fly.

Classical controllers (:func:`run_classical`): every row runs in parallel over cores inside
one jitted loop, :func:`pneumatic_env.closed_loop.step_row` (the same code as the envs and
:func:`pneumatic_env.rollout.simulate`), in chunks of 0.1 s, folding the error statistics into an
accumulator as it goes, so memory does not grow with the number of rows; full traces are
kept only for plant 0 of the figure scenarios.  Row i of plant j reads plant j's sensor-noise
stream ``numpy.random.default_rng(seeds[j])`` exactly as :func:`pneumatic_env.rollout.simulate`
draws it, so ``simulate(plant_j, reference, controller, duration, seeds[j])`` reproduces a
row's trace.

The controllers come from the one factory, :func:`pneumatic_env.controllers.factory.make_controllers`.
A learned policy (:func:`run_policy`) runs through :func:`agents.evaluate.policy_logs` (the
residual env's own arrays and loop) a few rows at a time; :func:`policy_rows` is that loop,
shared with the Ray engine (:mod:`evaluation.benchmark.distributed`).

Both reduce a log by the same rule (:func:`accumulate`): peak = max |F - F_d| and rms over
the samples t_k >= ``t_start``, and the fraction of those samples at the spool limit.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from agents.evaluate import policy_logs
from agents.policy import load_policy
from evaluation.benchmark.suite import DEFAULT_DURATION, DEFAULT_WINDOW_START, POLICY_ID
from evaluation.scenarios import Scenario
from pneumatic_env import closed_loop as CL
from pneumatic_env.config import EnvConfig, follow_indices
from pneumatic_env.controllers.factory import make_controllers
from pneumatic_env.exceptions import ConfigError, DivergenceError, PolicyLoadError
from pneumatic_env.params import PlantParams
from pneumatic_env.residual import agent_period_of
from pneumatic_env.resources import resolve_policy_path
from pneumatic_env.stability import check_log, plant_summary, rows_finite

__all__ = ["SuiteResult", "make_controllers", "run_classical", "run_policy", "policy_rows", "load_policy_arg"]

#: Control periods per jitted chunk (0.1 s at 100 us): the progress bar's grain.
_CHUNK = 1000
#: Observation entries of a rollout's loop configuration (written by the loop, never read).
_N_OBS = 16
#: Rows per call of the policy evaluator (bounds the memory of its full logs).
POLICY_CHUNK = 16


# ---- the batch rollout with on-the-fly statistics: the one batch loop, closed_loop.step_rows
#: acc row of :func:`accumulate`: [peak |e| (N), sum e^2 (N^2), samples, samples at the spool limit]
N_ACC = CL.N_ACC
#: the one rule that reduces a log to the benchmark's statistics (closed_loop's, also folded in
#: on the fly by closed_loop.step_rows)
accumulate = CL.accumulate
#: the jitted loop :func:`run_classical` runs (its numba dispatcher: compile and cache statistics)
BATCH_LOOP = CL.step_rows


def advance_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NZ: np.ndarray, PIDX: np.ndarray,
                 PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, OBS: np.ndarray, k0: int, m: int,
                 k_start: int, ACC: np.ndarray, LOG: np.ndarray, LOGROW: np.ndarray) -> None:
    """Advance every row by ``m`` control periods (samples k0+1 .. k0+m), statistics folded into
    ``ACC``; rows share plant PIDX[i]'s noise block ``NZ[PIDX[i]]`` (read from its row 0); row i
    is logged into ``LOG[LOGROW[i], k0:k0 + m]`` unless LOGROW[i] is -1.
    """
    CFG[:, CL.G_N] = m
    CFG[:, CL.G_K0] = 0
    A = np.zeros((S.shape[0], 1))
    CL.step_rows(S, P, R, NZ, PIDX, A, PN, C, CS, CFG, OBS, CL.NO_F, LOG, LOGROW, k0, ACC, k_start,
                 CL.NO_B, CL.NO_F, CL.NO_F, CL.NO_I, CL.NO_F, CL.NO_B, CL.NO_B, CL.NO_INFO, CL.NO_OBS)


def _check_finite(S: np.ndarray, k0: int, m: int, dt: float, ids: Sequence[str], scenarios: Sequence[Any],
                  plants: Sequence[PlantParams], si: np.ndarray, pi: np.ndarray, ci: np.ndarray) -> None:
    """Raise DivergenceError naming the first row (controller, scenario, plant) whose state is not finite."""
    ok = np.empty(S.shape[0], dtype=np.bool_)
    if rows_finite(S, ok):
        i = int(np.argmin(ok))
        raise DivergenceError(f"benchmark: {ids[ci[i]]} on scenario {scenarios[si[i]].id}, plant {pi[i]} "
                              f"({plant_summary(plants[pi[i]])}): the state became non-finite between "
                              f"t = {k0 * dt:.6g} and {(k0 + m) * dt:.6g} s (the integrator diverged)")


def _cfg_row(kind: int) -> np.ndarray:
    # the loop configuration of a rollout (pneumatic_env.rollout's): the observation is not read here
    return CL.loop_config(EnvConfig(), kind, base_obs=False)


@dataclass
class SuiteResult:
    """Per-plant statistics of a run: arrays indexed [controller, scenario, plant].

    ``peak`` and ``rms`` [N] of F - F_d over the window; ``saturation`` [-] the fraction of the
    window's samples with the spool command at +-u_max; ``traces[(scenario id, controller
    id)]`` the full log of plant 0 (columns ``closed_loop.LOG_COLUMNS``, SI units).
    """

    controllers: list[str]
    scenarios: list[Scenario]
    peak: np.ndarray
    rms: np.ndarray
    saturation: np.ndarray
    traces: dict[tuple[str, str], np.ndarray]

    def merge(self, other: SuiteResult) -> SuiteResult:
        """Append ``other``'s controllers (same scenarios and plants)."""
        if [s.id for s in other.scenarios] != [s.id for s in self.scenarios]:
            raise ValueError("merge: different scenarios")
        return SuiteResult(
            self.controllers + other.controllers, self.scenarios,
            np.concatenate([self.peak, other.peak]), np.concatenate([self.rms, other.rms]),
            np.concatenate([self.saturation, other.saturation]), {**self.traces, **other.traces},
        )


def finish_stats(acc: np.ndarray, shape: tuple[int, int, int]) -> tuple[np.ndarray, ...]:
    n = acc[:, 2]
    if np.any(n == 0):
        raise ConfigError("the metric window holds no samples: window_start must be < duration")
    peak = acc[:, 0].reshape(shape)
    rms = np.sqrt(acc[:, 1] / n).reshape(shape)
    sat = (acc[:, 3] / n).reshape(shape)
    return peak, rms, sat


def bar_label(ids: Sequence[str], width: int = 40) -> str:
    """``design1+design2``, or ``N controllers`` when the joined ids would not fit ``width`` characters."""
    joined = "+".join(ids)
    return joined if len(joined) <= width else f"{len(ids)} controllers"


def progress_bar(total: float, desc: str, enabled: bool, unit: str, scale: float | None = None) -> Any:
    """A tqdm bar; with ``scale``, integer counts shown as ``count * scale`` (e.g. periods -> s)."""
    kw: dict[str, Any] = {}
    if scale is not None:
        kw = {"unit_scale": scale,
              "bar_format": "{l_bar}{bar}| {n:.1f}/{total:.1f} " + unit + " [{elapsed}<{remaining}{postfix}]"}
    return tqdm(total=total, desc=desc, unit=unit, disable=not enabled, leave=False,
                file=sys.stderr, dynamic_ncols=True, **kw)


def window_steps(duration: float, t_start: float, dt: float) -> tuple[int, int]:
    n = int(round(duration / dt))
    k_start = int(round(t_start / dt))
    if abs(n * dt - duration) > 1e-9 * max(1.0, duration) or abs(k_start * dt - t_start) > 1e-9 * max(1.0, t_start):
        raise ConfigError(f"duration {duration} s and window start {t_start} s must be multiples of the "
                          f"control period {dt} s")
    if not 0 <= k_start < n:
        raise ConfigError(f"window start {t_start} s must lie in [0, duration={duration}) s")
    return n, k_start


def run_classical(controllers: dict[str, Any], scenarios: Sequence[Scenario], plants: Sequence[PlantParams],
                  seeds: Sequence[int], duration: float = DEFAULT_DURATION,
                  t_start: float = DEFAULT_WINDOW_START, trace_scenarios: Sequence[str] = (),
                  progress: bool = False, follow: Sequence[str] = ()) -> SuiteResult:
    """Run every (controller, scenario, plant) row in parallel; plant i uses noise seed ``seeds[i]``.

    ``follow``: plant fields every controller's nominal model takes from the row's plant (the
    preset's ``env.nominal_follows``; empty: the controllers' models are fixed).

    ``controllers``: id -> object with ``kind`` and ``arrays()`` (Design1, Design2,
    ZeroController).  Memory is O(rows), not O(rows x duration): traces are kept for plant 0 of
    ``trace_scenarios`` only.
    """
    ids = list(controllers)
    nc, ns, npl = len(ids), len(scenarios), len(plants)
    if len(seeds) != npl:
        raise ValueError("one noise seed per plant")
    dt = plants[0].control_period
    n, k_start = window_steps(duration, t_start, dt)
    # plant of row (scenario, plant): the scenario's overrides on top of plant i
    parr = np.stack([np.stack([s.plant_for(p).to_array() for p in plants]) for s in scenarios])
    rarr = np.stack([s.reference().to_array() for s in scenarios])
    ctrl = [controllers[c].arrays() for c in ids]
    rows = nc * ns * npl
    # row = (scenario, plant, controller) with the controller fastest, so that the threads'
    # static shares of prange mix the (differently costly) controllers evenly
    si, pi, ci = (a.ravel() for a in np.meshgrid(np.arange(ns), np.arange(npl), np.arange(nc), indexing="ij"))
    P = parr[si, pi].copy()
    R = rarr[si].copy()
    PN = np.stack([ctrl[c][0] for c in ci])
    C = np.stack([ctrl[c][1] for c in ci])
    if follow:
        fi = follow_indices(tuple(follow))
        PN[:, fi] = P[:, fi]
    CFG = np.stack([_cfg_row(int(controllers[ids[c]].kind)) for c in range(nc)])[ci].copy()
    PIDX = pi.astype(np.int64)
    S = np.zeros((rows, CL.N_ROW))
    CS = np.zeros((rows, CL.N_CSTATE))
    ACC = np.zeros((rows, N_ACC))
    want = [s.id for s in scenarios if s.id in set(trace_scenarios)]
    LOGROW = np.full(rows, -1, dtype=np.int64)
    keys: list[tuple[str, str]] = []
    for c in range(nc):
        for s_id in want:
            s = [x.id for x in scenarios].index(s_id)
            LOGROW[s * npl * nc + c] = len(keys)  # plant 0
            keys.append((s_id, ids[c]))
    LOG = np.zeros((len(keys), n, CL.N_LOG))
    rngs = [np.random.default_rng(int(sd)) for sd in seeds]
    nz0 = np.stack([g.standard_normal((1, 3))[0] for g in rngs])
    OBS = np.zeros((rows, _N_OBS), dtype=np.float32)  # written by the loop, not read
    # the one batch reset (closed_loop.reset_rows): row i's first sample from its plant's stream
    CL.reset_rows(S, P, R, np.ascontiguousarray(nz0[PIDX][:, None, :]), CS, CFG, OBS, np.zeros(rows),
                  np.zeros(rows, dtype=np.int64), np.arange(rows, dtype=np.int64), CL.NO_INFO)
    bar = progress_bar(n, f"{bar_label(ids)}: {rows} rollouts in parallel", progress, "s simulated", dt)
    k0 = 0
    with bar:
        if progress:  # compile on a copy of one period first, so the bar's ETA excludes the JIT
            bar.set_postfix_str("compiling (first run only)", refresh=True)
            advance_rows(S.copy(), P, R, np.zeros((npl, 1, 3)), PIDX, PN, C, CS.copy(), CFG, OBS, 0, 1, k_start,
                         ACC.copy(), LOG[:, :1].copy(), LOGROW)
            bar.set_postfix_str("")
            bar.reset(total=n)
        while k0 < n:
            m = min(_CHUNK, n - k0)
            nz = np.stack([g.standard_normal((m, 3)) for g in rngs])
            advance_rows(S, P, R, nz, PIDX, PN, C, CS, CFG, OBS, k0, m, k_start, ACC, LOG, LOGROW)
            _check_finite(S, k0, m, dt, ids, scenarios, plants, si, pi, ci)
            k0 += m
            bar.update(m)
    peak, rms, sat = (a.transpose(2, 0, 1) for a in finish_stats(ACC, (ns, npl, nc)))
    return SuiteResult(ids, list(scenarios), peak, rms, sat, {k: LOG[j] for j, k in enumerate(keys)})


def load_policy_arg(path: str | Path) -> Any:
    """Load the policy of ``--policy PATH`` with ``agents.policy.load_policy``; every failure is a
    PolicyLoadError naming the argument.

    ``path`` is a policy folder or the name of a shipped policy (``residual_anticipate``).
    """
    p = resolve_policy_path(path)
    if not p.exists():
        raise PolicyLoadError(f"--policy {str(path)!r}: no such file or directory")
    try:
        if p.is_file():
            with p.open("rb") as fh:
                fh.read(1)
    except OSError as exc:
        raise PolicyLoadError(f"--policy {str(path)!r}: cannot be read: {exc}") from exc
    try:
        return load_policy(p)
    except PolicyLoadError:
        raise
    except Exception as exc:  # a loader bug or an unexpected file: report it as a load error
        raise PolicyLoadError(f"--policy {str(path)!r}: {type(exc).__name__}: {exc}") from exc


def policy_rows(policy: Any, jobs: Sequence[tuple[int, int]], scenarios: Sequence[Scenario],
                plants: Sequence[PlantParams], seeds: Sequence[int], duration: float, t_start: float,
                chunk_rows: int, acc: np.ndarray, traces: dict[tuple[str, str], np.ndarray],
                trace_scenarios: Sequence[str] = (), done: Callable[[int], Any] | None = None,
                follow: Sequence[str] = ()) -> None:
    """Run the policy on ``jobs`` = [(scenario index, plant index)], ``chunk_rows`` at a time.

    Row j of ``jobs`` is folded into ``acc[j]`` (:func:`accumulate`); the log of plant 0 of
    every scenario in ``trace_scenarios`` goes to ``traces[(scenario id, "policy")]``.  Each
    row runs on the scenario's overrides on top of its plant, with the plant's noise seed.
    ``done(rows)`` is called after every chunk (a progress bar).  The local engine runs every
    row through here in one call, the Ray engine each task's share; a chunk of rows is one
    call of :func:`agents.evaluate.policy_logs`, so equal chunks give equal floats.
    """
    dt = plants[0].control_period
    n, k_start = window_steps(duration, t_start, dt)
    want = set(trace_scenarios)
    for j0 in range(0, len(jobs), chunk_rows):
        part = jobs[j0:j0 + chunk_rows]
        logs = np.asarray(policy_logs(policy, [scenarios[s].plant_for(plants[p]) for s, p in part],
                                      [scenarios[s].reference() for s, _ in part],
                                      [int(seeds[p]) for _, p in part], duration, follow=follow))
        if logs.shape != (len(part), n, CL.N_LOG):
            raise PolicyLoadError(f"policy_logs returned shape {logs.shape}, expected "
                                  f"{(len(part), n, CL.N_LOG)} (rows, 100 us periods, LOG_COLUMNS)")
        for k, ((s, p), log) in enumerate(zip(part, logs, strict=True)):
            check_log(log, plants[p], f"benchmark: policy on scenario {scenarios[s].id}, plant {p}")
            accumulate(np.ascontiguousarray(log), n, 0, k_start, plants[p].spool_max, acc[j0 + k])
            if p == 0 and scenarios[s].id in want:
                traces[(scenarios[s].id, POLICY_ID)] = log.copy()
        if done is not None:
            done(len(part))


def run_policy(policy: Any, scenarios: Sequence[Scenario], plants: Sequence[PlantParams],
               seeds: Sequence[int], duration: float = DEFAULT_DURATION,
               t_start: float = DEFAULT_WINDOW_START, trace_scenarios: Sequence[str] = (),
               progress: bool = False, chunk_rows: int = POLICY_CHUNK, follow: Sequence[str] = ()) -> SuiteResult:
    """Run the learned policy's rows through ``agents.evaluate.policy_logs`` (:func:`policy_rows`).

    ``follow``: as for :func:`run_classical` (the base controller's model takes these fields
    from each row's plant).

    Same plants and noise seeds as the classical rows, logs at the 100 us control period,
    reduced by the same rule, ``chunk_rows`` rollouts at a time (bounded memory).
    """
    ns, npl = len(scenarios), len(plants)
    dt = plants[0].control_period
    n, _ = window_steps(duration, t_start, dt)
    jobs = [(s, p) for s in range(ns) for p in range(npl)]  # row s * npl + p
    acc = np.zeros((ns * npl, N_ACC))
    traces: dict[tuple[str, str], np.ndarray] = {}
    bar = progress_bar(len(jobs) * n, f"policy: {len(jobs)} rollouts", progress, "s simulated", dt)
    with bar:
        if progress:  # one short rollout first, so the bar's ETA excludes the JIT warm-up
            bar.set_postfix_str("compiling (first run only)", refresh=True)
            period = agent_period_of(getattr(policy, "env_kwargs", {}))
            policy_logs(policy, [plants[0]], [scenarios[0].reference()], [int(seeds[0])], period)
            bar.set_postfix_str("")
            bar.reset(total=len(jobs) * n)
        policy_rows(policy, jobs, scenarios, plants, seeds, duration, t_start, chunk_rows, acc, traces,
                    trace_scenarios, lambda rows: bar.update(rows * n), follow)
    peak, rms, sat = finish_stats(acc, (1, ns, npl))
    return SuiteResult([POLICY_ID], list(scenarios), peak, rms, sat, traces)
