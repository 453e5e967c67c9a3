"""Printed tables and report.md: the benchmark's numbers beside the paper's.

:func:`format_tables` prints Tables 3 and 4, the other paper references and the robustness
rows (plain text or markdown) from a results dict; :func:`report_markdown` is report.md:
the command, the tables, the calibration verdicts (:mod:`~evaluation.benchmark.checks`),
the policy's verdict if any, the nominal model and the figures.
"""

from __future__ import annotations

from typing import Any

from evaluation.benchmark.checks import D1_FACTOR, D2_BAND, Check
from evaluation.benchmark.plan import BenchmarkPlan, is_paper_rig
from evaluation.verdict import format_verdict

__all__ = ["format_tables", "report_markdown"]


def _stat(r: dict[str, Any], stat: str, n_plants: int) -> str:
    if n_plants == 1:
        return f"{r[stat + '_mean']:.2f}"
    return f"{r[stat + '_mean']:.2f}+-{r[stat + '_std']:.2f} ({r[stat + '_worst']:.2f})"


def _table_rows(rows: list[dict[str, Any]], table: str | None) -> list[tuple[str, dict[str, dict[str, Any]]]]:
    by: dict[str, dict[str, dict[str, Any]]] = {}
    order: list[str] = []
    for r in rows:
        rob = r.get("suite") == "robustness"
        if (table == "R" and rob) or (table is None and not r["tables"] and not rob) or (
                table not in (None, "R") and table in r["tables"]):
            if r["scenario"] not in by:
                by[r["scenario"]] = {}
                order.append(r["scenario"])
            by[r["scenario"]][r["controller"]] = r
    if table == "4":
        order.sort(key=lambda s: next(iter(by[s].values()))["frequency_Hz"])
    return [(s, by[s]) for s in order]


def _label(row: dict[str, Any], table: str | None) -> str:
    if table == "3":
        return f"{row['amplitude_N']:g} N"
    if table == "4":
        return f"{row['frequency_Hz']:g} Hz"
    if table == "R":
        return str(row["scenario"])
    return f"{row['kind']} {row['amplitude_N']:g} N {row['frequency_Hz']:g} Hz"


_TITLES = {
    "3": "Table 3: sine 1.0 Hz, amplitude varied",
    "4": "Table 4: sine 90 N, frequency varied",
    None: "Figs. 7-8: triangle and tooth (amplitude and period chosen here; no paper numbers)",
    "R": "Robustness suite (evaluation/scenarios.py; ids in docs/benchmark.md)",
}


def format_tables(results: dict[str, Any], markdown: bool = False) -> str:
    """Tables 3, 4 and the other references, simulation beside the paper [N]."""
    rows, npl = results["rows"], results["n_plants"]
    ctrls = list(results["controllers"])
    out: list[str] = []
    for table in ("3", "4", None, "R"):
        body = _table_rows(rows, table)
        if not body:
            continue
        cols: list[str] = []
        for stat in ("peak", "rms"):
            for c in ctrls:
                cols.append(f"{stat} {c}")
                if c in ("design1", "design2") and table in ("3", "4"):
                    cols.append("paper")
        lines = []
        for _, by in body:
            first = next(iter(by.values()))
            cells = [_label(first, table)]
            for stat in ("peak", "rms"):
                for c in ctrls:
                    r = by.get(c)
                    cells.append(_stat(r, stat, npl) if r else "-")
                    if c in ("design1", "design2") and table in ("3", "4"):
                        cells.append(f"{r['paper_' + stat]:.2f}" if r and r.get("paper_" + stat) is not None else "-")
            lines.append(cells)
        head = ["reference"] + cols
        title = _TITLES[table]
        if markdown:
            out.append(f"### {title}\n")
            out.append("| " + " | ".join(head) + " |")
            out.append("|" + "---|" * len(head))
            out.extend("| " + " | ".join(c) + " |" for c in lines)
            out.append("")
        else:
            w = [max(len(head[i]), *(len(ln[i]) for ln in lines)) for i in range(len(head))]
            out.append(title)
            out.append("  ".join(h.rjust(w[i]) for i, h in enumerate(head)))
            out.extend("  ".join(c.rjust(w[i]) for i, c in enumerate(ln)) for ln in lines)
            out.append("")
    unit = ("mean over 1 plant" if npl == 1 else
            f"mean+-std over {npl} plants (worst in brackets)")
    win = results["window_s"]
    out.append(f"Errors in N, {unit}; window t >= {win[0]:g} s of a {win[1]:g} s run; F from the measured pressures.")
    return "\n".join(out)


