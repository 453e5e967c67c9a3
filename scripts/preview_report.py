#!/usr/bin/env python
"""The preview controllers against the base and the policy: table by row group, and figures.

    python scripts/preview_report.py RESULTS.json [RESULTS.json ...] [--figures docs/figures]
                                     [--no-traces]

For each benchmark ``results.json`` (``pneumatic-force benchmark ... --output DIR``), prints a
markdown table: per controller the mean over rows of the mean rms [N] on all rows, on the
rows whose reference jumps (tooth, steps), on the smooth rows, and on the fast smooth rows
(4-5 Hz sines, the chirp, the 5 Hz random); with a 95 % interval over plants for the first
(Student t on the per-plant mean over rows; the plants of a fixed rig differ in noise only),
and the policy's change against each row.  With ``--figures DIR`` writes there:

* ``preview_groups.png``: the mean rms per row group and controller, one panel per results file;
* ``preview_tooth.png``: the force error around the 90 N tooth's drop (paper rig, noise
  stream 0) for design1_adaptive and design1_preview: the drop met half-way;
* ``preview_sine5Hz.png``: the noise-free force error on the 90 N, 5 Hz sine for
  design1_adaptive and design1_preview_ff: the valve's phase lag removed by the ZPETC
  feedforward (``--no-traces`` skips these two simulations).

Quoted in docs/controllers.md ("Preview controllers") and docs/benchmark.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

#: the row groups (scenario id -> group test)
GROUPS = {
    "all": lambda s: True,
    "jump rows": lambda s: s.startswith(("tooth", "step")),
    "smooth rows": lambda s: not s.startswith(("tooth", "step")),
    "fast smooth": lambda s: s in ("sine_90N_4Hz", "sine_90N_5Hz", "chirp_90N_0.5to5Hz", "random_120N_5Hz"),
}
ORDER = ("design1", "design1_tuned", "design1_adaptive", "design1_preview", "design1_preview_ff", "policy_base",
         "policy")


def _t_interval(x: np.ndarray) -> tuple[float, float]:
    """(mean, half-width of the 95 % Student t interval) of the samples ``x``."""
    n = len(x)
    half = float(stats.t.ppf(0.975, n - 1) * x.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    return float(x.mean()), half


def per_plant(res: dict, cid: str) -> np.ndarray:
    """The mean over the run's rows of controller ``cid``'s rms, per plant [N]."""
    return np.mean([r["per_plant"]["rms"] for r in res["rows"] if r["controller"] == cid], axis=0)


def group_means(res: dict) -> tuple[dict[str, dict[str, float]], dict[str, tuple[float, float]]]:
    """(controller -> group -> mean over rows of rms_mean, controller -> (mean, 95 % half-width) over plants)."""
    by: dict[str, dict[str, dict]] = {}
    for r in res["rows"]:
        by.setdefault(r["controller"], {})[r["scenario"]] = r
    out, ci = {}, {}
    for c, rows in by.items():
        out[c] = {g: float(np.mean([r["rms_mean"] for s, r in rows.items() if f(s)])) for g, f in GROUPS.items()
                  if any(f(s) for s in rows)}
        ci[c] = _t_interval(per_plant(res, c))
    return out, ci


def table(res: dict) -> str:
    m, ci = group_means(res)
    ids = [c for c in ORDER if c in m] + [c for c in m if c not in ORDER]
    pol = m.get("policy")
    head = ["controller", *[f"{g} [N]" for g in GROUPS], "all: 95 % interval over plants"]
    if pol:
        head += ["policy vs it (all)", "policy / it - 1 per plant: 95 % interval"]
        pp = per_plant(res, "policy")
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for c in ids:
        cells = [f"`{c}`", *[f"{m[c][g]:.3f}" if g in m[c] else "-" for g in GROUPS],
                 f"{ci[c][0]:.3f} +- {ci[c][1]:.3f}"]
        if pol and c == "policy":
            cells += ["-", "-"]
        elif pol:
            mu, half = _t_interval(pp / per_plant(res, c) - 1.0)
            cells += [f"{100 * (pol['all'] / m[c]['all'] - 1):+.1f} %", f"{100 * mu:+.1f} +- {100 * half:.1f} %"]
        lines.append("| " + " | ".join(cells) + " |")
    v = res.get("verdict") or {}
    info = v.get("information")
    title = (f"{res['preset']}, {res['n_plants']} plant(s), seed {res['seed']}, {len({r['scenario'] for r in res['rows']})} "
             f"rows" + (f"; strongest classical row with the policy's information: `{info['strongest']}`" if info else ""))
    return title + "\n\n" + "\n".join(lines)


def groups_figure(results: list[dict], path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.2 * len(results), 3.8), dpi=110)
    for k, res in enumerate(results):
        m, _ = group_means(res)
        ids = [c for c in ORDER if c in m]
        ax = fig.add_subplot(1, len(results), k + 1)
        w = 0.8 / len(ids)
        for j, c in enumerate(ids):
            ax.bar(np.arange(len(GROUPS)) + (j - (len(ids) - 1) / 2) * w, [m[c].get(g, np.nan) for g in GROUPS], w,
                   label=c)
        ax.set_xticks(range(len(GROUPS)), list(GROUPS), fontsize=8)
        ax.set_ylabel("mean rms force error [N]")
        ax.set_title(f"{res['preset']} ({res['n_plants']} plants, seed {res['seed']})", fontsize=9)
        ax.grid(axis="y", alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)


def trace_figures(figdir: Path) -> None:
    from matplotlib.figure import Figure

    from pneumatic_env.controllers.factory import make_controller
    from pneumatic_env.controllers.nominal import nominal_model
    from pneumatic_env.references import Reference
    from pneumatic_env.rollout import simulate

    nom = nominal_model("paper_rig")
    c = {i: make_controller(i, nom, preset="paper_rig")
         for i in ("design1_adaptive", "design1_preview", "design1_preview_ff")}
    cases = [("preview_tooth.png", Reference("tooth", 90.0, 1.0), True, ("design1_adaptive", "design1_preview"),
              (1.46, 1.56), 1.5, "tooth 90 N, 1 Hz, paper rig: the 180 N drop met half-way by the jump rule",
              "time from the reference's drop [ms]"),
             ("preview_sine5Hz.png", Reference("sine", 90.0, 5.0), False, ("design1_adaptive", "design1_preview_ff"),
              (2.0, 2.4), 2.0, "sine 90 N, 5 Hz, paper rig, no sensor noise: the valve lag removed (ZPETC)",
              "time from t = 2 s [ms]")]
    for name, ref, noise, ids, (t0, t1), tz, title, xl in cases:
        fig = Figure(figsize=(8, 4.0), dpi=110)
        ax = fig.add_subplot(1, 1, 1)
        for cid, col in zip(ids, ("tab:blue", "tab:red"), strict=True):
            lg = simulate(nom.plant, ref, c[cid], t1 + 0.05, 0, noise=noise).log
            sel = (lg[:, 0] >= t0) & (lg[:, 0] <= t1)
            ax.plot(1e3 * (lg[sel, 0] - tz), lg[sel, 1] - lg[sel, 2], color=col, lw=1.2, label=cid)
        ax.set_xlabel(xl)
        ax.set_ylabel("force error F - F_d [N]")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(figdir / name)
        print(f"wrote {figdir / name}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+", help="benchmark results.json files")
    ap.add_argument("--figures", default=None, help="folder for the PNG figures (none if not given)")
    ap.add_argument("--no-traces", action="store_true", help="skip the two trace figures (simulations)")
    args = ap.parse_args()
    results = []
    for p in args.results:
        try:
            results.append(json.loads(Path(p).read_text()))
        except (OSError, json.JSONDecodeError) as exc:
            raise SystemExit(f"{p}: cannot read a benchmark results.json: {exc}") from exc
    for res in results:
        print(table(res) + "\n")
    if args.figures:
        figdir = Path(args.figures)
        figdir.mkdir(parents=True, exist_ok=True)
        groups_figure(results, figdir / "preview_groups.png")
        print(f"wrote {figdir / 'preview_groups.png'}")
        if not args.no_traces:
            trace_figures(figdir)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
