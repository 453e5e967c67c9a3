"""The verdict on a learned policy: the acceptance rules, computed from benchmark rows.

:func:`policy_verdict` is a pure function of the benchmark's rows (``results.json["rows"]``:
one dict per scenario x controller with ``rms_mean``, ``peak_mean``, ``peak_worst`` [N]). It
compares the policy with ``design1`` (the paper's gains) and ``design1_tuned`` (Design 1 retuned
for the preset, :mod:`evaluation.tuning`) row by row and applies the rules
(:class:`Rules`, defaults = the issue's):

1. overall mean rms (the mean over the rows of each row's mean rms over plants) at least
   ``rms_vs_design1`` = 30 % below design1's;
2. overall mean rms at least ``rms_vs_tuned`` = 10 % below design1_tuned's;
3. no row whose mean rms is worse (larger) than design1's;
4. no row whose mean peak is worse than design1's;
5. no row whose worst-case peak (the largest over plants) is more than
   ``worst_peak_tolerance`` = 10 % worse than design1's.

For a single rig (``paper_rig``, ``second_rig``: a preset without randomization) the issue asks
for rules 3 and 4 only, with the overall reduction reported: :meth:`Rules.for_rig`.  A rule
whose controllers are not in the run is "not evaluated" (``passed`` None) and named as such.

Two more comparisons, on every preset, when the caller names their rows (the benchmark does,
:mod:`evaluation.strongest`):

6. with ``strongest`` (the strongest classical row with the policy's information, measured on
   the run): overall mean rms at least ``rms_vs_strongest`` = 10 % below its;
7. with ``base`` (the policy's own base controller, residual zero): no row whose mean rms is
   more than ``base_rms_tolerance`` = 1 % above the base's, and none whose mean peak is more
   than ``base_peak_tolerance`` = 5 % above it (a residual must never make its base worse).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

__all__ = ["Rules", "policy_verdict", "format_verdict"]


@dataclass(frozen=True)
class Rules:
    """Thresholds [-] (fractions); None disables a rule (reported as not required)."""

    rms_vs_design1: float | None = 0.30
    rms_vs_tuned: float | None = 0.10
    worst_peak_tolerance: float | None = 0.10
    no_row_worse: bool = True
    rms_vs_strongest: float | None = 0.10
    base_rms_tolerance: float | None = 0.01
    base_peak_tolerance: float | None = 0.05

    @classmethod
    def for_rig(cls) -> Rules:
        """Rules for one fixed rig: no row worse than design1 (rms and peak), reduction reported;
        the comparisons with the strongest classical row and the policy's base stay.
        """
        return cls(rms_vs_design1=None, rms_vs_tuned=None, worst_peak_tolerance=None)


def _change(new: float, old: float) -> float | None:
    """Relative change new / old - 1 (None if old is 0 or either is not finite)."""
    if not (math.isfinite(new) and math.isfinite(old)) or old == 0:
        return None
    return new / old - 1.0


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:+.1f} %"


#: the classical adaptive Design 1: reported beside the policy when the run has it (not a rule)
ADAPTIVE = "design1_adaptive"


def policy_verdict(rows: Sequence[dict[str, Any]], rules: Rules = Rules(), policy: str = "policy",
                   design1: str = "design1", tuned: str = "design1_tuned", strongest: str | None = None,
                   base: str | None = None, missing: Sequence[str] = ()) -> dict[str, Any]:
    """The verdict dict (stored as ``results.json["verdict"]``); see the module docstring.

    ``missing``: candidate rows of the policy's information that the preset could build but the
    run left out; rule 6 then fails, naming them (the strongest row is measured among the rows
    run, so a run without a stronger candidate would be judged against a weaker one).

    Keys: ``rules`` (the thresholds), ``passed`` (True/False, or None if nothing could be
    evaluated), ``checks`` (list of ``{name, passed, detail}``), ``overall`` (mean over rows of
    the mean rms and mean peak per controller [N], and the policy's relative changes),
    ``rows`` (per scenario: the three controllers' ``rms_mean``, ``peak_mean``,
    ``peak_worst`` and the policy's relative changes), ``failing_rows`` (scenario ids that
    break rule 3, 4, 5 or 7).  ``strongest``, ``base``: the ids of rules 6 and 7 (None: those
    rules are not part of the verdict); the verdict's ``controllers`` names them.
    """
    by: dict[str, dict[str, dict[str, Any]]] = {}
    order: list[str] = []
    for r in rows:
        sid, cid = r["scenario"], r["controller"]
        if sid not in by:
            by[sid] = {}
            order.append(sid)
        by[sid][cid] = r
    have = {c for d in by.values() for c in d}
    out: dict[str, Any] = {"rules": asdict(rules), "controllers": {"policy": policy, "design1": design1,
                                                                   "design1_tuned": tuned, "strongest": strongest,
                                                                   "base": base}}
    if policy not in have or design1 not in have:
        missing = [c for c in (policy, design1) if c not in have]
        out.update(passed=None, rows=[], overall={}, failing_rows=[],
                   checks=[{"name": "verdict", "passed": None,
                            "detail": f"not evaluated: the run has no {', '.join(missing)} rows"}])
        return out
    use = [s for s in order if policy in by[s] and design1 in by[s]]
    has_tuned = tuned in have and all(tuned in by[s] for s in use)
    has_strong = strongest is not None and all(strongest in by[s] for s in use)
    has_base = base is not None and all(base in by[s] for s in use)
    per_row, bad = _compare_rows(by, use, rules, policy, design1, tuned if has_tuned else None,
                                 strongest if has_strong else None, base if has_base else None)
    overall = _overall(by, use, have, policy, design1, tuned if has_tuned else None,
                       strongest if has_strong else None, base if has_base else None)
    n = len(use)
    checks = (_design1_checks(rules, overall, bad, n, policy, design1, tuned, has_tuned)
              + _strongest_checks(rules, overall, policy, strongest, has_strong, missing)
              + _base_checks(rules, bad, n, base, has_base))
    evaluated = [c["passed"] for c in checks if c["passed"] is not None]
    out.update(passed=all(evaluated) if evaluated else None, checks=checks, overall=overall, rows=per_row,
               failing_rows=[e["scenario"] for e in per_row if e["failures"]])
    return out


def _compare_rows(by: dict[str, dict[str, dict[str, Any]]], use: list[str], rules: Rules, policy: str,
                  design1: str, tuned: str | None, strongest: str | None,
                  base: str | None) -> tuple[list[dict[str, Any]], dict[str, list[str]]]:
    """The per-row comparisons and rules 3, 4, 5 and 7: (verdict rows, failing scenario ids per rule).

    ``tuned``, ``strongest``, ``base``: None when the run lacks their rows on some scenario.
    The failing ids are keyed ``rms``, ``peak`` (rules 3, 4), ``worst`` (rule 5), ``base_rms``
    and ``base_peak`` (rule 7).
    """
    per_row = []
    bad: dict[str, list[str]] = {"rms": [], "peak": [], "worst": [], "base_rms": [], "base_peak": []}
    for s in use:
        p, d = by[s][policy], by[s][design1]
        t = by[s][tuned] if tuned is not None else None
        e: dict[str, Any] = {"scenario": s}
        extra = [(strongest, by[s][strongest] if strongest is not None else None),
                 (base, by[s][base] if base is not None else None)]
        for name, r in ((policy, p), (design1, d), (tuned, t), *extra):
            if r is not None:
                e[name] = {k: float(r[k]) for k in ("rms_mean", "peak_mean", "peak_worst")}
        e["rms_change_vs_design1"] = _change(p["rms_mean"], d["rms_mean"])
        e["peak_change_vs_design1"] = _change(p["peak_mean"], d["peak_mean"])
        e["worst_peak_change_vs_design1"] = _change(p["peak_worst"], d["peak_worst"])
        if t is not None:
            e["rms_change_vs_tuned"] = _change(p["rms_mean"], t["rms_mean"])
            e["peak_change_vs_tuned"] = _change(p["peak_mean"], t["peak_mean"])
        fails = []
        if rules.no_row_worse and not p["rms_mean"] <= d["rms_mean"]:
            bad["rms"].append(s)
            fails.append("mean rms worse than design1")
        if rules.no_row_worse and not p["peak_mean"] <= d["peak_mean"]:
            bad["peak"].append(s)
            fails.append("mean peak worse than design1")
        if rules.worst_peak_tolerance is not None and not p["peak_worst"] <= d["peak_worst"] * (
                1.0 + rules.worst_peak_tolerance):
            bad["worst"].append(s)
            fails.append(f"worst-case peak > {rules.worst_peak_tolerance:.0%} worse than design1")
        if strongest is not None:
            e["rms_change_vs_strongest"] = _change(p["rms_mean"], by[s][strongest]["rms_mean"])
        if base is not None:
            b = by[s][base]
            e["rms_change_vs_base"] = _change(p["rms_mean"], b["rms_mean"])
            e["peak_change_vs_base"] = _change(p["peak_mean"], b["peak_mean"])
            if rules.base_rms_tolerance is not None and not p["rms_mean"] <= b["rms_mean"] * (
                    1.0 + rules.base_rms_tolerance):
                bad["base_rms"].append(s)
                fails.append(f"mean rms > {rules.base_rms_tolerance:.0%} above its base")
            if rules.base_peak_tolerance is not None and not p["peak_mean"] <= b["peak_mean"] * (
                    1.0 + rules.base_peak_tolerance):
                bad["base_peak"].append(s)
                fails.append(f"mean peak > {rules.base_peak_tolerance:.0%} above its base")
        e["failures"] = fails
        per_row.append(e)
    return per_row, bad


def _overall(by: dict[str, dict[str, dict[str, Any]]], use: list[str], have: set[str], policy: str,
             design1: str, tuned: str | None, strongest: str | None, base: str | None) -> dict[str, Any]:
    """Mean over the rows ``use`` of each controller's mean rms and mean peak [N], and the policy's changes.

    ``tuned``, ``strongest``, ``base``: None when the run lacks their rows on some scenario.
    The adaptive Design 1 is reported beside them when the run has it (not a rule).
    """
    def mean_of(cid: str, key: str) -> float:
        return float(sum(float(by[s][cid][key]) for s in use) / len(use))

    overall: dict[str, Any] = {"n_rows": len(use)}
    for cid in (policy, design1) + ((tuned,) if tuned is not None else ()):
        overall[cid] = {"rms_mean": mean_of(cid, "rms_mean"), "peak_mean": mean_of(cid, "peak_mean")}
    overall["rms_change_vs_design1"] = _change(overall[policy]["rms_mean"], overall[design1]["rms_mean"])
    overall["peak_change_vs_design1"] = _change(overall[policy]["peak_mean"], overall[design1]["peak_mean"])
    if tuned is not None:
        overall["rms_change_vs_tuned"] = _change(overall[policy]["rms_mean"], overall[tuned]["rms_mean"])
        overall["peak_change_vs_tuned"] = _change(overall[policy]["peak_mean"], overall[tuned]["peak_mean"])
    if ADAPTIVE in have and all(ADAPTIVE in by[s] for s in use):
        # reported, not a rule: the classical adaptive Design 1 beside the policy
        overall[ADAPTIVE] = {"rms_mean": mean_of(ADAPTIVE, "rms_mean"), "peak_mean": mean_of(ADAPTIVE, "peak_mean")}
        overall["rms_change_vs_adaptive"] = _change(overall[policy]["rms_mean"], overall[ADAPTIVE]["rms_mean"])
    for cid, key in ((strongest, "strongest"), (base, "base")):
        if cid is not None:
            overall[cid] = {"rms_mean": mean_of(cid, "rms_mean"), "peak_mean": mean_of(cid, "peak_mean")}
            overall[f"rms_change_vs_{key}"] = _change(overall[policy]["rms_mean"], overall[cid]["rms_mean"])
    return overall


def _design1_checks(rules: Rules, overall: dict[str, Any], bad: dict[str, list[str]], n: int, policy: str,
                    design1: str, tuned: str, has_tuned: bool) -> list[dict[str, Any]]:
    """Rules 1-5, the comparisons with design1 and design1_tuned, as ``{name, passed, detail}`` checks."""
    checks: list[dict[str, Any]] = []
    if rules.rms_vs_design1 is not None:
        ch = overall["rms_change_vs_design1"]
        checks.append({"name": f"mean rms >= {rules.rms_vs_design1:.0%} below design1",
                       "passed": ch is not None and ch <= -rules.rms_vs_design1,
                       "detail": f"{overall[policy]['rms_mean']:.3f} vs {overall[design1]['rms_mean']:.3f} N "
                                 f"({_pct(ch)})"})
    if rules.rms_vs_tuned is not None:
        if has_tuned:
            ch = overall["rms_change_vs_tuned"]
            checks.append({"name": f"mean rms >= {rules.rms_vs_tuned:.0%} below design1_tuned",
                           "passed": ch is not None and ch <= -rules.rms_vs_tuned,
                           "detail": f"{overall[policy]['rms_mean']:.3f} vs {overall[tuned]['rms_mean']:.3f} N "
                                     f"({_pct(ch)})"})
        else:
            checks.append({"name": f"mean rms >= {rules.rms_vs_tuned:.0%} below design1_tuned", "passed": None,
                           "detail": f"not evaluated: no {tuned} rows in this run (add it to --controllers)"})
    bad_rms, bad_peak, bad_worst = bad["rms"], bad["peak"], bad["worst"]
    if rules.no_row_worse:
        checks.append({"name": "no row with a mean rms worse than design1", "passed": not bad_rms,
                       "detail": f"{len(bad_rms)} of {n} rows worse" + (f": {', '.join(bad_rms)}" if bad_rms else "")})
        checks.append({"name": "no row with a mean peak worse than design1", "passed": not bad_peak,
                       "detail": f"{len(bad_peak)} of {n} rows worse" + (f": {', '.join(bad_peak)}" if bad_peak else "")})
    if rules.worst_peak_tolerance is not None:
        checks.append({"name": f"no row with a worst-case peak > {rules.worst_peak_tolerance:.0%} worse than design1",
                       "passed": not bad_worst,
                       "detail": f"{len(bad_worst)} of {n} rows" + (f": {', '.join(bad_worst)}" if bad_worst else "")})
    return checks


def _strongest_checks(rules: Rules, overall: dict[str, Any], policy: str, strongest: str | None,
                      has_strong: bool, missing: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Rule 6, the comparison with the strongest classical row (empty when no ``strongest`` is named)."""
    if strongest is None or rules.rms_vs_strongest is None:
        return []
    name = (f"mean rms >= {rules.rms_vs_strongest:.0%} below the strongest classical row with the "
            f"policy's information ({strongest})")
    if missing:
        return [{"name": name, "passed": False,
                 "detail": f"not judged: the run left out {', '.join(missing)}, candidates with the policy's "
                           f"information that this preset can build (add them to --controllers, or leave "
                           f"--controllers at its default)"}]
    if not has_strong:
        return [{"name": name, "passed": None, "detail": f"not evaluated: no {strongest} rows on every scenario"}]
    ch = overall["rms_change_vs_strongest"]
    return [{"name": name, "passed": ch is not None and ch <= -rules.rms_vs_strongest,
             "detail": f"{overall[policy]['rms_mean']:.3f} vs {overall[strongest]['rms_mean']:.3f} N "
                       f"({_pct(ch)})"}]


def _base_checks(rules: Rules, bad: dict[str, list[str]], n: int, base: str | None,
                 has_base: bool) -> list[dict[str, Any]]:
    """Rule 7, never worse than the policy's own base (empty when no ``base`` is named)."""
    checks: list[dict[str, Any]] = []
    if base is None:
        return checks
    for tol, rows_bad, what in ((rules.base_rms_tolerance, bad["base_rms"], "mean rms"),
                                (rules.base_peak_tolerance, bad["base_peak"], "mean peak")):
        if tol is None:
            continue
        name = f"no row with a {what} > {tol:.0%} above the policy's own base ({base})"
        if has_base:
            checks.append({"name": name, "passed": not rows_bad,
                           "detail": f"{len(rows_bad)} of {n} rows" + (f": {', '.join(rows_bad)}" if rows_bad else "")})
        else:
            checks.append({"name": name, "passed": None, "detail": f"not evaluated: no {base} rows on every scenario"})
    return checks


def format_verdict(v: dict[str, Any], markdown: bool = False) -> str:
    """The verdict as text (stdout) or markdown (report.md): checks, overall, per-row table."""
    pol, d1, tu = (v["controllers"][k] for k in ("policy", "design1", "design1_tuned"))
    st, ba = v["controllers"].get("strongest"), v["controllers"].get("base")
    lines: list[str] = []
    state = {True: "PASS", False: "FAIL", None: "NOT EVALUATED"}[v["passed"]]
    lines.append(f"{'**' if markdown else ''}Verdict on the policy: {state}{'**' if markdown else ''}")
    lines.append("")
    for c in v["checks"]:
        mark = {True: "pass", False: "FAIL", None: "n/a"}[c["passed"]]
        lines.append(f"{'- ' if markdown else '  '}{mark}: {c['name']}: {c['detail']}")
    if not v["rows"]:
        return "\n".join(lines)
    o = v["overall"]
    lines.append("")
    tun = f", {tu} {o[tu]['rms_mean']:.3f} N" if tu in o else ""
    lines.append(f"Mean over {o['n_rows']} rows of the mean rms: {pol} {o[pol]['rms_mean']:.3f} N, "
                 f"{d1} {o[d1]['rms_mean']:.3f} N{tun}; change vs {d1} {_pct(o['rms_change_vs_design1'])}"
                 + (f", vs {tu} {_pct(o['rms_change_vs_tuned'])}" if "rms_change_vs_tuned" in o else "")
                 + (f"; {ADAPTIVE} {o[ADAPTIVE]['rms_mean']:.3f} N (policy vs it "
                    f"{_pct(o['rms_change_vs_adaptive'])}, reported, not a rule)" if ADAPTIVE in o else ""))
    if st is not None and st in o:
        lines.append(f"Strongest classical row with the policy's information: {st} {o[st]['rms_mean']:.3f} N "
                     f"(policy vs it {_pct(o['rms_change_vs_strongest'])})")
    if ba is not None and ba in o:
        lines.append(f"The policy's own base ({ba}): {o[ba]['rms_mean']:.3f} N (policy vs it {_pct(o['rms_change_vs_base'])})")
    lines.append("")
    head = ["scenario", f"rms {pol}", f"rms {d1}", "d rms", f"peak {pol}", f"peak {d1}", "d peak",
            f"worst pk {pol}", f"worst pk {d1}", "d worst"]
    if tu in o:
        head += [f"rms {tu}", "d rms vs tuned"]
    show_st, show_ba = st is not None and st in o, ba is not None and ba in o
    if show_st:
        head += [f"rms {st}", "d rms vs strongest"]
    if show_ba:
        head += [f"rms {ba}", "d rms vs base", "d peak vs base"]
    head.append("fails")
    body = []
    for e in v["rows"]:
        p, d = e[pol], e[d1]
        cells = [e["scenario"], f"{p['rms_mean']:.2f}", f"{d['rms_mean']:.2f}", _pct(e["rms_change_vs_design1"]),
                 f"{p['peak_mean']:.2f}", f"{d['peak_mean']:.2f}", _pct(e["peak_change_vs_design1"]),
                 f"{p['peak_worst']:.2f}", f"{d['peak_worst']:.2f}", _pct(e["worst_peak_change_vs_design1"])]
        if tu in o:
            cells += [f"{e[tu]['rms_mean']:.2f}", _pct(e.get("rms_change_vs_tuned"))]
        if show_st:
            cells += [f"{e[st]['rms_mean']:.2f}", _pct(e.get("rms_change_vs_strongest"))]
        if show_ba:
            cells += [f"{e[ba]['rms_mean']:.2f}", _pct(e.get("rms_change_vs_base")), _pct(e.get("peak_change_vs_base"))]
        cells.append("; ".join(e["failures"]) or "-")
        body.append(cells)
    if markdown:
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        lines.extend("| " + " | ".join(c) + " |" for c in body)
    else:
        w = [max(len(head[i]), *(len(b[i]) for b in body)) for i in range(len(head))]
        lines.append("  ".join(h.rjust(w[i]) for i, h in enumerate(head)))
        lines.extend("  ".join(c.rjust(w[i]) for i, c in enumerate(b)) for b in body)
    lines.append("")
    lines.append("Errors in N (means over plants; worst = largest over plants); d = relative change of the policy.")
    return "\n".join(lines)
