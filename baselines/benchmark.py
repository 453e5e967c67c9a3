"""The paper benchmark: Tables 3 and 4 and Figs. 5-9 of the paper, in simulation.

``pneumatic-force benchmark`` runs every scenario of the paper's suite with every requested
controller on the same plants and the same sensor noise, measures the peak and rms force
error over a stated window, and prints the tables side by side with the paper's numbers.
Into ``--out`` it writes ``results.json`` (schema in ``docs/benchmark.md``), ``results.csv``,
PNG figures in the style of the paper's Figs. 5-9 and ``report.md``, which links them and
computes the calibration verdicts (Design 2 within +-35 % of the paper, Design 1 within a
factor of 2, the frequency trends) from the numbers.

The suite (:data:`SCENARIOS`):

* Table 3: sine, 1.0 Hz, amplitude 75, 80, 85, 90, 95, 100 N;
* Table 4: sine, 90 N, frequency 0.5, 1.0, 1.5, 2.0, 2.5, 3.0 Hz (90 N at 1.0 Hz is the same
  experiment as Table 3's 90 N row, simulated once and reported in both tables, as the paper
  prints the same figures in both);
* Fig. 7's triangle and Fig. 8's tooth (sawtooth): the paper gives neither amplitude nor
  period; this benchmark uses 90 N (the amplitude of Table 4) and 1 Hz (Table 3's
  frequency), the same choice as :data:`agents.evaluate.PAPER_SUITE`.  The tooth drops by
  2 x 90 N once a period, which no valve follows: its peak error is that jump (about 180 N
  by definition) and its rms is dominated by the recoveries after the drops.

Beyond the paper, ``--scenarios robustness`` (``all`` = paper + robustness) runs the
robustness suite of :mod:`baselines.scenarios`: references and load cases (end stops,
external loads, springs, contacts, imposed motion) applied on top of each plant.

Metrics (docs/model.md sec. 12): with F from the *measured* pressures, peak = max |F - F_d| and
rms = sqrt(mean (F - F_d)^2) over the samples t_k = k dt with t_k >= ``window_start``
(default 1.0 s) up to the end of the run (default 3.0 s): a 2 s window holding a whole
number of periods of every paper reference (1 period at 0.5 Hz ... 6 at 3 Hz) after the
start-up transient.  The rule is :func:`baselines.rollout.force_metrics`'s.

Plants and noise: ``--plants N`` plants are drawn in order with
:func:`pneumatic_env.env.sample_plant` from ``numpy.random.default_rng(seed)`` out of the
preset's ``randomize`` block; the paper-rig preset has none, so every draw is its plant and
the N rows differ only in their sensor noise (plant 0 is always the preset's plant for
it).  Plant i's sensor noise is ``numpy.random.default_rng(seed + i)`` (:func:`noise_seeds`,
the convention of :mod:`agents.evaluate`), drawn exactly as :func:`baselines.rollout.simulate`
draws it, and is shared by every scenario and every controller:
``simulate(plant_i, reference, controller, duration, seed + i)`` reproduces a row's trace, so
the default run's plant 0 is ``simulate(..., seed=0)``.  Runs whose seeds differ by less than
N share noise streams: space the seeds by N or more to pool runs.  The controllers' nominal model is the preset's plant (what the
engineer believes the rig to be), also for the randomized draws.

Rollouts: every (controller, scenario, plant) row runs in parallel over cores inside one
jitted loop (:func:`pneumatic_env.closed_loop.step_row`, the same code as the envs) in
chunks of 0.1 s, accumulating the error statistics on the fly, so memory does not grow with
the number of rows; full traces are kept only for plant 0 of the figure scenarios.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import importlib.metadata
import json
import math
import platform
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit, prange

from pneumatic_env import closed_loop as CL
from pneumatic_env.config import EnvConfig, load_config, preset_path
from pneumatic_env.exceptions import ConfigError, DivergenceError, PolicyLoadError
from pneumatic_env.kernel import P_UMAX
from pneumatic_env.params import PlantParams
from pneumatic_env.seeds import seed_role
from pneumatic_env.stability import check_log

from .scenarios import (
    ALL_SCENARIOS,
    PAPER_SCENARIOS,
    PAPER_TABLE3,
    PAPER_TABLE4,
    ROBUSTNESS_SCENARIOS,
    PaperRow,
    Scenario,
)

__all__ = [
    "PAPER_TABLE3",
    "PAPER_TABLE4",
    "PaperRow",
    "Scenario",
    "SCENARIOS",
    "SCENARIO_GROUPS",
    "CONTROLLER_IDS",
    "DEFAULT_DURATION",
    "DEFAULT_WINDOW_START",
    "RESULTS_SCHEMA_VERSION",
    "BenchmarkPlan",
    "SuiteResult",
    "Check",
    "paper_figures",
    "resolve_scenarios",
    "draw_plants",
    "noise_seeds",
    "make_controllers",
    "run_classical",
    "run_policy",
    "build_rows",
    "calibration_checks",
    "check_results_schema",
    "prepare",
    "run",
    "add_arguments",
    "main",
]

#: Simulated time per scenario [s] and the start of the metric window [s].
DEFAULT_DURATION = 3.0
DEFAULT_WINDOW_START = 1.0
#: Version of the results.json layout (docs/benchmark.md).
RESULTS_SCHEMA_VERSION = 1
#: Control periods per jitted chunk (0.1 s at 100 us): the progress bar's grain.
_CHUNK = 1000
#: Rows per call of the policy evaluator (bounds the memory of its full logs).
_POLICY_CHUNK = 16


# ---- the suite (baselines.scenarios) ---------------------------------------------------
#: Every scenario of the paper suite, in report order.
SCENARIOS: tuple[Scenario, ...] = PAPER_SCENARIOS
_BY_ID = {s.id: s for s in ALL_SCENARIOS}
#: Named groups accepted by ``--scenarios`` besides the scenario ids.
SCENARIO_GROUPS: dict[str, tuple[str, ...]] = {
    "paper": tuple(s.id for s in SCENARIOS),
    "table3": tuple(s.id for s in SCENARIOS if "3" in s.tables),
    "table4": tuple(s.id for s in SCENARIOS if "4" in s.tables),
    "figures": tuple(s.id for s in SCENARIOS if s.figure),
    "robustness": tuple(s.id for s in ROBUSTNESS_SCENARIOS),
    "all": tuple(s.id for s in ALL_SCENARIOS),
}
#: Controller ids of ``--controllers``; "none" is the sanity row (valve held centred).
#: A learned policy enters with ``--policy PATH`` under the id "policy".
CONTROLLER_IDS: tuple[str, ...] = ("design1", "design2", "none", "design1_tuned")
_POLICY_ID = "policy"


def paper_figures() -> dict[str, Scenario]:
    """Figure number ("5".."8") -> its scenario."""
    return {s.figure: s for s in SCENARIOS if s.figure}


def _split_list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def resolve_scenarios(spec: str | Sequence[str]) -> list[Scenario]:
    """Scenarios from a comma list of ids and group names, in suite order, no duplicates."""
    names = _split_list(spec) if isinstance(spec, str) else list(spec)
    if not names:
        raise ConfigError("--scenarios: empty list")
    want: set[str] = set()
    for name in names:
        if name in SCENARIO_GROUPS:
            want.update(SCENARIO_GROUPS[name])
        elif name in _BY_ID:
            want.add(name)
        else:
            raise ConfigError(
                f"--scenarios: unknown scenario {name!r}; groups {sorted(SCENARIO_GROUPS)}, "
                f"ids {[s.id for s in ALL_SCENARIOS]}"
            )
    return [s for s in ALL_SCENARIOS if s.id in want]


def _resolve_controllers(spec: str | Sequence[str]) -> list[str]:
    names = _split_list(spec) if isinstance(spec, str) else list(spec)
    out: list[str] = []
    for name in names:
        if name == _POLICY_ID:
            raise ConfigError("--controllers: a learned policy is given with --policy PATH, not by id")
        if name not in CONTROLLER_IDS:
            raise ConfigError(f"--controllers: unknown controller {name!r}; choose from {list(CONTROLLER_IDS)}")
        if name not in out:
            out.append(name)
    return out


# ---- plants, noise, controllers ----------------------------------------------------------
def draw_plants(cfg: EnvConfig, n: int, seed: int) -> list[PlantParams]:
    """Draw ``n`` plants in order with :func:`~pneumatic_env.env.sample_plant`.

    The generator is ``numpy.random.default_rng(seed)``; the first k draws do not depend on
    ``n``.  Without a ``randomize`` block every plant is ``cfg.plant``.
    """
    from pneumatic_env.env import sample_plant

    rng = np.random.default_rng(seed)
    plants = [sample_plant(cfg, rng) for _ in range(n)]
    dts = {p.control_period for p in plants}
    if len(dts) != 1:
        raise ConfigError(f"the plants must share one control period, got {sorted(dts)} s")
    return plants


def noise_seeds(seed: int, n: int) -> list[int]:
    """Sensor-noise seed of plant i: ``seed + i`` (``numpy.random.default_rng`` of it)."""
    return [seed + i for i in range(n)]


def make_controllers(ids: Sequence[str], nominal: Any, preset: str | None = None) -> dict[str, Any]:
    """Build the controllers by id on the nominal model ``nominal``.

    ``nominal``: a :class:`baselines.nominal.NominalModel` (or a PlantParams, taken with Table
    2's alpha_n, beta_n).  ``design1``/``design2`` have the paper's gains, ``design1_tuned``
    the gains tuned for ``preset`` (``configs/tuned/design1_<preset>.yaml``).
    """
    from .nominal import nominal_from_config
    from .rollout import ZeroController
    from .tuning import tuned_design1

    if isinstance(nominal, PlantParams):
        nominal = nominal_from_config(EnvConfig(plant=nominal))
    make = {"design1": nominal.design1, "design2": nominal.design2, "none": ZeroController,
            "design1_tuned": lambda: tuned_design1(preset or "", nominal)}
    return {i: make[i]() for i in ids}


# ---- jitted batch rollout with on-the-fly statistics --------------------------------------
# acc row: [peak |e| (N), sum e^2 (N^2), samples, samples at the spool limit]
_ACC = 4


@njit(cache=True, error_model="numpy")
def _accumulate(buf: np.ndarray, m: int, k0: int, k_start: int, umax: float, acc: np.ndarray) -> None:
    """Fold ``m`` logged control periods (samples k0+1 .. k0+m) into ``acc`` for k >= k_start."""
    lim = umax * (1.0 - 1e-9)
    for j in range(m):
        if k0 + j + 1 < k_start:
            continue
        e = buf[j, 1] - buf[j, 2]
        ae = abs(e)
        if ae > acc[0] or not math.isfinite(ae):
            acc[0] = ae
        acc[1] += e * e
        acc[2] += 1.0
        if abs(buf[j, 3]) >= lim:
            acc[3] += 1.0


@njit(cache=True, parallel=True, error_model="numpy")
def _reset_rows(S: np.ndarray, P: np.ndarray, R: np.ndarray, NZ0: np.ndarray, PIDX: np.ndarray,
                CS: np.ndarray) -> None:
    for i in prange(S.shape[0]):
        CL.reset_row(S[i], P[i], R[i], NZ0[PIDX[i]], CS[i])


@njit(cache=True, parallel=True, error_model="numpy")
def _advance(S: np.ndarray, P: np.ndarray, R: np.ndarray, NZ: np.ndarray, PIDX: np.ndarray,
             PN: np.ndarray, C: np.ndarray, CS: np.ndarray, CFG: np.ndarray, k0: int, m: int,
             k_start: int, ACC: np.ndarray, LOG: np.ndarray, LOGROW: np.ndarray) -> None:
    """Advance every row by ``m`` control periods; rows share plant PIDX[i]'s noise block."""
    for i in prange(S.shape[0]):
        buf = np.empty((m, CL.N_LOG))
        obs = np.empty(16, dtype=np.float32)
        CFG[i, CL.G_N] = m
        CFG[i, CL.G_K0] = 0
        CL.step_row(S[i], P[i], R[i], NZ[PIDX[i]], 0.0, PN[i], C[i], CS[i], CFG[i], obs, buf)
        _accumulate(buf, m, k0, k_start, P[i, P_UMAX], ACC[i])
        li = LOGROW[i]
        if li >= 0:
            LOG[li, k0:k0 + m, :] = buf


def _check_finite(S: np.ndarray, k0: int, m: int, dt: float, ids: Sequence[str], scenarios: Sequence[Any],
                  plants: Sequence[PlantParams], si: np.ndarray, pi: np.ndarray, ci: np.ndarray) -> None:
    """Raise DivergenceError naming the first row (controller, scenario, plant) whose state is not finite."""
    from pneumatic_env.stability import plant_summary, rows_finite

    ok = np.empty(S.shape[0], dtype=np.bool_)
    if rows_finite(S, ok):
        i = int(np.argmin(ok))
        raise DivergenceError(f"benchmark: {ids[ci[i]]} on scenario {scenarios[si[i]].id}, plant {pi[i]} "
                              f"({plant_summary(plants[pi[i]])}): the state became non-finite between "
                              f"t = {k0 * dt:.6g} and {(k0 + m) * dt:.6g} s (the integrator diverged)")


def _cfg_row(kind: int) -> np.ndarray:
    # observation scales as in baselines.rollout (the observation is not used here)
    cfg = np.zeros(CL.N_CFG)
    cfg[CL.G_KIND] = kind
    for k, v in ((CL.G_FS, 250.0), (CL.G_DS, 2000.0), (CL.G_IS, 10.0), (CL.G_PS, 6e5),
                 (CL.G_VS, 1.0), (CL.G_OBSCLIP, 10.0)):
        cfg[k] = v
    return cfg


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


def _finish(acc: np.ndarray, shape: tuple[int, int, int]) -> tuple[np.ndarray, ...]:
    n = acc[:, 2]
    if np.any(n == 0):
        raise ConfigError("the metric window holds no samples: window_start must be < duration")
    peak = acc[:, 0].reshape(shape)
    rms = np.sqrt(acc[:, 1] / n).reshape(shape)
    sat = (acc[:, 3] / n).reshape(shape)
    return peak, rms, sat


def _progress(total: float, desc: str, enabled: bool, unit: str, scale: float | None = None) -> Any:
    """A tqdm bar; with ``scale``, integer counts shown as ``count * scale`` (e.g. periods -> s)."""
    from tqdm.auto import tqdm

    kw: dict[str, Any] = {}
    if scale is not None:
        kw = {"unit_scale": scale,
              "bar_format": "{l_bar}{bar}| {n:.1f}/{total:.1f} " + unit + " [{elapsed}<{remaining}{postfix}]"}
    return tqdm(total=total, desc=desc, unit=unit, disable=not enabled, leave=False,
                file=sys.stderr, dynamic_ncols=True, **kw)


def _steps(duration: float, t_start: float, dt: float) -> tuple[int, int]:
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
                  progress: bool = False) -> SuiteResult:
    """Run every (controller, scenario, plant) row in parallel; plant i uses noise seed ``seeds[i]``.

    ``controllers``: id -> object with ``kind`` and ``arrays()`` (Design1, Design2,
    ZeroController).  Memory is O(rows), not O(rows x duration): traces are kept for plant 0 of
    ``trace_scenarios`` only.
    """
    ids = list(controllers)
    nc, ns, npl = len(ids), len(scenarios), len(plants)
    if len(seeds) != npl:
        raise ValueError("one noise seed per plant")
    dt = plants[0].control_period
    n, k_start = _steps(duration, t_start, dt)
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
    CFG = np.stack([_cfg_row(int(controllers[ids[c]].kind)) for c in range(nc)])[ci].copy()
    PIDX = pi.astype(np.int64)
    S = np.zeros((rows, CL.N_ROW))
    CS = np.zeros((rows, CL.N_CSTATE))
    ACC = np.zeros((rows, _ACC))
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
    _reset_rows(S, P, R, nz0, PIDX, CS)
    bar = _progress(n, f"{'+'.join(ids)}: {rows} rollouts in parallel", progress, "s simulated", dt)
    k0 = 0
    with bar:
        if progress:  # compile on a copy of one period first, so the bar's ETA excludes the JIT
            bar.set_postfix_str("compiling (first run only)", refresh=True)
            _advance(S.copy(), P, R, np.zeros((npl, 1, 3)), PIDX, PN, C, CS.copy(), CFG, 0, 1, k_start,
                     ACC.copy(), LOG[:, :1].copy(), LOGROW)
            bar.set_postfix_str("")
            bar.reset(total=n)
        while k0 < n:
            m = min(_CHUNK, n - k0)
            nz = np.stack([g.standard_normal((m, 3)) for g in rngs])
            _advance(S, P, R, nz, PIDX, PN, C, CS, CFG, k0, m, k_start, ACC, LOG, LOGROW)
            _check_finite(S, k0, m, dt, ids, scenarios, plants, si, pi, ci)
            k0 += m
            bar.update(m)
    peak, rms, sat = (a.transpose(2, 0, 1) for a in _finish(ACC, (ns, npl, nc)))
    return SuiteResult(ids, list(scenarios), peak, rms, sat, {k: LOG[j] for j, k in enumerate(keys)})


