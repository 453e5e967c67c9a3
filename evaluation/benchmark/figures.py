"""The benchmark's PNG figures, in the style of the paper's Figs. 5-9.

:func:`write_figures` draws, into ``<out>/figures/``: one six-panel figure per figure scenario
(force, error, valve command, position, both pressures of plant 0; Figs. 5-8), Fig. 9's error
summary over every reference, and Tables 3 and 4 as curves beside the paper's numbers.
matplotlib is imported inside :func:`write_figures`: it is heavy and ``pneumatic-force
--help`` imports this package.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from evaluation.benchmark.plan import BenchmarkPlan
from evaluation.benchmark.run import SuiteResult
from evaluation.benchmark.suite import POLICY_ID
from evaluation.scenarios import Scenario
from pneumatic_env.outdir import save_figure
from pneumatic_env.plotting import VOLTS_PER_METRE

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["write_figures"]

_COLORS = {"design1": "C0", "design2": "C3", "policy": "C2", "none": "C7"}
_SPARE = ("C1", "C4", "C5", "C6", "C8", "C9", "tab:olive", "tab:cyan", "k")


def controller_colors(controllers: list[str]) -> dict[str, str]:
    """One distinct colour per controller: the fixed ones of ``_COLORS``, then the spare ones in order.

    (matplotlib's own colour cycle would start again at C0, Design 1's colour, for the first
    controller without a fixed one, e.g. design1_tuned.)
    """
    out = {c: _COLORS[c] for c in controllers if c in _COLORS}
    spare = [col for col in _SPARE if col not in out.values()]
    for c in controllers:
        if c not in out:
            out[c] = spare.pop(0) if spare else "0.4"
    return out
_PLOT_STEP = 4  # plot traces at 400 us (the logs are at 100 us)
_VALVE_MEAN_S = 5e-3  # [s] moving mean of the valve command in panel (c)


def _moving_mean(x: np.ndarray, seconds: float, log: np.ndarray) -> np.ndarray:
    """Centred moving mean of ``x`` over ``seconds`` (the log's sample time from its column 0)."""
    dt = float(log[1, 0] - log[0, 0]) if len(log) > 1 else seconds
    n = max(1, int(round(seconds / dt)))
    if n == 1 or len(x) < n:
        return x
    c = np.cumsum(np.concatenate(([0.0], x)))
    m = (c[n:] - c[:-n]) / n  # len(x) - n + 1 means, then padded at both ends with the edge values
    lo = (n - 1) // 2
    return np.concatenate((np.full(lo, m[0]), m, np.full(len(x) - len(m) - lo, m[-1])))


def write_figures(plan: BenchmarkPlan, res: SuiteResult, rows: list[dict[str, Any]]) -> list[tuple[str, str]]:
    """Draw the figures of ``res`` into ``plan.out / "figures"``; (title, relative path) of each.

    One six-panel figure per figure scenario (:func:`_scenario_figure`), Fig. 9's error summary
    (:func:`_error_summary_figure`) and, when the suite has their rows, Tables 3 and 4 as curves
    (:func:`_tables_figure`).
    """
    import matplotlib  # heavy: kept off the import of the package (pneumatic-force --help)

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figdir = plan.out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    out: list[tuple[str, str]] = []
    colors = controller_colors(list(res.controllers))

    def save(fig: Figure, name: str, title: str) -> None:
        FigureCanvasAgg(fig)
        save_figure(fig, figdir / name, dpi=100)
        out.append((title, f"figures/{name}"))

    for sc in res.scenarios:
        if not sc.figure:
            continue
        drawn = _scenario_figure(plan, res, sc, colors)
        if drawn is not None:
            save(drawn[0], f"fig{sc.figure}_{sc.id}.png", drawn[1])
    fig, title = _error_summary_figure(plan, res, rows, colors)
    save(fig, "fig9_error_summary.png", title)
    drawn = _tables_figure(plan, res, rows, colors)
    if drawn is not None:
        save(drawn[0], "tables_3_4.png", drawn[1])
    return out


def _scenario_figure(plan: BenchmarkPlan, res: SuiteResult, sc: Scenario, colors: dict[str, str]) -> tuple[Figure, str] | None:
    """Figs. 5-8: the six panels (force, error, valve command, position, both pressures) of plant 0.

    Returns (figure, title), or None when no controller has a trace of scenario ``sc``.
    """
    from matplotlib.figure import Figure

    traces = [(c, res.traces[(sc.id, c)]) for c in res.controllers if (sc.id, c) in res.traces]
    if not traces:
        return None
    vpm = VOLTS_PER_METRE(plan.config.plant.spool_max)
    fig = Figure(figsize=(11, 9.5))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.94, wspace=0.18, hspace=0.22)
    ax = fig.subplots(3, 2, sharex=True).ravel()
    # every _PLOT_STEP-th sample: the picture is the same, the drawing several times faster
    ref = traces[0][1][::_PLOT_STEP]
    ax[0].plot(ref[:, 0], ref[:, 2], "k--", lw=1.0, label="reference F_d", zorder=5)
    # Design 1 drawn last and on top, a learned residual (close to it) dashed underneath,
    # so that neither hides the other
    # the valve commands chatter with the sensor noise (+-0.5 V) and would hide each other:
    # panel (c) shows their 5 ms moving mean, each drawn thinner than the one below it
    order = sorted(traces, key=lambda ct: ct[0] == "design1")
    n_tr = len(order)
    for z, (c, full) in enumerate(order):
        col = colors[c]
        ls = "--" if c == POLICY_ID else "-"
        log = full[::_PLOT_STEP]
        t = log[:, 0]
        kw = {"color": col, "ls": ls, "zorder": 2 + z}
        under = (n_tr - 1 - z) / max(n_tr - 1, 1)  # 1 for the bottom trace, 0 for the top one
        ax[0].plot(t, log[:, 1], lw=0.8, label=f"F ({c})", **kw)
        ax[1].plot(t, log[:, 1] - log[:, 2], lw=0.7, label=c, **kw)
        u_mean = _moving_mean(full[:, 3], _VALVE_MEAN_S, full)[::_PLOT_STEP]
        ax[2].plot(t, 5.0 + u_mean * vpm, lw=0.8 + 1.8 * under, alpha=0.6 + 0.4 * (1 - under),
                   label=c, **{**kw, "ls": "-"})
        ax[3].plot(t, log[:, 6] * 1e3, lw=0.8, label=c, **kw)
        ax[4].plot(t, log[:, 4] / 1e3, lw=0.8, label=c, **kw)
        ax[5].plot(t, log[:, 5] / 1e3, lw=0.8, label=c, **kw)
    labels = ("force [N]", "force error F - F_d [N]", "valve command [V], 5 ms mean", "piston position x [mm]",
              "left pressure P_l [kPa]", "right pressure P_r [kPa]")
    for a, lab, yl in zip(ax, "abcdef", labels, strict=True):
        a.set_ylabel(yl)
        a.set_title(f"({lab})", loc="left", fontsize=9)
        a.axvspan(plan.window_start, plan.duration, color="0.93", zorder=-1)
        a.grid(alpha=0.3)
    lo_v = min(float(np.min(ln.get_ydata())) for ln in ax[2].get_lines())
    hi_v = max(float(np.max(ln.get_ydata())) for ln in ax[2].get_lines())
    ax[2].set_ylim(max(-0.2, lo_v - 0.5), min(10.2, hi_v + 0.5))  # zoomed on the commands, inside 0..10 V
    for a in ax[4:]:
        a.set_xlabel("time [s]")
    ax[0].legend(fontsize=7, loc="upper right")
    ax[1].legend(fontsize=7, loc="upper right")
    ax[2].legend(fontsize=7, loc="upper right")
    title = (f"Fig. {sc.figure}: {sc.describe()} (plant 0, seed {plan.seed}; grey = metric window)")
    fig.suptitle(title, fontsize=10)
    return fig, title


