"""``pneumatic-force synthesize``: LMI gain synthesis, poles and D-region plots.

Runs :func:`baselines.lmi.run_synthesize` on the nominal plant of an env preset and prints
the synthesised Design 1 gain ``K`` [1/s^2, 1/s], its Lyapunov matrix ``P`` (trace 1), the
closed-loop poles [rad/s] at both ends of the beta~ range of Table 2, the same for the
paper's ``K = [177.8, 74.9]``, then the Design 2 envelope and gains, then the gain and phase
margins of both designs' loops on the linearized plant
(:func:`baselines.linear_control.margins_report`).  Writes into ``--out``:

* ``dregion_design1.png``: the D-region with the pole loci of the synthesised and the
  paper's ``K`` over beta~ in [0.1068, 1.8933],
* ``dregion_design2.png``: the same for Design 2 over its envelope of ``b = beta h``,
* ``synthesis.json``: everything printed, machine-readable.

The plant (the ``plant`` of the preset's ``default`` block; its ``randomize`` block is
ignored) only enters Design 2, whose input gain ``beta h`` depends on the geometry and the
supply; Design 1's uncertainty is the dimensionless beta~ = beta / beta_n of Table 2.

Example::

    python -m pneumatic_env.cli synthesize --config paper_rig --out synthesis
    python -m pneumatic_env.cli synthesize --objective fastest_decay --lambda-min -200
"""

from __future__ import annotations

import argparse
import math
import os
from typing import Any

from baselines.linear_control import margins_report
from pneumatic_env.config import load_config
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import add_output_arguments, prepare_output_dir, write_json

__all__ = ["add_arguments", "main", "OBJECTIVES", "build_region"]

#: The objectives of :func:`baselines.lmi.synthesize_gains` (kept here so that building the
#: parser does not import cvxpy; a test checks it equals ``baselines.lmi.Objective``).
OBJECTIVES: tuple[str, ...] = ("feasibility", "fastest_decay", "min_gain")
#: Paper Sec. 6 D-region: lambda_min, lambda_max [rad/s], minimum damping ratio [-].
PAPER_REGION: tuple[float, float, float] = (-120.0, -2.0, 0.7)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``synthesize`` options to ``parser``."""
    parser.add_argument(
        "--preset", "--config", dest="config", default="paper_rig", metavar="C",
        help="env preset name (configs/<C>.yaml) or path to a YAML file; the plant of its "
             "'default' block is the nominal plant (default: paper_rig; --config is the old spelling)",
    )
    add_output_arguments(parser, "directory for dregion_design1.png, dregion_design2.png and synthesis.json "
                         "(created if missing; default: ./synthesis, or a fresh ./synthesis_2 ... when it holds "
                         "results; --out is the old spelling)", default="synthesis", metavar="DIR")
    parser.add_argument(
        "--objective", default="feasibility", choices=OBJECTIVES,
        help="feasibility: a gain deep inside the LMI set (largest common slack); "
             "fastest_decay: the largest guaranteed decay rate over the beta~ range; "
             "min_gain: the smallest gain norm (default: feasibility)",
    )
    parser.add_argument(
        "--lambda-min", type=float, default=None, metavar="RAD_S",
        help=f"left edge of the D-region strip, rad/s (default: paper {PAPER_REGION[0]:g})",
    )
    parser.add_argument(
        "--lambda-max", type=float, default=None, metavar="RAD_S",
        help=f"right edge of the strip, rad/s, < 0 (default: paper {PAPER_REGION[1]:g})",
    )
    parser.add_argument(
        "--min-damping", type=float, default=None, metavar="ZETA",
        help="smallest damping ratio of the conic sector, in (0, 1); theta = arccos(ZETA) "
             f"(default: paper {PAPER_REGION[2]:g})",
    )


def build_region(lambda_min: float | None, lambda_max: float | None,
                 min_damping: float | None) -> Any:
    """Build the :class:`baselines.lmi.DRegion` of the options (``None``: the paper value).

    Raises :class:`~pneumatic_env.exceptions.ConfigError` for a damping ratio outside (0, 1)
    and :class:`~pneumatic_env.exceptions.InfeasibleRegionError` for an ill-formed strip.
    """
    from baselines.lmi import (
        DRegion,  # cvxpy (heavy): kept off the import of this module (pneumatic-force --help)
    )

    lo = PAPER_REGION[0] if lambda_min is None else lambda_min
    hi = PAPER_REGION[1] if lambda_max is None else lambda_max
    zeta = PAPER_REGION[2] if min_damping is None else min_damping
    if not (math.isfinite(zeta) and 0.0 < zeta < 1.0):
        raise ConfigError(f"--min-damping={zeta}: a damping ratio strictly between 0 and 1")
    return DRegion(lo, hi, math.acos(zeta))


def main(args: argparse.Namespace) -> int:
    """Run the synthesis, print the report, write the figures and ``synthesis.json``."""
    from baselines.lmi import run_synthesize  # cvxpy (heavy): kept off pneumatic-force --help

    plant = load_config(args.config).plant
    region = build_region(args.lambda_min, args.lambda_max, args.min_damping)
    # the shared output rule (pneumatic_env.outdir): checked, created and locked before any compute
    out = prepare_output_dir(args.out, getattr(args, "overwrite", False),
                             ("dregion_design1.png", "dregion_design2.png", "synthesis.json"),
                             auto_fresh=str(args.out) == "synthesis")
    print(f"nominal plant from config {args.config!r}")
    report = run_synthesize(plant, os.fspath(out), region, args.objective)
    report["config"] = str(args.config)
    report["margins"] = margins_report(plant, report)
    print("Loop margins (plant linearized at 0 N, valve centred, balance pressure; broken at the spool):")
    for name, m in report["margins"].items():
        print(f"  {name}: gain margin {m['gain_margin_db']:.1f} dB at {m['phase_crossover_hz']:.1f} Hz, "
              f"phase margin {m['phase_margin_deg']:.1f} deg at {m['gain_crossover_hz']:.1f} Hz")
    path = out / "synthesis.json"
    write_json(path, report, default=None)
    for fig in report.get("figures", []):
        print(f"wrote {fig}")
    print(f"wrote {path}")
    return 0