def _load_policy(path: str | Path) -> Any:
    """Load a policy with ``agents.policy.load_policy``; every failure is a PolicyLoadError.

    ``path`` is a policy folder or the name of a shipped policy (``residual_ppo``).
    """
    from pneumatic_env.resources import resolve_policy_path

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
        from agents.evaluate import policy_logs  # noqa: F401  (needed by run_policy: check now)
        from agents.policy import load_policy
    except ImportError as exc:
        raise PolicyLoadError(
            f"--policy {str(path)!r}: cannot load learned policies, agents.policy is not available ({exc})"
        ) from exc
    try:
        return load_policy(p)
    except PolicyLoadError:
        raise
    except Exception as exc:  # a loader bug or an unexpected file: report it as a load error
        raise PolicyLoadError(f"--policy {str(path)!r}: {type(exc).__name__}: {exc}") from exc


def run_policy(policy: Any, scenarios: Sequence[Scenario], plants: Sequence[PlantParams],
               seeds: Sequence[int], duration: float = DEFAULT_DURATION,
               t_start: float = DEFAULT_WINDOW_START, trace_scenarios: Sequence[str] = (),
               progress: bool = False, chunk_rows: int = _POLICY_CHUNK) -> SuiteResult:
    """Run the learned policy's rows through ``agents.evaluate.policy_logs``.

    Same plants and noise seeds as the classical rows, logs at the 100 us control period,
    reduced by the same rule, ``chunk_rows`` rollouts at a time (bounded memory).
    """
    from agents.evaluate import policy_logs

    ns, npl = len(scenarios), len(plants)
    dt = plants[0].control_period
    n, k_start = _steps(duration, t_start, dt)
    jobs = [(s, p) for s in range(ns) for p in range(npl)]
    acc = np.zeros((ns * npl, _ACC))
    traces: dict[tuple[str, str], np.ndarray] = {}
    want = set(trace_scenarios)
    bar = _progress(len(jobs) * n, f"policy: {len(jobs)} rollouts", progress, "s simulated", dt)
    with bar:
        if progress:  # one short rollout first, so the bar's ETA excludes the JIT warm-up
            bar.set_postfix_str("compiling (first run only)", refresh=True)
            period = float(getattr(policy, "env_kwargs", {}).get("agent_period", 1e-3))
            policy_logs(policy, [plants[0]], [scenarios[0].reference()], [int(seeds[0])], period)
            bar.set_postfix_str("")
            bar.reset(total=len(jobs) * n)
        for j0 in range(0, len(jobs), chunk_rows):
            part = jobs[j0:j0 + chunk_rows]
            logs = np.asarray(policy_logs(policy, [scenarios[s].plant_for(plants[p]) for s, p in part],
                                          [scenarios[s].reference() for s, _ in part],
                                          [int(seeds[p]) for _, p in part], duration))
            if logs.shape != (len(part), n, CL.N_LOG):
                raise PolicyLoadError(f"policy_logs returned shape {logs.shape}, expected "
                                      f"{(len(part), n, CL.N_LOG)} (rows, 100 us periods, LOG_COLUMNS)")
            for (s, p), log in zip(part, logs, strict=True):
                check_log(log, plants[p], f"benchmark: policy on scenario {scenarios[s].id}, plant {p}")
                _accumulate(np.ascontiguousarray(log), n, 0, k_start, plants[p].spool_max, acc[s * npl + p])
                if p == 0 and scenarios[s].id in want:
                    traces[(scenarios[s].id, _POLICY_ID)] = log.copy()
            bar.update(len(part) * n)
    peak, rms, sat = _finish(acc, (1, ns, npl))
    return SuiteResult([_POLICY_ID], list(scenarios), peak, rms, sat, traces)


