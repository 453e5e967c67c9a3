"""Preparing the logs for the replays: smoothing, initial states, windows; the sensor noise."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import savgol_filter

from ..params import PlantParams
from .logs import LogSet, SegmentLog
from .replays import pressure_replay, window_replay

__all__ = ["WINDOW", "estimate_noise", "prepare", "validate"]

#: length of the stage-2 windows [s]
WINDOW = 0.2


@dataclass
class _Prepared:
    segs: list[SegmentLog]
    u: np.ndarray
    xs: np.ndarray
    vs: np.ndarray
    pl: np.ndarray
    pr: np.ndarray
    x: np.ndarray
    plsm: np.ndarray
    prsm: np.ndarray
    starts: np.ndarray
    pl0: np.ndarray
    pr0: np.ndarray
    windows: np.ndarray
    win_seg: np.ndarray


def _smooth(y: np.ndarray, n: int, order: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """Savitzky-Golay smoothing (or derivative) of ``y`` over ``n`` samples; short arrays as is."""
    if len(y) < n + 2:
        if deriv:
            return np.gradient(y, delta)
        return y.copy()
    return savgol_filter(y, n, order, deriv=deriv, delta=delta, mode="interp")


def prepare(segs: list[SegmentLog], period: float, with_windows: bool) -> _Prepared:
    """The segments end to end for the replays: commands, smoothed position and velocity,
    measured and smoothed pressures, each segment's start and initial pressures, and (with
    ``with_windows``) the stage-2 windows of every segment with motion.
    """
    u, xs, vs, pl, pr, x, plsm, prsm = ([] for _ in range(8))
    starts = [0]
    pl0, pr0 = [], []
    wins, wseg = [], []
    nw = max(5, int(round(WINDOW / period)))
    for gi, s in enumerate(segs):
        u.append(s.u)
        xsm = _smooth(s.x, 11, 2)
        xs.append(xsm)
        vs.append(_smooth(s.x, 21, 2, deriv=1, delta=period))
        pl.append(s.pl)
        pr.append(s.pr)
        x.append(s.x)
        plsm.append(_smooth(s.pl, 7, 2))
        prsm.append(_smooth(s.pr, 7, 2))
        # initial pressures: a straight line through the neutral start, at its first row, if the
        # piston rested there (sealed chambers: constant; a leaking valve: a slow drift, which a
        # mean would put mid-way), else a local quadratic fit at the first row
        m = s.neutral_rows if s.neutral_rows >= 5 else 0
        if m and float(np.ptp(xsm[:m])) < 1e-4:
            tn = np.arange(m)
            pl0.append(float(np.polyval(np.polyfit(tn, s.pl[:m], 1), 0.0)))
            pr0.append(float(np.polyval(np.polyfit(tn, s.pr[:m], 1), 0.0)))
        else:
            t = np.arange(min(15, s.n))
            pl0.append(float(np.polyval(np.polyfit(t, s.pl[:len(t)], min(2, len(t) - 1)), 0.0)))
            pr0.append(float(np.polyval(np.polyfit(t, s.pr[:len(t)], min(2, len(t) - 1)), 0.0)))
        k0 = starts[-1]
        if with_windows and s.kind != "hold":
            for a in range(0, s.n - 5, nw):
                wins.append((k0 + a, k0 + min(a + nw, s.n)))
                wseg.append(gi)
        starts.append(k0 + s.n)
    cat = np.concatenate
    return _Prepared(segs=segs, u=cat(u), xs=cat(xs), vs=cat(vs), pl=cat(pl), pr=cat(pr), x=cat(x),
                     plsm=cat(plsm), prsm=cat(prsm), starts=np.array(starts, dtype=np.int64),
                     pl0=np.array(pl0), pr0=np.array(pr0),
                     windows=np.array(wins, dtype=np.int64).reshape(-1, 2), win_seg=np.array(wseg, dtype=np.int64))


def estimate_noise(logs: LogSet, plant: PlantParams) -> dict[str, Any]:
    """Sensor noise (1 sigma) from the hold segments; ``None`` values when there are none."""
    holds = logs.by_kind("hold")
    out: dict[str, Any] = {"pressure_noise": None, "position_noise": None, "n": 0}
    if not holds:
        return out
    rp, rx = [], []
    for s in holds:
        t = np.arange(s.n)
        for y in (s.pl, s.pr):
            rp.append(y - np.polyval(np.polyfit(t, y, 1), t))
        rx.append(s.x - np.polyval(np.polyfit(t, s.x, 1), t))
    rp_a, rx_a = np.concatenate(rp), np.concatenate(rx)
    n = len(rx_a)
    sp2 = max(float(np.var(rp_a)) - plant.pressure_quantum ** 2 / 12.0, 0.0)
    sx2 = max(float(np.var(rx_a)) - plant.position_quantum ** 2 / 12.0, 0.0)
    out.update(pressure_noise=math.sqrt(sp2), position_noise=math.sqrt(sx2), n=n, n_pressure=len(rp_a))
    # 95 % interval of a standard deviation from n samples (chi-square, normal approximation)
    for key, m in (("pressure_noise", len(rp_a)), ("position_noise", n)):
        val = out[key]
        half = 1.96 / math.sqrt(2.0 * max(m - 1, 1))
        out[key + "_ci"] = (val * (1 - half), val * (1 + half))
    return out




def validate(held: list[SegmentLog], fitted: PlantParams, offset: float, period: float, sig_p: float,
              sig_x: float) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Replay the held-out segments with the fitted plant; residuals against the sensor noise."""
    prep = prepare(held, period, with_windows=True)
    N = len(prep.u)
    P = fitted.to_array()[None, :]
    off = np.array([offset])
    outp = np.empty((1, N, 2))
    pressure_replay(P, off, prep.u, prep.xs, prep.starts, prep.pl0, prep.pr0, outp)
    outw = np.full((1, N, 3), np.nan)
    win = prep.windows
    if len(win):
        window_replay(P, off, prep.u, win, prep.xs[win[:, 0]], prep.vs[win[:, 0]], prep.plsm[win[:, 0]],
                      prep.prsm[win[:, 0]], outw)
    per_seg = []
    traces = []
    for g, s in enumerate(held):
        a, b = int(prep.starts[g]), int(prep.starts[g + 1])
        ep = np.concatenate([outp[0, a:b, 0] - s.pl, outp[0, a:b, 1] - s.pr])
        ew_p = np.concatenate([outw[0, a:b, 0] - s.pl, outw[0, a:b, 1] - s.pr])
        ew_x = outw[0, a:b, 2] - s.x
        okp = np.isfinite(ew_p)
        okx = np.isfinite(ew_x)
        row = {"segment": s.name, "kind": s.kind,
               "pressure_rms_Pa": float(np.sqrt(np.mean(ep ** 2))),
               "pressure_ratio": float(np.sqrt(np.mean(ep ** 2)) / sig_p),
               "window_pressure_ratio": float(np.sqrt(np.mean(ew_p[okp] ** 2)) / sig_p) if okp.any() else math.nan,
               "window_position_rms_m": float(np.sqrt(np.mean(ew_x[okx] ** 2))) if okx.any() else math.nan,
               "window_position_ratio": float(np.sqrt(np.mean(ew_x[okx] ** 2)) / sig_x) if okx.any() else math.nan}
        per_seg.append(row)
        traces.append({"segment": s.name, "t": s.t, "pl": s.pl, "pr": s.pr, "x": s.x,
                       "pl_rep": outp[0, a:b, 0], "pr_rep": outp[0, a:b, 1],
                       "pl_win": outw[0, a:b, 0], "pr_win": outw[0, a:b, 1], "x_win": outw[0, a:b, 2],
                       "area_left": fitted.area_left, "area_right": fitted.area_right})
    allp = np.array([r["pressure_ratio"] for r in per_seg])
    summ = {"heldout_pressure_ratio": float(np.sqrt(np.mean(allp ** 2))),
            "heldout_window_position_ratio": _nanmax([r["window_position_ratio"] for r in per_seg]),
            "sensor_noise_used": {"pressure_noise": sig_p, "position_noise": sig_x}}
    return {"segments": per_seg, "summary": summ}, traces


def _nanmax(vals: list[float]) -> float:
    ok = [v for v in vals if math.isfinite(v)]
    return max(ok) if ok else math.nan