def report_markdown(plan: BenchmarkPlan, results: dict[str, Any], checks: list[Check],
                    figures: list[tuple[str, str]]) -> str:
    """The text of report.md; ``figures``: (title, path relative to the output folder) pairs."""
    lines = [
        "# Paper benchmark report",
        "",
        f"Command: `{' '.join(results['command'])}`",
        "",
        f"Preset `{plan.preset}` ({results['preset_path']}), seed {plan.seed}, {plan.n_plants} plant(s), "
        f"controllers {', '.join(results['controllers'])}; each scenario runs {plan.duration:g} s at the "
        f"{results['control_period_s'] * 1e6:g} us control period and the errors are taken over t >= "
        f"{plan.window_start:g} s (see docs/benchmark.md). Code {results['versions'].get('git_commit')}.",
        "",
        "## Tables (simulation beside the paper)",
        "",
        format_tables(results, markdown=True),
        "",
        "## Calibration verdicts",
        "",
        f"Computed from the numbers above (means over plants): Design 2 within +-{D2_BAND:.0%} of the paper on "
        f"every Table 3/4 row, Design 1 within a factor {D1_FACTOR:g}, Design 2 degrading as the frequency "
        f"rises, Design 1 roughly flat. The bands are meant for the paper_rig preset.",
        "",
    ]
    evaluated = [c for c in checks if c.passed is not None]
    if evaluated and not is_paper_rig(plan.preset_path):
        lines.append(f"Preset `{plan.preset}` is not the paper's rig: the verdicts below compare it with bands meant "
                     "for `paper_rig` and say how far this rig is from the paper's, not whether the model is "
                     "calibrated.")
        lines.append("")
    if not evaluated:
        lines.append("No calibration check applies to this run (needs design1/design2 on Table 3/4 rows).")
    else:
        fails = [c for c in evaluated if not c.passed]
        lines.append(f"**{len(evaluated) - len(fails)} of {len(evaluated)} checks pass.**")
        lines.append("")
        if fails:
            lines.append("Where the model does not reach the paper:")
            lines.append("")
            lines.extend(f"- FAIL {c.name}: {c.detail}" for c in fails)
            lines.append("")
        lines.append("<details><summary>All checks</summary>\n")
        lines.append("| check | verdict | numbers |")
        lines.append("|---|---|---|")
        for c in checks:
            v = "n/a" if c.passed is None else ("pass" if c.passed else "FAIL")
            lines.append(f"| {c.name} | {v} | {c.detail} |")
        lines.append("\n</details>")
    if results.get("verdict") is not None:
        lines += ["", "## Verdict on the policy (the acceptance rules of evaluation/verdict.py)", "",
                  f"Rule set: {results['verdict']['rule_set']}. Plants: {results['seed_role']}.", "",
                  format_verdict(results["verdict"], markdown=True)]
    lines += ["", f"Nominal model of the controllers (and of the policy's base): {plan.nominal.summary()}."]
    lines += ["", "## Figures", ""]
    if not figures:
        lines.append("(figures not written: --no-figures, or no figure scenario in the run)")
    for title, f in figures:
        lines += [f"### {title}", "", f"![{title}]({f})", ""]
    lines += ["## Files", "",
              "- `results.json`: every row with the per-plant values, the config, seeds, versions (schema in docs/benchmark.md)",
              "- `results.csv`: the rows without the per-plant lists", ""]
    return "\n".join(lines)