# ---- rows, calibration checks ------------------------------------------------------------
_ROW_STATS = ("peak_mean", "peak_std", "peak_worst", "rms_mean", "rms_std", "rms_worst")


def build_rows(res: SuiteResult) -> list[dict[str, Any]]:
    """One row per scenario x controller: statistics over plants [N] and the paper's figures.

    Standard deviations are over the plants (ddof = 0, so 0 for one plant); worst = max.
    """
    rows = []
    for si, sc in enumerate(res.scenarios):
        paper = sc.paper()
        for ci, cid in enumerate(res.controllers):
            pk, rm, sat = res.peak[ci, si], res.rms[ci, si], res.saturation[ci, si]
            pp = paper.get(cid) if paper else None
            row: dict[str, Any] = {
                "scenario": sc.id, "controller": cid, "kind": sc.kind,
                "amplitude_N": sc.amplitude, "frequency_Hz": sc.frequency,
                "tables": list(sc.tables), "figure": sc.figure, "suite": sc.suite, "n_plants": int(pk.size),
                "peak_mean": float(pk.mean()), "peak_std": float(pk.std()), "peak_worst": float(pk.max()),
                "rms_mean": float(rm.mean()), "rms_std": float(rm.std()), "rms_worst": float(rm.max()),
                "worst_plant_peak": int(np.argmax(pk)), "worst_plant_rms": int(np.argmax(rm)),
                "saturation_mean": float(sat.mean()),
                "paper_peak": pp[0] if pp else None, "paper_rms": pp[1] if pp else None,
                "peak_ratio": float(pk.mean() / pp[0]) if pp else None,
                "rms_ratio": float(rm.mean() / pp[1]) if pp else None,
                "per_plant": {"peak": [float(v) for v in pk], "rms": [float(v) for v in rm]},
            }
            rows.append(row)
    return rows


