#!/usr/bin/env python
"""Across-seed summary of benchmark runs of several policies (one run per seed, same plants).

    python scripts/policy_seeds_table.py RUN_SEED0/results.json RUN_SEED1/results.json ...

Each file is the ``results.json`` of ``pneumatic-force benchmark --policy ... --controllers
design1,design1_tuned`` on the same preset, seed and plant count (checked).  Prints, per run,
the mean over the rows of the mean rms of the policy, design1 and design1_tuned, the policy's
change vs both, the rows worse than design1 (mean rms / mean peak) and the verdict's failed
rules; then the mean over the runs of the two changes with a 95 % interval (Student t, n - 1
degrees of freedom).  Also the change vs design1_adaptive (when the runs list it) and the
worst-row score: the largest over the rows of max(rms ratio, mean-peak ratio, worst-peak
ratio / 1.1) against design1, <= 1 when every row passes the acceptance rules; on the selection
plants (12 of wide_full, seed 31337) it is the seed-selection score of
policies/residual_anticipate.  Quoted in history/policies/residual_gain/README.md.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

#: two-sided 95 % Student t quantiles by degrees of freedom
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}


def _means(data: dict) -> dict[str, float]:
    by: dict[str, list[float]] = {}
    for r in data["rows"]:
        by.setdefault(r["controller"], []).append(r["rms_mean"])
    return {c: sum(v) / len(v) for c, v in by.items()}


def _worse(data: dict) -> tuple[int, int]:
    rows = {(r["scenario"], r["controller"]): r for r in data["rows"]}
    sc = sorted({s for s, _ in rows})
    rms = sum(rows[(s, "policy")]["rms_mean"] > rows[(s, "design1")]["rms_mean"] for s in sc)
    peak = sum(rows[(s, "policy")]["peak_mean"] > rows[(s, "design1")]["peak_mean"] for s in sc)
    return rms, peak


def _worst_row(data: dict) -> float:
    """Largest over the rows of max(rms ratio, mean-peak ratio, worst-peak ratio / 1.1) against
    design1: <= 1 when every row passes the per-row acceptance rules (the seed-selection score).
    """
    rows = {(r["scenario"], r["controller"]): r for r in data["rows"]}
    score = 0.0
    for s in sorted({s for s, _ in rows}):
        p, b = rows[(s, "policy")], rows[(s, "design1")]
        score = max(score, p["rms_mean"] / b["rms_mean"], p["peak_mean"] / b["peak_mean"],
                    p["peak_worst"] / b["peak_worst"] / 1.1)
    return score


def main(argv: list[str]) -> int:
    """Print the table; 2 on incomparable runs."""
    if not argv:
        print(__doc__)
        return 2
    runs = [json.loads(Path(p).read_text()) for p in argv]
    for key in ("preset", "seed", "n_plants", "duration_s", "window_s"):
        if len({json.dumps(r[key]) for r in runs}) != 1:
            print(f"not comparable: {key} differs", file=sys.stderr)
            return 2
    print(f"preset {runs[0]['preset']}, {runs[0]['n_plants']} plants, seed {runs[0]['seed']}")
    print("| run | policy rms [N] | design1 [N] | design1_tuned [N] | vs design1 | vs design1_tuned | vs design1_adaptive "
          "| rows worse than design1 (rms / mean peak) | worst-row score | rules failed (of 5) |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---:|---|")
    ch1, ch2 = [], []
    for path, r in zip(argv, runs, strict=True):
        m = _means(r)
        c1 = 100 * (m["policy"] / m["design1"] - 1)
        c2 = 100 * (m["policy"] / m["design1_tuned"] - 1) if "design1_tuned" in m else float("nan")
        ch1.append(c1)
        ch2.append(c2)
        w = _worse(r)
        fails = [c["name"] for c in (r.get("verdict") or {}).get("checks", []) if not c.get("passed", True)]
        c3 = 100 * (m["policy"] / m["design1_adaptive"] - 1) if "design1_adaptive" in m else float("nan")
        print(f"| {Path(path).parent.name} | {m['policy']:.3f} | {m['design1']:.3f} | {m.get('design1_tuned', float('nan')):.3f} "
              f"| {c1:+.1f} % | {c2:+.1f} % | {c3:+.1f} % | {w[0]} / {w[1]} | {_worst_row(r):.3f} | {len(fails)} |")
    n = len(runs)
    for name, v in (("vs design1", ch1), ("vs design1_tuned", ch2)):
        mean = sum(v) / n
        if n > 1:
            sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1))
            half = _T95.get(n - 1, 1.96) * sd / math.sqrt(n)
            print(f"mean change {name} over {n} runs: {mean:+.1f} %, 95 % interval [{mean - half:+.1f}, {mean + half:+.1f}] %")
        else:
            print(f"change {name}: {mean:+.1f} % (one run: no interval)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
