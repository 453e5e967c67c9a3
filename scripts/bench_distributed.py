"""Wall time of the long jobs on the local engine vs Ray, side by side in one run.

Usage (from the repository root, the [distributed] extra installed)::

    python scripts/bench_distributed.py                       # 3 repeats, interleaved
    python scripts/bench_distributed.py --repeats 1 --plants 40 --timesteps 4096   # quick look

Rows, each a whole command as a user types it (a fresh process: imports, numba cache loads,
for Ray the start of a private Ray instance with all CPUs of this machine):

* ``pneumatic-force benchmark --preset wide --plants N --no-figures`` with ``--engine local``
  (numba's parallel loop over all cores) and ``--engine ray`` (plant chunks, one CPU each);
* ``pneumatic-force train --config configs/train/residual_ppo.yaml --seeds 0,1
  --total-timesteps T`` with ``--engine local`` (the seeds one after the other) and
  ``--engine ray`` (both seeds at once, one CPU each).

The engines alternate inside each repeat, so a change of the machine's load hits both
alike; the medians and every single time are printed, with the load average before and
after (the machine may be shared).  Also printed: the start of a bare Ray instance
(``ray.init`` + ``ray.shutdown``), the overhead every Ray command pays on one machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _run(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"command failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr[-2000:]}")
    return wall


def _ray_start() -> float:
    code = ("import time, ray; t = time.perf_counter(); ray.init(address=\"local\", include_dashboard=False, "
            "logging_level='warning'); ray.shutdown(); print(time.perf_counter() - t)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--plants", type=int, default=400)
    ap.add_argument("--timesteps", type=int, default=50_000, help="agent steps per seed")
    ap.add_argument("--skip-train", action="store_true")
    a = ap.parse_args()
    exe = shutil.which("pneumatic-force") or "pneumatic-force"
    tmp = Path(tempfile.mkdtemp(prefix="bench-distributed-"))
    rows: dict[str, list[float]] = {}
    cmds: dict[str, list[str]] = {}
    for eng in ("local", "ray"):
        cmds[f"benchmark --plants {a.plants}, {eng}"] = [
            exe, "benchmark", "--preset", "wide", "--plants", str(a.plants), "--no-figures", "--no-progress",
            "--engine", eng, "--output", str(tmp / f"bench_{eng}"), "--overwrite"]  # same folder every repeat
    if not a.skip_train:
        for eng in ("local", "ray"):
            cmds[f"train --seeds 0,1 ({a.timesteps} steps each), {eng}"] = [
                exe, "train", "--config", "configs/train/residual_ppo.yaml", "--seeds", "0,1",
                "--total-timesteps", str(a.timesteps), "--no-progress", "--engine", eng, "--output", "OUT"]
    load0 = os.getloadavg()
    # warm-up: numba's disk cache for this source tree (both engines read it)
    _run([exe, "benchmark", "--plants", "1", "--no-figures", "--no-progress", "--out", str(tmp / "warm")])
    starts = []
    for r in range(a.repeats):
        starts.append(_ray_start())
        for name, cmd in cmds.items():
            out = tmp / f"run_{r}_{len(rows.get(name, []))}_{abs(hash(name))}"
            cmd = [str(out) if c == "OUT" else c for c in cmd]
            rows.setdefault(name, []).append(_run(cmd))
            shutil.rmtree(out, ignore_errors=True)
            print(f"  repeat {r + 1}: {name}: {rows[name][-1]:.1f} s", file=sys.stderr, flush=True)
    load1 = os.getloadavg()
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"machine: {platform.machine()}, {os.cpu_count()} logical CPUs, python {platform.python_version()}; "
          f"load average before {load0[0]:.2f}, after {load1[0]:.2f} (1 min)")
    print(f"{'command':58s} {'median [s]':>10s}   all runs [s]")
    print(f"{'bare Ray instance start + shutdown':58s} {statistics.median(starts):10.1f}   "
          + ", ".join(f"{t:.1f}" for t in starts))
    for name, ts in rows.items():
        print(f"{name:58s} {statistics.median(ts):10.1f}   " + ", ".join(f"{t:.1f}" for t in ts))


if __name__ == "__main__":
    main()