@dataclass(frozen=True)
class Check:
    """One calibration verdict, computed from the numbers.

    ``passed`` is None when the rows it needs are not in the run (not evaluated).
    """

    name: str
    passed: bool | None
    detail: str


#: Calibration bands on the paper's Table 3/4 rows (relative to the paper's figure).
D2_BAND = 0.35  # Design 2: |sim / paper - 1| <= 0.35
D1_FACTOR = 2.0  # Design 1: 1/2 <= sim / paper <= 2
#: Trend criteria over Table 4's frequencies (both peak and rms): Design 2 degrades when its
#: 3 Hz value is >= D2_RISE x its 0.5 Hz value and it rises in >= D2_STEPS of the 5 steps;
#: Design 1 is flat when max/min over the frequencies <= D1_FLAT.  The paper's own numbers
#: give 2.16 / 1.95 (5 of 5 steps) for Design 2 and 1.12 / 1.45 for Design 1.
D2_RISE = 1.5
D2_STEPS = 4
D1_FLAT = 1.5


def _series(rows: list[dict[str, Any]], controller: str, table: str, key: str, stat: str
            ) -> list[tuple[float, float]] | None:
    pts = sorted((r[key], r[stat]) for r in rows if r["controller"] == controller and table in r["tables"])
    want = PAPER_TABLE3 if table == "3" else PAPER_TABLE4
    return pts if len(pts) == len(want) else None


def calibration_checks(rows: list[dict[str, Any]]) -> list[Check]:
    """Band checks per Table 3/4 row and the frequency-trend checks, from ``rows``' means.

    Uses ``peak_mean``/``rms_mean`` against ``paper_peak``/``paper_rms``; also valid on rows
    made of the paper's own numbers (which pass every check).
    """
    checks: list[Check] = []
    seen: set[str] = set()
    for r in rows:
        if r["controller"] not in ("design1", "design2") or r.get("paper_peak") is None:
            continue
        if r["scenario"] + r["controller"] in seen:
            continue
        seen.add(r["scenario"] + r["controller"])
        for stat in ("peak", "rms"):
            sim, pap = r[f"{stat}_mean"], r[f"paper_{stat}"]
            ratio = sim / pap
            if r["controller"] == "design2":
                ok = abs(ratio - 1.0) <= D2_BAND
                band = f"within +-{D2_BAND:.0%}"
            else:
                ok = 1.0 / D1_FACTOR <= ratio <= D1_FACTOR
                band = f"within a factor {D1_FACTOR:g}"
            checks.append(Check(
                f"{r['controller']} {stat} {r['scenario']} {band} of the paper", bool(ok),
                f"sim {sim:.2f} N vs paper {pap:.2f} N (ratio {ratio:.2f})"))
    for stat in ("peak", "rms"):
        s2 = _series(rows, "design2", "4", "frequency_Hz", f"{stat}_mean")
        name = f"design2 {stat} degrades as the frequency rises (Table 4)"
        if s2 is None:
            checks.append(Check(name, None, "Table 4 rows of design2 not in this run"))
        else:
            v = [b for _, b in s2]
            rise = v[-1] / v[0]
            steps = sum(1 for a, b in zip(v, v[1:], strict=False) if b > a)
            ok = rise >= D2_RISE and steps >= D2_STEPS
            checks.append(Check(name, bool(ok), f"{v[-1]:.2f} N at {s2[-1][0]:g} Hz / {v[0]:.2f} N at "
                                f"{s2[0][0]:g} Hz = {rise:.2f} (needs >= {D2_RISE:g}); rises in {steps} of "
                                f"{len(v) - 1} steps (needs >= {D2_STEPS})"))
        s1 = _series(rows, "design1", "4", "frequency_Hz", f"{stat}_mean")
        name = f"design1 {stat} roughly flat over frequency (Table 4)"
        if s1 is None:
            checks.append(Check(name, None, "Table 4 rows of design1 not in this run"))
        else:
            v = [b for _, b in s1]
            spread = max(v) / min(v) if min(v) > 0 else math.inf
            checks.append(Check(name, bool(spread <= D1_FLAT), f"max/min over {len(v)} frequencies = "
                                f"{spread:.2f} (needs <= {D1_FLAT:g}); range {min(v):.2f}-{max(v):.2f} N"))
    return checks


# ---- results.json schema -----------------------------------------------------------------
_TOP_KEYS = {
    "schema": str, "schema_version": int, "command": list, "preset": str, "preset_path": str,
    "config": dict, "seed": int, "n_plants": int, "duration_s": float, "window_s": list,
    "control_period_s": float, "controllers": dict, "scenarios": list, "plants": list,
    "rows": list, "calibration": dict, "figures": list, "versions": dict,
}
_ROW_KEYS = {
    "scenario": str, "controller": str, "kind": str, "amplitude_N": float, "frequency_Hz": float,
    "tables": list, "n_plants": int, "peak_mean": float, "peak_std": float, "peak_worst": float,
    "rms_mean": float, "rms_std": float, "rms_worst": float, "worst_plant_peak": int,
    "worst_plant_rms": int, "saturation_mean": float, "per_plant": dict,
}
_ROW_OPTIONAL = ("figure", "paper_peak", "paper_rms", "peak_ratio", "rms_ratio")


def check_results_schema(data: Any) -> None:
    """Raise ``ValueError`` listing every way ``data`` departs from the documented schema."""
    errs: list[str] = []

    def typed(obj: dict, key: str, typ: type, where: str) -> None:
        if key not in obj:
            errs.append(f"{where}: missing {key!r}")
        elif typ is float:
            if isinstance(obj[key], bool) or not isinstance(obj[key], int | float):
                errs.append(f"{where}.{key}: expected a number")
        elif not isinstance(obj[key], typ) or isinstance(obj[key], bool) and typ is int:
            errs.append(f"{where}.{key}: expected {typ.__name__}")

    if not isinstance(data, dict):
        raise ValueError("results: expected a JSON object")
    for k, t in _TOP_KEYS.items():
        typed(data, k, t, "results")
    if data.get("schema_version") != RESULTS_SCHEMA_VERSION:
        errs.append(f"results.schema_version: expected {RESULTS_SCHEMA_VERSION}")
    for i, row in enumerate(data.get("rows") or []):
        if not isinstance(row, dict):
            errs.append(f"rows[{i}]: expected an object")
            continue
        for k, t in _ROW_KEYS.items():
            typed(row, k, t, f"rows[{i}]")
        for k in _ROW_OPTIONAL:
            if k not in row:
                errs.append(f"rows[{i}]: missing {k!r} (null when not applicable)")
            elif row[k] is not None and k != "figure" and not isinstance(row[k], int | float):
                errs.append(f"rows[{i}].{k}: expected a number or null")
        for s in _ROW_STATS:
            v = row.get(s)
            if isinstance(v, int | float) and not (math.isfinite(v) and v >= 0):
                errs.append(f"rows[{i}].{s}={v}: expected a finite value >= 0 N")
        pp = row.get("per_plant")
        if isinstance(pp, dict) and not all(len(pp.get(k, [])) == row.get("n_plants") for k in ("peak", "rms")):
            errs.append(f"rows[{i}].per_plant: needs 'peak' and 'rms' lists of n_plants values")
    if not data.get("rows"):
        errs.append("results.rows: empty")
    if errs:
        raise ValueError("results.json does not follow the schema:\n  " + "\n  ".join(errs))


