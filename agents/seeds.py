"""``pneumatic-force train --seeds 0,1,2``: one training per seed and their aggregate.

    pneumatic-force train --config configs/train/tiny.yaml --seeds 0,1,2 --output runs/tiny_seeds
                          [--engine local|ray] [--address ADDR] [--cpus-per-task N]

Every seed is the same training config with ``seed`` replaced (the model seed; training env
i is seeded ``seed + i``, exactly as a single ``train --seed S``), trained into its own run
folder ``<output>/seed_<S>/`` (the layout of :mod:`agents.train`).  The validation set
(plants from ``validation.plant_seed``, noise seeds ``validation.noise_seed0 + i``) does
not depend on the seed, so the seeds' validation curves are comparable point by point.

Engines (:func:`run_trainings`, shared with :mod:`agents.sweep`):

* ``local``: the seeds one after the other in this process, as a plain ``train`` does;
* ``ray``: one Ray task per seed with ``--cpus-per-task`` CPUs.  The task imports the
  project inside the worker (registering the envs), trains into a temporary folder on the
  worker's machine and returns that folder as bytes through the object store; the head
  node unpacks it into ``<output>/seed_<S>/``.  No shared file system is needed, but the
  training config's env preset must be a preset name (``wide``) or a file that exists at the
  same path on every worker.

A seed whose folder holds a ``summary.json`` is finished and is not trained again (a rerun
of the same command only trains what is missing); a folder left by an interrupted training
(no ``summary.json``) is kept as ``seed_<S>.interrupted/`` and the seed is trained afresh.
A finished folder made with a different config is refused (ConfigError), never
overwritten.

The aggregate, in ``<output>/``:

* ``seeds.json``: the seeds, their folders, each seed's final figures, per figure the mean,
  the sample standard deviation and the 95 % interval, and the validation curves;
* ``seeds_table.md`` / ``seeds_table.csv``: one row per seed with its final validation
  figures (the paper metrics on the validation set, errors in N: mean rms and peak force
  error, rms ratio to Design 1, best rms, and the mean rms/peak per validation reference),
  then the mean and the interval;
* ``seeds_validation.png``: validation rms and peak error vs agent steps, each seed thin,
  the mean thick with its 95 % band, Design 1 dashed.

The interval is Student's t interval for the mean over seeds, two-sided 95 %:
``mean +- t_{0.975, n-1} s / sqrt(n)`` with ``s`` the sample standard deviation
(ddof = 1) of the n seeds' values; it assumes the seeds' values are independent draws
from a roughly normal distribution, and is undefined (reported null) for n = 1.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import stats
from tqdm.auto import tqdm

from agents.checkpoints import RUN_PATTERNS, _holds_run
from pneumatic_env.engines import (
    TASK_RETRIES,
    check_engine,
    gather,
    pack_folder,
    ray_session,
    unpack_folder,
    worker_threads,
)
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import prepare_output_dir, save_figure, write_csv, write_json, write_text
from pneumatic_env.textfile import read_json, read_yaml

__all__ = [
    "parse_seeds",
    "t_interval",
    "run_trainings",
    "train_seeds",
    "aggregate_seeds",
    "final_figures",
    "CONFIDENCE",
    "main_seeds",
]

#: Confidence level of the intervals over seeds.
CONFIDENCE = 0.95
#: what ``train --seeds`` writes into its folder (``--overwrite`` removes these globs, nothing else)
SEEDS_OUTPUTS = ("seeds.json", "seeds_table.csv", "seeds_table.md", "seeds_validation.png",
                 *(f"seed_*/{pat}" for pat in RUN_PATTERNS), *(f"seed_*.interrupted/{pat}" for pat in RUN_PATTERNS),
                 *(f"seed_*.tmp/{pat}" for pat in RUN_PATTERNS))


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``--seeds``: a comma list of distinct integers >= 0 (``0,1,2``)."""
    out: list[int] = []
    for tok in str(text).split(","):
        tok = tok.strip()
        if not tok:
            continue
        try:
            s = int(tok)
        except ValueError as exc:
            raise ConfigError(f"--seeds {text!r}: {tok!r} is not an integer") from exc
        if s < 0:
            raise ConfigError(f"--seeds {text!r}: seed {s} must be >= 0")
        if s in out:
            raise ConfigError(f"--seeds {text!r}: seed {s} given twice")
        out.append(s)
    if not out:
        raise ConfigError(f"--seeds {text!r}: no seed given (e.g. --seeds 0,1,2)")
    return out


