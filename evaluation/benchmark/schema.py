"""results.json: its layout (docs/benchmark.md), the rows, the file's content, writing and reading.

:func:`build_rows` turns a run's per-plant arrays into one row per scenario x controller (the
statistics over plants beside the paper's numbers); :func:`results_dict` assembles the whole
file (command, config, controllers, scenarios, plants, rows, calibration, versions);
:func:`write_results` writes ``results.json`` and ``results.csv``; :func:`read_results` loads
a results.json and checks it against the layout (:func:`check_results_schema`).
:data:`RESULTS_SCHEMA_VERSION` changes whenever the layout does.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import math
import platform
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from evaluation.benchmark.checks import BANDS, Check
from evaluation.benchmark.plan import BenchmarkPlan
from evaluation.benchmark.run import SuiteResult
from evaluation.benchmark.suite import POLICY_ID
from evaluation.strongest import BASE_ID
from pneumatic_env.config import CONFIG_DIR, EnvConfig, config_from_dict
from pneumatic_env.controllers.factory import TUNED_IDS
from pneumatic_env.controllers.nominal import (
    nominal_from_config,
    policy_base_follows_preset,
    preset_base,
)
from pneumatic_env.controllers.tuned import load_tuned, tuned_path
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.jsonable import jsonable
from pneumatic_env.outdir import write_csv, write_text
from pneumatic_env.params import PlantParams
from pneumatic_env.seeds import seed_role

__all__ = ["RESULTS_SCHEMA_VERSION", "build_rows", "check_results_schema", "results_dict", "write_results",
           "read_results", "load_config_block"]

#: Version of the results.json layout (docs/benchmark.md).
RESULTS_SCHEMA_VERSION = 1

# ---- rows ---------------------------------------------------------------------------------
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


# ---- the layout ---------------------------------------------------------------------------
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


# ---- the file's content ---------------------------------------------------------------------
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


def _controller_info(cid: str, obj: Any, plan: BenchmarkPlan) -> dict[str, Any]:
    if cid == POLICY_ID:
        # LoadedPolicy.meta: format, algorithm, provenance (its arrays stay out of the JSON)
        return {"class": type(obj).__name__, "path": str(plan.policy_path),
                "meta": jsonable(getattr(obj, "meta", {})), "base_controller": _policy_base_info(obj, plan)}
    if cid == "none":
        return {"class": "ZeroController", "description": "sanity row: the valve stays centred (u = 0)"}
    params = {f.name: jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.name != "nominal"}
    params["nominal"] = plan.nominal.to_json(plan.config.plant) if plan.nominal is not None else None
    if cid in TUNED_IDS:
        t = load_tuned(plan.preset_path, TUNED_IDS[cid])
        params["tuned_from"] = {"file": str(tuned_path(plan.preset_path, TUNED_IDS[cid])),
                                **{k: t.get(k) for k in ("command", "seed", "n_plants", "scenarios", "score",
                                                         "paper_gains_score")}}
    info = {"class": type(obj).__name__, "params": params}
    if cid == BASE_ID:
        info["description"] = "the policy's own base controller (its env_kwargs['base'] on this nominal model), residual zero"
    return info


def _shown(path: Path) -> str:
    """A tuned-gains file as a user reads it: ``configs/...`` for the package's presets, else the path given."""
    try:
        return str(Path("configs") / Path(path).resolve().relative_to(CONFIG_DIR.resolve()))
    except ValueError:
        return str(path)


