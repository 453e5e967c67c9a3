"""Design 1 vs Design 2 on the paper's 90 N sine: peak and rms force errors (docs/controllers.md).

Runs both controllers of :mod:`baselines` with their default (paper) gains on the default
plant (``PlantParams()``: Table 2 values and the assumptions of docs/model.md sec. 10, 2nd-order valve lag,
sensor noise and quantization on) for 3 s per run, measures the error F_measured - F_d [N]
for t >= 1 s, and prints a Markdown table with the paper's Table 4 values beside.  Each
scenario is run with ``--seeds`` sensor-noise seeds (both designs see the same noise); the
table gives the median over seeds and, in brackets, the min-max range.

``--kappa-rel K1 K2 ...`` adds a second table: Design 1's rms error [N] for each relative
nonlinear damping gain ``kappa_rel`` on plants with beta at Table 2's min, nominal and max,
at 1 and 3 Hz (median over the seeds).

    python scripts/controllers_table.py [--freqs 0.5 1 2 3] [--seeds 5]
    python scripts/controllers_table.py --kappa-rel 0 0.5 2 8
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from evaluation.scenarios import PAPER_TABLE4  # the paper's Table 4, defined once
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.rollout import force_metrics, simulate_batch

__all__ = ["run", "kappa_sweep", "main"]

def run(freqs: list[float], amplitude: float = 90.0, n_seeds: int = 5, duration: float = 3.0,
        t_start: float = 1.0) -> dict[float, np.ndarray]:
    """{frequency [Hz]: array (n_seeds, 4) of (D1 peak, D2 peak, D1 rms, D2 rms) [N]}."""
    plant = PlantParams()
    rows = [(f, s) for f in freqs for s in range(n_seeds)]
    refs = [Reference(kind="sine", amplitude=amplitude, frequency=f) for f, _ in rows]
    seeds = [s for _, s in rows]
    n = len(rows)
    ctrls: list[object] = [Design1()] * n + [Design2()] * n
    logs = simulate_batch([plant] * (2 * n), refs + refs, ctrls, duration=duration,
                          seeds=seeds + seeds)
    if not np.isfinite(logs).all():
        raise RuntimeError("non-finite values in a closed-loop log")
    out: dict[float, np.ndarray] = {f: np.zeros((n_seeds, 4)) for f in freqs}
    for i, (f, s) in enumerate(rows):
        p1, r1 = force_metrics(logs[i], t_start)
        p2, r2 = force_metrics(logs[n + i], t_start)
        out[f][s] = (p1, p2, r1, r2)
    return out


def kappa_sweep(kappa_rels: list[float], betas: tuple[float, ...] = (0.075, 0.7023, 1.3297),
                freqs: tuple[float, ...] = (1.0, 3.0), amplitude: float = 90.0, n_seeds: int = 5,
                duration: float = 3.0, t_start: float = 1.0) -> dict[tuple[float, float], np.ndarray]:
    """{(beta, frequency): array (len(kappa_rels),) of Design 1's median rms error [N]}."""
    rows = [(b, f, k, s) for b in betas for f in freqs for k in kappa_rels for s in range(n_seeds)]
    logs = simulate_batch(
        [PlantParams(beta=b) for b, _, _, _ in rows],
        [Reference(kind="sine", amplitude=amplitude, frequency=f) for _, f, _, _ in rows],
        [Design1(kappa_rel=k) for _, _, k, _ in rows],
        duration=duration, seeds=[s for _, _, _, s in rows],
    )
    rms = np.array([force_metrics(log, t_start)[1] for log in logs])
    rms = rms.reshape(len(betas), len(freqs), len(kappa_rels), n_seeds)
    return {(b, f): np.median(rms[i, j], axis=-1) for i, b in enumerate(betas)
            for j, f in enumerate(freqs)}


def _cell(x: np.ndarray) -> str:
    if x.size == 1:
        return f"{x[0]:.2f}"
    return f"{np.median(x):.2f} [{x.min():.2f}-{x.max():.2f}]"


def main(argv: list[str] | None = None) -> int:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--freqs", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0],
                    help="sine frequencies [Hz] (default: 0.5 1 2 3)")
    ap.add_argument("--amplitude", type=float, default=90.0, help="sine amplitude [N]")
    ap.add_argument("--seeds", type=int, default=5, help="noise seeds per scenario")
    ap.add_argument("--duration", type=float, default=3.0, help="run length [s]")
    ap.add_argument("--t-start", type=float, default=1.0, help="metrics window start [s]")
    ap.add_argument("--kappa-rel", type=float, nargs="+", default=None,
                    help="also sweep Design 1's kappa_rel over these values")
    a = ap.parse_args(argv)
    if a.seeds < 1 or not 0 <= a.t_start < a.duration:
        ap.error("need --seeds >= 1 and 0 <= --t-start < --duration")
    t0 = time.perf_counter()
    res = run(a.freqs, a.amplitude, a.seeds, a.duration, a.t_start)
    wall = time.perf_counter() - t0
    print(f"{a.amplitude:g} N sine, default plant, {a.duration:g} s runs, metrics for "
          f"t >= {a.t_start:g} s, median [min-max] over {a.seeds} noise seed(s); errors in N")
    print()
    print("| f (Hz) | D1 peak | D2 peak | D1 rms | D2 rms | paper D1 peak / D2 peak / D1 rms / D2 rms |")
    print("|---|---|---|---|---|---|")
    for f in a.freqs:
        m = res[f]
        paper = PAPER_TABLE4.get(f) if a.amplitude == 90.0 else None
        ptxt = (" / ".join(f"{v:.2f}" for v in (paper.design1_peak, paper.design2_peak, paper.design1_rms,
                                                 paper.design2_rms)) if paper else "-")
        print(f"| {f:g} | {_cell(m[:, 0])} | {_cell(m[:, 1])} | {_cell(m[:, 2])} | "
              f"{_cell(m[:, 3])} | {ptxt} |")
    print()
    print(f"({2 * len(a.freqs) * a.seeds} closed-loop runs in {wall:.1f} s, compilation included)")
    if a.kappa_rel:
        sweep = kappa_sweep(a.kappa_rel, amplitude=a.amplitude, n_seeds=a.seeds,
                            duration=a.duration, t_start=a.t_start)
        print()
        print(f"Design 1 rms error [N] vs kappa_rel, {a.amplitude:g} N sine, plant beta varied "
              f"(controller on beta_n = 0.7023), median over {a.seeds} seed(s)")
        print()
        print("| beta | f (Hz) | " + " | ".join(f"kappa_rel = {k:g}" for k in a.kappa_rel) + " |")
        print("|---|---|" + "---|" * len(a.kappa_rel))
        for (b, f), r in sweep.items():
            print(f"| {b:g} | {f:g} | " + " | ".join(f"{v:.2f}" for v in r) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
