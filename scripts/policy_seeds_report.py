#!/usr/bin/env python
"""One policy recipe, several training seeds, the same benchmark run: table with 95 % intervals.

    python scripts/policy_seeds_report.py RESULTS.json [RESULTS.json ...]

Each ``results.json`` is one ``pneumatic-force benchmark --policy P ... --output DIR`` run with
the same preset, plant seed, plants and rows and a different policy (one per training seed;
the classical rows are then identical, which is checked).  Groups the files by preset and
prints, per preset, a markdown table: per controller the mean over rows of the mean rms [N] on
all rows, the jump rows (tooth, steps) and the smooth rows, the mean peak, and a 95 % Student t
interval of the all-rows mean

* over plants (the per-plant mean over rows; for the policy and its base, averaged over seeds
  first): how much the figure depends on the draw;
* over seeds (policy and base only): how much it depends on the training seed;

then the policy's change against the strongest classical row with its information (the
verdict's, ``results.json["verdict"]["information"]``) and against its own base, paired per
plant (95 % interval), and per seed the rows whose mean rms is more than 1 % above the base's or
whose mean peak is more than 5 % above it (the never-worse rule).  (``policy_seeds_table.py``
summarises seeds against design1 and design1_tuned, the older acceptance rules; this one
against the strongest classical row and the policy's own base.)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from preview_report import _t_interval as t_interval  # noqa: E402  (the same 95 % Student t interval)

JUMPS = ("tooth", "step", "square")
ORDER = ("design1", "design1_tuned", "design1_adaptive", "design1_preview", "design1_preview_ff", "policy_base",
         "policy")


def rows_of(res: dict) -> dict[str, dict[str, dict]]:
    """controller -> scenario -> row."""
    by: dict[str, dict[str, dict]] = {}
    for r in res["rows"]:
        by.setdefault(r["controller"], {})[r["scenario"]] = r
    return by


def report(runs: list[dict], names: list[str]) -> str:
    by = [rows_of(r) for r in runs]
    scen = list(by[0]["policy"])
    for b, name in zip(by[1:], names[1:], strict=True):
        for c in b:
            if c in ("policy", "policy_base"):
                continue
            same = all(np.allclose(b[c][s]["per_plant"]["rms"], by[0][c][s]["per_plant"]["rms"]) for s in scen)
            if not same:
                raise SystemExit(f"{name}: its {c} rows differ from {names[0]}'s: not the same run")
    jump = np.array([s.startswith(JUMPS) for s in scen])
    pp = {c: np.array([[b[c][s]["per_plant"]["rms"] for s in scen] for b in by]) for c in by[0]}  # (seeds, rows, plants)
    pk = {c: np.array([[b[c][s]["peak_mean"] for s in scen] for b in by]) for c in by[0]}  # (seeds, rows)
    info = (runs[0].get("verdict") or {}).get("information") or {}
    ref = info.get("strongest")
    res0 = runs[0]
    out = [f"{res0['preset']}, {res0['n_plants']} plant(s), plant seed {res0['seed']}, {len(scen)} rows, "
           f"{len(runs)} policy seed(s) ({', '.join(names)}); strongest classical row with the policy's "
           f"information: `{ref}`", ""]
    head = ["controller", "all [N]", "jump rows [N]", "smooth rows [N]", "mean peak [N]", "all: 95 % over plants",
            "all: 95 % over seeds", "policy vs it, per plant: 95 %"]
    out += ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    pol_plant = pp["policy"].mean(axis=(0, 1))  # per plant, seed-averaged
    for c in [c for c in ORDER if c in pp] + [c for c in pp if c not in ORDER]:
        m = pp[c].mean(axis=2)  # (seeds, rows): the rows' rms_mean
        cells = [f"`{c}`", f"{m.mean():.3f}", f"{m[:, jump].mean():.3f}" if jump.any() else "-",
                 f"{m[:, ~jump].mean():.3f}", f"{pk[c].mean():.1f}"]
        mu, h = t_interval(pp[c].mean(axis=(0, 1)))
        cells.append(f"{mu:.3f} +- {h:.3f}")
        if c in ("policy", "policy_base") and len(runs) > 1:
            mu, h = t_interval(m.mean(axis=1))
            cells.append(f"{mu:.3f} +- {h:.3f}")
        else:
            cells.append("-")
        if c == "policy":
            cells.append("-")
        else:
            mu, h = t_interval(pol_plant / pp[c].mean(axis=(0, 1)) - 1.0)
            cells.append(f"{100 * mu:+.1f} +- {100 * h:.1f} %")
        out.append("| " + " | ".join(cells) + " |")
    out.append("")
    for k, name in enumerate(names):
        r_p, r_b = pp["policy"][k].mean(axis=1), pp["policy_base"][k].mean(axis=1)
        over_rms = [s for s, a, b in zip(scen, r_p, r_b, strict=True) if a > 1.01 * b]
        over_peak = [s for s, a, b in zip(scen, pk["policy"][k], pk["policy_base"][k], strict=True) if a > 1.05 * b]
        vs_ref = f"{100 * (r_p.mean() / pp[ref][k].mean() - 1):+.1f} %" if ref in pp else "-"
        out.append(f"- {name}: policy {r_p.mean():.3f} N, vs `{ref}` {vs_ref}, vs its base "
                   f"{100 * (r_p.mean() / r_b.mean() - 1):+.1f} %; rows > base +1 % rms: {len(over_rms)}"
                   f"{' (' + ', '.join(over_rms) + ')' if over_rms else ''}; rows > base +5 % peak: {len(over_peak)}"
                   f"{' (' + ', '.join(over_peak) + ')' if over_peak else ''}")
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", help="benchmark results.json files (one per policy seed; any presets)")
    args = ap.parse_args()
    groups: dict[tuple, list[tuple[str, dict]]] = {}
    for f in args.results:
        if not Path(f).is_file():
            raise SystemExit(f"{f}: no such results file (a benchmark run's results.json)")
        res = json.loads(Path(f).read_text())
        if not any(r["controller"] == "policy" for r in res["rows"]):
            raise SystemExit(f"{f}: no policy rows (run the benchmark with --policy)")
        groups.setdefault((res["preset"], res["seed"], res["n_plants"]), []).append((str(Path(f).parent.name), res))
    for runs in groups.values():
        print(report([r for _, r in runs], [n for n, _ in runs]) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