# ---- plan, run, outputs --------------------------------------------------------------------
@dataclass
class BenchmarkPlan:
    """Everything validated before any simulation work."""

    preset: str
    preset_path: Path
    config: EnvConfig
    scenarios: list[Scenario]
    controller_ids: list[str]
    policy_path: Path | None
    policy: Any
    n_plants: int
    seed: int
    duration: float
    window_start: float
    out: Path
    figures: bool
    progress: bool
    command: list[str]
    nominal: Any = None  # baselines.nominal.NominalModel of the preset
    engine: str = "local"  # "ray": baselines.distributed (Ray tasks by plant chunks)
    address: str | None = None
    cpus_per_task: float = 1.0
    chunk_plants: int | None = None


#: the default output folder; when it already holds results a fresh ``out/benchmark_N`` is used
DEFAULT_OUT = "out/benchmark"
#: what the benchmark writes into its folder (``--overwrite`` replaces these, nothing else)
BENCHMARK_OUTPUTS = ("results.json", "results.csv", "report.md", "figures")


def _positive_int(name: str, v: Any, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
        raise ConfigError(f"{name}={v!r}: must be an integer >= {lo}")
    return int(v)


def prepare(args: argparse.Namespace) -> BenchmarkPlan:
    """Validate every argument (and load the policy) before any rollout; typed errors."""
    scenarios = resolve_scenarios(args.scenarios)
    if getattr(args, "controllers", None) is None:
        args.controllers = _default_controllers(args)
    ids = _resolve_controllers(args.controllers)
    n_plants = _positive_int("--plants", args.plants)
    seed = _positive_int("--seed", args.seed, lo=0)
    duration, t_start = float(args.duration), float(args.window_start)
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"--duration={args.duration}: must be > 0 s")
    if not (math.isfinite(t_start) and 0 <= t_start < duration):
        raise ConfigError(f"--window-start={args.window_start}: must lie in [0, duration={duration}) s")
    path = preset_path(args.preset)
    cfg = load_config(path)
    _steps(duration, t_start, cfg.plant.control_period)
    policy = _load_policy(args.policy) if args.policy else None
    from .nominal import nominal_model

    nominal = nominal_model(path)
    if "design1_tuned" in ids:
        from .tuning import tuned_design1

        tuned_design1(path, nominal)  # a missing or broken gains file fails here, before any work
    if not ids and policy is None:
        raise ConfigError("nothing to run: give --controllers and/or --policy")
    engine, address, cpus, chunk = _engine_args(args)
    # checked (writable, not holding another run's files) before any compute
    from pneumatic_env.outdir import prepare_output_dir

    out = prepare_output_dir(args.out, getattr(args, "overwrite", False), BENCHMARK_OUTPUTS,
                             auto_fresh=str(args.out) == DEFAULT_OUT, option="--output")
    args.out = str(out)
    return BenchmarkPlan(
        preset=str(args.preset), preset_path=path, config=cfg, scenarios=scenarios, controller_ids=ids,
        policy_path=Path(args.policy) if args.policy else None, policy=policy, n_plants=n_plants,
        seed=seed, duration=duration, window_start=t_start, out=out, figures=not args.no_figures,
        progress=not args.no_progress, command=_command(args), nominal=nominal, engine=engine,
        address=address, cpus_per_task=cpus, chunk_plants=chunk,
    )


def _default_controllers(args: argparse.Namespace) -> str:
    """``design1,design2``; with ``--policy`` also ``design1_tuned`` when the preset has tuned gains."""
    if getattr(args, "policy", None):
        from .tuning import tuned_path

        try:
            if tuned_path(preset_path(args.preset)).exists():
                return "design1,design1_tuned,design2"
        except ConfigError:
            pass  # an unknown preset is reported by prepare()
    return "design1,design2"


def _engine_args(args: argparse.Namespace) -> tuple[str, str | None, float, int | None]:
    from pneumatic_env.engines import check_engine

    engine = check_engine(getattr(args, "engine", "local"), getattr(args, "address", None))
    cpus = float(getattr(args, "cpus_per_task", 1.0))
    if not (math.isfinite(cpus) and cpus > 0):
        raise ConfigError(f"--cpus-per-task={cpus}: must be > 0")
    chunk = getattr(args, "chunk_plants", None)
    if chunk is not None:
        chunk = _positive_int("--chunk-plants", chunk)
    return engine, getattr(args, "address", None), cpus, chunk


def _command(args: argparse.Namespace) -> list[str]:
    """Return the canonical command line that reproduces this run."""
    cmd = ["pneumatic-force", "benchmark", "--preset", str(args.preset), "--plants", str(args.plants),
           "--seed", str(args.seed), "--controllers", str(args.controllers), "--scenarios", str(args.scenarios),
           "--duration", f"{float(args.duration):g}", "--window-start", f"{float(args.window_start):g}",
           "--output", str(args.out)]
    if args.policy:
        cmd += ["--policy", str(args.policy)]
    if args.no_figures:
        cmd.append("--no-figures")
    if getattr(args, "engine", "local") != "local":
        cmd += ["--engine", str(args.engine)]
    return cmd


def _versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {"python": platform.python_version()}
    for dist in ("pneumatic-force", "numpy", "numba", "scipy", "gymnasium", "matplotlib",
                 "stable-baselines3", "torch"):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    try:
        out["git_commit"] = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=Path(__file__).resolve().parent, capture_output=True,
            text=True, timeout=5, check=True).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        out["git_commit"] = None
    return out


