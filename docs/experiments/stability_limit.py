"""How the derived RK4 stability limit compares with what the integrator really does.

A piston pressed into the right end stop (valve fully open for 0.15 s, then fully reversed),
the default plant with a lighter and lighter moving mass, integrated with the default 2 RK4
substeps per 100 us (validation bypassed, so the refused plants run too).  For each mass it
prints the limit ratio ``h |lambda| / rk4_radius()`` (> 1: refused at validation), whether
the state stayed finite over 0.3 s, and the standard deviation of the end-stop force over the
contact phase against a 40-substep reference run: a large value is chatter, an integration
that is bounded but wrong.

    python docs/experiments/stability_limit.py
"""

from __future__ import annotations

import numpy as np

from pneumatic_env import kernel as K
from pneumatic_env.params import PARAM_FIELDS, PlantParams
from pneumatic_env.stability import rk4_radius, stiff_modes


def run(mass: float, substeps: int) -> tuple[bool, float]:
    base = PlantParams(initial_position=0.45, pressure_noise=0.0, position_noise=0.0)
    p = base.to_array()
    p[PARAM_FIELDS.index("mass")] = mass
    p[PARAM_FIELDS.index("substeps")] = substeps
    s = np.zeros(K.N_STATE)
    K.reset_state(s, p, 0.0, 0.0, 0.0)
    fstop = []
    for i in range(3000):
        K.rk4_period(s, 0.002 if i < 1500 else -0.002, p)
        if not np.all(np.isfinite(s[:K.N_CONT])):
            return False, float("nan")
        fstop.append(s[K.S_FSTOP])
    return True, float(np.std(fstop[1000:1400]))


def main() -> None:
    r = rk4_radius()
    print(f"RK4 stability radius (smallest in the left half plane): {r:.4f}")
    print("mass [kg] | h|lambda|/radius | finite (2 substeps) | stop-force std 2 substeps [N] | 40 substeps [N]")
    for m in (0.326, 0.05, 0.03, 0.02, 0.015, 0.0125, 0.01, 0.005):
        d = PlantParams().to_dict()
        d["mass"] = m
        ratio = 5e-5 * max(rate for _, rate, _ in stiff_modes(d)) / r
        ok, sd = run(m, 2)
        _, sd_ref = run(m, 40)
        print(f"{m:9.4f} | {ratio:16.3f} | {str(ok):19s} | {sd:29.2f} | {sd_ref:.2f}")


if __name__ == "__main__":
    main()
