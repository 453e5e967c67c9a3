"""Sweeps behind the cascade's two design defaults (pneumatic_env.controllers.cascade.Cascade).

    nice -n 10 python docs/experiments/position_design_sweep.py

Table 1, the outer-loop pole omega_o = ratio * omega_f.
omega_f = 72.4 rad/s is Design 1's force-loop bandwidth (the fast root of s^2 + K_2 s + K_1
for the paper's gains).  For each ratio it prints the designed gains and, on the paper-rig
preset (seed-0 sensor noise), the rms and peak position errors of a 100 mm, 0.5 Hz sine
(t >= 1 s) and a 10 mm, 0.1 Hz sine (a low-speed, stick-slip case, t >= 2 s) with and
without the LuGre friction compensation, and the fraction of time the spool sits at its limit.
This is the measurement behind the default ``bandwidth_ratio = 1`` (docs/position.md).

Table 2, the LuGre observer's feedback gain k_z (v_z = -k_z e) at ratio 1: rms errors of
the benchmark's sine, slow and move scenarios for k_z = 0 ... 1000 1/s (and without
compensation), behind the default ``observer_gain = 50``.
"""

from __future__ import annotations

import numpy as np

from evaluation.position_benchmark import POSITION_SCENARIOS, scenario_metrics
from pneumatic_env.config import load_config
from pneumatic_env.controllers.cascade import (
    Cascade,
    force_loop_bandwidth,
    position_metrics,
    simulate_position_batch,
)
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.position_refs import PositionReference


def main() -> None:
    """Run the sweep and print the table."""
    plant = load_config("paper_rig").plant
    inner = Design1(nominal=plant)
    refs = [(PositionReference("sine", 0.25, 0.1, 0.5, stroke=plant.stroke), 1.0),
            (PositionReference("sine", 0.25, 0.01, 0.1, stroke=plant.stroke), 2.0)]
    ratios = [0.25, 0.5, 1.0, 1.5, 2.0, 3.0]
    rows = [(ra, fc, ref, t0) for ra in ratios for fc in (False, True) for ref, t0 in refs]
    ctrls = [Cascade(inner=inner, bandwidth_ratio=ra, friction_compensation=fc, observer_gain=0.0)
             for ra, fc, _, _ in rows]
    logs = simulate_position_batch([plant] * len(rows), [r for _, _, r, _ in rows], ctrls, duration=8.0,
                                   seeds=[0] * len(rows))
    wf = force_loop_bandwidth(inner)
    print(f"omega_f = {wf:.1f} rad/s; errors in mm; sat = fraction of samples with the spool at +-u_max")
    print("ratio  omega_o   K_p [N/m]  K_d [N s/m]  K_i [N/(m s)]  FC   "
          "sine100 rms  peak   sat   slow10 rms  peak   sat")
    umax = plant.spool_max
    for j in range(0, len(rows), 2):
        ra, fc = rows[j][0], rows[j][1]
        kp, kd, ki = ctrls[j].gains
        cells = []
        for k in range(2):
            log = logs[j + k]
            pk, rms = position_metrics(log, rows[j + k][3])
            sat = float(np.mean(np.abs(log[:, 7]) >= umax * (1 - 1e-9)))
            cells.append(f"{rms * 1e3:11.3f} {pk * 1e3:6.2f} {sat:5.2f}")
        print(f"{ra:5.2f}  {ra * wf:7.1f}  {kp:10.0f}  {kd:11.1f}  {ki:13.0f}  {'on ' if fc else 'off'}  "
              + "   ".join(cells))

    print("\nObserver gain k_z [1/s] (ratio 1, friction compensation on): rms error [mm] of the benchmark scenarios")
    kzs = [None, 0.0, 10.0, 30.0, 50.0, 100.0, 300.0, 1000.0]
    print(f"{'scenario':>24}  " + "  ".join(f"{'off' if k is None else f'{k:g}':>6}" for k in kzs))
    for sc in [s for s in POSITION_SCENARIOS if s.group in ("sine", "slow", "moves")]:
        p2 = plant.replace(initial_position=sc.start())
        cs = [Cascade(inner=Design1(nominal=p2), friction_compensation=k is not None, observer_gain=k or 0.0)
              for k in kzs]
        lg = simulate_position_batch([p2] * len(cs), [sc.reference] * len(cs), cs, sc.duration, [0] * len(cs))
        print(f"{sc.describe():>24}  " + "  ".join(f"{scenario_metrics(x, sc)['rms'] * 1e3:6.3f}" for x in lg))


if __name__ == "__main__":
    main()
