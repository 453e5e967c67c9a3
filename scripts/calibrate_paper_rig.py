"""Score candidate paper-rig plants against the paper's Tables 3 and 4 (Design 1 and Design 2).

Prints, per candidate, the worst Design 1 deviation as |log2(sim/paper)| (a factor of 2 is
1.0) and the worst Design 2 relative deviation (+-35 % is 0.35) over all peak and rms
entries, then the row-by-row table of the best candidate.  Metrics: measured force error,
t in [1, 4) s of a 4 s run, noise seed 0 (the benchmark's window).

    python scripts/calibrate_paper_rig.py            # the grid that chose configs/paper_rig.yaml
"""

from __future__ import annotations

import itertools

import numpy as np

from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.rollout import simulate_batch

# (Design 1 peak, Design 2 peak, Design 1 rms, Design 2 rms) [N], docs/model.md sec. 12
T3 = {75: (9.04, 22.28, 4.21, 16.83), 80: (10.74, 22.77, 5.25, 17.24), 85: (9.63, 23.26, 3.94, 17.66),
      90: (10.35, 23.85, 4.21, 18.25), 95: (9.53, 26.11, 3.82, 19.15), 100: (9.91, 26.71, 3.93, 20.29)}
T4 = {0.5: (9.54, 19.70, 4.33, 14.50), 1.5: (9.35, 28.50, 3.46, 20.23), 2.0: (9.74, 32.99, 3.35, 23.07),
      2.5: (10.42, 37.63, 4.23, 25.32), 3.0: (10.50, 42.47, 4.84, 28.30)}
ROWS = [(a, 1.0, v) for a, v in T3.items()] + [(90.0, f, v) for f, v in T4.items()]


def evaluate(kw: dict, verbose: bool = False) -> tuple[float, float]:
    """(worst D1 |log2 ratio|, worst D2 |relative deviation|) of the plant ``PlantParams(**kw)``."""
    plant = PlantParams().replace(**kw)
    refs = [Reference("sine", a, f) for a, f, _ in ROWS]
    n = len(refs)
    logs = simulate_batch([plant] * 2 * n, refs * 2, [Design1()] * n + [Design2()] * n, 4.0, seeds=[0] * 2 * n)
    w1 = w2 = 0.0
    for i, (a, f, paper) in enumerate(ROWS):
        res = []
        for j in (i, i + n):
            sel = logs[j, :, 0] >= 1.0
            e = logs[j, sel, 1] - logs[j, sel, 2]
            res.append((np.abs(e).max(), np.sqrt(np.mean(e * e))))
        (p1, r1), (p2, r2) = res
        w1 = max(w1, abs(np.log2(p1 / paper[0])), abs(np.log2(r1 / paper[2])))
        w2 = max(w2, abs(p2 / paper[1] - 1), abs(r2 / paper[3] - 1))
        if verbose:
            print(f"{a:5.0f} N {f:3.1f} Hz | D1 peak {p1:5.2f} ({paper[0]:5.2f}) rms {r1:5.2f} ({paper[2]:4.2f})"
                  f" | D2 peak {p2:5.2f} ({paper[1]:5.2f}) rms {r2:5.2f} ({paper[3]:5.2f})")
    return w1, w2


def main() -> None:
    """Run the grid and print the scores."""
    grid = {
        "beta": (0.7023, 1.15, 1.25),
        "pressure_noise": (1000.0, 2000.0, 2600.0),
        "friction": ((60.0, 40.0, 150.0), (52.0, 32.0, 110.0)),
    }
    best = None
    for beta, noise, (fs, fc, s2) in itertools.product(*grid.values()):
        kw = {"beta": beta, "pressure_noise": noise, "static_friction": fs, "coulomb_friction": fc,
              "viscous_friction": s2}
        w1, w2 = evaluate(kw)
        score = max(w1, w2 / 0.35)
        print(f"score {score:5.3f}  D1 worst |log2| {w1:4.2f}  D2 worst rel {w2:4.2f}  {kw}", flush=True)
        if best is None or score < best[0]:
            best = (score, kw)
    assert best is not None
    print("\nbest:", best[1])
    evaluate(best[1], verbose=True)


if __name__ == "__main__":
    main()
