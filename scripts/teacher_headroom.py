#!/usr/bin/env python
"""The privileged MPC teacher's headroom over the anticipation rule and over the base, per row group.

    python scripts/teacher_headroom.py [--presets wide_full,paper_rig,second_rig] [--plants 10]
                                          [--rig-plants 1] [--seed 4219] [--scenarios all] [--max-scenarios N] [--duration 3]
                                          [--policy policies/residual_anticipate] [--csv FILE]
                                          [--horizon 30] [--every 5] [--block 5] [--delta 0.15]
                                          [--delta-smooth 0.03] [--rate-weight 1.0] [--peak-weight 50]

Measured before any student is distilled from it: on every benchmark row (``--scenarios``)
and ``--plants`` plants of each randomized preset (``--rig-plants`` of a fixed rig; benchmark
convention: plants from ``default_rng(seed)``, noise of plant i from ``seed + i``), the
policy's env (``--policy``: its base ``design1_adaptive``, residual space, preview; on each
preset's own nominal model) is driven by

* ``base``: the zero residual (the base controller alone),
* ``rule``: the privileged anticipation rule (``agents.anticipation.anticipate_row``, the teacher
  of ``policies/residual_anticipate``),
* ``mpc``: the privileged sampling MPC (``agents.mpc``; it plans from t = 0.9 s, the rule
  before: the first second is not scored),

all through ``agents.mpc.run_rows`` with the same noise.  Prints, per preset and row group,
the mean rms and mean peak force error [N] over t >= 1 s and the MPC's change against the
base and the rule [%] (mean over the group's rows of the per-row change of the mean rms);
``--csv`` writes every row.  The groups: the paper's Table 3 sines, Table 4's frequencies,
triangle and tooth, the steps (jumps), fast smooth references (4-5 Hz sines, other
amplitudes, chirp, random multi-sines) and loads/stops/imposed motion.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402

from agents.evaluate import metrics_from_logs  # noqa: E402
from agents.mpc import MpcSettings, episode_logs  # noqa: E402
from agents.policy import load_policy  # noqa: E402
from evaluation.benchmark import noise_seeds, resolve_scenarios  # noqa: E402
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal  # noqa: E402
from pneumatic_env.env import draw_plants  # noqa: E402

GROUPS = ("table3_sines", "table4_freqs", "triangle_tooth", "steps", "fast_smooth", "loads_stops_motion")
MODES = ("base", "rule", "mpc")


def group_of(sc) -> str:
    """The row group of a benchmark scenario (module docstring)."""
    if "3" in sc.tables:
        return "table3_sines"
    if "4" in sc.tables:
        return "table4_freqs"
    if sc.kind in ("triangle", "tooth"):
        return "triangle_tooth"
    if sc.kind == "step":
        return "steps"
    if sc.plant or sc.plant_frac:
        return "loads_stops_motion"
    return "fast_smooth"


def run_preset(preset: str, pol, n_plants: int, seed: int, scenarios, settings: MpcSettings,
               duration: float = 3.0, chunk: int = 10, csv_path: str | None = None, before: list[dict] | None = None) -> list[dict]:
    """Every (scenario, plant) row of ``preset`` under the three drivers; one dict per row."""
    nom = nominal_model(preset)
    p = policy_on_nominal(pol, nom)
    plants = draw_plants(preset, n_plants, seed)
    seeds = noise_seeds(seed, n_plants)
    jobs = [(sc, i) for sc in scenarios for i in range(n_plants)]
    out = []
    for j0 in range(0, len(jobs), chunk):
        part = jobs[j0:j0 + chunk]
        pl = [sc.plant_for(plants[i]) for sc, i in part]
        rf = [sc.reference() for sc, _ in part]
        sd = [int(seeds[i]) for _, i in part]
        m = {mode: metrics_from_logs(episode_logs(p, pl, rf, sd, duration, mode, settings, nominal=nom.plant,
                                                  plan_from=0.9), 1.0) for mode in MODES}
        for k, (sc, i) in enumerate(part):
            out.append({"preset": preset, "scenario": sc.id, "group": group_of(sc), "plant": i,
                        **{f"{mode}_rms": m[mode][k, 1] for mode in MODES},
                        **{f"{mode}_peak": m[mode][k, 0] for mode in MODES}})
        print(f"  {preset}: {min(j0 + chunk, len(jobs))}/{len(jobs)} rows", file=sys.stderr, flush=True)
        if csv_path:  # after every chunk: an interrupted run keeps what it measured
            write_csv(csv_path, (before or []) + out)
    return out


def write_csv(path: str, rows: list[dict]) -> None:
    """Every row (one dict each) to ``path``."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def summarize(rows: list[dict]) -> None:
    """Print the per-group table of one preset's rows."""
    by_sc: dict[str, list[dict]] = {}
    for r in rows:
        by_sc.setdefault(r["scenario"], []).append(r)
    mean = {sid: {k: float(np.mean([r[k] for r in rs])) for k in rs[0] if k.endswith(("_rms", "_peak"))} | {
        "group": rs[0]["group"]} for sid, rs in by_sc.items()}
    print("| group | rows | base rms / peak | rule rms / peak | mpc rms / peak | mpc vs base | mpc vs rule | "
          "rows mpc > rule |")
    print("|---|---:|---|---|---|---:|---:|---:|")
    for g in GROUPS + ("all",):
        ms = [v for v in mean.values() if g in ("all", v["group"])]
        if not ms:
            continue
        f = {k: np.mean([v[k] for v in ms]) for k in ms[0] if k != "group"}
        vb = 100 * np.mean([v["mpc_rms"] / v["base_rms"] - 1 for v in ms])
        vr = 100 * np.mean([v["mpc_rms"] / v["rule_rms"] - 1 for v in ms])
        worse = sum(v["mpc_rms"] > v["rule_rms"] * (1 + 1e-9) for v in ms)
        print(f"| {g} | {len(ms)} | {f['base_rms']:.3f} / {f['base_peak']:.1f} | {f['rule_rms']:.3f} / "
              f"{f['rule_peak']:.1f} | {f['mpc_rms']:.3f} / {f['mpc_peak']:.1f} | {vb:+.1f} % | {vr:+.1f} % | "
              f"{worse} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--presets", default="wide_full,paper_rig,second_rig")
    ap.add_argument("--plants", type=int, default=10, help="plants of a randomized preset (default 10)")
    ap.add_argument("--rig-plants", type=int, default=1, help="plants of paper_rig / second_rig (default 1)")
    ap.add_argument("--seed", type=int, default=4219, help="plant seed (default 4219, used for nothing else)")
    ap.add_argument("--scenarios", default="all")
    ap.add_argument("--max-scenarios", type=int, default=0,
                    help="only the first N of --scenarios (default 0: all; a quick look)")
    ap.add_argument("--policy", default=str(ROOT / "policies" / "residual_anticipate"))
    ap.add_argument("--csv", default=None, help="write every row here")
    ap.add_argument("--duration", type=float, default=3.0,
                    help="episode length [s], scored from 1 s on (default 3, the benchmark's; 2 still holds "
                         "the tooth's drop and the steps at 1.5 s, at half the teacher's cost)")
    d = MpcSettings()
    ap.add_argument("--horizon", type=int, default=d.horizon)
    ap.add_argument("--every", type=int, default=d.every)
    ap.add_argument("--block", type=int, default=d.block)
    ap.add_argument("--delta", type=float, default=d.delta)
    ap.add_argument("--delta-smooth", type=float, default=d.delta_smooth)
    ap.add_argument("--rate-weight", type=float, default=d.rate_weight)
    ap.add_argument("--peak-weight", type=float, default=d.peak_weight)
    args = ap.parse_args()
    settings = MpcSettings(horizon=args.horizon, every=args.every, block=args.block, delta=args.delta,
                           delta_smooth=args.delta_smooth, rate_weight=args.rate_weight,
                           peak_weight=args.peak_weight)
    pol = load_policy(args.policy)
    scenarios = resolve_scenarios(args.scenarios)
    if args.max_scenarios > 0:
        scenarios = scenarios[:args.max_scenarios]
    allrows = []
    for preset in args.presets.split(","):
        t0 = time.time()
        n = args.rig_plants if preset.endswith("_rig") else args.plants
        rows = run_preset(preset, pol, n, args.seed, scenarios, settings, args.duration, csv_path=args.csv,
                          before=allrows)
        allrows += rows
        print(f"\n{preset}, {n} plant(s), seed {args.seed}, {settings}: mean rms / mean peak [N], "
              f"1 s <= t < {args.duration:g} s "
              f"({time.time() - t0:.0f} s)")
        summarize(rows)
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
