"""Throughput of ``pneumatic-force distill`` (DAgger): a staged profile, and revisions side by side.

Two modes:

* ``--profile``: one shortened run of :func:`agents.distill.distill` of *this* checkout with
  exclusive timers around its stages (a stage's time without the stages it calls):

  - **env stepping**: the residual vector env's ``step`` and ``reset`` (the jitted kernel);
  - **teacher**: :func:`agents.distill.teacher_action` (the anticipation rule, jitted);
  - **student inference**: the student's forward pass while it drives (rounds >= 1);
  - **history and features**: the feature map and the observation history;
  - **collect loop**: the rest of :func:`agents.distill.collect` (noise, buffers, statistics);
  - **fit**: :func:`agents.distill.fit` (normalisation and the Adam passes);
  - **other**: imports, setup, the gate, files.

* ``--before REV`` (default ``main``): the same shortened ``distill`` of the git revision
  ``REV`` and of this checkout, each in a fresh process, alternating, ``--repeats`` times; it
  prints the median agent steps per second of each (the command's own clock, ``distill.json``),
  per CPU second (process CPU time, all threads: the honest figure on a shared machine), the
  ratios, and each side's fit and behaviour errors per round (same seeds, so the students can
  be compared).  The revision is exported once (``git archive``) to a cache folder, so its
  numba cache is filled by the first (warm-up) run, which is not counted.

Run (shortened recipe; drop ``--rounds/--episodes/--steps`` for the shipped one)::

    PYTHONPATH=. python scripts/bench_distill.py --profile --rounds 1 --episodes 1 --steps 1000
    PYTHONPATH=. python scripts/bench_distill.py --before main --repeats 3 --rounds 1 --episodes 1 --steps 1000
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

STAGES = ["env stepping", "teacher", "student inference", "history and features", "collect loop", "fit"]

#: run in a child process with the checkout under test first on sys.path: distill, print JSON
CHILD = r"""
import json, sys, time, resource
root, out, kw = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
sys.path.insert(0, root)
from pneumatic_env.threads import omp_passive_default
omp_passive_default()
c0 = time.process_time()
from agents.distill import DistillSettings, distill
s = distill(kw.pop("config"), out, DistillSettings(**kw), progress=False, overwrite=True)
print("BENCH" + json.dumps({"cpu_s": time.process_time() - c0, "wall_s": s["wall_time_s"],
                            "agent_steps": s["agent_steps"], "rounds": s["rounds"]}))
"""


def _settings(args: argparse.Namespace) -> dict:
    return {"config": args.config, "teacher": "anticipate", "noise": 0.03, "seed": args.seed,
            "rounds": args.rounds, "episodes": args.episodes, "steps": args.steps or None}


def profile(args: argparse.Namespace) -> int:
    """The staged profile of this checkout (module docstring)."""
    from profile_train import Timers  # the exclusive stage timers of the training profile

    from pneumatic_env.threads import omp_passive_default

    omp_passive_default()
    c_all = time.process_time()
    import agents.distill as D
    from agents.history import History
    from pneumatic_env.residual import ResidualForceVectorEnv

    t = Timers(STAGES)
    t.wrap(ResidualForceVectorEnv, "step", "env stepping")
    t.wrap(ResidualForceVectorEnv, "reset", "env stepping")
    t.wrap(D, "teacher_action", "teacher")
    t.wrap(D._Student, "predict", "student inference")
    for name in ("push", "reset"):
        t.wrap(History, name, "history and features")
    if hasattr(D, "_features"):
        t.wrap(D, "_features", "history and features")
    t.wrap(D, "collect", "collect loop")
    t.wrap(D, "fit", "fit")
    kw = _settings(args)
    with tempfile.TemporaryDirectory(prefix="pf_bench_distill_") as tmp:
        s = D.distill(kw.pop("config"), Path(tmp) / "run", D.DistillSettings(**kw), progress=False)
    cpu = time.process_time() - c_all
    n = s["agent_steps"]
    print(f"distill {args.config} rounds {args.rounds} episodes {args.episodes} steps {args.steps}: {n} agent steps; "
          f"load average {os.getloadavg()[0]:.1f}")
    print(f"distill(): its clock {s['wall_time_s']:.1f} s = {s['agent_steps_per_s']:.0f} agent steps/s; "
          f"process CPU {cpu:.1f} s (imports included)\n")
    print("| stage | CPU us per agent step | share of CPU | wall us per agent step | calls |")
    print("|---|---:|---:|---:|---:|")
    for st in STAGES:
        print(f"| {st} | {1e6 * t.cpu[st] / n:.2f} | {100 * t.cpu[st] / cpu:.1f} % | {1e6 * t.wall[st] / n:.2f} | "
              f"{t.calls[st]} |")
    rest = cpu - sum(t.cpu.values())
    print(f"| other (imports, setup, gate, files) | {1e6 * rest / n:.2f} | {100 * rest / cpu:.1f} % | | |")
    staged = sum(t.cpu.values())
    print(f"\nthe staged loop: {1e6 * staged / n:.1f} CPU us per agent step = {n / staged:.0f} agent steps per CPU s")
    for r in s["rounds"]:
        print(f"round {r['round']}: samples {r['samples']}, fit_mse {r['fit_mse']:.6f}, behaviour rms error "
              f"{r['behaviour_rms_error_N']:.3f} N, vs teacher {r['behaviour_vs_teacher_rms']:.4f}")
    return 0


def _export(rev: str) -> Path:
    """The tree of git revision ``rev`` in a cache folder (kept, so its numba cache stays warm)."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", rev], capture_output=True, text=True,
                         check=True).stdout.strip()
    dest = Path(tempfile.gettempdir()) / f"pf_bench_distill_{sha[:12]}"
    if not (dest / "agents" / "distill.py").exists():
        dest.mkdir(parents=True, exist_ok=True)
        arch = subprocess.run(["git", "-C", str(ROOT), "archive", sha], capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)
    return dest


