"""Time ``pneumatic-force benchmark``: the default run and the ``--plants 100`` run.

The default run is the paper suite with Design 1 and Design 2 on one plant of the paper-rig
preset, timed after a JIT warm-up.

Usage (from the repository root)::

    python scripts/bench_paper_suite.py            # default run, median of 5 + 1 x --plants 100
    python scripts/bench_paper_suite.py --repeats 3 --big-plants 0   # skip the big run

Prints the wall-clock medians [s] side by side: the whole command (rollouts, figures,
results.json/csv, report) and the rollouts alone, with the process CPU time (all threads)
and the load average, since the machine's two cores are shared: on a busy machine the
wall clock grows, the CPU time much less (CPU / cores is the idle-machine estimate).
Targets (the benchmark's speed targets): default run <= 5 s after warm-up; --plants 100 well under a minute.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from evaluation import benchmark as B  # noqa: E402
from pneumatic_env.config import load_config  # noqa: E402
from pneumatic_env.env import draw_plants  # noqa: E402


def _args(out: Path, **kw: object) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    B.add_arguments(parser)
    argv = ["--out", str(out), "--no-progress", "--overwrite"]  # every repeat writes into the same folder
    for k, v in kw.items():
        flag = "--" + k.replace("_", "-")
        argv += [flag] if v is True else [flag, str(v)]
    return parser.parse_args(argv)


def _time_command(out: Path, repeats: int, **kw: object) -> list[tuple[float, float]]:
    times = []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        B.run(B.prepare(_args(out, **kw)))
        times.append((time.perf_counter() - t0, time.process_time() - c0))
    return times


def _time_rollouts(repeats: int, n_plants: int) -> list[tuple[float, float]]:
    cfg = load_config("paper_rig")
    plants = draw_plants(cfg, n_plants, 0)
    seeds = B.noise_seeds(0, n_plants)
    ctrls = B.make_controllers(["design1", "design2"], cfg.plant)
    times = []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        B.run_classical(ctrls, B.SCENARIOS, plants, seeds)
        times.append((time.perf_counter() - t0, time.process_time() - c0))
    return times


def main() -> None:
    """Run the timings and print them."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the default run (median)")
    ap.add_argument("--big-plants", type=int, default=100, help="plants of the big run (0 skips it)")
    a = ap.parse_args()
    import os

    import numba

    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t0 = time.perf_counter()
        B.run(B.prepare(_args(out)))  # warm-up: JIT compile or cache load, matplotlib import
        warm = time.perf_counter() - t0
        full = _time_command(out, a.repeats)
        sim = _time_rollouts(a.repeats, 1)
        print(f"machine: {numba.config.NUMBA_NUM_THREADS} numba threads; warm-up run {warm:.2f} s")
        print(f"{'run':<44} {'median [s]':>10} {'min [s]':>8} {'max [s]':>8} {'CPU med [s]':>11}  repeats")
        rows = [("default run, whole command (with figures)", full),
                ("default run, rollouts only (26 rows x 3 s)", sim)]
        if a.big_plants > 0:
            big = _time_command(out, 1, plants=a.big_plants, no_figures=True)
            rows.append((f"--plants {a.big_plants} --no-figures, whole command", big))
        for name, ts in rows:
            wall = [w for w, _ in ts]
            cpu = statistics.median(c for _, c in ts)
            print(f"{name:<44} {statistics.median(wall):>10.2f} {min(wall):>8.2f} {max(wall):>8.2f} "
                  f"{cpu:>11.2f}  {len(ts)}")
    print(f"load average (1 min) at start {load0:.2f}, at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
