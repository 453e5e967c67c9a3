"""Cold start of the quick start's benchmark, and what an edit recompiles.

Each repeat copies the project's packages, ``configs/`` and ``policies/`` into a fresh temporary
folder and runs, each as a fresh process the way a user types it
(``pneumatic-force benchmark --output DIR --no-progress``, paper-rig preset, one plant):

* **cold**: with an empty numba cache folder (``NUMBA_CACHE_DIR``): every kernel compiles;
* **warm**: again, the cache now filled;
* **cli edit**: after appending a comment to the copy's ``pneumatic_env/cli.py`` and
  ``pneumatic_env/plotting.py`` (no jitted module imports either: nothing may recompile);
* **vector env after it**: a fresh process on the cache the cold benchmark filled builds the
  vector env and the residual vector env (16 sub-envs each) and steps them: what they compile
  on top of the benchmark's kernels (they share the one batch loop, so nothing of the loop);
* **kernel edit** (``--kernel-edit``): after appending a comment to ``pneumatic_env/kernel.py``
  (the kernel and every module importing it recompile).

For each row: the wall-clock time, the CPU time of the process (all threads; other processes
on the machine disturb it far less than the wall clock), and the number of functions numba
compiled and saved (``NUMBA_DEBUG_CACHE``'s "data saved" lines).  The table gives medians over
``--repeats`` and the spread; "compile" = cold minus warm.  The load average is printed: on a
loaded machine quote the CPU figures.  Run:

    PYTHONPATH=. python scripts/bench_cold_start.py --repeats 3
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from pneumatic_env.numba_cache import PACKAGES  # noqa: E402  (the project's packages, one list)

DATA = ("configs", "policies")
COMMAND = ["benchmark", "--no-progress"]


def _copy(dst: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "_data")
    for name in PACKAGES + DATA:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, dst / name, ignore=ignore)


def _run(src: Path, cache: Path, out: Path, extra: list[str]) -> dict[str, float]:
    """One fresh process of the CLI; wall s, CPU s (children rusage), functions compiled."""
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache), NUMBA_DEBUG_CACHE="1")
    code = "import sys; from pneumatic_env.cli import main; sys.exit(main())"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, *COMMAND, *extra, "--output", str(out)],
                          env=env, cwd=src, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"bench_cold_start: the command failed:\n{proc.stderr[-3000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    compiled = len(re.findall(r"\[cache\] data saved", proc.stdout))
    return {"wall": wall, "cpu": cpu, "compiled": compiled}


#: the vector env row: both vector envs built and stepped (a fresh process, the cache as left)
VECTOR_CODE = ("import numpy as np; from pneumatic_env.vector import PneumaticForceVectorEnv; "
               "from pneumatic_env.residual import ResidualForceVectorEnv\n"
               "for cls in (PneumaticForceVectorEnv, ResidualForceVectorEnv):\n"
               "    v = cls(num_envs=16); v.reset(seed=0); [v.step(np.zeros((16, 1))) for _ in range(3)]")


def _run_code(src: Path, cache: Path, code: str) -> dict[str, float]:
    """One fresh process running ``code``; wall s, CPU s, functions compiled (as :func:`_run`)."""
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache), NUMBA_DEBUG_CACHE="1")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], env=env, cwd=src, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"bench_cold_start: the vector env run failed:\n{proc.stderr[-3000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "cpu": cpu, "compiled": len(re.findall(r"\[cache\] data saved", proc.stdout))}


def _append(path: Path) -> None:
    with open(path, "a") as f:
        f.write("\n# an edit (bench_cold_start)\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--kernel-edit", action="store_true", help="also the row after a kernel.py edit")
    ap.add_argument("extra", nargs="*", help="more arguments for the benchmark command (after --)")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    rows: dict[str, list[dict[str, float]]] = {}
    load0 = os.getloadavg()[0]
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory(prefix="pf_cold_") as tmp:
            src, cache = Path(tmp) / "src", Path(tmp) / "cache"
            _copy(src)
            rows.setdefault("cold (empty cache)", []).append(_run(src, cache, Path(tmp) / "o1", args.extra))
            rows.setdefault("warm (cache filled)", []).append(_run(src, cache, Path(tmp) / "o2", args.extra))
            rows.setdefault("then the vector envs (same cache, fresh process)", []).append(
                _run_code(src, cache, VECTOR_CODE))
            _append(src / "pneumatic_env" / "cli.py")
            _append(src / "pneumatic_env" / "plotting.py")
            rows.setdefault("after a cli.py + plotting.py edit", []).append(
                _run(src, cache, Path(tmp) / "o3", args.extra))
            if args.kernel_edit:
                _append(src / "pneumatic_env" / "kernel.py")
                rows.setdefault("after a kernel.py edit", []).append(_run(src, cache, Path(tmp) / "o4", args.extra))
    load1 = os.getloadavg()[0]

    def med(xs: list[float]) -> float:
        return statistics.median(xs)

    cmd = " ".join(["pneumatic-force", *COMMAND, *args.extra, "--output DIR"])
    print(f"command: {cmd}  ({args.repeats} repeats, fresh process each; load average "
          f"{load0:.1f} before, {load1:.1f} after; {os.cpu_count()} CPUs)\n")
    print("| row | wall s (median, min-max) | CPU s (median, min-max) | functions compiled |")
    print("|---|---:|---:|---:|")
    for name, rs in rows.items():
        w = [r["wall"] for r in rs]
        c = [r["cpu"] for r in rs]
        n = [r["compiled"] for r in rs]
        print(f"| {name} | {med(w):.1f} ({min(w):.1f}-{max(w):.1f}) | {med(c):.1f} ({min(c):.1f}-{max(c):.1f}) "
              f"| {med(n):.0f} |")
    cold, warm = rows["cold (empty cache)"], rows["warm (cache filled)"]
    comp_w = [a["wall"] - b["wall"] for a, b in zip(cold, warm, strict=True)]
    comp_c = [a["cpu"] - b["cpu"] for a, b in zip(cold, warm, strict=True)]
    print(f"\ncompile (cold - warm): wall {med(comp_w):.1f} s, CPU {med(comp_c):.1f} s (medians)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