def _jsonable(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _controller_info(cid: str, obj: Any, plan: BenchmarkPlan) -> dict[str, Any]:
    if cid == _POLICY_ID:
        # LoadedPolicy.meta: format, algorithm, provenance (its arrays stay out of the JSON)
        return {"class": type(obj).__name__, "path": str(plan.policy_path),
                "meta": _jsonable(getattr(obj, "meta", {})), "base_controller": _policy_base_info(obj, plan)}
    if cid == "none":
        return {"class": "ZeroController", "description": "sanity row: the valve stays centred (u = 0)"}
    params = {f.name: _jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.name != "nominal"}
    params["nominal"] = plan.nominal.to_json(plan.config.plant) if plan.nominal is not None else None
    if cid == "design1_tuned":
        from .tuning import load_tuned, tuned_path

        t = load_tuned(plan.preset_path)
        params["tuned_from"] = {"file": str(tuned_path(plan.preset_path)),
                                **{k: t.get(k) for k in ("command", "seed", "n_plants", "scenarios", "score",
                                                         "paper_gains_score")}}
    return {"class": type(obj).__name__, "params": params}


def _policy_base_info(policy: Any, plan: BenchmarkPlan) -> dict[str, Any]:
    """What the policy's base controller ran on: the preset's nominal model, and how the policy's
    training rig's nominal model differs from it (never used here).
    """
    from .nominal import base_on_nominal, nominal_from_config

    base = base_on_nominal(policy.env_kwargs.get("base", "design1"), plan.nominal)
    info: dict[str, Any] = {
        "class": type(base).__name__,
        "params": {f.name: _jsonable(getattr(base, f.name)) for f in dataclasses.fields(base) if f.name != "nominal"},
        "nominal": plan.nominal.to_json(),
    }
    try:
        block = policy.env_kwargs.get("config")
        train_cfg = block if isinstance(block, EnvConfig) else load_config_block(block)
        train_nom = nominal_from_config(train_cfg)
        info["training_nominal_differs"] = {k: {"preset": a, "training": b}
                                            for k, (a, b) in plan.nominal.differences(train_nom.plant).items()}
    except (ConfigError, TypeError, AttributeError) as exc:
        info["training_nominal_differs"] = f"unknown ({exc})"
    return info


def load_config_block(block: Any) -> EnvConfig:
    """EnvConfig of a config block (a policy's ``env_kwargs["config"]``)."""
    from pneumatic_env.config import config_from_dict

    return config_from_dict(block)


def run(plan: BenchmarkPlan) -> dict[str, Any]:
    """Run the plan, write every output into ``plan.out`` and return the results dict."""
    cfg = plan.config
    plants = draw_plants(cfg, plan.n_plants, plan.seed)
    seeds = noise_seeds(plan.seed, plan.n_plants)
    traced = [s.id for s in plan.scenarios if s.figure] if plan.figures else []
    if plan.nominal is None:
        from .nominal import nominal_model

        plan.nominal = nominal_model(plan.preset_path)
    ctrls = make_controllers(plan.controller_ids, plan.nominal, str(plan.preset_path))
    res: SuiteResult | None = None
    engine: dict[str, Any] = {"name": "local"}
    if plan.engine == "ray":
        from .distributed import run_suite_ray

        res, engine = run_suite_ray(plan, plants, seeds, traced, plan.address, plan.cpus_per_task,
                                    plan.chunk_plants)
        if plan.policy is not None:
            ctrls[_POLICY_ID] = plan.policy
    elif ctrls:
        res = run_classical(ctrls, plan.scenarios, plants, seeds, plan.duration, plan.window_start,
                            traced, plan.progress)
    if plan.policy is not None and plan.engine != "ray":
        from .nominal import policy_on_nominal

        # the policy's base controller keeps its gains but runs on the preset's nominal model
        pres = run_policy(policy_on_nominal(plan.policy, plan.nominal), plan.scenarios, plants, seeds,
                          plan.duration, plan.window_start,
                          traced, plan.progress)
        res = pres if res is None else res.merge(pres)
        ctrls[_POLICY_ID] = plan.policy
    assert res is not None
    rows = build_rows(res)
    checks = calibration_checks(rows)
    verdict = None
    if plan.policy is not None:
        from .verdict import Rules, policy_verdict

        rules = Rules() if cfg.randomize else Rules.for_rig()
        verdict = policy_verdict(rows, rules)
        verdict["rule_set"] = ("held-out plants (randomized preset): issue 10's five rules" if cfg.randomize else
                               "one rig (no randomize block): no row worse than design1, reduction reported")
    plan.out.mkdir(parents=True, exist_ok=True)
    figures = _figures(plan, res, rows) if plan.figures else []
    rand_fields = sorted(cfg.randomize)
    results = {
        "schema": "pneumatic-force benchmark results",
        "schema_version": RESULTS_SCHEMA_VERSION,
        "command": plan.command,
        "preset": plan.preset,
        "preset_path": str(plan.preset_path),
        "config": _jsonable(cfg),
        "seed": plan.seed,
        "n_plants": plan.n_plants,
        "duration_s": plan.duration,
        "window_s": [plan.window_start, plan.duration],
        "control_period_s": plants[0].control_period,
        "controllers": {c: _controller_info(c, o, plan) for c, o in ctrls.items()},
        "scenarios": [{"id": s.id, "kind": s.kind, "amplitude_N": s.amplitude, "frequency_Hz": s.frequency,
                       "tables": list(s.tables), "figure": s.figure, "suite": s.suite,
                       "description": s.describe(), "reference": _jsonable(s.reference()),
                       "plant_overrides": s.overrides()} for s in plan.scenarios],
        "plants": [{"index": i, "noise_seed": sd,
                    "randomized": {k: _jsonable(getattr(p, k)) for k in rand_fields}}
                   for i, (p, sd) in enumerate(zip(plants, seeds, strict=True))],
        "rows": rows,
        "calibration": {
            "bands": {"design2_relative": D2_BAND, "design1_factor": D1_FACTOR, "design2_rise": D2_RISE,
                      "design2_rising_steps": D2_STEPS, "design1_flat": D1_FLAT},
            "all_passed": (all(c.passed for c in checks if c.passed is not None)
                           if any(c.passed is not None for c in checks) else None),
            "checks": [dataclasses.asdict(c) for c in checks],
        },
        "figures": [f for _, f in figures],
        "nominal_model": plan.nominal.to_json(cfg.plant),
        "seed_role": seed_role(plan.seed, plan.n_plants) if cfg.randomize else "fixed rig (plants differ in noise only)",
        "verdict": verdict,
        "versions": _versions(),
        "engine": {k: v for k, v in engine.items() if k != "diagnostics"},
    }
    check_results_schema(results)
    (plan.out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    _write_csv(plan.out / "results.csv", rows)
    (plan.out / "report.md").write_text(_report(plan, results, checks, figures))
    return results


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    cols = [k for k in rows[0] if k != "per_plant"]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([" ".join(r[c]) if c == "tables" else ("" if r[c] is None else r[c]) for c in cols])


# ---- text tables -------------------------------------------------------------------------
def _stat(r: dict[str, Any], stat: str, n_plants: int) -> str:
    if n_plants == 1:
        return f"{r[stat + '_mean']:.2f}"
    return f"{r[stat + '_mean']:.2f}+-{r[stat + '_std']:.2f} ({r[stat + '_worst']:.2f})"


def _table_rows(rows: list[dict[str, Any]], table: str | None) -> list[tuple[str, dict[str, dict[str, Any]]]]:
    by: dict[str, dict[str, dict[str, Any]]] = {}
    order: list[str] = []
    for r in rows:
        rob = r.get("suite") == "robustness"
        if (table == "R" and rob) or (table is None and not r["tables"] and not rob) or (
                table not in (None, "R") and table in r["tables"]):
            if r["scenario"] not in by:
                by[r["scenario"]] = {}
                order.append(r["scenario"])
            by[r["scenario"]][r["controller"]] = r
    if table == "4":
        order.sort(key=lambda s: next(iter(by[s].values()))["frequency_Hz"])
    return [(s, by[s]) for s in order]


def _label(row: dict[str, Any], table: str | None) -> str:
    if table == "3":
        return f"{row['amplitude_N']:g} N"
    if table == "4":
        return f"{row['frequency_Hz']:g} Hz"
    if table == "R":
        return str(row["scenario"])
    return f"{row['kind']} {row['amplitude_N']:g} N {row['frequency_Hz']:g} Hz"


_TITLES = {
    "3": "Table 3: sine 1.0 Hz, amplitude varied",
    "4": "Table 4: sine 90 N, frequency varied",
    None: "Figs. 7-8: triangle and tooth (amplitude and period chosen here; no paper numbers)",
    "R": "Robustness suite (baselines/scenarios.py; ids in docs/benchmark.md)",
}


def format_tables(results: dict[str, Any], markdown: bool = False) -> str:
    """Tables 3, 4 and the other references, simulation beside the paper [N]."""
    rows, npl = results["rows"], results["n_plants"]
    ctrls = list(results["controllers"])
    out: list[str] = []
    for table in ("3", "4", None, "R"):
        body = _table_rows(rows, table)
        if not body:
            continue
        cols: list[str] = []
        for stat in ("peak", "rms"):
            for c in ctrls:
                cols.append(f"{stat} {c}")
                if c in ("design1", "design2") and table in ("3", "4"):
                    cols.append("paper")
        lines = []
        for _, by in body:
            first = next(iter(by.values()))
            cells = [_label(first, table)]
            for stat in ("peak", "rms"):
                for c in ctrls:
                    r = by.get(c)
                    cells.append(_stat(r, stat, npl) if r else "-")
                    if c in ("design1", "design2") and table in ("3", "4"):
                        cells.append(f"{r['paper_' + stat]:.2f}" if r and r.get("paper_" + stat) is not None else "-")
            lines.append(cells)
        head = ["reference"] + cols
        title = _TITLES[table]
        if markdown:
            out.append(f"### {title}\n")
            out.append("| " + " | ".join(head) + " |")
            out.append("|" + "---|" * len(head))
            out.extend("| " + " | ".join(c) + " |" for c in lines)
            out.append("")
        else:
            w = [max(len(head[i]), *(len(ln[i]) for ln in lines)) for i in range(len(head))]
            out.append(title)
            out.append("  ".join(h.rjust(w[i]) for i, h in enumerate(head)))
            out.extend("  ".join(c.rjust(w[i]) for i, c in enumerate(ln)) for ln in lines)
            out.append("")
    unit = ("mean over 1 plant" if npl == 1 else
            f"mean+-std over {npl} plants (worst in brackets)")
    win = results["window_s"]
    out.append(f"Errors in N, {unit}; window t >= {win[0]:g} s of a {win[1]:g} s run; F from the measured pressures.")
    return "\n".join(out)


def _report(plan: BenchmarkPlan, results: dict[str, Any], checks: list[Check],
            figures: list[tuple[str, str]]) -> str:
    lines = [
        "# Paper benchmark report",
        "",
        f"Command: `{' '.join(results['command'])}`",
        "",
        f"Preset `{plan.preset}` ({results['preset_path']}), seed {plan.seed}, {plan.n_plants} plant(s), "
        f"controllers {', '.join(results['controllers'])}; each scenario runs {plan.duration:g} s at the "
        f"{results['control_period_s'] * 1e6:g} us control period and the errors are taken over t >= "
        f"{plan.window_start:g} s (see docs/benchmark.md). Code {results['versions'].get('git_commit')}.",
        "",
        "## Tables (simulation beside the paper)",
        "",
        format_tables(results, markdown=True),
        "",
        "## Calibration verdicts",
        "",
        f"Computed from the numbers above (means over plants): Design 2 within +-{D2_BAND:.0%} of the paper on "
        f"every Table 3/4 row, Design 1 within a factor {D1_FACTOR:g}, Design 2 degrading as the frequency "
        f"rises, Design 1 roughly flat. The bands are meant for the paper_rig preset.",
        "",
    ]
    evaluated = [c for c in checks if c.passed is not None]
    if not evaluated:
        lines.append("No calibration check applies to this run (needs design1/design2 on Table 3/4 rows).")
    else:
        fails = [c for c in evaluated if not c.passed]
        lines.append(f"**{len(evaluated) - len(fails)} of {len(evaluated)} checks pass.**")
        lines.append("")
        if fails:
            lines.append("Where the model does not reach the paper:")
            lines.append("")
            lines.extend(f"- FAIL {c.name}: {c.detail}" for c in fails)
            lines.append("")
        lines.append("<details><summary>All checks</summary>\n")
        lines.append("| check | verdict | numbers |")
        lines.append("|---|---|---|")
        for c in checks:
            v = "n/a" if c.passed is None else ("pass" if c.passed else "FAIL")
            lines.append(f"| {c.name} | {v} | {c.detail} |")
        lines.append("\n</details>")
    if results.get("verdict") is not None:
        from .verdict import format_verdict

        lines += ["", "## Verdict on the policy (issue 10's rules; baselines/verdict.py)", "",
                  f"Rule set: {results['verdict']['rule_set']}. Plants: {results['seed_role']}.", "",
                  format_verdict(results["verdict"], markdown=True)]
    lines += ["", f"Nominal model of the controllers (and of the policy's base): {plan.nominal.summary()}."]
    lines += ["", "## Figures", ""]
    if not figures:
        lines.append("(figures not written: --no-figures, or no figure scenario in the run)")
    for title, f in figures:
        lines += [f"### {title}", "", f"![{title}]({f})", ""]
    lines += ["## Files", "",
              "- `results.json`: every row with the per-plant values, the config, seeds, versions (schema in docs/benchmark.md)",
              "- `results.csv`: the rows without the per-plant lists", ""]
    return "\n".join(lines)


# ---- figures -----------------------------------------------------------------------------
_COLORS = {"design1": "C0", "design2": "C3", "policy": "C2", "none": "C7"}
_PLOT_STEP = 4  # plot traces at 400 us (the logs are at 100 us)


def _figures(plan: BenchmarkPlan, res: SuiteResult, rows: list[dict[str, Any]]) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from pneumatic_env.plotting import VOLTS_PER_METRE

    figdir = plan.out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    out: list[tuple[str, str]] = []
    umax = plan.config.plant.spool_max
    vpm = VOLTS_PER_METRE(umax)

    def save(fig: Figure, name: str, title: str) -> None:
        FigureCanvasAgg(fig)
        fig.savefig(figdir / name, dpi=100)
        out.append((title, f"figures/{name}"))

    for sc in res.scenarios:
        if not sc.figure:
            continue
        traces = [(c, res.traces[(sc.id, c)]) for c in res.controllers if (sc.id, c) in res.traces]
        if not traces:
            continue
        fig = Figure(figsize=(11, 9.5))
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.94, wspace=0.18, hspace=0.22)
        ax = fig.subplots(3, 2, sharex=True).ravel()
        # every _PLOT_STEP-th sample: the picture is the same, the drawing several times faster
        ref = traces[0][1][::_PLOT_STEP]
        ax[0].plot(ref[:, 0], ref[:, 2], "k--", lw=1.0, label="reference F_d", zorder=5)
        # Design 1 drawn last and on top, a learned residual (close to it) dashed underneath,
        # so that neither hides the other
        order = sorted(traces, key=lambda ct: ct[0] == "design1")
        for z, (c, full) in enumerate(order):
            col = _COLORS.get(c, None)
            ls = "--" if c == _POLICY_ID else "-"
            log = full[::_PLOT_STEP]
            t = log[:, 0]
            kw = {"color": col, "ls": ls, "zorder": 2 + z}
            ax[0].plot(t, log[:, 1], lw=0.8, label=f"F ({c})", **kw)
            ax[1].plot(t, log[:, 1] - log[:, 2], lw=0.7, label=c, **kw)
            ax[2].plot(t, 5.0 + log[:, 3] * vpm, lw=0.6, alpha=0.8, label=c, **kw)
            ax[3].plot(t, log[:, 6] * 1e3, lw=0.8, label=c, **kw)
            ax[4].plot(t, log[:, 4] / 1e3, lw=0.8, label=c, **kw)
            ax[5].plot(t, log[:, 5] / 1e3, lw=0.8, label=c, **kw)
        labels = ("force [N]", "force error F - F_d [N]", "valve command [V]", "piston position x [mm]",
                  "left pressure P_l [kPa]", "right pressure P_r [kPa]")
        for a, lab, yl in zip(ax, "abcdef", labels, strict=True):
            a.set_ylabel(yl)
            a.set_title(f"({lab})", loc="left", fontsize=9)
            a.axvspan(plan.window_start, plan.duration, color="0.93", zorder=-1)
            a.grid(alpha=0.3)
        ax[2].set_ylim(-0.2, 10.2)
        for a in ax[4:]:
            a.set_xlabel("time [s]")
        ax[0].legend(fontsize=7, loc="upper right")
        ax[1].legend(fontsize=7, loc="upper right")
        title = (f"Fig. {sc.figure}: {sc.describe()} (plant 0, seed {plan.seed}; grey = metric window)")
        fig.suptitle(title, fontsize=10)
        save(fig, f"fig{sc.figure}_{sc.id}.png", title)

    # Fig. 9: error summary across the references.  Markers, not bars: the axis is
    # logarithmic (errors span 1-200 N) and a bar on a log axis has no meaningful base.
    fig = Figure(figsize=(max(8.0, 0.75 * len(res.scenarios) * len(res.controllers) / 2 + 4), 7))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.2, top=0.93, hspace=0.08)
    axs = fig.subplots(2, 1, sharex=True)
    x = np.arange(len(res.scenarios))
    w = 0.6 / max(len(res.controllers), 1)
    by = {(r["scenario"], r["controller"]): r for r in rows}
    for k, stat in enumerate(("peak", "rms")):
        a = axs[k]
        for j, c in enumerate(res.controllers):
            rr = [by[(s.id, c)] for s in res.scenarios]
            pos = x - 0.3 + w * (j + 0.5)
            col = _COLORS.get(c)
            if plan.n_plants > 1:  # +-1 std over the plants (kept > 0 on the log axis), worst plant
                lo = [r[f"{stat}_mean"] - min(r[f"{stat}_std"], 0.9 * r[f"{stat}_mean"]) for r in rr]
                hi = [r[f"{stat}_mean"] + r[f"{stat}_std"] for r in rr]
                a.vlines(pos, lo, hi, color=col, lw=1.2, alpha=0.7)
                a.plot(pos, [r[f"{stat}_worst"] for r in rr], "x", color=col, ms=5,
                       label=f"{c} (worst plant)" if k == 0 else None)
            a.plot(pos, [r[f"{stat}_mean"] for r in rr], "o", color=col, ms=6,
                   label=f"{c} (simulation)" if k == 0 else None)
            pp = [(p, r[f"paper_{stat}"]) for p, r in zip(pos, rr, strict=True) if r[f"paper_{stat}"] is not None]
            if pp:
                a.plot([p for p, _ in pp], [v for _, v in pp], "s", mfc="none", mec=col, mew=1.6, ms=8,
                       label=f"{c} (paper)" if k == 0 else None)
        a.set_ylabel(f"{stat} error [N]")
        a.set_yscale("log")
    axs[0].legend(fontsize=7, ncol=2)
    axs[1].set_xticks(x, [s.describe() for s in res.scenarios], rotation=35, ha="right", fontsize=8)
    title = ("Fig. 9: force error for the different references (filled: simulation"
             + (" mean, line: +-1 std over plants, x: worst plant" if plan.n_plants > 1 else "") + "; open squares: paper)")
    fig.suptitle(title, fontsize=10)
    save(fig, "fig9_error_summary.png", title)

    # Tables 3 and 4 as curves
    have = [t for t in ("3", "4") if any(t in s.tables for s in res.scenarios)]
    if have:
        fig = Figure(figsize=(11, 3.6 * len(have)))
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.1, top=0.9, wspace=0.18, hspace=0.35)
        axs = np.atleast_2d(fig.subplots(len(have), 2))
        for i, table in enumerate(have):
            key = "amplitude_N" if table == "3" else "frequency_Hz"
            for k, stat in enumerate(("peak", "rms")):
                a = axs[i, k]
                for c in res.controllers:
                    pts = sorted((r[key], r) for r in rows if r["controller"] == c and table in r["tables"])
                    xs = [p for p, _ in pts]
                    col = _COLORS.get(c)
                    a.plot(xs, [r[f"{stat}_mean"] for _, r in pts], "o-", color=col, label=f"{c} (sim)")
                    if plan.n_plants > 1:
                        a.plot(xs, [r[f"{stat}_worst"] for _, r in pts], ":", color=col, label=f"{c} worst")
                    pv = [(p, r[f"paper_{stat}"]) for p, r in pts if r[f"paper_{stat}"] is not None]
                    if pv:
                        a.plot([p for p, _ in pv], [v for _, v in pv], "s--", color=col, mfc="none",
                               label=f"{c} (paper)")
                a.set_xlabel("amplitude [N]" if table == "3" else "frequency [Hz]")
                a.set_ylabel(f"{stat} error [N]")
                a.set_title(f"Table {table}: {stat} error", fontsize=9)
                a.grid(alpha=0.3)
        axs[0, 0].legend(fontsize=7)
        title = "Tables 3 and 4: simulation (filled) vs the paper (open squares)"
        fig.suptitle(title, fontsize=10)
        save(fig, "tables_3_4.png", title)
    return out


