#!/usr/bin/env python
"""Headroom of a beta correction: Design 1 told each plant's true alpha and beta (an oracle).

    python docs/experiments/oracle_beta.py [--preset wide_full] [--seed 777] [--plants 12] [--scenarios all]
                                     [--gains-from PRESET]

For every plant drawn from ``--preset`` (benchmark convention: plants from
``default_rng(seed)``, noise of plant i from ``seed + i``), the benchmark's batch runner
compares design1 (paper gains) and design1_tuned on the preset's nominal model with
oracle variants whose alpha_n, beta_n are the plant's true alpha, beta (what the ``gain``
residual space can reach with a* = log10(beta_n / beta)): ``orc_paper`` (paper gains),
``orc_tuned`` (design1_tuned's gains, or those of ``--gains-from``'s preset: e.g. the
gains a policy trained on ``wide_full`` runs with on a rig) and three raised-gain variants,
and ``design1_adaptive`` when the preset has its tuned gains.  The nominal model is the
preset's (its ``nominal:`` block included).  Prints the mean rms over
all rows, the change vs design1 and design1_tuned, the count of rows worse than design1 (mean
rms, mean peak, worst peak > 1.1x), then those rows.  Not a controller: the true beta is not
measurable on a rig.  Quoted in docs/research/residual.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402

from evaluation.benchmark import noise_seeds, resolve_scenarios, run_classical  # noqa: E402
from pneumatic_env.config import load_config  # noqa: E402
from pneumatic_env.controllers.design1 import PAPER_K  # noqa: E402
from pneumatic_env.controllers.nominal import nominal_model  # noqa: E402
from pneumatic_env.controllers.tuned import load_tuned, tuned_design1, tuned_path  # noqa: E402
from pneumatic_env.env import draw_plants  # noqa: E402


def main() -> int:
    """Run the comparison and print it."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="wide_full")
    ap.add_argument("--seed", type=int, default=777)
    ap.add_argument("--plants", type=int, default=12)
    ap.add_argument("--scenarios", default="all")
    ap.add_argument("--gains-from", default=None, help="take orc_tuned's gains from this preset's tuned file")
    args = ap.parse_args()
    cfg = load_config(args.preset)
    nom = nominal_model(args.preset)
    plants = draw_plants(cfg, args.plants, args.seed)
    seeds = noise_seeds(args.seed, args.plants)
    sc = resolve_scenarios(args.scenarios)
    t0 = time.time()
    base = {"design1": nom.design1(), "tuned": tuned_design1(args.preset, nom)}
    if tuned_path(args.preset, adaptive=True).exists():
        base["design1_adaptive"] = tuned_design1(args.preset, nom, adaptive=True)
    res = run_classical(base, sc, plants, seeds)
    rms = {c: res.rms[i] for i, c in enumerate(res.controllers)}  # [scenario, plant]
    peak = {c: res.peak[i] for i, c in enumerate(res.controllers)}
    tg = load_tuned(args.gains_from or args.preset)["gains"]
    k1, k2 = PAPER_K
    variants = {"orc_paper": {}, "orc_tuned": {"K": tuple(tg["K"]), "kappa_rel": tg.get("kappa_rel", 0.5)},
                "orc_K1x4": {"K": (4 * k1, k2)}, "orc_K1x8K2x1.5": {"K": (8 * k1, 1.5 * k2)},
                "orc_K1x16": {"K": (16 * k1, k2)}}
    for v in variants:
        rms[v] = np.zeros_like(rms["design1"])
        peak[v] = np.zeros_like(rms["design1"])
    for j, p in enumerate(plants):
        ctr = {v: dataclasses.replace(nom.design1(**g), alpha_n=p.alpha, beta_n=p.beta) for v, g in variants.items()}
        r = run_classical(ctr, sc, [p], [seeds[j]])
        for i, c in enumerate(r.controllers):
            rms[c][:, j] = r.rms[i][:, 0]
            peak[c][:, j] = r.peak[i][:, 0]
    print(f"{args.plants} plants of {args.preset}, seed {args.seed}, {len(sc)} scenarios, {time.time() - t0:.0f} s")
    d1m, tm = rms["design1"].mean(), rms["tuned"].mean()
    d1 = rms["design1"].mean(1)
    for c in rms:
        m = rms[c].mean(1)
        print(f"{c:16s} mean rms {rms[c].mean():7.3f} N  vs design1 {100 * (rms[c].mean() / d1m - 1):+6.1f} %  "
              f"vs design1_tuned {100 * (rms[c].mean() / tm - 1):+6.1f} %  rows rms>D1 {(m > d1 * 1.0001).sum():2d}  "
              f"mean peak>D1 {(peak[c].mean(1) > peak['design1'].mean(1) * 1.0001).sum():2d}  "
              f"worst peak>1.1 D1 {(peak[c].max(1) > 1.1 * peak['design1'].max(1)).sum():2d}")
    for c in ("orc_paper", "orc_tuned", "tuned"):
        for k, s in enumerate(sc):
            mp, dp = peak[c][k].mean(), peak["design1"][k].mean()
            if mp > dp * 1.0001 or rms[c][k].mean() > rms["design1"][k].mean() * 1.0001 \
                    or peak[c][k].max() > 1.1 * peak["design1"][k].max():
                print(f"  {c:10s} {s.id:38s} rms {rms[c][k].mean():6.2f} vs {rms['design1'][k].mean():6.2f}  "
                      f"peak {mp:6.2f} vs {dp:6.2f}  worst {peak[c][k].max():6.2f} vs {peak['design1'][k].max():6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