def _error_summary_figure(plan: BenchmarkPlan, res: SuiteResult, rows: list[dict[str, Any]],
                          colors: dict[str, str]) -> tuple[Figure, str]:
    """Fig. 9: peak and rms error of every controller over every reference; (figure, title).

    Markers, not bars: the axis is logarithmic (errors span 1-200 N) and a bar on a log axis
    has no meaningful base.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(max(8.0, 0.75 * len(res.scenarios) * len(res.controllers) / 2 + 4), 7))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.2, top=0.93, hspace=0.08)
    axs = fig.subplots(2, 1, sharex=True)
    x = np.arange(len(res.scenarios))
    w = 0.6 / max(len(res.controllers), 1)
    by = {(r["scenario"], r["controller"]): r for r in rows}
    for k, stat in enumerate(("peak", "rms")):
        a = axs[k]
        for j, c in enumerate(res.controllers):
            rr = [by[(s.id, c)] for s in res.scenarios]
            pos = x - 0.3 + w * (j + 0.5)
            col = colors[c]
            if plan.n_plants > 1:  # +-1 std over the plants (kept > 0 on the log axis), worst plant
                lo = [r[f"{stat}_mean"] - min(r[f"{stat}_std"], 0.9 * r[f"{stat}_mean"]) for r in rr]
                hi = [r[f"{stat}_mean"] + r[f"{stat}_std"] for r in rr]
                a.vlines(pos, lo, hi, color=col, lw=1.2, alpha=0.7)
                a.plot(pos, [r[f"{stat}_worst"] for r in rr], "x", color=col, ms=5,
                       label=f"{c} (worst plant)" if k == 0 else None)
            a.plot(pos, [r[f"{stat}_mean"] for r in rr], "o", color=col, ms=6,
                   label=f"{c} (simulation)" if k == 0 else None)
            pp = [(p, r[f"paper_{stat}"]) for p, r in zip(pos, rr, strict=True) if r[f"paper_{stat}"] is not None]
            if pp:
                a.plot([p for p, _ in pp], [v for _, v in pp], "s", mfc="none", mec=col, mew=1.6, ms=8,
                       label=f"{c} (paper)" if k == 0 else None)
        a.set_ylabel(f"{stat} error [N]")
        a.set_yscale("log")
    axs[0].legend(fontsize=7, ncol=2)
    axs[1].set_xticks(x, [s.describe() for s in res.scenarios], rotation=35, ha="right", fontsize=8)
    title = ("Fig. 9: force error for the different references (filled: simulation"
             + (" mean, line: +-1 std over plants, x: worst plant" if plan.n_plants > 1 else "") + "; open squares: paper)")
    fig.suptitle(title, fontsize=10)
    return fig, title


def _tables_figure(plan: BenchmarkPlan, res: SuiteResult, rows: list[dict[str, Any]],
                   colors: dict[str, str]) -> tuple[Figure, str] | None:
    """Tables 3 and 4 as curves beside the paper's numbers; (figure, title), or None without their rows."""
    from matplotlib.figure import Figure

    have = [t for t in ("3", "4") if any(t in s.tables for s in res.scenarios)]
    if not have:
        return None
    fig = Figure(figsize=(11, 3.6 * len(have)))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.1, top=0.9, wspace=0.18, hspace=0.35)
    axs = np.atleast_2d(fig.subplots(len(have), 2))
    for i, table in enumerate(have):
        key = "amplitude_N" if table == "3" else "frequency_Hz"
        for k, stat in enumerate(("peak", "rms")):
            a = axs[i, k]
            for c in res.controllers:
                pts = sorted((r[key], r) for r in rows if r["controller"] == c and table in r["tables"])
                xs = [p for p, _ in pts]
                col = colors[c]
                a.plot(xs, [r[f"{stat}_mean"] for _, r in pts], "o-", color=col, label=f"{c} (sim)")
                if plan.n_plants > 1:
                    a.plot(xs, [r[f"{stat}_worst"] for _, r in pts], ":", color=col, label=f"{c} worst")
                pv = [(p, r[f"paper_{stat}"]) for p, r in pts if r[f"paper_{stat}"] is not None]
                if pv:
                    a.plot([p for p, _ in pv], [v for _, v in pv], "s--", color=col, mfc="none",
                           label=f"{c} (paper)")
            a.set_xlabel("amplitude [N]" if table == "3" else "frequency [Hz]")
            a.set_ylabel(f"{stat} error [N]")
            a.set_title(f"Table {table}: {stat} error", fontsize=9)
            a.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=7)
    title = "Tables 3 and 4: simulation (filled) vs the paper (open squares)"
    fig.suptitle(title, fontsize=10)
    return fig, title
