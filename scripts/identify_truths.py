#!/usr/bin/env python3
"""Identification against known truths: excite -> identify on emulated rigs, scored.

For each truth (a "true" plant the identifier is not told: Table 2's ranges on the paper's rig,
and rigs unlike the paper's: other bore, stroke, supply, valve size and bandwidth, mass), this
script runs the default excitation recipe (``pneumatic_env.hardware.excite``) on the emulated
plant in this process (:class:`~pneumatic_env.hardware.excite.InProcessRig`: the emulator's
protocol without its child process), identifies the logs with the default spec starting from
the rig's datasheet values (geometry, supply, valve size, mass; everything uncertain at the
PlantParams defaults), and prints:

* per parameter, the relative error against the truth and the targets (beta, alpha 3 %; dead
  volumes, f_c 10 %; f_s, sigma_2 20 %; pressure noise 10 %);
* the coverage of the 95 % intervals over all fitted parameters and truths (target >= 90 %);
* the held-out replay residual / sensor noise (target <= 1.3);
* the prediction check: Design 1 (on the identified nominal model) over the ``paper`` scenarios,
  rms error on the identified plant vs on the true plant, same noise (target within 10 %);
* the identification wall time per truth (target: 60 s of logs in <= 3 min on 2 cores).

Usage::

    python scripts/identify_truths.py                 # 10 truths (about 3-5 min each on 2 cores)
    python scripts/identify_truths.py --truths 2 --seconds 20 --no-prediction   # a quick look
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pneumatic_env.hardware.config import hardware_config_from_dict
from pneumatic_env.hardware.excite import InProcessRig, default_recipe, run_recipe
from pneumatic_env.identification import FitSpec, identify_logs, load_logs
from pneumatic_env.params import PlantParams

TARGETS = {"beta": 0.03, "alpha": 0.03, "dead_volume_left": 0.10, "dead_volume_right": 0.10,
           "coulomb_friction": 0.10, "static_friction": 0.20, "viscous_friction": 0.20, "pressure_noise": 0.10}
INFO = ("valve_frequency", "valve_damping", "stribeck_velocity", "position_noise")

#: rigs unlike the paper's: datasheet (geometry, supply, valve size, mass) told to the identifier
RIGS = {
    "paper": {},
    "bore32": {"area_left": 8.04e-4, "area_right": 8.04e-4, "stroke": 0.4, "supply_pressure": 501e3,
               "port_width": 0.010, "mass": 1.2, "initial_position": 0.2, "initial_pressure_left": 301e3,
               "initial_pressure_right": 301e3, "spring_position": 0.2, "motion_center": 0.2},
    "bore20": {"area_left": 3.14e-4, "area_right": 3.14e-4, "stroke": 0.3, "supply_pressure": 708e3,
               "port_width": 0.004, "mass": 0.2, "initial_position": 0.15, "initial_pressure_left": 404e3,
               "initial_pressure_right": 404e3, "spring_position": 0.15, "motion_center": 0.15},
    "long": {"stroke": 0.8, "mass": 0.5, "supply_pressure": 558e3, "initial_position": 0.4,
             "initial_pressure_left": 330e3, "initial_pressure_right": 330e3, "spring_position": 0.4,
             "motion_center": 0.4},
}


def draw_truth(rng: np.random.Generator, rig: str) -> dict[str, float]:
    """The uncertain parameters of one truth (Table 2's alpha, beta ranges; plausible spreads)."""
    fc = float(rng.uniform(25.0, 50.0))
    t = {
        "alpha": float(rng.uniform(1.0, 1.3997)),
        "beta": float(rng.uniform(0.35, 1.25)),
        "dead_volume_left": float(rng.uniform(1.0e-5, 3.0e-5)),
        "dead_volume_right": float(rng.uniform(1.0e-5, 3.0e-5)),
        "valve_frequency": float(rng.uniform(60.0, 140.0)),
        "valve_damping": float(rng.uniform(0.5, 0.9)),
        "coulomb_friction": fc,
        "static_friction": fc * float(rng.uniform(1.2, 1.6)),
        "viscous_friction": float(rng.uniform(80.0, 220.0)),
        "stribeck_velocity": float(rng.uniform(0.01, 0.03)),
        "pressure_noise": float(rng.uniform(700.0, 2500.0)),
        "position_noise": float(rng.uniform(1e-5, 4e-5)),
    }
    if rig == "bore32":
        t.update(dead_volume_left=t["dead_volume_left"] * 1.6, dead_volume_right=t["dead_volume_right"] * 1.6,
                 coulomb_friction=fc * 1.5, static_friction=t["static_friction"] * 1.5)
    return t


def hardware_for(rig: dict[str, float], truth: dict[str, float], seed: int) -> object:
    geo = PlantParams(**rig) if rig else PlantParams()
    fmax = 0.9 * min(geo.area_left, geo.area_right) * (geo.supply_pressure - geo.exhaust_pressure)
    return hardware_config_from_dict({
        "driver": "emulated", "control_period": 1e-3, "plant": dict(rig),
        "safety": {"force_max": max(200.0, fmax), "pressure_max": max(650e3, geo.supply_pressure + 50e3)},
        "emulator": {"mode": "lockstep", "seed": seed, "plant": dict(truth)},
        # a position sensor of the rig's stroke over 0..10 V
        "calibration": {"x": {"gain": geo.stroke / 10.0, "offset": 0.0, "v_min": 0.0, "v_max": 10.0}},
    })


def prediction(ident_yaml: Path, true_plant: PlantParams) -> tuple[float, list[tuple[str, float, float]]]:
    """Design 1 on the identified nominal model: paper scenarios' rms on the identified vs true plant."""
    from evaluation.benchmark.run import run_classical
    from evaluation.benchmark.suite import resolve_scenarios
    from pneumatic_env.config import load_config
    from pneumatic_env.controllers.factory import make_controllers
    from pneumatic_env.controllers.nominal import nominal_model

    cfg = load_config(ident_yaml)
    ctrl = make_controllers(["design1"], nominal_model(ident_yaml))
    scen = resolve_scenarios("paper")
    res = run_classical(ctrl, scen, [cfg.plant, true_plant], seeds=[0, 0])
    rows = []
    worst = 0.0
    for i, s in enumerate(scen):
        a, b = float(res.rms[0, i, 0]), float(res.rms[0, i, 1])
        rows.append((s.id, a, b))
        worst = max(worst, abs(a / b - 1.0))
    return worst, rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--truths", type=int, default=10, help="number of truths (default 10)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=None, help="shorten the recipe to about this long [s]")
    ap.add_argument("--no-prediction", action="store_true", help="skip the Design 1 benchmark rows")
    ap.add_argument("--bootstrap", type=int, default=200)
    ap.add_argument("--first", type=int, default=0,
                    help="start at truth FIRST (the earlier truths are drawn, not run: the same truths)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    rig_names = list(RIGS)
    order = [rig_names[0]] * 6 + rig_names[1:]
    while len(order) < args.truths:
        order += rig_names
    errs: dict[str, list[float]] = {n: [] for n in (*TARGETS, *INFO)}
    inside, total = 0, 0
    ratios, walls, preds = [], [], []
    import yaml

    from pneumatic_env.config import load_config  # noqa: F401 - fail early if broken
    from pneumatic_env.identification.outputs import preset_block

    for k in range(args.truths):
        rig_name = order[k]
        truth = draw_truth(rng, rig_name)
        if k < args.first:
            continue
        hw = hardware_for(RIGS[rig_name], truth, seed=args.seed * 1000 + k)
        true_plant = hw.emulated_plant()
        with tempfile.TemporaryDirectory() as tmp:
            logdir = Path(tmp) / "logs"
            logdir.mkdir()
            segs = default_recipe(true_plant.stroke, hw.safety.stroke_margin, args.seconds)
            t0 = time.perf_counter()
            man = run_recipe(InProcessRig(true_plant, hw.calibration, hw.control_period, seed=args.seed * 1000 + k),
                             hw, segs, logdir, echo=lambda s: None)
            t_ex = time.perf_counter() - t0
            logs = load_logs(logdir, hw.plant)
            t0 = time.perf_counter()
            res = identify_logs(logs, hw.plant, FitSpec(), n_boot=args.bootstrap, progress=False, seed=k)
            wall = time.perf_counter() - t0
            walls.append(wall)
            seconds = sum(s.n for s in logs.segments) * logs.period
            print(f"\ntruth {k} ({rig_name}): {seconds:.1f} s of logs, excite {t_ex:.0f} s, identify {wall:.0f} s; "
                  f"complete={man['complete']}")
            print(f"  {'parameter':20s} {'truth':>11s} {'fit':>11s} {'error':>8s} {'target':>7s}  in 95 % CI")
            for n, pr in res.params.items():
                tv = truth.get(n, 0.0 if n == "valve_null_offset" else float(getattr(true_plant, n)))
                lo, hi = pr.ci
                ok = bool(lo <= tv <= hi)
                inside += ok
                total += 1
                e = (pr.value - tv) / tv if tv else pr.value
                if n in errs:
                    errs[n].append(e)
                tgt = f"{TARGETS[n] * 100:.0f} %" if n in TARGETS else ""
                flag = "" if n not in TARGETS or abs(e) <= TARGETS[n] else "  MISS"
                print(f"  {n:20s} {tv:11.4g} {pr.value:11.4g} {e * 100:7.2f}% {tgt:>7s}  {'yes' if ok else 'NO'}{flag}")
            r = res.validation["summary"]["heldout_pressure_ratio"]
            ratios.append(r)
            print(f"  held-out pressure residual / noise {r:.3f}; windowed position residual / noise "
                  f"{res.validation['summary']['heldout_window_position_ratio']:.1f}")
            for w in res.warnings:
                print(f"  warning: {w}")
            if not args.no_prediction:
                yml = Path(tmp) / "identified.yaml"
                yml.write_text(yaml.safe_dump(preset_block(res, hw.plant, {"kinds": ["sine"], "amplitude": 90.0,
                                                                           "frequency": 1.0}, None, FitSpec(),
                                                           "benchmark"), sort_keys=False))
                sim_truth = true_plant.replace(control_period=1e-4, substeps=2)
                worst, rows = prediction(yml, sim_truth)
                preds.append(worst)
                print(f"  prediction: Design 1 rms on identified vs true plant, worst of {len(rows)} paper rows "
                      f"{worst * 100:.2f} % (" + ", ".join(f"{i} {a:.2f}/{b:.2f} N" for i, a, b in rows[:3]) + ", ...)")
        sys.stdout.flush()

    print("\n=== summary over", args.truths, "truths ===")
    print(f"{'parameter':20s} {'median |err|':>12s} {'max |err|':>10s} {'target':>7s} {'within':>8s}")
    for n in (*TARGETS, *INFO):
        a = np.abs(np.array(errs[n]))
        if not len(a):
            continue
        tgt = TARGETS.get(n)
        within = f"{int(np.sum(a <= tgt))}/{len(a)}" if tgt else ""
        print(f"{n:20s} {np.median(a) * 100:11.2f}% {a.max() * 100:9.2f}% "
              f"{(f'{tgt * 100:.0f} %') if tgt else '':>7s} {within:>8s}")
    print(f"95 % interval coverage: {inside}/{total} = {100 * inside / max(total, 1):.1f} % (target >= 90 %)")
    print(f"held-out pressure residual / noise: max {max(ratios):.3f}, median {float(np.median(ratios)):.3f} "
          "(target <= 1.3)")
    if preds:
        print(f"prediction (Design 1, paper rows, rms identified vs true): worst {max(preds) * 100:.2f} %, "
              f"median {float(np.median(preds)) * 100:.2f} % (target within 10 %)")
    print(f"identify wall time: median {float(np.median(walls)):.0f} s, max {max(walls):.0f} s "
          "(target <= 180 s for 60 s of logs on 2 cores)")
    return 0 if all(math.isfinite(r) for r in ratios) else 1


if __name__ == "__main__":
    sys.exit(main())
