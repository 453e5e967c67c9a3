"""Calibration checks: the benchmark's rows against the paper's Tables 3 and 4.

Computed from the numbers, never written by hand: per Table 3/4 row, Design 2's mean peak and
rms within :data:`D2_BAND` of the paper's and Design 1's within a factor :data:`D1_FACTOR`;
over Table 4's frequencies, Design 2 degrading (:data:`D2_RISE`, :data:`D2_STEPS`) and Design
1 roughly flat (:data:`D1_FLAT`).  The paper's numbers come with the scenarios
(:meth:`evaluation.scenarios.Scenario.paper`, :data:`evaluation.scenarios.PAPER_TABLE3` and
``PAPER_TABLE4``); the rows are :func:`evaluation.benchmark.schema.build_rows`'.  The bands
are meant for the paper_rig preset.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from evaluation.scenarios import PAPER_TABLE3, PAPER_TABLE4

__all__ = ["Check", "D2_BAND", "D1_FACTOR", "D2_RISE", "D2_STEPS", "D1_FLAT", "BANDS", "calibration_checks"]


@dataclass(frozen=True)
class Check:
    """One calibration verdict, computed from the numbers.

    ``passed`` is None when the rows it needs are not in the run (not evaluated).
    """

    name: str
    passed: bool | None
    detail: str


#: Calibration bands on the paper's Table 3/4 rows (relative to the paper's figure).
D2_BAND = 0.35  # Design 2: |sim / paper - 1| <= 0.35
D1_FACTOR = 2.0  # Design 1: 1/2 <= sim / paper <= 2
#: Trend criteria over Table 4's frequencies (both peak and rms): Design 2 degrades when its
#: 3 Hz value is >= D2_RISE x its 0.5 Hz value and it rises in >= D2_STEPS of the 5 steps;
#: Design 1 is flat when max/min over the frequencies <= D1_FLAT.  The paper's own numbers
#: give 2.16 / 1.95 (5 of 5 steps) for Design 2 and 1.12 / 1.45 for Design 1.
D2_RISE = 1.5
D2_STEPS = 4
D1_FLAT = 1.5
#: The bands as results.json's ``calibration.bands`` block.
BANDS: dict[str, float] = {"design2_relative": D2_BAND, "design1_factor": D1_FACTOR, "design2_rise": D2_RISE,
                           "design2_rising_steps": D2_STEPS, "design1_flat": D1_FLAT}


def _series(rows: list[dict[str, Any]], controller: str, table: str, key: str, stat: str
            ) -> list[tuple[float, float]] | None:
    pts = sorted((r[key], r[stat]) for r in rows if r["controller"] == controller and table in r["tables"])
    want = PAPER_TABLE3 if table == "3" else PAPER_TABLE4
    return pts if len(pts) == len(want) else None


#: the band of a Table 3/4 row per design: (the rule on sim / paper, its words)
_BANDS: dict[str, tuple[Callable[[float], bool], str]] = {
    "design2": (lambda ratio: abs(ratio - 1.0) <= D2_BAND, f"within +-{D2_BAND:.0%}"),
    "design1": (lambda ratio: 1.0 / D1_FACTOR <= ratio <= D1_FACTOR, f"within a factor {D1_FACTOR:g}"),
}


def _degrades(pts: list[tuple[float, float]]) -> tuple[bool, str]:
    """Design 2's trend rule over (frequency, value) points: a rise of D2_RISE in >= D2_STEPS steps."""
    v = [b for _, b in pts]
    rise = v[-1] / v[0]
    steps = sum(1 for a, b in zip(v, v[1:], strict=False) if b > a)
    return rise >= D2_RISE and steps >= D2_STEPS, (
        f"{v[-1]:.2f} N at {pts[-1][0]:g} Hz / {v[0]:.2f} N at {pts[0][0]:g} Hz = {rise:.2f} (needs >= "
        f"{D2_RISE:g}); rises in {steps} of {len(v) - 1} steps (needs >= {D2_STEPS})")


def _flat(pts: list[tuple[float, float]]) -> tuple[bool, str]:
    """Design 1's trend rule: max / min over the frequencies at most D1_FLAT."""
    v = [b for _, b in pts]
    spread = max(v) / min(v) if min(v) > 0 else math.inf
    return spread <= D1_FLAT, (f"max/min over {len(v)} frequencies = {spread:.2f} (needs <= {D1_FLAT:g}); "
                               f"range {min(v):.2f}-{max(v):.2f} N")


#: the frequency-trend checks over Table 4: (controller, what it must do, its rule)
_TRENDS: tuple[tuple[str, str, Callable[[list[tuple[float, float]]], tuple[bool, str]]], ...] = (
    ("design2", "degrades as the frequency rises", _degrades),
    ("design1", "roughly flat over frequency", _flat),
)


def calibration_checks(rows: list[dict[str, Any]]) -> list[Check]:
    """Band checks per Table 3/4 row and the frequency-trend checks, from ``rows``' means.

    Uses ``peak_mean``/``rms_mean`` against ``paper_peak``/``paper_rms``; also valid on rows
    made of the paper's own numbers (which pass every check).
    """
    checks: list[Check] = []
    seen: set[str] = set()
    for r in rows:
        if r["controller"] not in _BANDS or r.get("paper_peak") is None:
            continue
        if r["scenario"] + r["controller"] in seen:
            continue
        seen.add(r["scenario"] + r["controller"])
        rule, band = _BANDS[r["controller"]]
        for stat in ("peak", "rms"):
            sim, pap = r[f"{stat}_mean"], r[f"paper_{stat}"]
            ratio = sim / pap
            checks.append(Check(
                f"{r['controller']} {stat} {r['scenario']} {band} of the paper", bool(rule(ratio)),
                f"sim {sim:.2f} N vs paper {pap:.2f} N (ratio {ratio:.2f})"))
    for stat in ("peak", "rms"):
        for controller, does, rule in _TRENDS:
            name = f"{controller} {stat} {does} (Table 4)"
            pts = _series(rows, controller, "4", "frequency_Hz", f"{stat}_mean")
            if pts is None:
                checks.append(Check(name, None, f"Table 4 rows of {controller} not in this run"))
            else:
                ok, detail = rule(pts)
                checks.append(Check(name, bool(ok), detail))
    return checks
