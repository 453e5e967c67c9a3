#!/usr/bin/env python
"""Evaluate a trained residual policy on the paper suite and write its shipped folder.

    python docs/experiments/ship_residual.py RUN_DIR history/policies/residual_ppo [--which best|final]
                                       [--n-plants 20] [--config wide_full]
                                       [--seeds-json SEEDS.json] [--train-command CMD]

Copies the exported policy (``RUN_DIR/best_policy`` = lowest *validation* rms, or
``RUN_DIR/policy`` = the last one) with its training config and training curve into DEST,
runs :func:`evaluation.policy_table.suite_table` (Design 1 vs Design 1 + residual on ``--n-plants``
plants drawn from ``--config`` with the held-out test seed, identical noise), prints the
table and writes ``DEST/evaluation.json`` and ``DEST/README.md`` (command, training time on
this machine, the table; with ``--seeds-json``, the output of ``docs/experiments/residual_seeds.py
--json``: the seeds' table with their mean and 95 % interval).  All figures in the README are
the ones measured here or by those commands.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def main() -> int:
    """Run the evaluation and write DEST."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("dest", type=Path)
    ap.add_argument("--which", choices=("best", "final"), default="best")
    ap.add_argument("--n-plants", type=int, default=20)
    ap.add_argument("--config", default="wide_full")
    ap.add_argument("--seeds-json", type=Path, default=None)
    ap.add_argument("--train-command", default="docs/experiments/train_residual.sh runs/residual_v")
    args = ap.parse_args()

    from agents.policy import load_policy
    from evaluation.policy_table import suite_table
    from pneumatic_env.env import draw_plants
    from pneumatic_env.seeds import TEST_SEED

    src = args.run_dir / ("best_policy" if args.which == "best" else "policy")
    pol = load_policy(src)
    args.dest.mkdir(parents=True, exist_ok=True)
    for name in ("policy.json", "policy.npz"):
        shutil.copy2(src / name, args.dest / name)
    shutil.copy2(args.run_dir / "train_config.yaml", args.dest / "train_config.yaml")
    if (args.run_dir / "training_curve.png").exists():
        shutil.copy2(args.run_dir / "training_curve.png", args.dest / "training_curve.png")
    if (args.run_dir / "eval.csv").exists():
        shutil.copy2(args.run_dir / "eval.csv", args.dest / "validation.csv")
    summary = json.loads((args.run_dir / "summary.json").read_text())

    t0 = time.time()
    res = suite_table(pol, n_plants=args.n_plants, config=args.config)
    t_eval = time.time() - t0
    table = res.to_markdown()
    print(table)
    print(f"evaluation took {t_eval:.0f} s")
    out = res.to_dict()
    out.update({"policy": str(src), "which": args.which, "eval_wall_time_s": t_eval,
                "per_plant": {"columns": ["peak", "rms"], "rows": [r.label for r in res.rows],
                              "plant_beta": [p.beta for p in draw_plants(args.config, args.n_plants, TEST_SEED)],
                              "design1": res.raw["design1"].round(4).tolist(),
                              "policy": res.raw["policy"].round(4).tolist()}})
    (args.dest / "evaluation.json").write_text(json.dumps(out, indent=2) + "\n")

    d1, pol_rms = res.mean_rms
    val = pol.meta.get("validation", {})
    kw = pol.env_kwargs
    cfg_name = pol.meta.get("name", "residual")
    space = kw.get("residual_space", "spool")
    authority = (f"{kw['residual_scale']:g} N/s on Design 1's virtual input v (residual space `v`)"
                 if space == "v" else f"{kw['residual_scale']} u_max on the spool command (residual space `spool`)")
    hist = (f"an observation history of {pol.history_frames} frames {pol.history_stride} agent steps apart"
            if pol.stateful else "no observation history")
    rule = ("the lowest worst-row score, max over the validation references of max(rms ratio, mean-peak ratio, "
            "worst-peak ratio / 1.1) vs Design 1" if val.get("selection") == "worst_row" else
            "the lowest validation rms among the evaluations where no validation reference has a worse mean peak "
            "than Design 1")
    seeds_md = ""
    if args.seeds_json is not None:
        import math

        import numpy as np

        rows = json.loads(args.seeds_json.read_text())
        ch = np.array([r["change"] for r in rows])
        t95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571}.get(len(ch) - 1, 1.96)
        half = t95 * ch.std(ddof=1) / math.sqrt(len(ch)) if len(ch) > 1 else float("nan")
        tab = rows[0]["table"]
        seeds_md = ("\n## Seeds\n\n`python docs/experiments/residual_seeds.py "
                    + " ".join(Path(r["run"]).name for r in rows)
                    + f" --n-plants {tab['n_plants']} --config {tab['config']} --plant-seed {tab['plant_seed']}`"
                    " (run folders outside the repository): each seed's best policy on the paper suite, "
                    f"{tab['n_plants']} held-out plants of `{tab['config']}` (plant seed {tab['plant_seed']}).\n\n"
                    "| run | checkpoint [steps] | D1 rms [N] | policy rms [N] | change | rows worse (rms/peak) | "
                    "worst-row score | training wall time | agent steps/s |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n")
        for r in rows:
            wall = r.get("wall_time_s") or float("nan")
            sps = (r.get("timesteps") or 0) / wall if wall == wall and wall else float("nan")
            seeds_md += (f"| {Path(r['run']).name} | {r['checkpoint']} | {r['d1_rms']:.3f} | {r['policy_rms']:.3f} | "
                         f"{100 * r['change']:+.1f}% | {r['rows_worse_rms']}/{r['rows_worse_peak']} | "
                         f"{r['worst_row']:.3f} | {wall / 60:.1f} min | {sps:.0f} |\n")
        seeds_md += (f"\nMean rms change over the {len(ch)} seeds {100 * ch.mean():+.1f}%, 95 % interval "
                     f"[{100 * (ch.mean() - half):+.1f}%, {100 * (ch.mean() + half):+.1f}%] (Student t, "
                     f"{len(ch) - 1} degrees of freedom).\n")
    readme = f"""# {cfg_name}: a residual policy on top of Design 1

Made by `docs/experiments/ship_residual.py {args.run_dir} {args.dest} --which {args.which} --n-plants {args.n_plants}`
(everything below was measured by that command or by the training run).

* **Policy**: `policy.json` + `policy.npz` (numpy-only format of `agents/policy.py`; load with
  `agents.policy.load_policy("{args.dest}")`). Algorithm {pol.meta.get('algo', '?').upper()},
  actor MLP {[w.shape[0] for w, _ in pol.layers[:-1]]} ({pol.activation}), residual authority
  {authority}, {hist}, agent period {kw['agent_period'] * 1e3:g} ms, reference preview
  {kw['preview_steps']} samples every {kw['preview_dt'] * 1e3:g} ms. This is the
  `{args.which}` policy of the run ({'chosen by the validation callback at ' + str(val.get('timesteps')) + ' steps: ' + rule if args.which == 'best' else 'the last update'}).
* **Training config**: `train_config.yaml` (resolved copy of `configs/train/{cfg_name}.yaml`).
* **Training command**: `{args.train_command}`
  (= `pneumatic-force train --config configs/train/{cfg_name}.yaml --output runs/{cfg_name}_seedN --seed N`).
* **Training time on this machine**: {summary['wall_time_s'] / 60:.1f} min wall clock for
  {summary['timesteps']:,} agent steps ({summary['timesteps'] / summary['wall_time_s']:.0f} steps/s;
  2 shared cores, {platform.processor() or platform.machine()}, other jobs running).
* **Training curve**: `training_curve.png` (validation rms and peak error vs steps on the fixed
  validation plants, Design 1 dashed; mean training episode reward), data in `validation.csv`.

## Paper suite, {res.n_plants} held-out plants of `{args.config}`

{table}

Mean rms error over the rows: Design 1 {d1:.3f} N, Design 1 + residual {pol_rms:.3f} N
({100 * res.rms_reduction:.1f}% lower). No row's mean peak worse than Design 1:
{res.peak_not_worse}. Evaluation wall time {t_eval:.0f} s.
{seeds_md}"""
    (args.dest / "README.md").write_text(readme)
    return 0


if __name__ == "__main__":
    sys.exit(main())
