"""Where the compensated cascade's low-speed limit cycle comes from (docs/position.md).

    python docs/experiments/position_limit_cycle.py

The 10 mm, 0.1 Hz sine of the position benchmark with the compensated cascade, 6 s, window
t >= 2 s, on the paper rig as is, with ideal sensors (no noise, no quantization), and with
ideal sensors and an ideal valve (valve_order 0).  Printed: rms position error [mm], the
standard deviation of the measured force about its 0.2 s moving mean [N] and the dominant
frequency of that oscillation [Hz].
"""

from __future__ import annotations

import numpy as np

from evaluation.position_benchmark import POSITION_SCENARIOS, scenario_metrics
from pneumatic_env.config import load_config
from pneumatic_env.controllers.cascade import Cascade, simulate_position
from pneumatic_env.controllers.design1 import Design1


def main() -> None:
    """Run the three variants and print the table."""
    plant = load_config("paper_rig").plant
    sc = next(s for s in POSITION_SCENARIOS if s.id == "slow_sine_10mm_0.1Hz")
    nominal = plant.replace(initial_position=sc.start())
    ideal = nominal.replace(pressure_noise=0.0, position_noise=0.0, position_quantum=0.0, pressure_quantum=0.0)
    cases = [("paper rig", nominal), ("ideal sensors", ideal), ("ideal sensors + ideal valve", ideal.replace(valve_order=0))]
    print(f"{'variant':>28}  rms [mm]  force osc. std [N]  frequency [Hz]")
    for name, pl in cases:
        log = simulate_position(pl, sc.reference, Cascade(inner=Design1(nominal=nominal)), 6.0, 0).log
        sel = log[:, 0] >= 2.0
        f = log[sel, 5]
        osc = f - np.convolve(f, np.ones(2001) / 2001, "same")
        core = osc[1000:-1000]
        spec = np.abs(np.fft.rfft(core))
        freqs = np.fft.rfftfreq(core.size, plant.control_period)
        k = 1 + int(np.argmax(spec[1:]))
        print(f"{name:>28}  {scenario_metrics(log, sc)['rms'] * 1e3:8.3f}  {np.std(core):18.1f}  {freqs[k]:14.1f}")


if __name__ == "__main__":
    main()
