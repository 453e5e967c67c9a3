"""``pneumatic-force sweep --config SWEEP.yaml``: a resumable hyperparameter search.

    pneumatic-force sweep --config configs/sweep/tiny.yaml [--output DIR] [--total-timesteps N]
                          [--engine local|ray] [--address ADDR] [--cpus-per-task N] [--no-progress]

A sweep file names a training config and the keys to vary (dotted paths into it; every
trial's config is validated like ``train --config``, so an unknown key or a bad value is
refused before anything runs)::

    train_config: ../train/tiny.yaml   # relative to this file (or absolute)
    method: grid                       # grid (every combination) | random
    n_trials: 4                        # random: number of trials; grid: optional cap
    seed: 0                            # the random sampler's seed
    metric: worst_rms_ratio            # see METRICS; lower is better
    output: runs/sweep_tiny            # default runs/sweep_<file stem>
    parameters:
      algo_kwargs.learning_rate: {values: [1.0e-3, 3.0e-4]}   # grid or random choice
      policy.log_std_init: {low: -3.0, high: -1.0}            # random only: uniform
      algo_kwargs.gamma: {low: 0.95, high: 0.999, log: true}  # random only: log-uniform
      algo_kwargs.n_epochs: {low: 2, high: 6, int: true}      # random only: integers low..high

The trials are a pure function of the file (grid order, or ``numpy.random.default_rng(seed)``
draws), so a rerun regenerates the same list.  Trial k trains into ``<output>/trial_<k>/``
(the run folder of :mod:`agents.train`), is scored from its final validation
(:data:`METRICS`, from the validation callback's ``eval_refs.csv``, whose rows are the
validation references: mean peak and rms over the validation plants) and appended to
``<output>/trials.jsonl`` as soon as it finishes; ``results.csv`` / ``results.md`` hold
every finished trial, best first.

Resuming: run the same command again.  A trial folder appears only once its training has
ended (written as ``trial_<k>.tmp`` and renamed), so finished trials are recognised, never
rerun and never overwritten; an interrupted trial (a ``.tmp`` left by Ctrl-C, a crash or a
lost Ray worker) is trained again from its start, its partial folder kept as
``trial_<k>.interrupted``.  The sweep file is copied to ``<output>/sweep.yaml`` on the first
run; resuming with a changed sweep (other trials) is refused.

Engines as in :mod:`agents.seeds`: ``local`` trains the trials one after the other, ``ray``
runs one Ray task per trial (``--cpus-per-task`` CPUs each) and gathers the run folders on
this machine.  (Optuna's samplers are not wired in: grid and random need no extra package.)
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.checkpoints import RUN_PATTERNS
from agents.config import config_from_mapping, load_yaml
from agents.seeds import _final_refs, run_trainings
from pneumatic_env.engines import add_engine_arguments, check_engine
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import check_relative_path, prepare_output_dir, write_csv, write_text
from pneumatic_env.textfile import read_json, read_yaml

__all__ = ["METRICS", "SweepSpec", "load_sweep", "trial_params", "trial_config", "score_run", "run_sweep",
           "add_arguments", "main"]

#: metric name -> what it is (lower is better for all).
METRICS: dict[str, str] = {
    "worst_rms_ratio": "max over the validation references of rms / Design 1's rms [-]",
    "worst_peak_ratio": "max over the validation references of peak / Design 1's peak [-]",
    "worst_rms": "max over the validation references of the mean rms force error [N]",
    "worst_peak": "max over the validation references of the mean peak force error [N]",
    "mean_rms": "mean rms force error over all validation rows [N]",
}
#: what a sweep writes into its folder (``--overwrite`` removes these globs, nothing else)
SWEEP_OUTPUTS = ("sweep.yaml", "trials.jsonl", "results.csv", "results.md",
                 *(f"trial_*/{pat}" for pat in RUN_PATTERNS), *(f"trial_*.interrupted/{pat}" for pat in RUN_PATTERNS),
                 *(f"trial_*.tmp/{pat}" for pat in RUN_PATTERNS))
_KEYS = {"train_config", "method", "n_trials", "seed", "metric", "output", "parameters"}
_PARAM_KEYS = {"values", "low", "high", "log", "int"}


class SweepSpec:
    """A validated sweep file (see the module docstring)."""

    def __init__(self, path: Path, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data
        self.train_config = Path(data["train_config"])
        self.method: str = data.get("method", "grid")
        self.n_trials: int | None = data.get("n_trials")
        self.seed: int = data.get("seed", 0)
        self.metric: str = data.get("metric", "worst_rms_ratio")
        self.output: str = data.get("output") or str(Path("runs") / f"sweep_{path.stem}")
        self.parameters: dict[str, dict[str, Any]] = data["parameters"]


def _int_ok(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file; every trial's training config is validated here."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"sweep config {str(path)!r}: no such file")
    data = load_yaml(p)
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: must be a mapping with train_config and parameters")
    unknown = set(data) - _KEYS
    if unknown:
        raise ConfigError(f"{p}: unknown key(s) {sorted(unknown)}; allowed {sorted(_KEYS)}")
    for req in ("train_config", "parameters"):
        if req not in data:
            raise ConfigError(f"{p}: missing {req!r}")
    data = dict(data)
    tc = Path(str(data["train_config"]))
    data["train_config"] = str(tc if tc.is_absolute() else (p.parent / tc))
    if data.get("method", "grid") not in ("grid", "random"):
        raise ConfigError(f"{p}: method={data.get('method')!r}: must be grid or random")
    if "n_trials" in data and not (_int_ok(data["n_trials"]) and data["n_trials"] >= 1):
        raise ConfigError(f"{p}: n_trials={data['n_trials']!r}: must be an integer >= 1")
    if data.get("method") == "random" and "n_trials" not in data:
        raise ConfigError(f"{p}: method random needs n_trials")
    if not _int_ok(data.get("seed", 0)) or data.get("seed", 0) < 0:
        raise ConfigError(f"{p}: seed={data.get('seed')!r}: must be an integer >= 0")
    if data.get("metric", "worst_rms_ratio") not in METRICS:
        raise ConfigError(f"{p}: metric={data.get('metric')!r}: must be one of {list(METRICS)}")
    if data.get("output") is not None:
        check_relative_path(data["output"], f"{p}: output")
    params = data["parameters"]
    if not isinstance(params, dict) or not params:
        raise ConfigError(f"{p}: parameters: a non-empty mapping of dotted config keys")
    for key, spec in params.items():
        where = f"{p}: parameters.{key}"
        if not isinstance(spec, dict) or set(spec) - _PARAM_KEYS:
            raise ConfigError(f"{where}: must be {{values: [...]}} or {{low, high[, log, int]}} "
                              f"(allowed keys {sorted(_PARAM_KEYS)})")
        if "values" in spec:
            if set(spec) != {"values"} or not isinstance(spec["values"], list) or not spec["values"]:
                raise ConfigError(f"{where}: values must be a non-empty list (and alone)")
        else:
            if data.get("method", "grid") == "grid":
                raise ConfigError(f"{where}: a grid needs values: [...], not a range")
            lo, hi = spec.get("low"), spec.get("high")
            if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                       for v in (lo, hi)) or not lo < hi:
                raise ConfigError(f"{where}: needs numbers low < high, got low={lo!r} high={hi!r}")
            if spec.get("log") and lo <= 0:
                raise ConfigError(f"{where}: log-uniform needs low > 0")
            if spec.get("int") and not (_int_ok(lo) and _int_ok(hi)):
                raise ConfigError(f"{where}: int: true needs integer low and high")
    spec = SweepSpec(p, data)
    base = _base_mapping(spec)
    for k, params_k in enumerate(trial_params(spec)):
        try:
            trial_config(spec, k, params_k, base)
        except ConfigError as exc:
            raise ConfigError(f"{p}: trial {k} {params_k}: {exc}") from exc
    return spec


def trial_params(spec: SweepSpec) -> list[dict[str, Any]]:
    """The trials' parameter values, in trial order (deterministic)."""
    keys = list(spec.parameters)
    if spec.method == "grid":
        combos = itertools.product(*(spec.parameters[k]["values"] for k in keys))
        out = [dict(zip(keys, c, strict=True)) for c in combos]
        return out[:spec.n_trials] if spec.n_trials else out
    rng = np.random.default_rng(spec.seed)
    out = []
    for _ in range(int(spec.n_trials or 1)):
        t: dict[str, Any] = {}
        for k in keys:
            s = spec.parameters[k]
            if "values" in s:
                t[k] = s["values"][int(rng.integers(len(s["values"])))]
            elif s.get("int"):
                t[k] = int(rng.integers(int(s["low"]), int(s["high"]) + 1))
            elif s.get("log"):
                t[k] = float(math.exp(rng.uniform(math.log(s["low"]), math.log(s["high"]))))
            else:
                t[k] = float(rng.uniform(s["low"], s["high"]))
        out.append(t)
    return out


