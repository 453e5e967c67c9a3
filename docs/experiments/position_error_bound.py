"""The inner loop's bounded force error as a bound on the position error (docs/position.md).

    python docs/experiments/position_error_bound.py

For the cascade's designed gains (paper rig, triple pole at omega_o = omega_f) it prints
||g||_1, the L1 norm of the impulse response from a force disturbance d to the position error
(numerically and in closed form 4 e^-2 / (m omega_o^2)), then, for a few benchmark scenarios
with and without friction compensation, the measured inner-loop force error F - F_d (true
force), the outer loop's total disturbance d = (F - F_d) - (F_fr - f_hat), the bound
||g||_1 max|d| it implies, and the peak and rms position errors actually reached.
"""

from __future__ import annotations

import numpy as np

from evaluation.position_benchmark import POSITION_SCENARIOS, scenario_metrics
from pneumatic_env import position_loop as PL
from pneumatic_env.config import load_config
from pneumatic_env.controllers.cascade import (
    Cascade,
    force_loop_bandwidth,
    position_error_bound,
    simulate_position,
)
from pneumatic_env.controllers.design1 import Design1


def main() -> None:
    """Print the bound and the measured errors."""
    plant = load_config("paper_rig").plant
    casc = Cascade(inner=Design1(nominal=plant))
    kp, kd, ki = casc.gains
    g1 = position_error_bound(plant.mass, kp, kd, ki, 1.0)
    print(f"omega_f = {force_loop_bandwidth(casc.inner):.1f} rad/s, omega_o = {casc.omega_o:.1f} rad/s, "
          f"K_p = {kp:.0f} N/m, K_d = {kd:.1f} N s/m, K_i = {ki:.0f} N/(m s)")
    print(f"||g||_1 = {g1 * 1e3:.4f} mm/N (closed form 4 e^-2 / (m omega_o^2) = "
          f"{4 * np.exp(-2) / (plant.mass * casc.omega_o**2) * 1e3:.4f} mm/N)\n")
    col = {c: i for i, c in enumerate(PL.LOG_COLUMNS)}
    print(f"{'scenario':>24}  FC   |F-F_d| peak/rms [N]  |d| peak [N]  bound [mm]  measured peak/rms [mm]")
    by = {s.id: s for s in POSITION_SCENARIOS}
    for sid in ("sine_100mm_1Hz", "sine_150mm_0.5Hz", "moves_150mm_500mmps", "slow_sine_10mm_0.1Hz"):
        sc = by[sid]
        p2 = plant.replace(initial_position=sc.start())
        for fc in (False, True):
            log = simulate_position(p2, sc.reference, casc.replace(inner=Design1(nominal=p2), friction_compensation=fc),
                                    sc.duration, 0).log
            sel = log[:, 0] >= sc.window_start
            f_true = log[:, col["p_left"]] * plant.area_left - log[:, col["p_right"]] * plant.area_right
            fe = (f_true - log[:, col["force_ref"]])[sel]
            d = fe - (log[:, col["friction"]] - log[:, col["friction_est"]])[sel]
            m = scenario_metrics(log, sc)
            print(f"{sc.describe():>24}  {'on ' if fc else 'off'}  {np.abs(fe).max():9.1f} / {np.sqrt(np.mean(fe**2)):5.2f}"
                  f"  {np.abs(d).max():12.1f}  {g1 * np.abs(d).max() * 1e3:10.2f}  "
                  f"{m['peak'] * 1e3:10.3f} / {m['rms'] * 1e3:.3f}")


if __name__ == "__main__":
    main()