def t_interval(values: Sequence[float], confidence: float = CONFIDENCE) -> dict[str, Any]:
    """Mean, sample std (ddof 1) and Student's t interval of the mean of ``values``.

    ``{"n", "mean", "std", "half_width", "low", "high"}``; std and the interval are None for
    fewer than 2 values (no spread can be estimated).
    """
    v = np.asarray([float(x) for x in values], dtype=float)
    n = int(v.size)
    out: dict[str, Any] = {"n": n, "mean": float(v.mean()) if n else None, "std": None,
                           "half_width": None, "low": None, "high": None}
    if n >= 2:
        s = float(v.std(ddof=1))
        hw = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * s / math.sqrt(n))
        out.update(std=s, half_width=hw, low=out["mean"] - hw, high=out["mean"] + hw)
    return out


# ---- one training, in this process or in a Ray worker ------------------------------------
def _train_task(cfg: Any, num_cpus: float) -> dict[str, Any]:
    """Train ``cfg`` in a worker into a temporary folder; return its summary and bytes."""
    from pneumatic_env.threads import omp_passive_default

    omp_passive_default()  # before torch loads in this worker (see agents.train_cli)
    import pneumatic_env  # noqa: F401  (registers the envs, numba cache folder)
    from agents.train import train

    worker_threads(num_cpus)
    with tempfile.TemporaryDirectory(prefix="pneumatic-train-") as tmp:
        t0 = time.time()
        summary = train(cfg, Path(tmp) / "run", progress_bar=False, verbose=0)
        return {"summary": summary, "folder": pack_folder(Path(tmp) / "run"), "host": socket.gethostname(),
                "pid": os.getpid(), "task_wall_s": time.time() - t0}


def _absolute_env_preset(cfg: Any) -> Any:
    """``env.config`` given as a relative YAML path, made absolute (a Ray worker has another cwd)."""
    p = Path(cfg.env.config)
    if p.suffix in (".yaml", ".yml") and p.is_file() and not p.is_absolute():
        return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, config=str(p.resolve())))
    return cfg


def _finished(dest: Path) -> bool:
    """A finished run folder: its ``summary.json`` is a readable JSON object.

    A corrupted one (cut, edited into garbage) says so; the folder is then set aside as
    ``.interrupted`` and the run trained again.
    """
    sj = dest / "summary.json"
    if not sj.is_file():
        return False
    try:
        ok = isinstance(read_json(sj, "summary"), dict)
    except ConfigError as exc:
        print(f"note: {exc}; training {dest.name} again (the folder is kept as {dest.name}.interrupted)")
        return False
    if not ok:
        print(f"note: {sj}: not a training summary; training {dest.name} again")
    return ok


