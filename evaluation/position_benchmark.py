"""The position benchmark: ``pneumatic-force benchmark --task position``.

Runs every scenario of :data:`POSITION_SCENARIOS` with every requested position controller
(:data:`pneumatic_env.controllers.cascade.POSITION_CONTROLLER_IDS`: ``pid`` the spool PID, ``cascade`` the
outer position law over Design 1 without friction compensation, ``cascade_fc`` with the
Appendix's LuGre compensation) and optionally a learned residual policy (``--policy``, run
through ``PneumaticPositionResidual-v0``), on the same plants and the same sensor noise, and
writes ``results.json``, ``results.csv``, ``report.md`` and figures into ``--output``.

Scenarios (the reference starts where the piston rests, x_d(0) = initial position):

* ``step``: steps of 10, 50, 100, 200 and 350 mm, placed symmetrically about mid-stroke
  (the 350 mm one from 75 to 425 mm of the 500 mm stroke), at t = 0.1 s, 3 s runs;
* ``sine``: 50-150 mm amplitude at 0.2-1 Hz about mid-stroke, window t >= 1 s, at least
  two periods;
* ``moves``: minimum-jerk point-to-point sequences (velocity and acceleration limited,
  :mod:`pneumatic_env.position_refs`), with a 1 s final hold;
* ``slow``: low-speed cases where stick-slip shows: 10 mm and 25 mm sines at 0.1 Hz (peak
  speeds 6.3 and 15.7 mm/s, below the 20 mm/s Stribeck velocity) and a 20 mm move at 5 mm/s.

Metrics, all on the *true* position x (the controllers see only the measured one), SI in the
JSON, mm / % / s in the tables: rms and peak of x - x_d over the scenario's window; for the
sines the rms as a percentage of the amplitude; for steps and moves the steady-state error
|mean(x - x_f)| over the last 0.5 s (x_f the final target), the overshoot beyond x_f as a
percentage of the last step or move, and the settling time after the step or the end of the
last move to within max(2 % of it, 0.2 mm), staying there.

Plants: ``--plants N`` draws N plants from the preset's ``randomize`` block
(``numpy.random.default_rng(seed)``, as the force benchmark); plant i's sensor noise is
``default_rng(seed + i)``, shared by every controller and scenario.  ``--preset`` takes a
plant preset (``paper_rig``, ``wide``) or a position preset (``position``,
``position_wide``).  The controllers' model is the preset's nominal plant.

size: about 500 lines, not split: the suite, runner, metrics, outputs and options of one
subcommand, each a short section that nothing else uses.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from agents.policy import load_policy
from pneumatic_env import position_loop as PL
from pneumatic_env.config import EnvConfig, load_config
from pneumatic_env.controllers.cascade import (
    POSITION_CONTROLLER_IDS,
    force_loop_bandwidth,
    make_position_controller,
    simulate_position_batch,
)
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError, PolicyLoadError
from pneumatic_env.jsonable import jsonable
from pneumatic_env.outdir import prepare_output_dir, save_figure, write_csv, write_text
from pneumatic_env.params import PlantParams
from pneumatic_env.position import PneumaticPositionEnv, load_position_config
from pneumatic_env.position_refs import R_B, R_C, R_D, R_N, PositionReference
from pneumatic_env.stability import check_log
from pneumatic_env.terminal import fit_width

__all__ = ["PositionScenario", "POSITION_SCENARIOS", "POSITION_GROUPS", "scenario_metrics", "run_position",
           "main", "DEFAULT_CONTROLLERS", "METRICS"]

DEFAULT_CONTROLLERS = ",".join(POSITION_CONTROLLER_IDS)
#: the default output folder (a fresh ``_2``, ``_3`` ... when it holds results)
DEFAULT_POSITION_OUT = "out/position_benchmark"
#: what the position benchmark writes (``--overwrite`` removes these globs, nothing else)
POSITION_OUTPUTS = ("results.json", "results.csv", "report.md", "figures/position_*.png")
#: metric name -> (unit in the JSON, scale and unit of the tables)
METRICS: dict[str, tuple[str, float, str]] = {
    "rms": ("m", 1e3, "mm"), "peak": ("m", 1e3, "mm"), "rms_pct": ("%", 1.0, "%"),
    "ss_error": ("m", 1e3, "mm"), "overshoot_pct": ("%", 1.0, "%"), "settling_time": ("s", 1.0, "s"),
}
_ROWS_PER_BATCH = 8  # bounds the memory of the full 100 us logs (about 10 MB per 10 s row)
_STROKE = 0.5
_MID = 0.25


@dataclass(frozen=True)
class PositionScenario:
    """One benchmark case: a reference, a duration [s] and the metric window start [s]."""

    id: str
    group: str
    reference: PositionReference
    duration: float
    window_start: float

    def describe(self) -> str:
        """Short human description."""
        r = self.reference
        if r.kind == "step":
            return f"step {abs(r.amplitude) * 1e3:g} mm"
        if r.kind == "sine":
            return f"sine {r.amplitude * 1e3:g} mm {r.frequency:g} Hz"
        return f"moves {max(abs(t - r.centre) for t in r.targets) * 1e3:g} mm at {r.v_max * 1e3:g} mm/s"

    def start(self) -> float:
        """x_d(0) [m]: where the piston rests at t = 0."""
        return float(self.reference(0.0)[0][0])


def _build() -> tuple[PositionScenario, ...]:
    out: list[PositionScenario] = []
    for size_mm in (10, 50, 100, 200, 350):
        a = size_mm * 1e-3
        ref = PositionReference("step", _MID - a / 2, a, t_step=0.1, stroke=_STROKE)
        out.append(PositionScenario(f"step_{size_mm}mm", "step", ref, 3.0, 0.1))
    for amp_mm, f in ((50, 0.2), (50, 1.0), (100, 0.5), (100, 1.0), (150, 0.5), (150, 1.0)):
        ref = PositionReference("sine", _MID, amp_mm * 1e-3, f, stroke=_STROKE)
        dur = 1.0 + max(2.0 / f, 2.0)
        out.append(PositionScenario(f"sine_{amp_mm}mm_{f:g}Hz", "sine", ref, dur, 1.0))
    for amp_mm, vmax, amax in ((100, 0.3, 3.0), (150, 0.5, 5.0)):
        a = amp_mm * 1e-3
        ref = PositionReference("moves", _MID, a, targets=(_MID + a, _MID - a, _MID + a, _MID), v_max=vmax,
                                a_max=amax, dwell=0.4, t_start=0.1, stroke=_STROKE)
        out.append(PositionScenario(f"moves_{amp_mm}mm_{vmax * 1e3:g}mmps", "moves", ref,
                                    round(ref.end_time() + 1.0, 1), 0.0))
    for amp_mm in (10, 25):
        ref = PositionReference("sine", _MID, amp_mm * 1e-3, 0.1, stroke=_STROKE)
        out.append(PositionScenario(f"slow_sine_{amp_mm}mm_0.1Hz", "slow", ref, 12.0, 2.0))
    ref = PositionReference("moves", _MID, 0.02, targets=(_MID + 0.02,), v_max=0.005, a_max=1.0, dwell=0.0,
                            t_start=0.1, stroke=_STROKE)
    out.append(PositionScenario("slow_move_20mm_5mmps", "slow", ref, round(ref.end_time() + 1.0, 1), 0.0))
    return tuple(out)


POSITION_SCENARIOS: tuple[PositionScenario, ...] = _build()
POSITION_GROUPS = ("step", "sine", "moves", "slow")
_BY_ID = {s.id: s for s in POSITION_SCENARIOS}
_FIG_IDS = ("step_100mm", "sine_100mm_1Hz", "moves_150mm_500mmps", "slow_sine_10mm_0.1Hz")


def resolve_position_scenarios(spec: str) -> list[PositionScenario]:
    """``all`` (or the force default ``paper``), groups and/or scenario ids, comma separated."""
    names = [s.strip() for s in spec.split(",") if s.strip()]
    if not names:
        raise ConfigError("--scenarios: empty list")
    out: list[PositionScenario] = []
    for name in names:
        if name in ("all", "paper"):
            picked = list(POSITION_SCENARIOS)
        elif name in POSITION_GROUPS:
            picked = [s for s in POSITION_SCENARIOS if s.group == name]
        elif name in _BY_ID:
            picked = [_BY_ID[name]]
        else:
            raise ConfigError(f"--scenarios: {name!r} is not a position group ({', '.join(POSITION_GROUPS)}, all) "
                              f"or scenario id ({', '.join(_BY_ID)})")
        out += [s for s in picked if s not in out]
    return out


# ---- metrics -----------------------------------------------------------------------------
def scenario_metrics(log: np.ndarray, sc: PositionScenario) -> dict[str, float | None]:
    """The metrics of one run (``log`` columns ``position_loop.LOG_COLUMNS``), SI units."""
    t, x, xd = log[:, 0], log[:, 1], log[:, 2]
    sel = t >= sc.window_start - 1e-9
    e = x[sel] - xd[sel]
    out: dict[str, float | None] = {
        "rms": float(np.sqrt(np.mean(e * e))), "peak": float(np.max(np.abs(e))), "rms_pct": None,
        "ss_error": None, "overshoot_pct": None, "settling_time": None,
    }
    r = sc.reference
    if r.kind == "sine":
        out["rms_pct"] = 100.0 * out["rms"] / r.amplitude  # type: ignore[operator]
        return out
    if r.kind == "step":
        xf, size, t_event = r.centre + r.amplitude, r.amplitude, r.t_step
    else:
        rr = r.to_array()

        k = int(rr[R_N]) - 1
        xf, size, t_event = r.targets[-1], float(rr[R_B + k]), float(rr[R_C + k] + rr[R_D + k])
    tail = t >= t[-1] - 0.5
    out["ss_error"] = float(abs(np.mean(x[tail] - xf)))
    after = t >= t_event
    direction = 1.0 if size >= 0 else -1.0
    out["overshoot_pct"] = float(max(0.0, np.max((x[after] - xf) * direction)) / abs(size) * 100.0)
    tol = max(0.02 * abs(size), 2e-4)
    outside = np.flatnonzero(after & (np.abs(x - xf) > tol))
    if outside.size == 0:
        out["settling_time"] = 0.0
    elif outside[-1] == len(t) - 1:
        out["settling_time"] = math.inf  # not settled by the end of the run
    else:
        out["settling_time"] = float(t[outside[-1] + 1] - t_event)
    return out


# ---- running -----------------------------------------------------------------------------
def _load_preset(name: str) -> tuple[EnvConfig, str]:
    """A plant preset (EnvConfig) or the base of a position preset."""
    try:
        return load_config(name), "plant"
    except ConfigError as first:
        try:
            return load_position_config(name).base, "position"
        except ConfigError:
            raise first from None


def _progress(total: int, desc: str, enabled: bool) -> Any:
    return tqdm(total=total, desc=desc, unit="s simulated", disable=not enabled, leave=False, file=sys.stderr,
                dynamic_ncols=True)


def _policy_log(policy: Any, plant: PlantParams, sc: PositionScenario, seed: int) -> np.ndarray:
    kw = {k: v for k, v in policy.env_kwargs.items() if k != "task"}
    env = PneumaticPositionEnv(**kw)
    env.set_trace_logging(True)
    obs, _ = env.reset(seed=seed, options={"plant": plant, "reference": sc.reference, "noise_seed": seed})
    steps = int(round(sc.duration / (plant.control_period * env.config.frame_skip)))
    for _ in range(steps):
        obs, _, term, _, info = env.step(policy.predict(obs).astype(np.float32))
        if term and info.get("diverged"):
            break
    log = env.trace_log()
    check_log(log, plant, f"position benchmark, the policy on {sc.id}")  # DivergenceError, never NaN rows
    return log


def run_position(controller_ids: list[str], scenarios: list[PositionScenario], plants: list[PlantParams],
                 seeds: list[int], nominal: PlantParams, policy: Any = None, progress: bool = False,
                 keep_traces: tuple[str, ...] = _FIG_IDS) -> tuple[dict[tuple[str, str], list[dict]], dict]:
    """Metrics per (scenario id, controller id): one dict per plant; traces of plant 0."""
    ctrls = {c: make_position_controller(c, nominal) for c in controller_ids}
    jobs: list[tuple[PositionScenario, int, str]] = [(sc, i, c) for sc in scenarios for i in range(len(plants))
                                                     for c in ctrls]
    results: dict[tuple[str, str], list[dict]] = {}
    traces: dict[tuple[str, str], np.ndarray] = {}
    total = int(sum(sc.duration for sc, _, _ in jobs)) + (
        int(sum(sc.duration for sc in scenarios) * len(plants)) if policy is not None else 0)
    with _progress(total, "position benchmark", progress) as bar:
        for sc in scenarios:
            sj = [(i, c) for s2, i, c in jobs if s2 is sc]
            for j0 in range(0, len(sj), _ROWS_PER_BATCH):
                part = sj[j0:j0 + _ROWS_PER_BATCH]
                pls = [plants[i].replace(initial_position=sc.start()) for i, _ in part]
                logs = simulate_position_batch(pls, [sc.reference] * len(part), [ctrls[c] for _, c in part],
                                               sc.duration, [seeds[i] for i, _ in part])
                for (i, c), log in zip(part, logs, strict=True):
                    results.setdefault((sc.id, c), []).append(scenario_metrics(log, sc))
                    if i == 0 and sc.id in keep_traces:
                        traces[(sc.id, c)] = log[::4].copy()
                bar.update(int(sc.duration * len(part)))
            if policy is not None:
                for i, pl in enumerate(plants):
                    log = _policy_log(policy, pl.replace(initial_position=sc.start()), sc, seeds[i])
                    results.setdefault((sc.id, "policy"), []).append(scenario_metrics(log, sc))
                    if i == 0 and sc.id in keep_traces:
                        traces[(sc.id, "policy")] = log[::4].copy()
                    bar.update(int(sc.duration))
    return results, traces


def _stats(vals: list[float | None]) -> dict[str, float | None]:
    v = [x for x in vals if x is not None]
    if not v:
        return {"mean": None, "std": None, "worst": None}
    a = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(a)):  # a settling time of a run that never settled
        return {"mean": math.inf, "std": None, "worst": math.inf}
    return {"mean": float(np.mean(a)), "std": float(np.std(a)), "worst": float(np.max(a))}


def build_rows(results: dict[tuple[str, str], list[dict]], scenarios: list[PositionScenario],
               controllers: list[str]) -> list[dict[str, Any]]:
    """One row per (scenario, controller): mean/std/worst of each metric over the plants."""
    rows = []
    for sc in scenarios:
        for c in controllers:
            per = results[(sc.id, c)]
            row: dict[str, Any] = {"scenario": sc.id, "group": sc.group, "description": sc.describe(),
                                   "controller": c, "duration_s": sc.duration, "window_start_s": sc.window_start}
            for m in METRICS:
                for k, v in _stats([p[m] for p in per]).items():
                    row[f"{m}_{k}"] = v
            row["per_plant"] = per
            rows.append(row)
    return rows


def _fmt(v: float | None, m: str) -> str:
    if v is None:
        return "-"
    if math.isinf(v):
        return "n.s."
    scale = METRICS[m][1]
    return f"{v * scale:.3g}" if m != "settling_time" else f"{v:.2f}"


def format_position_tables(rows: list[dict[str, Any]], controllers: list[str], n_plants: int,
                           markdown: bool = False) -> str:
    """Per group: the metrics that apply, one column per controller (means; worst if N > 1)."""
    show = {"step": ("overshoot_pct", "settling_time", "ss_error", "rms"),
            "sine": ("rms", "rms_pct", "peak"), "moves": ("rms", "peak", "ss_error", "overshoot_pct",
                                                          "settling_time"),
            "slow": ("rms", "peak", "rms_pct")}
    out: list[str] = []
    by = {(r["scenario"], r["controller"]): r for r in rows}
    scen = []
    for r in rows:
        if (r["scenario"], r["group"], r["description"]) not in scen:
            scen.append((r["scenario"], r["group"], r["description"]))
    for g in POSITION_GROUPS:
        ss = [s for s in scen if s[1] == g]
        if not ss:
            continue
        mets = show[g]
        head = ["scenario"] + [f"{m} [{METRICS[m][2]}] {c}" for m in mets for c in controllers]
        lines = []
        for sid, _, desc in ss:
            cells = [desc]
            for m in mets:
                for c in controllers:
                    r = by[(sid, c)]
                    cell = _fmt(r[f"{m}_mean"], m)
                    if n_plants > 1 and r[f"{m}_worst"] is not None:
                        cell += f" ({_fmt(r[f'{m}_worst'], m)})"
                    cells.append(cell)
            lines.append(cells)
        if markdown:
            out += [f"### {g}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            out += ["| " + " | ".join(c) + " |" for c in lines]
            out.append("")
        else:
            w = [max(len(head[i]), *(len(ln[i]) for ln in lines)) for i in range(len(head))]
            out.append(f"[{g}]")
            out.append("  ".join(h.rjust(w[i]) for i, h in enumerate(head)))
            out += ["  ".join(c.rjust(w[i]) for i, c in enumerate(ln)) for ln in lines]
            out.append("")
    note = "means over 1 plant" if n_plants == 1 else f"means over {n_plants} plants, worst in brackets"
    out.append(f"Position errors of the true piston position; {note}; n.s. = not settled by the end of the run.")
    return "\n".join(out)


_COLORS = {"pid": "C3", "cascade": "C1", "cascade_fc": "C0", "policy": "C2"}


def _figures(out: Path, rows: list[dict[str, Any]], traces: dict, controllers: list[str],
             scenarios: list[PositionScenario]) -> list[str]:
    import matplotlib  # heavy: only when a figure is drawn (kept off pneumatic-force --help)

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    names: list[str] = []
    for sc in scenarios:
        have = [(c, traces[(sc.id, c)]) for c in controllers if (sc.id, c) in traces]
        if not have:
            continue
        fig = Figure(figsize=(11, 7))
        FigureCanvasAgg(fig)
        ax = fig.subplots(3, 1, sharex=True)
        ref = have[0][1]
        ax[0].plot(ref[:, 0], ref[:, 2] * 1e3, "k--", lw=1.0, label="reference x_d")
        for c, log in have:
            col = _COLORS.get(c)
            ax[0].plot(log[:, 0], log[:, 1] * 1e3, color=col, lw=0.8, label=c)
            ax[1].plot(log[:, 0], (log[:, 1] - log[:, 2]) * 1e3, color=col, lw=0.8, label=c)
            ax[2].plot(log[:, 0], log[:, 5], color=col, lw=0.6, label=f"F measured ({c})")
        ax[0].set_ylabel("position [mm]")
        ax[1].set_ylabel("x - x_d [mm]")
        ax[2].set_ylabel("force [N]")
        ax[2].set_xlabel("time [s]")
        for a in ax:
            a.grid(alpha=0.3)
            a.axvspan(sc.window_start, sc.duration, color="0.94", zorder=-1)
        ax[0].legend(fontsize=7, loc="upper right")
        ax[1].legend(fontsize=7, loc="upper right")
        fig.suptitle(f"{sc.describe()} (plant 0; grey = metric window)", fontsize=10)
        name = f"figures/position_{sc.id}.png"
        save_figure(fig, out / name, dpi=100)
        names.append(name)
    # summary: rms per scenario and controller
    fig = Figure(figsize=(max(8.0, 0.6 * len(scenarios) + 3), 5))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(bottom=0.32)
    a = fig.subplots()
    by = {(r["scenario"], r["controller"]): r for r in rows}
    x = np.arange(len(scenarios))
    w = 0.8 / max(1, len(controllers))
    for j, c in enumerate(controllers):
        vals = [by[(s.id, c)]["rms_mean"] * 1e3 for s in scenarios]
        a.bar(x - 0.4 + w * (j + 0.5), vals, w, color=_COLORS.get(c), label=c)
    a.set_yscale("log")
    a.set_ylabel("rms position error [mm]")
    a.set_xticks(x, [s.describe() for s in scenarios], rotation=40, ha="right", fontsize=8)
    a.grid(alpha=0.3, axis="y", which="both")
    a.legend(fontsize=8)
    fig.suptitle("Position benchmark: rms error per scenario (log scale)", fontsize=10)
    name = "figures/position_summary.png"
    save_figure(fig, out / name, dpi=100)
    names.append(name)
    return names


def main(args: argparse.Namespace) -> int:
    """``pneumatic-force benchmark --task position``: validate, run, write, print."""
    out = Path(getattr(args, "output", None) or getattr(args, "out", None) or DEFAULT_POSITION_OUT)
    if str(out) == "out/benchmark":  # the force task's default folder
        out = Path(DEFAULT_POSITION_OUT)
    ctrl_spec = args.controllers if args.controllers not in (None, "design1,design2") else DEFAULT_CONTROLLERS
    ids = [c.strip() for c in ctrl_spec.split(",") if c.strip()]
    for c in ids:
        if c not in POSITION_CONTROLLER_IDS:
            raise ConfigError(f"--controllers: {c!r} is not a position controller ({DEFAULT_CONTROLLERS})")
    scen_spec = args.scenarios if args.scenarios not in (None, "paper") else "all"
    scenarios = resolve_position_scenarios(scen_spec)
    for name, default in (("duration", 3.0), ("window_start", 1.0)):
        v = getattr(args, name, default)
        if v is not None and float(v) != default:
            raise ConfigError(f"--{name.replace('_', '-')}: the position task sets the duration and window per "
                              "scenario (docs/position.md); leave it at its default")
    n_plants, seed = args.plants, args.seed
    if isinstance(n_plants, bool) or not isinstance(n_plants, int) or n_plants < 1:
        raise ConfigError(f"--plants={n_plants!r}: must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"--seed={seed!r}: must be an integer >= 0")
    cfg, kind = _load_preset(args.preset)
    policy = None
    if getattr(args, "policy", None):
        policy = load_policy(args.policy)
        if policy.env_kwargs.get("task") != "position":
            raise PolicyLoadError(f"--policy {args.policy}: a force-task policy; the position task needs one "
                                  "trained on PneumaticPositionResidual-v0 (env_kwargs task: position)")
    if not ids and policy is None:
        raise ConfigError("nothing to run: give --controllers and/or --policy")
    # the shared output rule (pneumatic_env.outdir), checked before any compute
    out = prepare_output_dir(out, getattr(args, "overwrite", False), POSITION_OUTPUTS,
                             auto_fresh=str(out) == DEFAULT_POSITION_OUT)
    plants = draw_plants(cfg, n_plants, seed)
    seeds = [seed + i for i in range(n_plants)]
    results, traces = run_position(ids, scenarios, plants, seeds, cfg.plant, policy,
                                   progress=not getattr(args, "no_progress", False))
    cols = ids + (["policy"] if policy is not None else [])
    rows = build_rows(results, scenarios, cols)
    out.mkdir(parents=True, exist_ok=True)
    figures = [] if getattr(args, "no_figures", False) else _figures(out, rows, traces, cols, scenarios)

    ctrl_info = {}
    for c in ids:
        obj = make_position_controller(c, cfg.plant)
        info: dict[str, Any] = {"class": type(obj).__name__}
        if hasattr(obj, "gains"):
            info.update(gains_N_per_m_Ns_per_m_N_per_ms=list(obj.gains), omega_o_rad_s=obj.omega_o,
                        omega_f_rad_s=force_loop_bandwidth(obj.inner),
                        friction_compensation=obj.friction_compensation)
        else:
            info.update(kp_m_per_m=obj.kp, ki_m_per_ms=obj.ki, kd_ms_per_m=obj.kd)
        ctrl_info[c] = info
    if policy is not None:
        ctrl_info["policy"] = {"path": str(args.policy), "meta": jsonable(policy.meta, inf_as_string=True)}
    res = {
        "schema": "pneumatic-force position benchmark results", "schema_version": 1,
        "preset": str(args.preset), "preset_kind": kind, "seed": seed, "n_plants": n_plants,
        "controllers": ctrl_info,
        "scenarios": [{"id": s.id, "group": s.group, "description": s.describe(), "duration_s": s.duration,
                       "window_start_s": s.window_start, "reference": jsonable(s.reference, inf_as_string=True)} for s in scenarios],
        "plants": [{"index": i, "noise_seed": sd, "randomized": {k: jsonable(getattr(p, k), inf_as_string=True) for k in cfg.randomize}}
                   for i, (p, sd) in enumerate(zip(plants, seeds, strict=True))],
        "metrics_units": {m: u[0] for m, u in METRICS.items()},
        "rows": jsonable(rows, inf_as_string=True), "figures": figures, "log_columns": list(PL.LOG_COLUMNS),
    }
    write_text(out / "results.json", json.dumps(res, indent=1) + "\n")
    flat = [k for k in rows[0] if k != "per_plant"]
    write_csv(out / "results.csv", (["" if r[k] is None else r[k] for k in flat] for r in rows), flat)
    table_md = format_position_tables(rows, cols, n_plants, markdown=True)
    cmd = (f"pneumatic-force benchmark --task position --preset {args.preset} --plants {n_plants} --seed {seed} "
           f"--controllers {ctrl_spec} --scenarios {scen_spec} --output {out}")
    if policy is not None:
        cmd += f" --policy {args.policy}"
    report = ["# Position benchmark report", "", f"Command: `{cmd}`", "", table_md, "", "## Figures", ""]
    report += [f"![{f}]({f})" for f in figures]
    write_text(out / "report.md", "\n".join(report) + "\n")
    print(fit_width(format_position_tables(rows, cols, n_plants)))  # 100 columns
    print(f"\nWrote {out / 'results.json'}, results.csv, report.md" + (f" and {len(figures)} figures" if figures else ""))
    return 0
