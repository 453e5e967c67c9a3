"""Time per frame of ``env.render()`` (``render_mode="rgb_array"``), with the old renderer beside it.

Rows, measured side by side in one run (medians over ``--frames`` frames after 2 untimed ones):

* ``env.render()``: :class:`pneumatic_env.plotting.TraceRenderer`, one figure per env redrawn;
* ``trace_figure_rgb`` (a new figure per frame, the renderer before), for comparison.

Each frame follows 100 env steps (10 ms simulated; the picture shows the last 2000 control
periods, 0.2 s).  Run:

    nice -n 10 python scripts/bench_render.py --frames 30
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pneumatic_env  # noqa: E402,F401  (registers the ids)
from pneumatic_env.plotting import trace_figure_rgb  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=30, help="timed frames per row (default 30)")
    args = ap.parse_args()
    env = gym.make("PneumaticForce-v0", render_mode="rgb_array")
    env.reset(seed=0)
    act = np.zeros(1, dtype=np.float32)
    times: dict[str, list[tuple[float, float]]] = {"env.render() (TraceRenderer)": [], "trace_figure_rgb (new figure per frame)": []}
    shape = None
    for k in range(args.frames + 2):
        for _ in range(100):
            env.step(act)
        t0, c0 = time.perf_counter(), time.process_time()
        img = env.render()
        t1, c1 = time.perf_counter(), time.process_time()
        trace_figure_rgb(np.array(env.unwrapped._trace).reshape(-1, 6), env.unwrapped.plant.spool_max)
        t2, c2 = time.perf_counter(), time.process_time()
        shape = img.shape
        if k >= 2:
            times["env.render() (TraceRenderer)"].append((t1 - t0, c1 - c0))
            times["trace_figure_rgb (new figure per frame)"].append((t2 - t1, c2 - c1))
    print(f"frame {shape}, {args.frames} frames each, medians; load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores (the CPU column is what other processes disturb least):\n")
    print("| renderer | wall ms per frame (median) | min-max | CPU ms per frame (median) |")
    print("|---|---|---|---|")
    for name, v in times.items():
        w = [a for a, _ in v]
        c = [b for _, b in v]
        print(f"| {name} | {1e3 * statistics.median(w):.1f} | {1e3 * min(w):.1f}-{1e3 * max(w):.1f} "
              f"| {1e3 * statistics.median(c):.1f} |")


if __name__ == "__main__":
    main()
