"""``pneumatic-force benchmark``: its arguments and its entry point.

:func:`add_arguments` declares the options (docs/benchmark.md), :func:`main` validates them
into a plan (:func:`~evaluation.benchmark.plan.prepare`), runs it
(:func:`~evaluation.benchmark.pipeline.run`) and prints the tables, the calibration summary
and, with ``--policy``, the verdict.  ``--task position`` hands over to
:mod:`evaluation.position_benchmark`.  Nothing heavy is imported here (matplotlib only when the
figures are drawn, Ray only with ``--engine ray``).
"""

from __future__ import annotations

import argparse

from evaluation.benchmark.pipeline import run
from evaluation.benchmark.plan import DEFAULT_OUT, is_paper_rig, prepare
from evaluation.benchmark.report import format_tables
from evaluation.benchmark.suite import (
    CONTROLLER_IDS,
    DEFAULT_DURATION,
    DEFAULT_WINDOW_START,
    POLICY_ID,
    SCENARIO_GROUPS,
)
from evaluation.position_benchmark import main as position_main
from evaluation.verdict import format_verdict
from pneumatic_env.engines import add_engine_arguments
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import add_output_arguments
from pneumatic_env.terminal import fit_width

__all__ = ["add_arguments", "main"]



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
                             "configs/tuned/; design1_adaptive = design1_tuned with its beta_n corrected online, "
                             "docs/controllers.md); default design1,design2; with --policy also design1_tuned and "
                             "design1_adaptive when the preset has their tuned gains (configs/tuned/)")
    parser.add_argument("--policy", default=None, metavar="PATH",
                        help="a saved learned policy folder (agents.policy.load_policy) or the name of "
                             "a shipped one (residual_anticipate, the one shipped as the best), row id 'policy'")
    parser.add_argument("--policy-base", default="file", choices=("file", "preset", "trained"),
                        help="the policy's base controller gains: as its policy file says (default; "
                             "base.follows_preset), the preset's own tuned design1_adaptive gains (preset), or the "
                             "gains it was trained with (trained); always on the preset's nominal model")
    parser.add_argument("--scenarios", default="paper",
                        help=f"comma list of groups ({', '.join(SCENARIO_GROUPS)}) or scenario ids "
                             "(e.g. sine_90N_2Hz, triangle_90N_1Hz); default paper")
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION,
                        help=f"simulated time per scenario [s] (default {DEFAULT_DURATION:g})")
    parser.add_argument("--window-start", type=float, default=DEFAULT_WINDOW_START,
                        help=f"metrics over t >= this [s] (default {DEFAULT_WINDOW_START:g})")
    add_output_arguments(parser, "output directory (default out/benchmark; --out is the old spelling)", default=DEFAULT_OUT,
                         overwrite_help="replace the results in a non-empty output folder (only the files the "
                                        "benchmark writes); without it a non-empty folder is refused before any "
                                        "compute (the default folder moves on to out/benchmark_2, ...)")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--task", choices=("force", "position"), default="force",
                        help="force: the paper benchmark (default); position: the position benchmark "
                             "(evaluation.position_benchmark, docs/position.md)")
    add_engine_arguments(parser, "chunk of plants")
    parser.add_argument("--chunk-plants", type=int, default=None, metavar="N",
                        help="plants per Ray task (default: about 4 tasks per CPU of the cluster)")


def main(args: argparse.Namespace) -> int:
    """Validate, run, write the outputs, print the tables; 0 on success."""
    if getattr(args, "task", "force") == "position":
        if getattr(args, "engine", "local") != "local":
            raise ConfigError("--engine ray runs the force benchmark only (not --task position)")
        return position_main(args)
    plan = prepare(args)
    results = run(plan)
    print(fit_width(format_tables(results)))  # tables split to 100 columns
    print(f"\nNominal model of the controllers: {plan.nominal.summary()}")
    print(f"Plants: {results['seed_role']}")
    pinfo = results["controllers"].get(POLICY_ID)
    if pinfo:
        diff = pinfo["base_controller"]["training_nominal_differs"]
        what = (", ".join(diff) if isinstance(diff, dict) and diff else "nothing") if isinstance(diff, dict) else diff
        bc = pinfo["base_controller"]
        trained = bc.get("trained_on") or {}
        print(f"The policy's base {bc['class']} runs on that model with gains from {bc.get('gains_from')}; it was "
              f"trained on {trained.get('controller', 'its stored base')} with gains {trained.get('gains')} "
              f"(preset {trained.get('preset', 'not recorded')}); the policy's training rig's nominal model differs "
              f"in: {what}")
    cal = results["calibration"]
    checks = [c for c in cal["checks"] if c["passed"] is not None]
    if checks and not is_paper_rig(plan.preset_path):
        print(f"\nCalibration against the paper's bands: not applied (preset {plan.preset!r} is not the paper's "
              "rig, configs/paper_rig.yaml; the bands are meant for it)")
    elif checks:
        n_ok = sum(1 for c in checks if c["passed"])
        print(f"\nCalibration: {n_ok} of {len(checks)} checks pass (details in report.md)")
        for c in checks:
            if not c["passed"]:
                print(f"  FAIL {c['name']}: {c['detail']}")
    if results.get("verdict") is not None:
        print("\n" + fit_width(format_verdict(results["verdict"])))
    print(f"\nWrote {plan.out / 'results.json'}, results.csv, report.md"
          + (f" and {len(results['figures'])} figures" if results["figures"] else ""))
    return 0
