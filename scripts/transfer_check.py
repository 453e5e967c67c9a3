#!/usr/bin/env python3
"""Transfer to a rig unlike the training draws: the shipped residual vs one re-distilled on the
rig's identified draws, both against the rig's strongest classical controller, on the TRUE plant.

The recipe, each step a documented command (docs/identification.md), run in ``--work``:

1. the rig: an emulated hardware preset written here (``rig.yaml``).  The default, ``bore20_slow``,
   is outside every training draw of the shipped policy: a 20 mm bore (3.14e-4 m^2; the draws
   have 24-34 mm), a 0.3 m stroke (0.5 m), 7 bar gauge supply, a 4 mm port, a 50 Hz valve
   (80-120 Hz), dead volumes of 2.5e-5 / 2.0e-5 m^3, beta 0.45, alpha 1.2.  The identifier is
   told its datasheet (geometry, supply, port, mass), not the rest;
2. ``pneumatic-force hardware excite --in-process --unpaced`` on it, then ``pneumatic-force
   identify``: ``id/identified.yaml``, a preset of the identified rig (its ``randomize`` block
   draws each fitted parameter over its 95 % interval);
3. ``pneumatic-force tune --adaptive`` on the identified preset: the ``design1_adaptive`` gains
   the rig's strongest classical row (``design1_preview_ff``) and both policies' bases run on;
4. ``pneumatic-force distill`` with the shipped recipe (``configs/train/residual_anticipate.yaml``)
   whose ``env.config`` is the identified preset and whose base is that preset's tuned
   ``design1_adaptive`` (``base_gains: tuned_adaptive``, ``base_follows_preset: true``), by
   the recipe's 4 DAgger rounds of 3 episodes on 64 draws (``--rounds``, ``--episodes``,
   ``--n-envs``): the residual re-distilled on the identified draws;
5. every row of ``--scenarios`` on the TRUE plant (the hardware preset's emulated plant, the
   benchmark's control period), ``--noise-seeds`` sensor-noise streams, every controller on the
   identified nominal model with the identified preset's tuned gains: ``design1_adaptive``,
   ``design1_preview_ff``, the shipped policy (its base following the preset) and the
   re-distilled one, each policy beside its own base (the zero residual).

It prints the mean over rows of the mean rms [N] (all rows, jump rows, smooth rows), the mean
peak, each row against ``design1_preview_ff`` and its own base, and the rows above the base by
more than 1 % rms or 5 % peak.  Steps whose outputs exist in ``--work`` are not re-run (delete
them, or pass a new ``--work``, to start over).

    python scripts/transfer_check.py --work runs/transfer            # about 20-30 min on 2 cores
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

#: the rigs: (datasheet told to the identifier, the emulated truth it is not told)
RIGS: dict[str, tuple[dict, dict]] = {
    "bore20_slow": (
        {"area_left": 3.14e-4, "area_right": 3.14e-4, "stroke": 0.3, "supply_pressure": 801e3,
         "port_width": 0.004, "mass": 0.3, "initial_position": 0.15, "initial_pressure_left": 451e3,
         "initial_pressure_right": 451e3, "spring_position": 0.15, "motion_center": 0.15},
        {"beta": 0.45, "alpha": 1.2, "dead_volume_left": 2.5e-5, "dead_volume_right": 2.0e-5,
         "valve_frequency": 50.0, "valve_damping": 0.7, "static_friction": 50.0, "coulomb_friction": 35.0,
         "viscous_friction": 150.0, "stribeck_velocity": 0.015, "pressure_noise": 1500.0,
         "position_noise": 3.0e-5},
    ),
}
JUMPS = ("tooth", "square", "step")


def run(cmd: list[str], log: Path) -> None:
    """Run one documented command, its output into ``log``; stop with its tail if it fails."""
    print(f"$ {shlex.join(cmd)}", flush=True)
    t0 = time.perf_counter()
    with log.open("w") as f:
        rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT, cwd=REPO)
    if rc:
        sys.exit(f"step failed (exit {rc}): {shlex.join(cmd)}\n" + "".join(log.read_text().splitlines(True)[-15:]))
    print(f"  ({time.perf_counter() - t0:.0f} s; log {log})", flush=True)


def write_rig(name: str, path: Path) -> None:
    """The emulated hardware preset of rig ``name`` (configs/hardware/emulated_rig_b.yaml's
    loop, safety and emulator settings, this rig's datasheet and truth).
    """
    from pneumatic_env.params import PlantParams

    sheet, truth = RIGS[name]
    data = yaml.safe_load((REPO / "configs/hardware/emulated_rig_b.yaml").read_text())
    d = data["default"]
    d["plant"] = dict(sheet)
    geo = PlantParams(**sheet)
    d["calibration"]["x"]["gain"] = geo.stroke / 10.0  # a position sensor of the rig's stroke over 0..10 V
    d["safety"]["force_max"] = max(200.0, 0.9 * min(geo.area_left, geo.area_right) * (geo.supply_pressure - geo.exhaust_pressure))
    d["safety"]["pressure_max"] = max(650e3, geo.supply_pressure + 50e3)
    d["emulator"]["plant"] = dict(truth)
    path.write_text(f"# transfer_check's emulated rig {name!r} (scripts/transfer_check.py)\n" + yaml.safe_dump(data, sort_keys=False))


def distill_config(ident: Path, path: Path) -> None:
    """The shipped recipe on the identified preset's draws, its base on that preset's tuned gains."""
    cfg = yaml.safe_load((REPO / "configs/train/residual_anticipate.yaml").read_text())
    cfg["env"]["config"] = str(ident.resolve())
    cfg["env"]["base_gains"] = "tuned_adaptive"
    cfg["env"]["base_follows_preset"] = True
    path.write_text("# the shipped residual_anticipate recipe on an identified rig's draws (scripts/transfer_check.py)\n"
                    + yaml.safe_dump(cfg, sort_keys=False))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rig", default="bore20_slow", choices=sorted(RIGS))
    ap.add_argument("--work", default="runs/transfer", help="folder of every step's outputs (default runs/transfer)")
    ap.add_argument("--policy", default="residual_anticipate", help="the shipped policy (default residual_anticipate)")
    ap.add_argument("--seconds", type=float, default=None, help="excitation length [s] (default: the full recipe)")
    ap.add_argument("--max-nfev", type=int, default=40, help="identify: evaluations per stage (default 40)")
    ap.add_argument("--bootstrap", type=int, default=200, help="identify: bootstrap draws over segments (default 200)")
    ap.add_argument("--allow-misfit", action="store_true",
                    help="identify: keep a fit that does not replay its held-out logs (implied by a shortened fit, "
                         "--max-nfev below 40 or --seconds below the full recipe: a quick look, not a result)")
    ap.add_argument("--tune-scenarios", default="paper", help="tune: the rows the gains are tuned on (default paper)")
    ap.add_argument("--tune-max-scenarios", type=int, default=0, help="tune: keep only the first N of those rows (0: all)")
    ap.add_argument("--rounds", type=int, default=4, help="distill: DAgger rounds (default 4: the shipped recipe's)")
    ap.add_argument("--episodes", type=int, default=3, help="distill: episodes per round (default 3)")
    ap.add_argument("--n-envs", type=int, default=64, help="distill: plants side by side (default 64)")
    ap.add_argument("--steps", type=int, default=3000, help="distill: agent steps per episode (default 3000)")
    ap.add_argument("--scenarios", default="all", help="evaluation rows (default all: the benchmark's 37)")
    ap.add_argument("--max-scenarios", type=int, default=0, help="keep only the first N rows (0: all)")
    ap.add_argument("--noise-seeds", type=int, default=3, help="sensor-noise streams on the true plant (default 3)")
    args = ap.parse_args(argv)

    work = (REPO / args.work) if not Path(args.work).is_absolute() else Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    cli = [sys.executable, "-m", "pneumatic_env.cli"]
    rig, logs, ident = work / "rig.yaml", work / "logs", work / "id" / "identified.yaml"
    if not rig.exists():
        write_rig(args.rig, rig)
    if not (logs / "manifest.json").exists():
        run(cli + ["hardware", "excite", "--preset", str(rig), "--output", str(logs), "--in-process", "--unpaced",
                   "--overwrite", *(["--seconds", str(args.seconds)] if args.seconds else [])], work / "excite.log")
    misfit_ok = args.allow_misfit or args.max_nfev < 40 or args.seconds is not None
    if misfit_ok and not args.allow_misfit:
        print("a shortened identification (--max-nfev < 40 or --seconds): its fit is kept even if it does not replay "
              "the held-out logs; the table is a quick look, not a result", flush=True)
    if not ident.exists():
        run(cli + ["identify", "--logs", str(logs), "--preset", str(rig), "--output", str(ident.parent), "--no-progress",
                   "--no-figures", "--overwrite", "--max-nfev", str(args.max_nfev), "--bootstrap", str(args.bootstrap),
                   *(["--allow-misfit"] if misfit_ok else [])], work / "identify.log")
    from pneumatic_env.controllers.tuned import tuned_path

    if not tuned_path(ident, adaptive=True).exists():
        from evaluation.benchmark.suite import resolve_scenarios

        tune_rows = [s.id for s in resolve_scenarios(args.tune_scenarios)]
        if args.tune_max_scenarios:
            tune_rows = tune_rows[: args.tune_max_scenarios]
        run(cli + ["tune", "--preset", str(ident), "--plants", "1", "--scenarios", ",".join(tune_rows), "--adaptive",
                   "--no-progress"], work / "tune.log")
    redistilled = work / "redistilled"
    if not (redistilled / "policy.json").exists():
        distill_config(ident, work / "distill_config.yaml")
        run(cli + ["distill", "--config", str(work / "distill_config.yaml"), "--teacher", "anticipate", "--noise", "0.03",
                   "--rounds", str(args.rounds), "--episodes", str(args.episodes), "--n-envs", str(args.n_envs),
                   "--steps", str(args.steps), "--seed", "100", "--no-progress", "--overwrite", "-o", str(redistilled)],
            work / "distill.log")
    evaluate(args, rig, ident, redistilled)
    return 0


def evaluate(args: argparse.Namespace, rig: Path, ident: Path, redistilled: Path) -> None:
    """Every row on the rig's TRUE plant; print the table."""
    import dataclasses

    from agents.policy import load_policy
    from evaluation.benchmark.run import load_policy_arg, run_classical, run_policy
    from evaluation.benchmark.suite import noise_seeds, resolve_scenarios
    from pneumatic_env.controllers.factory import make_controllers
    from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal
    from pneumatic_env.hardware.config import load_hardware_config
    from pneumatic_env.params import PlantParams

    hw = load_hardware_config(rig)
    grid = PlantParams()  # the benchmark's control period and RK4 substeps (the hardware preset's is its 1 ms loop)
    true_plant = hw.env.plant.replace(**hw.emulator.plant, control_period=grid.control_period, substeps=grid.substeps)
    scen = resolve_scenarios(args.scenarios)
    if args.max_scenarios:
        scen = scen[: args.max_scenarios]
    n = args.noise_seeds
    plants, seeds = [true_plant] * n, noise_seeds(0, n)
    nom = nominal_model(ident)
    rms, peak = {}, {}
    ctrl = make_controllers(["design1_adaptive", "design1_preview_ff"], nom, preset=ident)
    res = run_classical(ctrl, scen, plants, seeds)
    for k, cid in enumerate(ctrl):
        rms[cid], peak[cid] = res.rms[k].mean(axis=1), res.peak[k].mean(axis=1)

    def follow(pol):  # the base on the identified preset's tuned gains, whatever the file says
        pol = dataclasses.replace(pol, meta={**pol.meta, "base": {**(pol.meta.get("base") or {}), "follows_preset": True}})
        return policy_on_nominal(pol, nom, ident)

    for name, pol in (("shipped", load_policy_arg(args.policy)), ("redistilled", load_policy(redistilled))):
        for label, p in ((name, pol), (f"{name}_base", pol.zeroed())):
            r = run_policy(follow(p), scen, plants, seeds)
            rms[label], peak[label] = r.rms[0].mean(axis=1), r.peak[0].mean(axis=1)
    jump = np.array([s.kind in JUMPS for s in scen])
    ref = "design1_preview_ff"
    print(f"\n{args.rig}: TRUE plant, {len(scen)} rows x {n} noise stream(s); gains and nominal model: "
          f"the identified preset's ({ident.relative_to(REPO) if ident.is_relative_to(REPO) else ident})")
    print("| controller | all [N] | jump rows [N] | smooth rows [N] | mean peak [N] | vs design1_preview_ff | "
          "vs own base | rows > base +1 % rms / +5 % peak |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for c in rms:
        base = f"{c}_base" if c in ("shipped", "redistilled") else None
        vs_ref = 100 * (rms[c].mean() / rms[ref].mean() - 1)
        vs_base, worse = "-", "-"
        if base:
            vs_base = f"{100 * (rms[c].mean() / rms[base].mean() - 1):+.1f} %"
            worse = f"{int(np.sum(rms[c] > 1.01 * rms[base]))} / {int(np.sum(peak[c] > 1.05 * peak[base]))}"
        sm = f"{rms[c][~jump].mean():.3f}" if (~jump).any() else "-"
        jp = f"{rms[c][jump].mean():.3f}" if jump.any() else "-"
        print(f"| `{c}` | {rms[c].mean():.3f} | {jp} | {sm} | {peak[c].mean():.1f} | {vs_ref:+.1f} % | {vs_base} | {worse} |")


if __name__ == "__main__":
    sys.exit(main())
