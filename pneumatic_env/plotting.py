"""Matplotlib pictures of tracking runs (Agg backend, no screen needed)."""

from __future__ import annotations

import numpy as np

__all__ = ["trace_figure_rgb", "VOLTS_PER_METRE"]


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
