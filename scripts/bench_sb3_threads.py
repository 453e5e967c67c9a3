"""Plain stable-baselines3 PPO on ``PneumaticForceResidual-v0``: torch threads before/after.

The call a newcomer writes, ``PPO("MlpPolicy", gym.make("PneumaticForceResidual-v0")).learn(N)``,
timed in a fresh Python process per variant (thread settings are per process):

* ``default``: nothing set (torch's default pool: one thread per core; OpenMP threads spin);
* ``set_threads(1) after import``: the same script plus ``pneumatic_env.set_threads(1)`` after
  stable_baselines3 (and so torch) is imported, the documented fix;
* ``OMP_WAIT_POLICY=PASSIVE``: the variable exported in the shell before Python starts,
  torch's thread count left alone.

Agent steps per second of ``learn`` alone (model construction excluded); every repeat runs the
variants in turn, the table gives the median over ``--repeats`` and the min-max.  The machine's
load (other processes) is printed; it hits all variants alike.  Run:

    nice -n 10 python scripts/bench_sb3_threads.py --steps 30000 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CHILD = r"""
import json, sys, time
import gymnasium as gym
from stable_baselines3 import PPO
import pneumatic_env
if {fix!r}:
    pneumatic_env.set_threads(1)
import torch
model = PPO("MlpPolicy", gym.make("PneumaticForceResidual-v0"), seed=0, verbose=0)
t0 = time.perf_counter()
model.learn({steps})
dt = time.perf_counter() - t0
print(json.dumps({{"fps": {steps} / dt, "torch_threads": torch.get_num_threads()}}))
"""

VARIANTS = {
    "default": (False, {}),
    "set_threads(1) after import": (True, {}),
    "OMP_WAIT_POLICY=PASSIVE": (False, {"OMP_WAIT_POLICY": "PASSIVE"}),
}


def run_variant(name: str, steps: int) -> dict:
    fix, extra = VARIANTS[name]
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env.update(extra)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    out = subprocess.run([sys.executable, "-c", _CHILD.format(fix=fix, steps=steps)], env=env,
                         capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"variant {name!r} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=30_000, help="agent steps per learn() call (default 30000)")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats (default 3)")
    args = ap.parse_args()
    import torch

    print(f"python {platform.python_version()}, torch {torch.__version__}, {os.cpu_count()} cores, "
          f"load average before {os.getloadavg()[0]:.2f}")
    fps: dict[str, list[float]] = {k: [] for k in VARIANTS}
    threads: dict[str, int] = {}
    for r in range(args.repeats):
        for name in VARIANTS:
            res = run_variant(name, args.steps)
            fps[name].append(res["fps"])
            threads[name] = res["torch_threads"]
            print(f"  repeat {r + 1}/{args.repeats} {name}: {res['fps']:.0f} agent steps/s", flush=True)
    print(f"\nPPO('MlpPolicy', gym.make('PneumaticForceResidual-v0')).learn({args.steps}), "
          f"medians of {args.repeats} (load average after {os.getloadavg()[0]:.2f}):\n")
    print("| variant | torch threads | agent steps/s (median) | min-max |")
    print("|---|---|---|---|")
    for name, v in fps.items():
        print(f"| {name} | {threads[name]} | {statistics.median(v):.0f} | {min(v):.0f}-{max(v):.0f} |")


if __name__ == "__main__":
    main()
