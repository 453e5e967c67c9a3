"""Single-env ``step()`` throughput of PneumaticForce-v0, steps/s (target >= 80,000).

Rows, side by side in one run (each step = one 100 us control period at the default
``frame_skip = 1``, the default RK4 substeps inside):

* ``make``: ``gymnasium.make("PneumaticForce-v0")`` at default settings, with the wrappers
  every user gets (TimeLimit, OrderEnforcing, PassiveEnvChecker); the figure the target is about;
* ``make_no_checker``: the same with ``disable_env_checker=True``;
* ``unwrapped``: ``env.unwrapped.step`` (the env class alone: action check, jitted loop,
  observation copy, info dict).

Actions are uniform in [-1, 1], drawn before the clock starts, as (1,) float32 arrays.  Every
row is warmed up (numba compile and caches), then each repeat runs every row in turn (so
background load hits all rows alike) for ``--steps`` steps after an untimed reset; the table
gives the median over ``--repeats`` and the min-max spread.  Run::

    python scripts/bench_env_step.py            # 7 repeats of 10,000 steps
    python scripts/bench_env_step.py --repeats 9 --steps 20000 --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pneumatic_env  # noqa: E402,F401  (registers the ids)

__all__ = ["main", "TARGET_STEPS_PER_S"]

TARGET_STEPS_PER_S = 80_000.0


def cpu_name() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict[str, object]:
    """CPU, core count, load and library versions, for the record."""
    cpu = cpu_name()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "loadavg_1_5_15": [round(x, 2) for x in load],
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "gymnasium": gym.__version__,
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
    }


def _timed_steps(step: Callable[[np.ndarray], object], reset: Callable[[], object],
                 actions: np.ndarray) -> float:
    """Return the steps/s of ``len(actions)`` calls of ``step`` after an untimed ``reset``."""
    reset()
    t0 = time.perf_counter()
    for a in actions:
        step(a)
    return len(actions) / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table (and optionally write JSON)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7, help="timed repeats per row (>= 5), default 7")
    ap.add_argument("--steps", type=int, default=10_000,
                    help="steps per repeat (<= 20000, the registered episode length), default 10000")
    ap.add_argument("--warmup", type=int, default=3000, help="untimed warm-up steps per row")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures to this file")
    args = ap.parse_args(argv)
    if args.repeats < 5:
        ap.error("--repeats must be >= 5")
    if not 1 <= args.steps <= 20_000:
        ap.error("--steps must be in [1, 20000] (one episode, no reset inside the timing)")

    envs = {
        "make": gym.make("PneumaticForce-v0"),
        "make_no_checker": gym.make("PneumaticForce-v0", disable_env_checker=True),
    }
    envs["unwrapped"] = gym.make("PneumaticForce-v0").unwrapped
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (args.steps, 1)).astype(np.float32)
    rows: dict[str, tuple[Callable, Callable]] = {}
    for name, env in envs.items():
        rows[name] = (env.step, lambda env=env: env.reset(seed=0))
    for step, reset in rows.values():  # warm-up: compile, caches, branch predictors
        _timed_steps(step, reset, actions[: args.warmup])

    results: dict[str, list[float]] = {name: [] for name in rows}
    for _ in range(args.repeats):
        for name, (step, reset) in rows.items():
            results[name].append(_timed_steps(step, reset, actions))

    info = machine_info()
    print("PneumaticForce-v0 single-env step() throughput (frame_skip 1: one 100 us control period per step)")
    for k, v in info.items():
        print(f"  {k:15s} {v}")
    print(f"  repeats {args.repeats} x {args.steps} steps, warm-up {args.warmup}\n")
    print(f"{'row':18s} {'median steps/s':>15s} {'min':>10s} {'max':>10s} {'us/step':>8s}  target")
    summary: dict[str, dict[str, float]] = {}
    for name, vals in results.items():
        med = statistics.median(vals)
        summary[name] = {"median": med, "min": min(vals), "max": max(vals), "runs": vals}
        tgt = ""
        if name == "make":
            tgt = f"{'MET' if med >= TARGET_STEPS_PER_S else 'MISSED'} (>= {TARGET_STEPS_PER_S:,.0f})"
        print(f"{name:18s} {med:15,.0f} {min(vals):10,.0f} {max(vals):10,.0f} {1e6 / med:8.2f}  {tgt}")
    if args.json is not None:
        args.json.write_text(json.dumps({"machine": info, "steps": args.steps, "repeats": args.repeats,
                                         "target": TARGET_STEPS_PER_S, "rows": summary}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
