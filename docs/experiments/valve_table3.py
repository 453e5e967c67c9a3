#!/usr/bin/env python3
"""The valve characteristic against Table 3's growth of Design 2's error with amplitude.

Table 3 (paper): Design 2's rms force error grows x1.21 from the 75 N to the 100 N sine (1 Hz);
the ``paper_rig`` preset with the linear valve gives x1.56.  This script sweeps the optional
piecewise characteristic (docs/model.md sec. 2) of the paper rig's plant over a grid of
overlaps, centre leakages and areas at half opening (no value is tuned to the paper's number),
runs the benchmark's Design 2 and Design 1 rows for both amplitudes (the benchmark's own
``run_classical``, the paper rig's noise seed) and prints the growth for each.

Usage::

    nice python docs/experiments/valve_table3.py
"""

from __future__ import annotations

import itertools
import sys

from evaluation.benchmark.run import run_classical
from evaluation.benchmark.suite import noise_seeds, resolve_scenarios
from evaluation.scenarios import PAPER_TABLE3
from pneumatic_env.config import load_config
from pneumatic_env.controllers.factory import make_controllers
from pneumatic_env.controllers.nominal import nominal_model

OVERLAPS = (0.0, 0.01, 0.02, 0.04, 0.06, 0.08, 0.10)   # fraction of u_max
LEAKS = (0.0, 0.002)                              # fraction of W u_max
HALVES = (0.5, 0.4, 0.6)                          # area at half opening / full area


def main() -> int:
    cfg = load_config("paper_rig")
    base = cfg.plant
    ctrl = make_controllers(["design1", "design2"], nominal_model("paper_rig"))
    scen = resolve_scenarios("sine_75N_1Hz,sine_100N_1Hz")
    cases = [("linear", base)]
    for o, lk, h in itertools.product(OVERLAPS, LEAKS, HALVES):
        if o == 0.0 and lk == 0.0 and h == 0.5:
            continue
        p = base.replace(valve_characteristic="piecewise", valve_overlap=o * base.spool_max,
                         valve_leakage_area=lk * base.port_width * base.spool_max, valve_area_half=h)
        cases.append((f"overlap {o * 100:4.1f} % leak {lk * 100:3.1f} % half {h:.2f}", p))
    seed = noise_seeds(0, 1)[0]
    res = run_classical(ctrl, scen, [p for _, p in cases], seeds=[seed] * len(cases))
    ids = list(ctrl)
    print(f"{'plant':40s} " + " ".join(f"{c + ' 75N':>11s} {c + ' 100N':>12s} {'growth':>7s}" for c in ids))
    for j, (name, _) in enumerate(cases):
        cols = []
        for i in range(len(ids)):
            a, b = float(res.rms[i, 0, j]), float(res.rms[i, 1, j])
            cols.append(f"{a:11.2f} {b:12.2f} {b / a:7.3f}")
        print(f"{name:40s} " + " ".join(cols))
    for c in ids:
        a, b = PAPER_TABLE3[75.0].get(c)[1], PAPER_TABLE3[100.0].get(c)[1]
        print(f"paper Table 3 {c} rms: {a} N -> {b} N, growth {b / a:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
