"""The D-region picture: strip and sector shaded, each gain's pole loci over a gain interval.

matplotlib is imported inside :func:`plot_dregion`: it is heavy, and the synthesis is used
without plots (``baselines.lmi`` is imported by the tests and the synthesis command).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from baselines.lmi.region import DRegion, _check_range, _grid, closed_loop_poles
from baselines.lmi.synthesis import LmiResult
from pneumatic_env.outdir import save_figure

__all__ = ["plot_dregion"]


def plot_dregion(
    results_or_gains: Mapping[str, LmiResult | ArrayLike],
    region: DRegion,
    beta_tilde_range: Sequence[float],
    path: str | os.PathLike[str],
    grid: int = 400,
    title: str | None = None,
) -> str:
    """PNG of the D-region (strip and sector shaded) with each gain's pole loci over the range.

    ``results_or_gains`` maps a label to an :class:`LmiResult` or a gain ``K`` (units of the
    design); the loci are the poles of ``A - b B K`` for ``grid`` log-spaced values of ``b`` over
    ``beta_tilde_range`` (x marks ``b_min``, o marks ``b_max``).  Axes in rad/s.  Uses the Agg
    canvas directly (no global backend switch).  Returns the path written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # heavy: only when a plot is drawn
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    lo, hi = _check_range(beta_tilde_range)
    _grid(lo, hi, grid)  # validates grid
    bs = np.geomspace(lo, hi, int(grid))  # log spacing: Design 2 ranges span decades
    loci = {
        name: closed_loop_poles(r.K if isinstance(r, LmiResult) else r, bs)
        for name, r in results_or_gains.items()
    }
    all_poles = np.concatenate([p.reshape(-1) for p in loci.values()]) if loci else np.zeros(0)
    re_min = min(region.lambda_min, float(np.min(all_poles.real)) if all_poles.size else 0.0)
    re_max = max(0.0, float(np.max(all_poles.real)) if all_poles.size else 0.0)
    x0 = 1.08 * re_min
    x1 = re_max + 0.05 * (re_max - x0) + 1.0
    im_max = float(np.max(np.abs(all_poles.imag))) if all_poles.size else 0.0
    y1 = max(1.3 * im_max, 0.25 * (x1 - x0), 1.0)

    fig = Figure(figsize=(12.0, 5.0), dpi=110)
    FigureCanvasAgg(fig)
    tan = math.tan(region.theta)
    # Right panel: zoom on the slow end, where the sector and lambda_max bind.
    zx0 = 6.0 * region.lambda_max - 3.0
    zx1 = 0.5
    views = [(x0, x1, y1, "full view"), (zx0, zx1, 0.5 * (zx1 - zx0), "zoom near lambda_max")]
    colours = ["tab:red", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive"]
    for j, (vx0, vx1, vy, sub) in enumerate(views):
        ax = fig.add_subplot(1, 2, j + 1)
        ax.axvspan(region.lambda_min, region.lambda_max, color="tab:blue", alpha=0.12,
                   label="strip")
        far = -x0 * 2.0
        ax.add_patch(
            Polygon([(0.0, 0.0), (-far, far * tan), (-far, -far * tan)], closed=True,
                    color="tab:green", alpha=0.12,
                    label=f"sector (zeta >= {region.min_damping:.2f})")
        )
        ax.add_patch(
            Polygon(
                [
                    (region.lambda_max, -region.lambda_max * tan),
                    (region.lambda_min, -region.lambda_min * tan),
                    (region.lambda_min, region.lambda_min * tan),
                    (region.lambda_max, region.lambda_max * tan),
                ],
                closed=True, fill=False, edgecolor="k", linewidth=1.0, label="D-region",
            )
        )
        for i, (name, poles) in enumerate(loci.items()):
            c = colours[i % len(colours)]
            margin = float(np.min(region.distance(poles)))
            ax.plot(poles.real.ravel(), poles.imag.ravel(), ".", ms=2.0, color=c,
                    label=f"{name} (margin {margin:.3g} rad/s)")
            ax.plot(poles[0].real, poles[0].imag, "x", ms=8, color=c)
            ax.plot(poles[-1].real, poles[-1].imag, "o", ms=6, mfc="none", color=c)
        ax.axhline(0.0, color="0.5", linewidth=0.5)
        ax.axvline(0.0, color="0.5", linewidth=0.5)
        ax.set_xlim(vx0, vx1)
        ax.set_ylim(-vy, vy)
        ax.set_xlabel("Re s (rad/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.set_title(sub, fontsize=9)
        if j == 0:
            ax.legend(loc="upper left", fontsize=7)
    fig.suptitle(title or "closed-loop poles", fontsize=10)
    fig.text(0.5, 0.005, f"b in [{lo:.4g}, {hi:.4g}]; x: poles at b_min, o: poles at b_max",
             ha="center", fontsize=8)
    fig.tight_layout(rect=(0.0, 0.03, 1.0, 0.97))
    out = os.fspath(path)
    save_figure(fig, out)  # atomic (pneumatic_env.outdir)
    return out