def _policy_base_info(policy: Any, plan: BenchmarkPlan) -> dict[str, Any]:
    """What the policy's base controller ran on: the preset's nominal model, and how the policy's
    training rig's nominal model differs from it (never used here).
    """
    base, tuned_file = preset_base(policy, plan.preset_path, plan.nominal)
    info: dict[str, Any] = {
        "class": type(base).__name__,
        "params": {f.name: jsonable(getattr(base, f.name)) for f in dataclasses.fields(base) if f.name != "nominal"},
        "nominal": plan.nominal.to_json(),
        # what it runs on here: the preset's tuned gains (file named) or the policy's own
        "gains_from": (_shown(tuned_path(plan.preset_path, True).parent / tuned_file) if tuned_file else
                       "the policy file (its training base's gains)" + (
                           ": the policy's base follows the preset, but the preset has no tuned gains file "
                           f"({_shown(tuned_path(plan.preset_path, True))})" if policy_base_follows_preset(policy)
                           else "")),
        # what the policy file says it was trained on (controller, gains, tuned file, preset)
        "trained_on": jsonable((getattr(policy, "meta", None) or {}).get("base")
                                or {"gains": jsonable(policy.env_kwargs.get("base", "design1")),
                                    "note": "not recorded by this policy file"}),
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
    return config_from_dict(block)



def results_dict(plan: BenchmarkPlan, plants: Sequence[PlantParams], seeds: Sequence[int], ctrls: dict[str, Any],
                 rows: list[dict[str, Any]], checks: list[Check], figures: list[tuple[str, str]],
                 verdict: dict[str, Any] | None, engine: dict[str, Any]) -> dict[str, Any]:
    """The content of results.json (checked against the layout before it is returned).

    ``ctrls``: id -> controller object (or the loaded policy under "policy"); ``figures``:
    (title, relative path) pairs; ``engine``: the engine's info (its ``diagnostics`` left out).
    """
    cfg = plan.config
    rand_fields = sorted(cfg.randomize)
    results = {
        "schema": "pneumatic-force benchmark results",
        "schema_version": RESULTS_SCHEMA_VERSION,
        "command": plan.command,
        "preset": plan.preset,
        "preset_path": str(plan.preset_path),
        "config": jsonable(cfg),
        "seed": plan.seed,
        "n_plants": plan.n_plants,
        "duration_s": plan.duration,
        "window_s": [plan.window_start, plan.duration],
        "control_period_s": plants[0].control_period,
        "controllers": {c: _controller_info(c, o, plan) for c, o in ctrls.items()},
        "scenarios": [{"id": s.id, "kind": s.kind, "amplitude_N": s.amplitude, "frequency_Hz": s.frequency,
                       "tables": list(s.tables), "figure": s.figure, "suite": s.suite,
                       "description": s.describe(), "reference": jsonable(s.reference()),
                       "plant_overrides": s.overrides()} for s in plan.scenarios],
        "plants": [{"index": i, "noise_seed": sd,
                    "randomized": {k: jsonable(getattr(p, k)) for k in rand_fields}}
                   for i, (p, sd) in enumerate(zip(plants, seeds, strict=True))],
        "rows": rows,
        "calibration": {
            "bands": dict(BANDS),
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
    return results


def write_results(out: Path, results: dict[str, Any]) -> None:
    """Write ``out/results.json`` and ``out/results.csv`` (the rows without the per-plant lists)."""
    write_text(out / "results.json", json.dumps(results, indent=1) + "\n")
    _write_csv(out / "results.csv", results["rows"])


def read_results(path: str | Path) -> dict[str, Any]:
    """Load a results.json (or the folder holding one) and check it against the layout.

    A missing or unreadable file, invalid JSON or a departure from the layout is a
    :class:`~pneumatic_env.exceptions.ConfigError` naming the file and the problem.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "results.json"
    try:
        data = json.loads(p.read_text())
    except OSError as exc:
        raise ConfigError(f"{p}: cannot be read: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{p}: not valid JSON: {exc}") from exc
    try:
        check_results_schema(data)
    except ValueError as exc:
        raise ConfigError(f"{p}: {exc}") from exc
    return data


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    cols = [k for k in rows[0] if k != "per_plant"]
    write_csv(path, ([" ".join(r[c]) if c == "tables" else ("" if r[c] is None else r[c]) for c in cols]
                     for r in rows), cols)