def _check_same_config(dest: Path, cfg: Any) -> None:
    saved = dest / "train_config.yaml"
    if saved.is_file():
        try:
            old = read_yaml(saved, "train_config.yaml")
        except ConfigError as exc:
            old = exc
        if not isinstance(old, dict):
            raise ConfigError(f"{saved}: unreadable or not a training config; cannot tell which config made this "
                              f"finished run: remove the folder {dest} (or choose another --output) to train it again")
        new = yaml.safe_load(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
        if old != new:
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise ConfigError(f"{dest}: a finished run of another config (differs in {diff}); "
                              "choose another --output or remove that folder")


def _set_aside(dest: Path) -> None:
    """Keep an unfinished attempt (``<dest>`` or ``<dest>.tmp``) as ``<dest>.interrupted``.

    An older ``.interrupted`` folder is replaced: only the latest attempt is kept.
    """
    for cand in (dest.with_name(dest.name + ".tmp"), dest):
        if cand.exists():
            aside = dest.with_name(dest.name + ".interrupted")
            if aside.exists():
                shutil.rmtree(aside)
            cand.rename(aside)


def run_trainings(jobs: Sequence[tuple[Any, Any, Path]], engine: str = "local", address: str | None = None,
                  cpus_per_task: float = 1.0, progress: bool = True,
                  on_done: Callable[[Any, Path, dict[str, Any]], None] | None = None) -> dict[Any, dict[str, Any]]:
    """Train every ``(key, TrainConfig, run folder)`` job that is not finished yet.

    Finished folders (a ``summary.json``) are skipped after checking they hold the same
    config; the rest train locally one by one or as Ray tasks.  A job's folder appears
    only complete: it is written as ``<folder>.tmp`` and renamed when the training ended.
    ``on_done(key, folder, summary)`` runs on this process as each job finishes (in
    completion order).  Returns key -> summary for every job, finished before or now.
    """
    out: dict[Any, dict[str, Any]] = {}
    todo = []
    for key, cfg, dest in jobs:
        dest = Path(dest)
        cfg = _absolute_env_preset(cfg)
        if _finished(dest):
            _check_same_config(dest, cfg)
            out[key] = read_json(dest / "summary.json", "summary")
        else:
            _set_aside(dest)
            todo.append((key, cfg, dest))

    def landed(key: Any, dest: Path, summary: dict[str, Any]) -> None:
        out[key] = summary
        if on_done is not None:
            on_done(key, dest, summary)

    if engine == "local":
        from agents.train import train

        # one bar over the jobs (trainings done), and each training's own step bar under it
        with tqdm(total=len(todo), unit="training", desc=f"local: {len(todo)} trainings", disable=not progress,
                  leave=False, position=0) as bar:
            for key, cfg, dest in todo:
                tmp = dest.with_name(dest.name + ".tmp")
                summary = train(cfg, tmp, progress_bar=bool(progress), verbose=1)
                summary["output_dir"] = str(dest)
                write_json(tmp / "summary.json", summary)
                tmp.rename(dest)
                landed(key, dest, summary)
                bar.update(1)
        return out
    if engine != "ray":
        raise ConfigError(f"engine {engine!r}: must be local or ray")
    if not todo:
        return out
    with ray_session(address, cpus_per_task=cpus_per_task) as ray:
        # a killed worker is re-run TASK_RETRIES times (a training is deterministic from its seed)
        remote = ray.remote(_train_task).options(num_cpus=cpus_per_task, max_retries=TASK_RETRIES)
        refs = {remote.remote(cfg, cpus_per_task): (key, cfg, dest) for key, cfg, dest in todo}
        bar = tqdm(total=sum(int(c.total_timesteps) for _, c, _ in todo), unit="step", unit_scale=True,
                   desc=f"ray: {len(todo)} trainings", disable=not progress, leave=False)

        def land_task(ref: Any, got: dict[str, Any]) -> None:  # each finished training lands at once
            key, cfg, dest = refs[ref]
            tmp = dest.with_name(dest.name + ".tmp")
            if tmp.exists():
                shutil.rmtree(tmp)
            unpack_folder(got["folder"], tmp)
            summary = dict(got["summary"])
            summary.update(output_dir=str(dest), worker={"host": got["host"], "pid": got["pid"]},
                           task_wall_s=got["task_wall_s"])
            write_json(tmp / "summary.json", summary)
            tmp.rename(dest)
            landed(key, dest, summary)
            bar.update(int(cfg.total_timesteps))

        with bar:
            gather(ray, {ref: f"training {key} -> {dest}" for ref, (key, _, dest) in refs.items()}, land_task)
    return out


# ---- seeds ---------------------------------------------------------------------------------
def _eval_curve(run: Path) -> dict[int, dict[str, float]]:
    """timesteps -> eval.csv row (the last row of a step wins: the final validation repeats it)."""
    rows: dict[int, dict[str, float]] = {}
    with (run / "eval.csv").open() as fh:
        for r in csv.DictReader(fh):
            rows[int(float(r["timesteps"]))] = {k: float(v) for k, v in r.items()}
    return rows


def _final_refs(run: Path) -> dict[str, dict[str, float]]:
    """Per validation reference, the last validation's figures (eval_refs.csv)."""
    path = run / "eval_refs.csv"
    if not path.is_file():
        return {}
    last: dict[str, dict[str, float]] = {}
    step = -1
    with path.open() as fh:
        for r in csv.DictReader(fh):
            t = int(float(r["timesteps"]))
            if t > step:
                step, last = t, {}
            if t == step:
                last[r["reference"]] = {k: float(r[k]) for k in ("peak", "d1_peak", "rms", "d1_rms")}
    return last


def final_figures(run: str | Path) -> dict[str, float]:
    """A run folder's final validation figures [N, or -- for ratios] (see the module docstring)."""
    run = Path(run)
    summary = json.loads((run / "summary.json").read_text())
    fin = summary.get("final_validation") or {}
    out = {k: float(fin[k]) for k in ("rms", "peak", "rms_ratio", "d1_rms", "d1_peak") if k in fin}
    out["best_rms"] = float(summary.get("best_validation_rms", math.nan))
    for label, r in _final_refs(run).items():
        out[f"rms [{label}]"] = r["rms"]
        out[f"peak [{label}]"] = r["peak"]
    return out


def aggregate_seeds(base: str | Path, seeds: Sequence[int], folders: Sequence[str | Path]) -> dict[str, Any]:
    """Write ``seeds.json``, ``seeds_table.md/.csv`` and ``seeds_validation.png`` into ``base``."""
    base = Path(base)
    figs = {s: final_figures(f) for s, f in zip(seeds, folders, strict=True)}
    keys = list(dict.fromkeys(k for s in seeds for k in figs[s]))
    stats = {k: t_interval([figs[s][k] for s in seeds if k in figs[s]]) for k in keys}
    curves = {s: _eval_curve(Path(f)) for s, f in zip(seeds, folders, strict=True)}
    common = sorted(set.intersection(*(set(c) for c in curves.values())))
    band = {}
    for metric in ("rms", "peak"):
        band[metric] = [dict(timesteps=t, **t_interval([curves[s][t][metric] for s in seeds])) for t in common]
    d1 = {m: float(next(iter(curves.values()))[common[0]][f"d1_{m}"]) if common else None for m in ("rms", "peak")}
    doc = {
        "seeds": list(seeds), "folders": {str(s): str(f) for s, f in zip(seeds, folders, strict=True)},
        "interval": {"confidence": CONFIDENCE, "method": "Student t interval of the mean over seeds: "
                     "mean +- t_{0.975, n-1} * s / sqrt(n), s the sample std (ddof 1); null for n < 2"},
        "per_seed": {str(s): figs[s] for s in seeds}, "stats": stats,
        "validation_curves": {"timesteps": common, "design1": d1, **band},
    }
    write_json(base / "seeds.json", doc)
    _write_table(base, seeds, figs, keys, stats)
    try:
        _plot_band(base / "seeds_validation.png", seeds, curves, common, band, d1)
    except Exception as exc:  # a plot must not lose finished trainings
        print(f"seeds_validation.png not plotted: {exc}")
    return doc


def _fmt(v: Any) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.3f}"


