"""The benchmark's plan: every argument validated (and the policy loaded) before any work.

:func:`prepare` turns the parsed ``pneumatic-force benchmark`` arguments into a
:class:`BenchmarkPlan`, refusing a bad value with an error naming it (unknown scenario or
controller, bad plant count or seed, a window that does not fit the run or the control
period, a missing preset, tuned-gains file or policy, an output folder holding another run)
before any rollout; :func:`evaluation.benchmark.pipeline.run` then executes it.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from evaluation.benchmark.run import load_policy_arg, window_steps
from evaluation.benchmark.suite import resolve_controllers, resolve_scenarios
from evaluation.scenarios import Scenario
from evaluation.strongest import default_rows, policy_has_preview
from pneumatic_env.config import EnvConfig, load_config, preset_path
from pneumatic_env.controllers.factory import TUNED_IDS
from pneumatic_env.controllers.nominal import (
    base_controller_id,
    nominal_model,
)
from pneumatic_env.controllers.tuned import tuned_design1, tuned_path
from pneumatic_env.engines import check_engine
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import prepare_output_dir

__all__ = ["BenchmarkPlan", "DEFAULT_OUT", "BENCHMARK_OUTPUTS", "prepare", "is_paper_rig"]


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
    nominal: Any = None  # pneumatic_env.controllers.nominal.NominalModel of the preset
    engine: str = "local"  # "ray": evaluation.benchmark.distributed (Ray tasks by plant chunks)
    address: str | None = None
    cpus_per_task: float = 1.0
    chunk_plants: int | None = None
    policy_preview: bool | None = None  # the policy's observation shows the reference ahead (None: no policy)


#: the default output folder; when it already holds results a fresh ``out/benchmark_N`` is used
DEFAULT_OUT = "out/benchmark"
#: what the benchmark writes into its folder (``--overwrite`` replaces these, nothing else)
#: (glob patterns: a user's own file inside figures/ stays)
BENCHMARK_OUTPUTS = ("results.json", "results.csv", "report.md", "figures/fig*_*.png", "figures/tables_3_4.png")


def _positive_int(name: str, v: Any, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
        raise ConfigError(f"{name}={v!r}: must be an integer >= {lo}")
    return int(v)


def prepare(args: argparse.Namespace) -> BenchmarkPlan:
    """Validate every argument (and load the policy) before any rollout; typed errors."""
    scenarios = resolve_scenarios(args.scenarios)
    policy = load_policy_arg(args.policy) if args.policy else None
    preview = policy_has_preview(policy) if policy is not None else None
    if getattr(args, "controllers", None) is None:
        args.controllers = _default_controllers(args, preview)
    ids = resolve_controllers(args.controllers)
    n_plants = _positive_int("--plants", args.plants)
    seed = _positive_int("--seed", args.seed, lo=0)
    duration, t_start = float(args.duration), float(args.window_start)
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"--duration={args.duration}: must be > 0 s")
    if not (math.isfinite(t_start) and 0 <= t_start < duration):
        raise ConfigError(f"--window-start={args.window_start}: must lie in [0, duration={duration}) s")
    path = preset_path(args.preset)
    cfg = load_config(path)
    window_steps(duration, t_start, cfg.plant.control_period)
    choice = getattr(args, "policy_base", "file")
    if policy is not None and choice != "file":  # --policy-base preset | trained: overrides the file's choice
        base = policy.env_kwargs.get("base", "design1")
        rec = dict(policy.meta.get("base") or {"controller": base_controller_id(base), "gains": base})
        policy.meta["base"] = {**rec, "follows_preset": choice == "preset"}
    nominal = nominal_model(path)
    for cid, adaptive in TUNED_IDS.items():
        if cid in ids:  # a missing or broken gains file fails here, before any work
            tuned_design1(path, nominal, adaptive=adaptive)
    if not ids and policy is None:
        raise ConfigError("nothing to run: give --controllers and/or --policy")
    if getattr(args, "engine", "local") == "ray" and cfg.nominal_follows:
        raise ConfigError(f"--engine ray: preset {args.preset!r} has env.nominal_follows "
                          f"{list(cfg.nominal_follows)} (the controllers' model follows each plant); "
                          "run it with the local engine")
    engine, address, cpus, chunk = _engine_args(args)
    # checked (writable, not holding another run's files) before any compute
    out = prepare_output_dir(args.out, getattr(args, "overwrite", False), BENCHMARK_OUTPUTS,
                             auto_fresh=str(args.out) == DEFAULT_OUT, option="--output")
    args.out = str(out)
    return BenchmarkPlan(
        preset=str(args.preset), preset_path=path, config=cfg, scenarios=scenarios, controller_ids=ids,
        policy_path=Path(args.policy) if args.policy else None, policy=policy, n_plants=n_plants,
        seed=seed, duration=duration, window_start=t_start, out=out, figures=not args.no_figures,
        progress=not args.no_progress, command=_command(args), nominal=nominal, engine=engine,
        address=address, cpus_per_task=cpus, chunk_plants=chunk, policy_preview=preview,
    )


def is_paper_rig(path: Any) -> bool:
    """Whether ``path`` is the shipped paper-rig preset (the one the calibration bands are for)."""
    from pneumatic_env.config import CONFIG_DIR

    try:
        return Path(path).resolve() == (CONFIG_DIR / "paper_rig.yaml").resolve()
    except (OSError, TypeError):
        return False


def _default_controllers(args: argparse.Namespace, preview: bool | None = None) -> str:
    """``design1,design2``; with ``--policy`` the classical rows of the policy's information
    (``preview``: its observation shows the reference ahead; :func:`evaluation.strongest.default_rows`)
    that the preset has tuned gains for, then ``design2``: a policy is compared with the
    strongest classical controllers that know what it knows.
    """
    if getattr(args, "policy", None):
        try:
            path = preset_path(args.preset)
            have = [c for c, a in TUNED_IDS.items() if tuned_path(path, a).exists()]
            return ",".join(default_rows(bool(preview), have))
        except ConfigError:
            pass  # an unknown preset is reported by prepare()
    return "design1,design2"


def _engine_args(args: argparse.Namespace) -> tuple[str, str | None, float, int | None]:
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

