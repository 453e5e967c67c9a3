"""Grid search for the spool-PID baseline's gains (pneumatic_env.controllers.cascade.PID_GAINS).

    nice -n 10 python scripts/tune_position_pid.py

On the paper-rig preset (nominal plant, seed-0 sensor noise) it scores every (k_p, k_i, k_d)
of a coarse grid by the sum of the rms position errors [m] of two references that the
benchmark also runs: a 100 mm, 0.5 Hz sine (t >= 1 s) and a 100 mm point-to-point move
sequence (v_max 0.3 m/s, a_max 3 m/s^2; whole run), and prints the ten best.  A grid-tuned PID
is a fair, strong version of the plain baseline: it gets no model, only its three gains.
"""

from __future__ import annotations

import itertools

import numpy as np

from pneumatic_env.config import load_config
from pneumatic_env.controllers.cascade import PidSpool, position_metrics, simulate_position_batch
from pneumatic_env.position_refs import PositionReference


def main() -> None:
    """Run the grid and print the best gains."""
    plant = load_config("paper_rig").plant
    refs = [PositionReference("sine", 0.25, 0.1, 0.5, stroke=plant.stroke),
            PositionReference("moves", 0.25, 0.1, targets=(0.35, 0.15, 0.35, 0.25), v_max=0.3, a_max=3.0,
                              dwell=0.3, stroke=plant.stroke)]
    windows = [1.0, 0.0]
    kps = [0.02, 0.05, 0.1, 0.2, 0.5, 1.0]
    kis = [0.0, 2.0, 5.0, 10.0]  # as multiples of k_p [1/s]
    kds = [0.0, 5e-4, 1e-3, 2e-3, 4e-3, 8e-3]
    grid = list(itertools.product(kps, kis, kds))
    ctrls = [PidSpool(kp=kp, ki=kp * ki, kd=kd, nominal=plant) for kp, ki, kd in grid]
    rows = [(c, r) for c in ctrls for r in refs]
    logs = simulate_position_batch([plant] * len(rows), [r for _, r in rows], [c for c, _ in rows],
                                   duration=4.0, seeds=[0] * len(rows))
    scores = []
    for j, (kp, ki, kd) in enumerate(grid):
        rms = [position_metrics(logs[2 * j + k], windows[k])[1] for k in range(2)]
        score = float(np.sum(rms)) if all(np.isfinite(rms)) else np.inf
        scores.append((score, kp, kp * ki, kd, rms))
    scores.sort(key=lambda s: s[0])
    print("score [mm]  k_p [m/m]  k_i [m/(m s)]  k_d [m s/m]  sine rms [mm]  moves rms [mm]")
    for sc, kp, ki, kd, rms in scores[:10]:
        print(f"{sc * 1e3:10.3f}  {kp:9.3g}  {ki:13.3g}  {kd:11.3g}  {rms[0] * 1e3:13.3f}  {rms[1] * 1e3:14.3f}")


if __name__ == "__main__":
    main()