def _base_mapping(spec: SweepSpec) -> dict[str, Any]:
    if not spec.train_config.is_file():
        raise ConfigError(f"{spec.path}: train_config {str(spec.train_config)!r}: no such file")
    data = load_yaml(spec.train_config) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{spec.train_config}: must be a mapping")
    return data


def trial_config(spec: SweepSpec, k: int, params: dict[str, Any], base: dict[str, Any] | None = None,
                 total_timesteps: int | None = None) -> Any:
    """The validated :class:`~agents.config.TrainConfig` of trial ``k``."""
    data = copy.deepcopy(base if base is not None else _base_mapping(spec))
    for key, val in params.items():
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ConfigError(f"parameter {key!r}: {part!r} is not a section")
            node = nxt
        node[parts[-1]] = val
    if total_timesteps is not None:
        data["total_timesteps"] = int(total_timesteps)
    data.pop("output_dir", None)
    name = f"{data.get('name', spec.train_config.stem)}_trial{k}"
    data["name"] = name
    return config_from_mapping(data, name=name)


def score_run(run: str | Path, metric: str) -> dict[str, float]:
    """Figures of a finished trial folder: every metric of :data:`METRICS` (``score`` = ``metric``'s)."""
    run = Path(run)
    refs = _final_refs(run)
    if not refs:
        raise ConfigError(f"{run}: no validation rows (eval_refs.csv) to score")
    summary = read_json(run / "summary.json", "trial summary")
    if not isinstance(summary, dict):
        raise ConfigError(f"{run / 'summary.json'}: not a training summary (a JSON object)")
    fin = summary.get("final_validation") or {}
    out = {
        "worst_rms_ratio": max(r["rms"] / r["d1_rms"] for r in refs.values()),
        "worst_peak_ratio": max(r["peak"] / r["d1_peak"] for r in refs.values()),
        "worst_rms": max(r["rms"] for r in refs.values()),
        "worst_peak": max(r["peak"] for r in refs.values()),
        "mean_rms": float(fin.get("rms", math.nan)),
    }
    out["score"] = out[metric]
    out["timesteps"] = float(summary.get("timesteps", math.nan))
    out["wall_time_s"] = float(summary.get("wall_time_s", math.nan))
    return out


