#!/usr/bin/env python
"""The privileged MPC teachers' headroom over the strongest classical controllers, per row group.

    python scripts/teacher_headroom.py [--presets wide_full,paper_rig,second_rig] [--plants 10]
                                          [--rig-plants 1] [--seed 4219] [--scenarios all] [--max-scenarios N]
                                          [--duration 3] [--plan-from 0.9] [--drivers base,preview,ff,mpc,cem]
                                          [--policy policies/residual_anticipate] [--csv FILE]
                                          [--horizon 30] [--every 5] [--block 5] [--delta 0.15]
                                          [--delta-smooth 0.03] [--rate-weight 1.0] [--peak-weight 50]
                                          [--cem-horizon 40] [--cem-tail 20] [--cem-every 10] [--cem-block 5]
                                          [--cem-samples 32] [--cem-iterations 2] [--cem-elites 6]
                                          [--cem-sigma 0.3] [--cem-sigma-smooth 0.05] [--cem-peak-weight 0]
                                          [--cem-rate-weight 1] [--cem-seed 0] [--cem-rule]

Measured before any student is distilled: on every benchmark row (``--scenarios``) and
``--plants`` plants of each randomized preset (``--rig-plants`` of a fixed rig; benchmark
convention: plants from ``default_rng(seed)``, noise of plant i from ``seed + i``), the
policy's env (``--policy``: its residual space, on each preset's own nominal model) runs with
the same noise under the drivers (``--drivers``), each a base controller and what drives the
residual on top of it:

* ``base``: ``design1_adaptive`` (the preset's tuned gains), zero residual;
* ``preview``: ``design1_preview`` (+ the closed-form jump rule), zero residual;
* ``ff``: ``design1_preview_ff`` (+ the ZPETC feedforward), zero residual: the strongest
  classical row with a preview;
* ``mpc``: the shooting teacher (``agents.mpc.plan_row``, :class:`MpcSettings`) on ``design1_adaptive``;
* ``cem``: the sampling teacher (``agents.mpc.cem_plan_row``, :class:`CemSettings`) on
  ``design1_preview_ff``: its zero residual *is* the strongest row, so what it gains is
  the headroom any residual has over it;
* ``anticipate``: the privileged anticipation rule on the policy's own base (the teacher
  of ``policies/residual_anticipate``).

The teachers plan from ``--plan-from`` on (before it: the zero residual, the rule for
``mpc``); the score is the mean rms and peak force error [N] over t >= 1 s.  Prints, per
preset and row group, the mean rms / mean peak of every driver and the teachers' change
against ``ff``, ``preview`` and ``base`` [%] (mean over the group's rows of the per-row change
of the mean rms); ``--csv`` writes every row (after every chunk: an interrupted run keeps what
it measured).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402

from agents.evaluate import metrics_from_logs  # noqa: E402
from agents.mpc import CemSettings, MpcSettings, episode_logs  # noqa: E402
from agents.policy import load_policy  # noqa: E402
from evaluation.benchmark import noise_seeds, resolve_scenarios  # noqa: E402
from pneumatic_env.controllers.factory import make_controller  # noqa: E402
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal  # noqa: E402
from pneumatic_env.env import draw_plants  # noqa: E402
from pneumatic_env.exceptions import ConfigError  # noqa: E402

GROUPS = ("sines_1_3Hz", "triangle_tooth", "steps", "fast_smooth", "constant_load", "imposed_motion",
          "stops_other_loads")
#: driver -> (base controller id, or None for the policy's own base; agents.mpc.episode_logs mode)
DRIVERS = {"base": ("design1_adaptive", "base"), "preview": ("design1_preview", "base"),
           "ff": ("design1_preview_ff", "base"), "mpc": ("design1_adaptive", "mpc"),
           "cem": ("design1_preview_ff", "cem"), "anticipate": (None, "rule")}


def group_of(sc) -> str:
    """The row group of a benchmark scenario (module docstring)."""
    plant = dict(sc.plant)
    if plant.get("load_mode") == "motion":
        return "imposed_motion"
    if plant.get("load_mode") == "force" and not plant.get("load_force_amplitude"):
        return "constant_load"
    if sc.plant or sc.plant_frac:
        return "stops_other_loads"
    if sc.kind in ("triangle", "tooth"):
        return "triangle_tooth"
    if sc.kind == "step":
        return "steps"
    if sc.kind == "sine" and sc.tables:
        return "sines_1_3Hz"
    return "fast_smooth"


def run_preset(preset: str, pol, n_plants: int, seed: int, scenarios, settings: dict, drivers: list[str],
               duration: float = 3.0, plan_from: float = 0.9, chunk: int = 10, csv_path: str | None = None,
               before: list[dict] | None = None) -> list[dict]:
    """Every (scenario, plant) row of ``preset`` under ``drivers``; one dict per row.

    ``settings``: mode -> the teacher's settings (``"mpc"``, ``"cem"``).  Prints each
    driver's wall time per chunk to stderr.
    """
    nom = nominal_model(preset)
    p = policy_on_nominal(pol, nom)
    pols = {}
    for d in drivers:
        cid = DRIVERS[d][0]
        if cid is None:
            pols[d] = p
        else:
            kw = dict(p.env_kwargs)
            kw["base"] = make_controller(cid, nom, preset=preset)
            pols[d] = dataclasses.replace(p, env_kwargs=kw)
    plants = draw_plants(preset, n_plants, seed)
    seeds = noise_seeds(seed, n_plants)
    jobs = [(sc, i) for sc in scenarios for i in range(n_plants)]
    out = []
    wall = dict.fromkeys(drivers, 0.0)
    for j0 in range(0, len(jobs), chunk):
        part = jobs[j0:j0 + chunk]
        pl = [sc.plant_for(plants[i]) for sc, i in part]
        rf = [sc.reference() for sc, _ in part]
        sd = [int(seeds[i]) for _, i in part]
        m = {}
        for d in drivers:
            mode = DRIVERS[d][1]
            t0 = time.time()
            m[d] = metrics_from_logs(episode_logs(pols[d], pl, rf, sd, duration, mode, settings.get(mode),
                                                  nominal=nom.plant, plan_from=plan_from), 1.0)
            wall[d] += time.time() - t0
        for k, (sc, i) in enumerate(part):
            out.append({"preset": preset, "scenario": sc.id, "group": group_of(sc), "plant": i,
                        **{f"{d}_rms": m[d][k, 1] for d in drivers},
                        **{f"{d}_peak": m[d][k, 0] for d in drivers}})
        print(f"  {preset}: {min(j0 + chunk, len(jobs))}/{len(jobs)} rows; wall "
              + ", ".join(f"{d} {w:.0f} s" for d, w in wall.items()), file=sys.stderr, flush=True)
        if csv_path:  # after every chunk: an interrupted run keeps what it measured
            write_csv(csv_path, (before or []) + out)
    return out


def write_csv(path: str, rows: list[dict]) -> None:
    """Every row (one dict each) to ``path``."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def summarize(rows: list[dict], drivers: list[str]) -> None:
    """Print the per-group table of one preset's rows: every driver's mean rms / peak, the teachers' changes."""
    by_sc: dict[str, list[dict]] = {}
    for r in rows:
        by_sc.setdefault(r["scenario"], []).append(r)
    mean = {sid: {k: float(np.mean([r[k] for r in rs])) for k in rs[0] if k.endswith(("_rms", "_peak"))} | {
        "group": rs[0]["group"]} for sid, rs in by_sc.items()}
    pairs = [(a, b) for a in ("cem", "mpc") for b in ("ff", "preview", "base") if a in drivers and b in drivers]
    print("| group | rows | " + " | ".join(f"{d} rms / peak" for d in drivers) + " | "
          + " | ".join(f"{a} vs {b}" for a, b in pairs) + (" | rows cem > ff |" if ("cem", "ff") in pairs else " |"))
    print("|---|---:|" + "---|" * len(drivers) + "---:|" * len(pairs) + ("---:|" if ("cem", "ff") in pairs else ""))
    for g in GROUPS + ("all",):
        ms = [v for v in mean.values() if g in ("all", v["group"])]
        if not ms:
            continue
        f = {k: np.mean([v[k] for v in ms]) for k in ms[0] if k != "group"}
        cells = [f"{f[d + '_rms']:.3f} / {f[d + '_peak']:.1f}" for d in drivers]
        cells += [f"{100 * np.mean([v[a + '_rms'] / v[b + '_rms'] - 1 for v in ms]):+.1f} %" for a, b in pairs]
        if ("cem", "ff") in pairs:
            cells.append(str(sum(v["cem_rms"] > v["ff_rms"] * (1 + 1e-9) for v in ms)))
        print(f"| {g} | {len(ms)} | " + " | ".join(cells) + " |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--presets", default="wide_full,paper_rig,second_rig")
    ap.add_argument("--plants", type=int, default=10, help="plants of a randomized preset (default 10)")
    ap.add_argument("--rig-plants", type=int, default=1, help="plants of paper_rig / second_rig (default 1)")
    ap.add_argument("--seed", type=int, default=4219, help="plant seed (default 4219, used for nothing else)")
    ap.add_argument("--scenarios", default="all")
    ap.add_argument("--max-scenarios", type=int, default=0,
                    help="only the first N of --scenarios (default 0: all; a quick look)")
    ap.add_argument("--policy", default=str(ROOT / "policies" / "residual_anticipate"))
    ap.add_argument("--csv", default=None, help="write every row here")
    ap.add_argument("--duration", type=float, default=3.0,
                    help="episode length [s], scored from 1 s on (default 3, the benchmark's; 2 still holds "
                         "the tooth's drop and the steps at 1.5 s, at half the teacher's cost)")
    ap.add_argument("--plan-from", type=float, default=0.9,
                    help="the teachers plan from this time [s] on (default 0.9; the score starts at 1 s)")
    ap.add_argument("--drivers", default="base,preview,ff,mpc,cem",
                    help=f"comma-separated, of {', '.join(DRIVERS)} (default base,preview,ff,mpc,cem)")
    d = MpcSettings()
    ap.add_argument("--horizon", type=int, default=d.horizon, help="mpc: horizon [agent steps]")
    ap.add_argument("--every", type=int, default=d.every)
    ap.add_argument("--block", type=int, default=d.block)
    ap.add_argument("--delta", type=float, default=d.delta)
    ap.add_argument("--delta-smooth", type=float, default=d.delta_smooth)
    ap.add_argument("--rate-weight", type=float, default=d.rate_weight)
    ap.add_argument("--peak-weight", type=float, default=d.peak_weight)
    c = CemSettings()
    for f in dataclasses.fields(CemSettings):
        if f.name != "rule":
            ap.add_argument(f"--cem-{f.name.replace('_', '-')}", type=type(getattr(c, f.name)),
                            default=getattr(c, f.name), help=f"cem: {f.name} (default {getattr(c, f.name)})")
    ap.add_argument("--cem-rule", action="store_true",
                    help="cem: also try the privileged anticipation rule (with a jump in sight) as a candidate and mean")
    args = ap.parse_args()
    drivers = [x for x in args.drivers.split(",") if x]
    bad = [x for x in drivers if x not in DRIVERS]
    if bad or not drivers:
        raise ConfigError(f"--drivers {args.drivers!r}: unknown {bad}; choose from {list(DRIVERS)}")
    settings = {"mpc": MpcSettings(horizon=args.horizon, every=args.every, block=args.block, delta=args.delta,
                                   delta_smooth=args.delta_smooth, rate_weight=args.rate_weight,
                                   peak_weight=args.peak_weight),
                "cem": CemSettings(**{f.name: getattr(args, f"cem_{f.name}") for f in dataclasses.fields(CemSettings)})}
    pol = load_policy(args.policy)
    scenarios = resolve_scenarios(args.scenarios)
    if args.max_scenarios > 0:
        scenarios = scenarios[:args.max_scenarios]
    allrows = []
    for preset in args.presets.split(","):
        t0 = time.time()
        n = args.rig_plants if preset.endswith("_rig") else args.plants
        rows = run_preset(preset, pol, n, args.seed, scenarios, settings, drivers, args.duration, args.plan_from,
                          csv_path=args.csv, before=allrows)
        allrows += rows
        used = {m: s for m, s in settings.items() if any(DRIVERS[x][1] == m for x in drivers)}
        print(f"\n{preset}, {n} plant(s), seed {args.seed}, {used}: mean rms / mean peak [N], "
              f"1 s <= t < {args.duration:g} s "
              f"({time.time() - t0:.0f} s)")
        summarize(rows, drivers)
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
