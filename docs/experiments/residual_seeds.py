#!/usr/bin/env python
"""Compare the best policies of several training runs (seeds) on held-out plants.

    python docs/experiments/residual_seeds.py RUN_DIR [RUN_DIR ...] [--n-plants 10] [--config wide_full]
                                        [--plant-seed 31337] [--duration 3.0] [--json OUT.json]

For each run, ``RUN_DIR/best_policy`` (the checkpoint the validation callback chose) runs the
paper suite (:data:`evaluation.scenarios.PAPER_SUITE`, 13 rows) beside its base controller alone
on ``--n-plants`` plants of ``--config`` drawn with ``--plant-seed`` (a seed used neither by
training, whose envs draw from seeds 0..n_envs-1 + the model seed, nor by validation, 777),
identical noise for both.  Printed per run: mean rms over the rows and its change vs Design 1,
the number of rows whose mean rms or mean peak is worse than Design 1's, and the worst-row
score (largest over the rows of max(rms ratio, mean-peak ratio, worst-peak ratio / 1.1); <= 1
when every row passes).  Then the mean over the runs and a 95 % interval (Student t, n - 1
degrees of freedom) of the rms change.  Also prints the runs' training wall time and agent
steps/s (``summary.json``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

#: two-sided 95 % Student t quantiles by degrees of freedom
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}


def main() -> int:
    """Evaluate every run's best policy and print the table."""
    import numpy as np

    from agents.policy import load_policy
    from evaluation.policy_table import suite_table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--n-plants", type=int, default=10)
    ap.add_argument("--config", default="wide_full")
    ap.add_argument("--plant-seed", type=int, default=31337)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    out = []
    print("| run | checkpoint [steps] | D1 rms | policy rms | change | rows worse (rms/peak) | worst-row score | "
          "training | steps/s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for run in args.runs:
        pol = load_policy(run / "best_policy")
        res = suite_table(pol, n_plants=args.n_plants, config=args.config, plant_seed=args.plant_seed,
                          duration=args.duration)
        d1, p = res.mean_rms
        worse_rms = sum(r.pol_rms > r.d1_rms for r in res.rows)
        worse_peak = sum(r.pol_peak > r.d1_peak for r in res.rows)
        raw = res.raw
        score = max(max(r.pol_rms / r.d1_rms, r.pol_peak / r.d1_peak,
                        float(raw["policy"][j, :, 0].max() / (1.1 * raw["design1"][j, :, 0].max())))
                    for j, r in enumerate(res.rows))
        summ = json.loads((run / "summary.json").read_text()) if (run / "summary.json").exists() else {}
        ts = pol.meta.get("validation", {}).get("timesteps")
        row = {"run": str(run), "checkpoint": ts, "d1_rms": d1, "policy_rms": p, "change": p / d1 - 1,
               "rows_worse_rms": worse_rms, "rows_worse_peak": worse_peak, "worst_row": score,
               "wall_time_s": summ.get("wall_time_s"), "timesteps": summ.get("timesteps"),
               "table": res.to_dict()}
        out.append(row)
        wall = summ.get("wall_time_s") or float("nan")
        sps = (summ.get("timesteps") or 0) / wall if wall == wall and wall else float("nan")
        print(f"| {run.name} | {ts} | {d1:.3f} | {p:.3f} | {100 * (p / d1 - 1):+.1f}% | {worse_rms}/{worse_peak} | "
              f"{score:.3f} | {wall / 60:.1f} min | {sps:.0f} |", flush=True)
    ch = np.array([r["change"] for r in out])
    n = len(ch)
    if n >= 2:
        half = _T95.get(n - 1, 1.96) * ch.std(ddof=1) / math.sqrt(n)
        print(f"\nrms change over {n} runs: mean {100 * ch.mean():+.1f}%, 95% interval "
              f"[{100 * (ch.mean() - half):+.1f}%, {100 * (ch.mean() + half):+.1f}%] (Student t, {n - 1} dof)")
    print(f"{args.n_plants} plants of {args.config}, plant seed {args.plant_seed}, paper suite (13 rows), "
          f"{args.duration:g} s runs, errors over t >= 1 s")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
