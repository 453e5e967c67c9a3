"""``pneumatic-force identify --logs DIR [--preset RIG] --output OUT``.

Reads the excitation logs of ``pneumatic-force hardware excite`` (:mod:`.logs`), fits the
rig's uncertain parameters by replaying the logged commands through the kernel (:mod:`.fit`)
and writes a simulation preset of the identified rig with its record (:mod:`.outputs`).

``--preset``: the rig's preset, a hardware preset (``configs/hardware/``) or a simulation
preset or YAML path: the datasheet values (geometry, supply, valve size, mass) and the starting
point of the fit.  ``--spec FILE``: a YAML block ``{fit: [names], fixed: {name: value}}``
(default: :data:`~.fit.DEFAULT_FIT`, nothing fixed beyond the preset).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from ..config import CONFIG_DIR, load_config, preset_path, read_block
from ..exceptions import ConfigError
from ..params import PlantParams
from .fit import DEFAULT_FIT, FitSpec, identify_logs
from .logs import LogError, load_logs
from .outputs import OUTPUTS, preset_block, write_outputs

__all__ = ["add_arguments", "main", "rig_preset", "MAX_HELDOUT_RATIO"]

#: Held-out pressure residual / sensor noise above which a fit is refused: a model that cannot
#: replay the logs within a few noise levels is not a simulation of the rig (gauge instead of
#: absolute pressures, another rig's preset, a leak the model lacks).  A good fit reads 1.0-1.3.
MAX_HELDOUT_RATIO = 3.0
#: parameters without which no preset is written: the chambers' flow and thermodynamics that
#: every controller's model and every replay rest on (refused when fitted and not determined)
CORE = ("beta", "alpha")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pneumatic-force identify``."""
    parser.description = ("Fit a rig's uncertain plant parameters to the logs of `hardware excite`; "
                          "write OUT/identified.yaml (a preset), identification.json, report.md, a figure.")
    parser.add_argument("--logs", required=True, type=Path, help="folder written by `pneumatic-force hardware excite`")
    parser.add_argument("--preset", default="emulated", metavar="RIG",
                        help="the rig's preset: hardware (configs/hardware/) or simulation preset name, or a YAML "
                             "path; its geometry and supply are kept, its values start the fit (default: emulated)")
    parser.add_argument("-o", "--output", required=True, type=Path, help="output folder")
    parser.add_argument("--overwrite", action="store_true", help="replace this command's files in --output")
    parser.add_argument("--spec", type=Path, default=None,
                        help="YAML file {fit: [names], fixed: {name: value}} (default fit: " + ", ".join(DEFAULT_FIT) + ")")
    parser.add_argument("--fit", default=None, metavar="NAMES",
                        help="comma-separated names to fit instead of the spec's (e.g. add mass)")
    parser.add_argument("--bootstrap", type=int, default=200, help="bootstrap draws over segments (default 200)")
    parser.add_argument("--max-nfev", type=int, default=40, help="least-squares evaluations per stage (default 40)")
    parser.add_argument("--allow-misfit", action="store_true",
                        help=f"write the outputs even when the fitted model replays the held-out segments at more "
                             f"than {MAX_HELDOUT_RATIO:g} x the sensor noise (default: refused, nothing written)")
    parser.add_argument("--no-figures", action="store_true", help="skip validation.png")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def rig_preset(name: str | Path) -> tuple[PlantParams, dict[str, Any] | None, dict[str, Any] | None, str]:
    """(nominal plant, reference block, env block, source) of a hardware or simulation preset."""
    from ..hardware.config import HARDWARE_CONFIG_DIR, make_hardware_config

    try:
        hw_path: Path | None = preset_path(name, HARDWARE_CONFIG_DIR, "hardware preset")
    except ConfigError:
        hw_path = None  # not a hardware preset's name: a simulation preset's (below)
    if hw_path is not None:
        block = read_block(hw_path)
        if isinstance(block, dict) and "driver" in block:
            # a hardware preset: its own errors (a bad number names its key and value) are the answer,
            # not a retry as a simulation preset that would only complain about its sections
            hw = make_hardware_config(hw_path)
            return hw.plant, block.get("reference"), block.get("env"), str(name)
    path = preset_path(name, CONFIG_DIR, "preset")
    cfg = load_config(path)
    block = read_block(path)
    return cfg.plant, block.get("reference"), block.get("env"), str(name)