def _write_table(base: Path, seeds: Sequence[int], figs: dict[int, dict[str, float]], keys: list[str],
                 stats: dict[str, dict[str, Any]]) -> None:
    head = ["seed", *keys]
    rows = [[str(s), *(_fmt(figs[s].get(k)) for k in keys)] for s in seeds]
    rows.append(["mean", *(_fmt(stats[k]["mean"]) for k in keys)])
    rows.append([f"{CONFIDENCE:.0%} interval", *(f"{_fmt(stats[k]['low'])} .. {_fmt(stats[k]['high'])}"
                                                   if stats[k]["low"] is not None else "-" for k in keys)])
    write_csv(base / "seeds_table.csv", rows, head)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines += ["", f"Final validation of each seed (errors in N; rms_ratio = rms / Design 1's rms). "
              f"Interval: Student t, two-sided {CONFIDENCE:.0%}, over {len(seeds)} seeds."]
    write_text(base / "seeds_table.md", "\n".join(lines) + "\n")


def _plot_band(png: Path, seeds: Sequence[int], curves: dict[int, dict[int, dict[str, float]]],
               common: list[int], band: dict[str, list[dict[str, Any]]], d1: dict[str, float | None]) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    for ax, metric in zip(axes, ("rms", "peak"), strict=True):
        for s in seeds:
            ts = sorted(curves[s])
            ax.plot(ts, [curves[s][t][metric] for t in ts], lw=0.7, alpha=0.6, label=f"seed {s}")
        b = band[metric]
        mean = [r["mean"] for r in b]
        ax.plot(common, mean, "k-", lw=2, label=f"mean of {len(seeds)} seeds")
        if len(seeds) >= 2:
            ax.fill_between(common, [r["low"] for r in b], [r["high"] for r in b], color="k", alpha=0.15,
                            label=f"{CONFIDENCE:.0%} t-interval")
        if d1[metric] is not None:
            ax.axhline(d1[metric], ls="--", c="C3", label="Design 1")
        ax.set(xlabel="agent steps", ylabel=f"validation {metric} force error [N]", title=f"{metric} error")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, png, dpi=90)