# ---- command line ------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pneumatic-force benchmark``."""
    parser.add_argument("--preset", default="paper_rig",
                        help="config preset name in configs/ or a YAML path (default paper_rig)")
    parser.add_argument("--plants", type=int, default=1,
                        help="number of plants drawn from the preset's randomize block (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the plant draws and the sensor noise")
    parser.add_argument("--controllers", default=None,
                        help=f"comma list from {', '.join(CONTROLLER_IDS)} ('none' = valve centred, a "
                             "sanity row; design1_tuned = Design 1 with the preset's tuned gains, "
                             "configs/tuned/); default design1,design2, with --policy also design1_tuned "
                             "if the preset has tuned gains")
    parser.add_argument("--policy", default=None, metavar="PATH",
                        help="a saved learned policy folder (agents.policy.load_policy) or the name of "
                             "a shipped one (residual_ppo), row id 'policy'")
    parser.add_argument("--scenarios", default="paper",
                        help=f"comma list of groups ({', '.join(SCENARIO_GROUPS)}) or scenario ids "
                             "(e.g. sine_90N_2Hz, triangle_90N_1Hz); default paper")
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION,
                        help=f"simulated time per scenario [s] (default {DEFAULT_DURATION:g})")
    parser.add_argument("--window-start", type=float, default=DEFAULT_WINDOW_START,
                        help=f"metrics over t >= this [s] (default {DEFAULT_WINDOW_START:g})")
    parser.add_argument("-o", "--output", "--out", dest="out", default="out/benchmark",
                        help="output directory (default out/benchmark; --out is the old spelling)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results in a non-empty output folder (only the files the benchmark "
                             "writes); without it a non-empty folder is refused before any compute (the "
                             "default folder moves on to out/benchmark_2, ...)")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--task", choices=("force", "position"), default="force",
                        help="force: the paper benchmark (default); position: the position benchmark "
                             "(baselines.position_benchmark, docs/position.md)")
    from pneumatic_env.engines import add_engine_arguments

    add_engine_arguments(parser, "chunk of plants")
    parser.add_argument("--chunk-plants", type=int, default=None, metavar="N",
                        help="plants per Ray task (default: about 4 tasks per CPU of the cluster)")


