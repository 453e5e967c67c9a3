#!/usr/bin/env python
"""The jump-anticipation residual: its teacher's headroom, and a picture of a tooth drop.

    python scripts/anticipation.py [--preset paper_rig] [--plants 1] [--seed 0] [--review]
                                      [--policy policies/residual_anticipate] [--figure PNG]

On the rows of the benchmark whose reference jumps (tooth, steps), with ``--review`` also on
the references of the independent review (``REVIEW_CASES``), on ``--plants`` plants of
``--preset`` (benchmark convention: plants from ``default_rng(seed)``, noise of plant i from
``seed + i``), prints the mean rms and peak error [N] over t >= 1 s of:

* ``base``: the policy's base controller alone (``design1_adaptive`` with the policy's gains),
* ``teacher``: the same base driven by the privileged anticipation teacher
  (``agents.distill._anticipate``: it reads the true plant's full-stroke force rate),
* ``policy``: the distilled student (``--policy``), which reads only measured signals,
* ``rule``: the teacher's rule written by hand on what a rig knows instead of the truth (the
  corrected model's full-stroke force rates of ``env.rate_limits`` for R, the model valve's
  lag): the classical counterpart of the policy, not a benchmark controller,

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
from numba import njit  # noqa: E402

from agents.distill import _anticipate, push_toward_jump, valve_lag  # noqa: E402
from agents.evaluate import metrics_from_logs, policy_logs  # noqa: E402
from agents.policy import load_policy, make_residual_env  # noqa: E402
from evaluation.benchmark import noise_seeds, resolve_scenarios  # noqa: E402
from pneumatic_env import closed_loop as CL  # noqa: E402
from pneumatic_env import kernel as K  # noqa: E402
from pneumatic_env.config import load_config  # noqa: E402
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal  # noqa: E402
from pneumatic_env.env import draw_plants  # noqa: E402
from pneumatic_env.references import Reference, next_jump  # noqa: E402
from pneumatic_env.rollout import simulate_batch  # noqa: E402


@njit(cache=True)
def model_rule(S: np.ndarray, PN: np.ndarray, R: np.ndarray, horizon: float, period: float, out: np.ndarray,
               jmin: float) -> None:
    """The teacher's rule on what a rig knows: the corrected model's full-stroke rates
    (``laws.rate_limits``, ``X_RUP``/``X_RDN``) for R and the model valve's lag.
    """
    for i in range(S.shape[0]):
        jump, tj, dfd = next_jump(R[i], S[i, K.S_T], horizon, jmin)
        out[i] = 0.0
        if jump != 0.0:
            full = S[i, CL.X_RUP] if jump > 0.0 else S[i, CL.X_RDN]
            out[i] = push_toward_jump(jump, tj, dfd, full, valve_lag(PN[i]), S[i, CL.X_ERR], period)


#: references outside the benchmark on which the independent review probed the policy (docs/residual.md)
REVIEW_CASES = {
    "square_5N_1Hz": Reference("square", 5.0, 1.0),
    "step_20N_1.7s": Reference("step", 20.0, offset=-10.0, t_step=1.7),
    "square_20N_0.5Hz": Reference("square", 20.0, 0.5, phase=0.3),
    "square_20N_33Hz": Reference("square", 20.0, 33.0),
    "square_60N_2Hz": Reference("square", 60.0, 2.0, phase=0.3),
    "step_200N_1.7s": Reference("step", 200.0, offset=-100.0, t_step=1.7),
    "sine_150N_6Hz": Reference("sine", 150.0, 6.0),
    "triangle_150N_3Hz": Reference("triangle", 150.0, 3.0),
}


def rule_logs(pol, plants, refs, seeds, nominal, mode: str, duration: float = 3.0) -> np.ndarray:
    """The policy's env driven by the action 0 (``"base"``: the base alone), the privileged
    teacher (``"teacher"``) or the hand-written rule on the model (``"rule"``); logs at 100 us.
    """
    cfg = make_residual_env(pol.env_kwargs).unwrapped.config
    horizon = float(cfg.jump_preview) or cfg.preview_steps * cfg.preview_dt
    period, jmin = float(pol.env_kwargs["agent_period"]), float(cfg.jump_min)

    def rule(S: np.ndarray, P: np.ndarray, R: np.ndarray, PN: np.ndarray) -> np.ndarray:
        out = np.zeros(S.shape[0])
        if mode == "teacher":
            _anticipate(S, P, R, horizon, period, out, jmin)
        elif mode == "rule":
            model_rule(S, PN, R, horizon, period, out, jmin)
        return out

    return policy_logs(pol, plants, refs, seeds, duration, nominal=nominal, rule=rule)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="paper_rig")
    ap.add_argument("--plants", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--policy", default=str(ROOT / "policies" / "residual_anticipate"))
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "anticipation_tooth.png"))
    ap.add_argument("--review", action="store_true",
                    help="also the references of the independent review (REVIEW_CASES: small and close jumps, a 200 N step, fast large sines)")
    args = ap.parse_args()

    nom = nominal_model(args.preset)
    pol = policy_on_nominal(load_policy(args.policy), nom)  # the preset's model, as the benchmark runs it
    plants = draw_plants(load_config(args.preset), args.plants, args.seed)
    seeds = noise_seeds(args.seed, args.plants)
    traces = {}
    print(f"{args.preset}, {args.plants} plant(s), seed {args.seed}: mean rms / mean peak [N], t >= 1 s")
    cases = [(sc.id, sc.plant_for, sc.reference()) for sc in resolve_scenarios("all")
             if sc.id.startswith(("tooth", "step"))]
    if args.review:
        cases += [(name, lambda p: p, ref) for name, ref in REVIEW_CASES.items()]
    for sid, plant_for, ref in cases:
        pl = [plant_for(p) for p in plants]
        rf = [ref] * len(pl)
        runs = {"design1": simulate_batch(pl, rf, [nom.design1()] * len(pl), 3.0, list(seeds)),
                "base": rule_logs(pol, pl, rf, seeds, nom.plant, "base"),
                "policy": policy_logs(pol, pl, rf, seeds, 3.0, nominal=nom.plant),
                "teacher": rule_logs(pol, pl, rf, seeds, nom.plant, "teacher"),
                "rule": rule_logs(pol, pl, rf, seeds, nom.plant, "rule")}
        m = {k: metrics_from_logs(v, 1.0) for k, v in runs.items()}
        print(f"  {sid:22s} " + "  ".join(f"{k} {v[:, 1].mean():6.2f} / {v[:, 0].mean():6.1f}" for k, v in m.items()))
        if sid.startswith("tooth_90N"):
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