def _spec_record(spec: SweepSpec, trials: list[dict[str, Any]], total_timesteps: int | None) -> dict[str, Any]:
    return {"sweep": {k: v for k, v in spec.data.items() if k != "output"}, "total_timesteps": total_timesteps,
            "trials": trials}


def _append_line(path: Path, row: dict[str, Any]) -> None:
    with path.open("a") as fh:
        fh.write(json.dumps(row, default=float) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def _read_lines(path: Path, n_trials: int) -> dict[int, dict[str, Any]]:
    """The trials logged in ``trials.jsonl``: which trials finished (their scores are recomputed).

    A line that is not a JSON object with an integer ``trial`` in range (cut by a crash,
    edited, binary garbage) is skipped, and its trial is scored from its folder again.
    """
    rows: dict[int, dict[str, Any]] = {}
    if path.is_file():
        text = path.read_bytes().decode("utf-8", errors="replace")
        for line in text.splitlines():
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by a crash: its trial is re-scored from its folder
            k = r.get("trial") if isinstance(r, dict) else None
            if isinstance(k, int) and not isinstance(k, bool) and 0 <= k < n_trials:
                rows[k] = r
    return rows


def run_sweep(spec: SweepSpec, output: str | Path | None = None, engine: str = "local",
              address: str | None = None, cpus_per_task: float = 1.0, progress: bool = True,
              total_timesteps: int | None = None, overwrite: bool = False) -> list[dict[str, Any]]:
    """Run (or resume) the sweep; return the finished trials' rows, best first.

    The folder follows :func:`pneumatic_env.outdir.prepare_output_dir`: new or empty, or
    holding this same sweep (resumed), or ``overwrite`` (removes only the sweep's files).
    """
    out = Path(output or spec.output)
    trials = trial_params(spec)
    record = _spec_record(spec, trials, total_timesteps)
    saved = out / "sweep.yaml"
    same = False
    if saved.is_file() and not overwrite:
        try:
            old = read_yaml(saved, "sweep.yaml")
        except ConfigError as exc:
            raise ConfigError(f"{saved}: unreadable ({exc}); cannot tell which sweep this folder holds: choose "
                              "another --output, or pass --overwrite to start it again") from exc
        if old != yaml.safe_load(yaml.safe_dump(record, sort_keys=False)):
            raise ConfigError(f"{out}: holds another sweep (its sweep.yaml differs from {spec.path} with these "
                              "options); resume with the same file and options, or choose another --output")
        same = True
    out = prepare_output_dir(out, overwrite, SWEEP_OUTPUTS, resume=same)
    if not same:
        write_text(saved, yaml.safe_dump(record, sort_keys=False))
    base = _base_mapping(spec)
    jobs = [(k, trial_config(spec, k, t, base, total_timesteps), out / f"trial_{k}") for k, t in enumerate(trials)]
    log = out / "trials.jsonl"
    logged = _read_lines(log, len(trials))
    for k, _, folder in jobs:  # a logged score is never trusted: recomputed from the trial's folder
        if k in logged:
            if not (folder / "summary.json").is_file():
                del logged[k]  # logged, but its folder is gone or unfinished: trained again
                continue
            fresh = {"trial": k, "params": trials[k], "metric": spec.metric, **score_run(folder, spec.metric),
                     "folder": str(folder)}
            if any(logged[k].get(f) != fresh[f] for f in ("params", "metric", "score")):
                print(f"note: {log}: trial {k}'s line differs from its folder's figures (edited?); "
                      "using the figures recomputed from the folder")
            logged[k] = fresh

    def land(k: int, folder: Path, summary: dict[str, Any]) -> None:
        row = {"trial": k, "params": trials[k], "metric": spec.metric, **score_run(folder, spec.metric),
               "folder": str(folder)}
        _append_line(log, row)
        logged[k] = row
        _write_results(out, spec, trials, logged)

    try:
        run_trainings(jobs, engine, address, cpus_per_task, progress, on_done=land)
    finally:
        # trials finished in an earlier run whose line was lost (a crash between the folder's
        # rename and the append) are scored from their folders; nothing finished is dropped
        for k, _, folder in jobs:
            if k not in logged and (folder / "summary.json").is_file():
                land(k, folder, {})
        _write_results(out, spec, trials, logged)
    return sorted(logged.values(), key=lambda r: (r["score"], r["trial"]))


def _write_results(out: Path, spec: SweepSpec, trials: Sequence[dict[str, Any]], rows: dict[int, dict[str, Any]]
                   ) -> None:
    order = sorted(rows.values(), key=lambda r: (r["score"], r["trial"]))
    pkeys = list(spec.parameters)
    figs = ["score", *METRICS, "timesteps", "wall_time_s"]
    write_csv(out / "results.csv", ([i + 1, r["trial"], *(json.dumps(r["params"][k]) for k in pkeys),
                                     *(r[f] for f in figs)] for i, r in enumerate(order)),
              ["rank", "trial", *pkeys, *figs])
    head = ["rank", "trial", *pkeys, f"score ({spec.metric})", *(m for m in METRICS if m != spec.metric)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, r in enumerate(order):
        cells = [str(i + 1), str(r["trial"]), *(json.dumps(r["params"][k]) for k in pkeys), f"{r['score']:.4f}",
                 *(f"{r[m]:.4f}" for m in METRICS if m != spec.metric)]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"{len(rows)} of {len(trials)} trials finished; score = {spec.metric}: {METRICS[spec.metric]}; "
              "lower is better. Errors in N, from each trial's final validation."]
    write_text(out / "results.md", "\n".join(lines) + "\n")


# ---- CLI --------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pneumatic-force sweep``."""
    parser.add_argument("--config", required=True, help="sweep file (configs/sweep/<name>.yaml)")
    parser.add_argument("--output", "-o", default=None, help="sweep folder (default: output of the file, "
                                                             "else runs/sweep_<name>)")
    parser.add_argument("--total-timesteps", type=int, default=None, help="override every trial's total_timesteps")
    parser.add_argument("--overwrite", action="store_true",
                        help="start again in a folder holding a sweep or other files: removes only the sweep's "
                             "files (sweep.yaml, trials.jsonl, results.*, the trials' run files)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_engine_arguments(parser, "trial")


def main(args: argparse.Namespace) -> int:
    """Entry point of ``pneumatic-force sweep`` (``pneumatic_env.cli.main`` has set
    ``OMP_WAIT_POLICY=PASSIVE`` before this module, which loads torch, was imported).
    """
    if args.total_timesteps is not None and args.total_timesteps <= 0:
        raise ConfigError(f"--total-timesteps={args.total_timesteps}: must be > 0")
    if not (math.isfinite(args.cpus_per_task) and args.cpus_per_task > 0):
        raise ConfigError(f"--cpus-per-task={args.cpus_per_task}: must be > 0")
    spec = load_sweep(args.config)
    engine = check_engine(args.engine, args.address)
    rows = run_sweep(spec, args.output, engine, args.address, args.cpus_per_task, not args.no_progress,
                     args.total_timesteps, overwrite=getattr(args, "overwrite", False))
    out = Path(args.output or spec.output)
    print((out / "results.md").read_text())
    best = rows[0] if rows else None
    print(json.dumps({"trials": len(rows), "best_trial": best["trial"] if best else None,
                      "best_score": best["score"] if best else None, "output_dir": str(out)}, default=float))
    return 0
