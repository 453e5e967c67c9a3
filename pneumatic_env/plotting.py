"""Matplotlib pictures of tracking runs (Agg backend, no screen needed)."""

from __future__ import annotations

import numpy as np

__all__ = ["trace_figure_rgb", "TraceRenderer", "VOLTS_PER_METRE"]


def VOLTS_PER_METRE(u_max: float) -> float:  # noqa: N802 - a unit conversion factor
    """Valve command scale: 5 V per u_max (0 V <-> -u_max, 5 V centred, 10 V <-> +u_max)."""
    return 5.0 / u_max


def trace_figure_rgb(trace: np.ndarray, u_max: float, width_px: int = 640, height_px: int = 480) -> np.ndarray:
    """Render ``trace`` rows (t, F, F_d, u, P_l, P_r) in SI units to an (H, W, 3) uint8 image."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_px / 100, height_px / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    if len(trace):
        t = trace[:, 0]
        ax1.plot(t, trace[:, 2], "k--", lw=1, label="F_d")
        ax1.plot(t, trace[:, 1], "C0", lw=1, label="F")
        ax1.legend(loc="upper right", fontsize=7)
        ax2.plot(t, 5.0 + trace[:, 3] * VOLTS_PER_METRE(u_max), "C1", lw=1)
        ax3.plot(t, trace[:, 4] / 1e3, "C2", lw=1, label="P_l")
        ax3.plot(t, trace[:, 5] / 1e3, "C3", lw=1, label="P_r")
        ax3.legend(loc="upper right", fontsize=7)
    ax1.set_ylabel("force [N]")
    ax2.set_ylabel("valve [V]")
    ax2.set_ylim(0, 10)
    ax3.set_ylabel("pressure [kPa]")
    ax3.set_xlabel("time [s]")
    fig.tight_layout()
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
    return img


class TraceRenderer:
    """A reusable picture of the recent trace for ``env.render()``: one figure, blitted.

    :func:`trace_figure_rgb` builds and lays out a new figure for every frame (0.1-0.5 s).
    This keeps one figure whose axes stay fixed while the data fit: time runs on a fixed axis
    "time before now" [s] (the current time in the corner), the force and pressure ranges
    widen or narrow in round steps only when needed.  Between such changes a frame restores
    the cached background and draws only the lines (``scripts/bench_render.py`` measures
    it).  Panels: force vs reference [N], valve command [V], chamber pressures [kPa].
    """

    def __init__(self, width_px: int = 640, height_px: int = 480) -> None:
        import matplotlib

        matplotlib.use("Agg", force=False)
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.width_px = int(width_px)
        fig = Figure(figsize=(width_px / 100, height_px / 100), dpi=100)
        fig.subplots_adjust(left=0.12, right=0.97, bottom=0.1, top=0.95, hspace=0.12)
        self.fig = fig
        self.canvas = FigureCanvasAgg(fig)
        self.axes = fig.subplots(3, 1, sharex=True)
        ax1, ax2, ax3 = self.axes
        kw = {"animated": True, "lw": 1}
        (self.l_ref,) = ax1.plot([], [], "k--", label="F_d", **kw)
        (self.l_f,) = ax1.plot([], [], "C0", label="F", **kw)
        ax1.legend(loc="upper left", fontsize=7)
        (self.l_u,) = ax2.plot([], [], "C1", **kw)
        (self.l_pl,) = ax3.plot([], [], "C2", label="P_l", **kw)
        (self.l_pr,) = ax3.plot([], [], "C3", label="P_r", **kw)
        ax3.legend(loc="upper left", fontsize=7)
        self.t_text = ax1.text(0.99, 0.96, "", transform=ax1.transAxes, ha="right", va="top", fontsize=8,
                               animated=True)
        ax1.set_ylabel("force [N]")
        ax2.set_ylabel("valve [V]")
        ax2.set_ylim(0, 10)
        ax3.set_ylabel("pressure [kPa]")
        ax3.set_xlabel("time before now [s]")
        for a in self.axes:
            a.grid(alpha=0.3)
        self._lines = (self.l_ref, self.l_f, self.l_u, self.l_pl, self.l_pr, self.t_text)
        self._limits: tuple[float, ...] | None = None
        self._background = None

    @staticmethod
    def _range(lo: float, hi: float, step: float, cur: tuple[float, float] | None) -> tuple[float, float]:
        """Keep ``cur`` while [lo, hi] fits and fills a quarter of it; else a rounded new one."""
        if cur is not None and cur[0] <= lo and hi <= cur[1] and (hi - lo) >= 0.25 * (cur[1] - cur[0]):
            return cur
        pad = 0.1 * (hi - lo) + 0.5 * step
        return (float(np.floor((lo - pad) / step) * step), float(np.ceil((hi + pad) / step) * step))

    def render(self, trace: np.ndarray, u_max: float) -> np.ndarray:
        """``trace`` rows (t, F, F_d, u, P_l, P_r) in SI units -> an (H, W, 3) uint8 image."""
        trace = np.asarray(trace, dtype=np.float64).reshape(-1, 6)
        step = max(1, len(trace) // self.width_px)
        tr = trace[::step]
        now = float(trace[-1, 0]) if len(trace) else 0.0
        t = tr[:, 0] - now
        self.l_ref.set_data(t, tr[:, 2])
        self.l_f.set_data(t, tr[:, 1])
        self.l_u.set_data(t, 5.0 + tr[:, 3] * VOLTS_PER_METRE(u_max))
        self.l_pl.set_data(t, tr[:, 4] / 1e3)
        self.l_pr.set_data(t, tr[:, 5] / 1e3)
        self.t_text.set_text(f"t = {now:.3f} s")
        old = self._limits
        if len(tr):
            span = float(np.ceil(max(-t[0], 1e-3) / 0.05) * 0.05)  # round 50 ms steps
            f = self._range(float(tr[:, 1:3].min()), float(tr[:, 1:3].max()), 10.0, old[1:3] if old else None)
            p = self._range(float(tr[:, 4:6].min()) / 1e3, float(tr[:, 4:6].max()) / 1e3, 25.0,
                            old[3:5] if old else None)
            limits = (span, *f, *p)
        else:
            limits = old or (1.0, -100.0, 100.0, 0.0, 700.0)
        if limits != old or self._background is None:  # the axes change: a full draw
            self.axes[0].set_xlim(-limits[0], 0.0)
            self.axes[0].set_ylim(limits[1], limits[2])
            self.axes[2].set_ylim(limits[3], limits[4])
            self._limits = limits
            self.canvas.draw()
            self._background = self.canvas.copy_from_bbox(self.fig.bbox)
        else:
            self.canvas.restore_region(self._background)
        renderer = self.canvas.get_renderer()
        for artist in self._lines:
            artist.axes.draw_artist(artist) if artist.axes is not None else artist.draw(renderer)
        return np.asarray(self.canvas.buffer_rgba())[:, :, :3].copy()