def _child(root: Path, kw: dict, extra_env: dict | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="pf_bench_distill_run_") as tmp:
        env = dict(os.environ, PYTHONPATH=str(root), **(extra_env or {}))
        p = subprocess.run([sys.executable, "-c", CHILD, str(root), str(Path(tmp) / "run"), json.dumps(kw)],
                           capture_output=True, text=True, env=env, cwd=str(root))
    if p.returncode != 0:
        raise SystemExit(f"distill in {root} failed:\n{p.stderr[-3000:]}")
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("BENCH")][-1]
    return json.loads(line[5:])


def compare(args: argparse.Namespace) -> int:
    """Revision ``--before`` against this checkout, alternating (module docstring)."""
    sides = {"before": (_export(args.before), {}), "after": (ROOT, {})}
    for item in args.variant:  # extra sides: this checkout with environment variables set
        sides[f"after {item}"] = (ROOT, dict(kv.split("=", 1) for kv in item.split(",")))
    kw = _settings(args)
    for name, (root, env) in sides.items():  # warm-up: numba caches, file caches
        print(f"warm-up {name} ({root}) ...", flush=True)
        _child(root, dict(kw, rounds=0, episodes=1, steps=50), env)
    res: dict[str, list[dict]] = {k: [] for k in sides}
    for i in range(args.repeats):
        for name, (root, env) in sides.items():
            r = _child(root, kw, env)
            res[name].append(r)
            print(f"repeat {i} {name}: {r['agent_steps'] / r['wall_s']:.0f} agent steps/s (its clock), "
                  f"{r['agent_steps'] / r['cpu_s']:.0f} per CPU s; load {os.getloadavg()[0]:.1f}", flush=True)
    n = res["after"][0]["agent_steps"]
    med = {k: {"wall": statistics.median(n / r["wall_s"] for r in v), "cpu": statistics.median(n / r["cpu_s"] for r in v)}
           for k, v in res.items()}
    print(f"\n{n} agent steps per run ({kw}), {args.repeats} repeats, before = {args.before}\n")
    print("| side | agent steps/s (distill's clock, median) | agent steps per CPU s (median) |")
    print("|---|---:|---:|")
    for k in sides:
        print(f"| {k} | {med[k]['wall']:.0f} | {med[k]['cpu']:.0f} |")
    for k in list(sides)[1:]:
        print(f"| ratio {k} / before | {med[k]['wall'] / med['before']['wall']:.2f} | "
              f"{med[k]['cpu'] / med['before']['cpu']:.2f} |")
    print()
    print("| round | fit_mse before | fit_mse after | behaviour rms N before | after | vs teacher before | after |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for rb, ra in zip(res["before"][0]["rounds"], res["after"][0]["rounds"], strict=True):
        print(f"| {rb['round']} | {rb['fit_mse']:.6f} | {ra['fit_mse']:.6f} | {rb['behaviour_rms_error_N']:.3f} | "
              f"{ra['behaviour_rms_error_N']:.3f} | {rb['behaviour_vs_teacher_rms']:.4f} | "
              f"{ra['behaviour_vs_teacher_rms']:.4f} |")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "train" / "residual_anticipate.yaml"))
    ap.add_argument("--profile", action="store_true", help="staged profile of this checkout (else: --before vs this)")
    ap.add_argument("--before", default="main", help="git revision to compare against (default main)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--variant", action="append", default=[], metavar="VAR=VALUE[,VAR=VALUE]",
                    help="a further side: this checkout with these environment variables (repeatable)")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--steps", type=int, default=1000, help="agent steps per episode (0: the config's env.max_episode_steps)")
    ap.add_argument("--seed", type=int, default=100, help="first plant seed (the shipped policy's: 100)")
    args = ap.parse_args(argv)
    return profile(args) if args.profile else compare(args)


if __name__ == "__main__":
    raise SystemExit(main())
