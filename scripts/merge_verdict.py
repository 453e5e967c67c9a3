"""Print the policy verdict of two benchmark runs on the same plants, merged.

    python scripts/merge_verdict.py RUN_WITH_POLICY/results.json RUN_WITH_TUNED/results.json

When the policy rows and the ``design1_tuned`` rows come from separate runs (e.g. the slow
policy run was made before the tuned gains existed), this merges their rows and applies
:func:`evaluation.verdict.policy_verdict`. It refuses runs that are not comparable: another
preset, seed, plant count, window or scenario set, or ``design1`` rows that differ (the same
plants and noise give bit-identical ``design1`` rows).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from evaluation.verdict import Rules, format_verdict, policy_verdict


def main(argv: list[str]) -> int:
    """Merge, check, print; 0 on success, 2 on incomparable runs."""
    if len(argv) != 2:
        print(__doc__)
        return 2
    a, b = (json.loads(Path(p).read_text()) for p in argv)
    for key in ("preset", "seed", "n_plants", "duration_s", "window_s"):
        if a[key] != b[key]:
            print(f"not comparable: {key} {a[key]!r} vs {b[key]!r}", file=sys.stderr)
            return 2
    if {s["id"] for s in a["scenarios"]} != {s["id"] for s in b["scenarios"]}:
        print("not comparable: other scenarios", file=sys.stderr)
        return 2
    d1a = {r["scenario"]: r["per_plant"] for r in a["rows"] if r["controller"] == "design1"}
    d1b = {r["scenario"]: r["per_plant"] for r in b["rows"] if r["controller"] == "design1"}
    if d1a != d1b:
        print("not comparable: the design1 rows differ (other plants, noise or code)", file=sys.stderr)
        return 2
    rows = a["rows"] + [r for r in b["rows"] if r["controller"] != "design1"]
    rules = Rules() if a["config"]["randomize"] else Rules.for_rig()
    print(f"preset {a['preset']}, seed {a['seed']}, {a['n_plants']} plant(s), {len(d1a)} scenarios; "
          f"design1 rows identical in both runs")
    print(format_verdict(policy_verdict(rows, rules)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
