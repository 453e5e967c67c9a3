#!/usr/bin/env python
"""The jump-anticipation residual: its teacher's headroom, and a picture of a tooth drop.

    python benchmarks/anticipation.py [--preset paper_rig] [--plants 1] [--seed 0]
                                      [--policy policies/residual_anticipate] [--figure PNG]

On the rows of the benchmark whose reference jumps (tooth, steps), on ``--plants`` plants of
``--preset`` (benchmark convention: plants from ``default_rng(seed)``, noise of plant i from
``seed + i``), prints the mean rms and peak error [N] over t >= 1 s of:

* ``base``: the policy's base controller alone (``design1_adaptive`` with the policy's gains),
* ``teacher``: the same base driven by the privileged anticipation teacher
  (``agents.distill._anticipate``: it reads the true plant's full-stroke force rate),
* ``policy``: the distilled student (``--policy``), which reads only measured signals,

and writes ``--figure`` (default ``docs/figures/anticipation_tooth.png``): force error around
the 90 N tooth's drop at t = 1.5 s for Design 1, the base, the policy and the teacher.  Quoted
in ``policies/residual_anticipate/README.md`` and ``docs/residual.md``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402

from agents.distill import _anticipate  # noqa: E402
from agents.evaluate import metrics_from_logs, policy_logs  # noqa: E402
from agents.policy import load_policy, make_residual_env  # noqa: E402
from baselines.benchmark import draw_plants, noise_seeds, resolve_scenarios  # noqa: E402
from baselines.nominal import nominal_model, policy_on_nominal  # noqa: E402
from baselines.rollout import simulate_batch  # noqa: E402
from pneumatic_env.config import load_config  # noqa: E402


def rule_logs(pol, plants, refs, seeds, nominal, teacher: bool, duration: float = 3.0) -> np.ndarray:
    """The policy's env driven by the action 0 (the base alone) or by the teacher; logs at 100 us."""
    cfg = make_residual_env(pol.env_kwargs).unwrapped.config
    horizon = float(cfg.jump_preview) or cfg.preview_steps * cfg.preview_dt
    period = float(pol.env_kwargs["agent_period"])

    def rule(S: np.ndarray, P: np.ndarray, R: np.ndarray) -> np.ndarray:
        out = np.zeros(S.shape[0])
        if teacher:
            _anticipate(S, P, R, horizon, period, out)
        return out

    return policy_logs(pol, plants, refs, seeds, duration, nominal=nominal, rule=rule)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="paper_rig")
    ap.add_argument("--plants", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--policy", default=str(ROOT / "policies" / "residual_anticipate"))
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "anticipation_tooth.png"))
    args = ap.parse_args()

    nom = nominal_model(args.preset)
    pol = policy_on_nominal(load_policy(args.policy), nom)  # the preset's model, as the benchmark runs it
    plants = draw_plants(load_config(args.preset), args.plants, args.seed)
    seeds = noise_seeds(args.seed, args.plants)
    traces = {}
    print(f"{args.preset}, {args.plants} plant(s), seed {args.seed}: mean rms / mean peak [N], t >= 1 s")
    for sc in resolve_scenarios("all"):
        if not sc.id.startswith(("tooth", "step")):
            continue
        pl = [sc.plant_for(p) for p in plants]
        rf = [sc.reference()] * len(pl)
        runs = {"design1": simulate_batch(pl, rf, [nom.design1()] * len(pl), 3.0, list(seeds)),
                "base": rule_logs(pol, pl, rf, seeds, nom.plant, teacher=False),
                "policy": policy_logs(pol, pl, rf, seeds, 3.0, nominal=nom.plant),
                "teacher": rule_logs(pol, pl, rf, seeds, nom.plant, teacher=True)}
        m = {k: metrics_from_logs(v, 1.0) for k, v in runs.items()}
        print(f"  {sc.id:22s} " + "  ".join(f"{k} {v[:, 1].mean():6.2f} / {v[:, 0].mean():6.1f}" for k, v in m.items()))
        if sc.id.startswith("tooth"):
            traces = {k: v[0] for k, v in runs.items()}
    if traces and args.figure:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(8, 4.2), dpi=110)
        ax = fig.add_subplot(1, 1, 1)
        styles = {"design1": ("design1 (the paper)", "0.55", "-"), "base": ("base: design1_adaptive", "tab:blue", "-"),
                  "policy": ("policy (residual_anticipate)", "tab:red", "-"),
                  "teacher": ("teacher (privileged)", "k", ":")}
        for k, (label, col, ls) in styles.items():
            lg = traces[k]
            sel = (lg[:, 0] >= 1.46) & (lg[:, 0] <= 1.56)
            ax.plot(1e3 * (lg[sel, 0] - 1.5), lg[sel, 1] - lg[sel, 2], color=col, ls=ls, lw=1.4, label=label)
        ax.axvline(0.0, color="0.8", lw=0.8)
        ax.set_xlabel("time from the reference's drop [ms]")
        ax.set_ylabel("force error F - F_d [N]")
        ax.set_title(f"tooth 90 N, 1 Hz on {args.preset}: the 180 N drop met half-way")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
        fig.tight_layout()
        fig.savefig(args.figure)
        print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