def main(args: argparse.Namespace) -> int:
    """Run ``pneumatic-force identify``; returns the exit code."""
    from ..outdir import prepare_output_dir

    t0 = time.perf_counter()
    c0 = time.process_time()
    plant, reference, env, source = rig_preset(args.preset)
    spec_d: dict[str, Any] = {}
    if args.spec is not None:
        try:
            spec_d = yaml.safe_load(Path(args.spec).read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ConfigError(f"--spec {args.spec}: {exc}") from exc
        if not isinstance(spec_d, dict):
            raise ConfigError(f"--spec {args.spec}: must be a mapping {{fit: [...], fixed: {{...}}}}")
    if args.fit:
        spec_d = {**spec_d, "fit": [n.strip() for n in args.fit.split(",") if n.strip()]}
    spec = FitSpec.from_dict(spec_d)
    if args.bootstrap < 0 or args.max_nfev < 1:
        raise ConfigError("--bootstrap must be >= 0 and --max-nfev >= 1")
    logs = load_logs(args.logs, plant)          # every check before any output is touched
    out = prepare_output_dir(args.output, overwrite=args.overwrite, outputs=OUTPUTS)
    seconds = sum(s.n for s in logs.segments) * logs.period
    print(f"identify: {len(logs.segments)} segments, {seconds:.1f} s of logs from {args.logs}; fitting "
          f"{', '.join(spec.fit)}", file=sys.stderr)
    res = identify_logs(logs, plant, spec, n_boot=args.bootstrap, max_nfev=args.max_nfev,
                        progress=not args.no_progress)
    core = [n for n in CORE if n in res.params and not res.params[n].determined]
    if core and not args.allow_misfit:
        raise LogError(f"the logs do not determine {', '.join(core)} (no segment excites the valve and the "
                       f"chambers: the recipe's spool steps and chirps at the stops); a preset from them would "
                       f"hold values the fit left at its bounds, so nothing was written (--allow-misfit writes "
                       f"anyway)")
    ratio = float(res.validation["summary"]["heldout_pressure_ratio"])
    if not (ratio <= MAX_HELDOUT_RATIO) and not args.allow_misfit:
        raise LogError(f"the fitted model replays the held-out segments at {ratio:.3g} x the sensor noise (a good "
                       f"fit: 1.0-1.3; refused above {MAX_HELDOUT_RATIO:g}): these logs are not reproduced by this "
                       f"rig's model. Check that pressures are absolute Pa (not gauge), that --preset is this "
                       f"rig's datasheet, and the rig for leaks (a valve with an overlap or leakage: fit the valve "
                       f"characteristic, docs/identification.md); nothing was written (--allow-misfit writes anyway)")
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0  # every thread of this process (numba's workers included)
    command = "pneumatic-force identify " + " ".join(shlex.quote(a) for a in sys.argv[2:]) \
        if len(sys.argv) > 1 and sys.argv[1] == "identify" else "pneumatic-force identify --logs " + str(args.logs)
    record = {
        "command": command,
        "logs": str(args.logs),
        "preset": source,
        "n_segments": len(logs.segments),
        "seconds": seconds,
        "heldout": [s.name for s in logs.segments if s.holdout],
        "spec": {"fit": list(spec.fit), "fixed": spec.fixed},
        "parameters": {n: p.to_dict() for n, p in res.params.items()},
        "valve_null_offset_m": res.offset,
        "valve_null_offset_V": res.offset / plant.spool_max * 5.0,
        "correlations": res.correlations,
        "warnings": res.warnings,
        "residuals": res.residuals,
        "validation": res.validation,
        "stages": res.stages,
        "noise": {k: v for k, v in res.traces["noise"].items()},
        "wall_s": wall,
        "cpu_s": cpu,
    }
    preset = preset_block(res, plant, reference, env, spec, str(args.logs))
    write_outputs(out, res, record, preset, figures=not args.no_figures)
    for w in res.warnings:
        print(f"warning: {w}", file=sys.stderr)
    print(f"{'parameter':20s} {'value':>12s}   95 % interval")
    for n, p in res.params.items():
        lo, hi = p.ci
        print(f"{n:20s} {p.value:12.5g}   {lo:.5g} .. {hi:.5g}{'' if p.determined else '   NOT DETERMINED'}")
    v = res.validation["summary"]
    print(f"held-out pressure residual / sensor noise: {v['heldout_pressure_ratio']:.3f}")
    print(f"identify: wrote {', '.join(n for n in OUTPUTS if (out / n).exists())} to {out} in {wall:.1f} s "
          f"({cpu:.1f} s of CPU)")
    return 0


if __name__ == "__main__":
    p = argparse.ArgumentParser(prog="python -m pneumatic_env.identification.cli")
    add_arguments(p)
    sys.exit(main(p.parse_args()))