def main(args: argparse.Namespace) -> int:
    """Validate, run, write the outputs, print the tables; 0 on success."""
    if getattr(args, "task", "force") == "position":
        if getattr(args, "engine", "local") != "local":
            raise ConfigError("--engine ray runs the force benchmark only (not --task position)")
        from .position_benchmark import main as position_main

        return position_main(args)
    plan = prepare(args)
    results = run(plan)
    print(format_tables(results))
    print(f"\nNominal model of the controllers: {plan.nominal.summary()}")
    print(f"Plants: {results['seed_role']}")
    pinfo = results["controllers"].get(_POLICY_ID)
    if pinfo:
        diff = pinfo["base_controller"]["training_nominal_differs"]
        what = (", ".join(diff) if isinstance(diff, dict) and diff else "nothing") if isinstance(diff, dict) else diff
        print(f"The policy's base {pinfo['base_controller']['class']} runs on that model (its own gains); the "
              f"policy's training rig's nominal model differs in: {what}")
    cal = results["calibration"]
    checks = [c for c in cal["checks"] if c["passed"] is not None]
    if checks:
        n_ok = sum(1 for c in checks if c["passed"])
        print(f"\nCalibration: {n_ok} of {len(checks)} checks pass (details in report.md)")
        for c in checks:
            if not c["passed"]:
                print(f"  FAIL {c['name']}: {c['detail']}")
    if results.get("verdict") is not None:
        from .verdict import format_verdict

        print("\n" + format_verdict(results["verdict"]))
    print(f"\nWrote {plan.out / 'results.json'}, results.csv, report.md"
          + (f" and {len(results['figures'])} figures" if results["figures"] else ""))
    return 0
