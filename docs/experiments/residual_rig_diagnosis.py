#!/usr/bin/env python
"""Where a residual policy's peak error arises on a fixed rig: sensor noise or end-stop contact.

    python docs/experiments/residual_rig_diagnosis.py [--policy history/policies/residual_ppo] [--preset paper_rig]
                                                [--seeds 5]

For the 90 N sines at 0.5 and 1 Hz and the 90 N triangle, runs Design 1 alone and Design 1 +
the policy (base controller on the preset's own plant as its model) on the preset's plant with
its own pressure noise and with the noise lowered to 1 kPa and 0.3 kPa, ``--seeds`` noise
seeds each (7 000 000 + i), and prints the mean peak and rms measured-force errors [N] over
t >= 1 s of 3 s runs.  Then, for the first seed, the time, reference, piston position and
velocity at each controller's peak (a peak at x = 0 or x = stroke is in contact with a stop).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def main() -> int:
    """Print the noise sweep and the peak locations."""
    import numpy as np

    from agents.evaluate import design1_logs, metrics_from_logs, policy_logs
    from agents.policy import load_policy
    from pneumatic_env.config import load_config
    from pneumatic_env.references import Reference

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="history/policies/residual_ppo")
    ap.add_argument("--preset", default="paper_rig")
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    pol = load_policy(args.policy)
    cfg = load_config(args.preset)
    refs = [Reference("sine", 90.0, 0.5), Reference("sine", 90.0, 1.0), Reference("triangle", 90.0, 1.0)]
    seeds = [7_000_000 + i for i in range(args.seeds)]
    print("| pressure noise [Pa] | reference | D1 peak | policy peak | D1 rms | policy rms |")
    print("|---:|---|---:|---:|---:|---:|")
    for noise in (cfg.plant.pressure_noise, 1000.0, 300.0):
        pl = cfg.plant.replace(pressure_noise=noise)
        P = [pl] * (len(refs) * len(seeds))
        R = [r for r in refs for _ in seeds]
        S = [s for _ in refs for s in seeds]
        a = metrics_from_logs(policy_logs(pol, P, R, S, 3.0, nominal=cfg.plant))
        b = metrics_from_logs(design1_logs(P, R, S, 3.0, pol.env_kwargs.get("base", "design1"), cfg.plant))
        for j, r in enumerate(refs):
            sl = slice(j * len(seeds), (j + 1) * len(seeds))
            print(f"| {noise:.0f} | {r.kind} {r.amplitude:g} N {r.frequency:g} Hz | {b[sl, 0].mean():.2f} | "
                  f"{a[sl, 0].mean():.2f} | {b[sl, 1].mean():.2f} | {a[sl, 1].mean():.2f} |")
    print(f"\nPeak location, seed {seeds[0]} (x in [0, {cfg.plant.stroke:g}] m):")
    for noise in (cfg.plant.pressure_noise, 300.0):
        pl = cfg.plant.replace(pressure_noise=noise)
        for r in refs:
            logs = {"design1": design1_logs([pl], [r], seeds[:1], 3.0, pol.env_kwargs.get("base", "design1"),
                                            cfg.plant)[0],
                    "policy": policy_logs(pol, [pl], [r], seeds[:1], 3.0, nominal=cfg.plant)[0]}
            for name, lg in logs.items():
                t = lg[:, 0]
                e = np.abs(lg[:, 1] - lg[:, 2]) * (t >= 1.0)
                k = int(np.argmax(e))
                print(f"  noise {noise:.0f} Pa, {r.kind} {r.frequency:g} Hz, {name:8s}: peak {e[k]:.2f} N at "
                      f"t {t[k]:.4f} s, F_d {lg[k, 2]:.1f} N, x {lg[k, 6]:.4f} m, v {lg[k, 7]:+.4f} m/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