def train_seeds(cfg: Any, seeds: Sequence[int], output: str | Path | None = None, engine: str = "local",
                address: str | None = None, cpus_per_task: float = 1.0, progress: bool = True,
                overwrite: bool = False) -> dict[str, Any]:
    """Train ``cfg`` once per seed into ``<output>/seed_<S>/`` and write the aggregate there.

    The folder: new or empty, or holding this command's seeds (a rerun trains only what is
    missing), or ``overwrite`` (removes only the seeds' files); a folder holding a single
    run is refused (:func:`pneumatic_env.outdir.prepare_output_dir`).
    """
    base = Path(output or cfg.output_dir or Path("runs") / f"{cfg.name}_seeds")
    if base.is_dir() and not overwrite:
        single = _holds_run(base)
        if single:
            raise ConfigError(f"--output {str(base)!r}: holds a single training run ({', '.join(single[:4])}); "
                              "--seeds writes one seed_<S>/ folder per seed and the aggregate beside them, which "
                              "would mix with it: choose another --output")
    mine = base.is_dir() and (any(base.glob("seed_*")) or (base / "seeds.json").is_file())
    base = prepare_output_dir(base, overwrite, SEEDS_OUTPUTS, resume=mine and not overwrite)
    jobs = [(s, dataclasses.replace(cfg, seed=int(s), output_dir=None), base / f"seed_{s}") for s in seeds]
    t0 = time.time()
    run_trainings(jobs, engine, address, cpus_per_task, progress)
    wall = time.time() - t0
    doc = aggregate_seeds(base, list(seeds), [d for _, _, d in jobs])
    doc["wall_time_s"] = wall
    doc["engine"] = engine
    write_json(base / "seeds.json", doc)
    return doc


def main_seeds(cfg: Any, args: Any) -> int:
    """``train --seeds`` (called by :func:`agents.train_cli.main`, which has read the config)."""
    if args.seeds is None:
        raise ConfigError("--engine and --address apply to --seeds runs: give --seeds S0,S1,...")
    if args.seed is not None:
        raise ConfigError("--seed and --seeds exclude each other")
    if args.resume is not None:
        raise ConfigError("--resume continues one run; it does not combine with --seeds (a rerun of the "
                          "--seeds command skips the finished seeds)")
    if not (math.isfinite(args.cpus_per_task) and args.cpus_per_task > 0):
        raise ConfigError(f"--cpus-per-task={args.cpus_per_task}: must be > 0")
    seeds = parse_seeds(args.seeds)
    engine = check_engine(args.engine, args.address)
    doc = train_seeds(cfg, seeds, args.output, engine, args.address, args.cpus_per_task,
                      progress=not args.no_progress, overwrite=getattr(args, "overwrite", False))
    base = Path(next(iter(doc["folders"].values()))).parent
    print((base / "seeds_table.md").read_text())
    print(json.dumps({"seeds": doc["seeds"], "engine": engine, "wall_time_s": doc["wall_time_s"],
                      "output_dir": str(base)}, default=float))
    return 0
