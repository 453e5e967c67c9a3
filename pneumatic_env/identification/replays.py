"""Batched replays of logged commands through the plant kernel, for the fit (numba, parallel).

Both functions take a *batch* of packed parameter rows (``PlantParams.to_array()`` layout, one
row per candidate plant: the fit's point and its finite-difference perturbations) and run them
in one jitted call, rows in parallel (``prange``):

* :func:`pressure_replay`: the chamber pressures and the valve spool under the logged command,
  with the piston's *measured* motion imposed (paper eqs. 1-7 through the kernel's own
  :func:`~pneumatic_env.kernel.volumes`, :func:`~pneumatic_env.kernel.valve_terms`,
  :func:`~pneumatic_env.kernel.valve_rates` and :func:`~pneumatic_env.kernel.alpha_beta`):
  what the valve and thermodynamics stage fits, free of the friction still unknown then;
* :func:`window_replay`: the whole plant (:func:`~pneumatic_env.kernel.rk4_period`, the
  kernel the simulation runs) open loop over short windows, each started from the measured
  state: what the friction stage fits and what validation compares.

``offset`` is the valve's null offset [m]: the spool sits at ``command + offset``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .. import kernel as K

__all__ = ["pressure_replay", "window_replay"]


@njit(cache=True, error_model="numpy")
def _prhs(pl: float, pr: float, sp: float, spr: float, x: float, v: float, uc: float,
          p: np.ndarray) -> tuple[float, float, float, float]:
    """d(P_l, P_r, spool, spool rate)/dt with the piston at ``x`` [m] moving at ``v`` [m/s]."""
    umax = p[K.P_UMAX]
    dsp = 0.0
    dspr = 0.0
    if int(p[K.P_VORD]) == 0:
        spool = uc
    else:
        spool = sp
        dsp, dspr = K.valve_rates(uc, sp, spr, p)
    if spool > umax:
        spool = umax
    elif spool < -umax:
        spool = -umax
    alpha, beta = K.alpha_beta(0.0, p)
    vl, vr = K.volumes(x, p)
    tl, tr = K.valve_terms(pl, pr, spool, beta, p)
    dpl = -alpha * pl * p[K.P_SL] * v / vl + tl / vl
    dpr = alpha * pr * p[K.P_SR] * v / vr + tr / vr
    return dpl, dpr, dsp, dspr


@njit(cache=True, parallel=True, error_model="numpy")
def pressure_replay(params: np.ndarray, offset: np.ndarray, u: np.ndarray, xs: np.ndarray,
                    starts: np.ndarray, pl0: np.ndarray, pr0: np.ndarray, out: np.ndarray) -> None:
    """Replay the pressures of every segment for every parameter row (module docstring).

    ``params`` (n_rows, N_PARAMS); ``offset`` (n_rows,) [m]; ``u`` (N,) spool commands [m] and
    ``xs`` (N,) piston positions [m] (smoothed measurement) of all segments end to end;
    ``starts`` (n_seg + 1,) row index where each segment starts (and the end); ``pl0``, ``pr0``
    (n_seg,) initial pressures [Pa]; ``out`` (n_rows, N, 2): the replayed P_l, P_r at every row.
    Row k's command is held from sample k to k + 1 (the replay format's rule).
    """
    n_rows = params.shape[0]
    n_seg = starts.shape[0] - 1
    for j in prange(n_rows):
        p = params[j]
        off = offset[j]
        umax = p[K.P_UMAX]
        dt = p[K.P_DT]
        n_sub = int(p[K.P_NSUB])
        h = dt / n_sub
        order = int(p[K.P_VORD])
        for g in range(n_seg):
            k0 = starts[g]
            k1 = starts[g + 1]
            pl = pl0[g]
            pr = pr0[g]
            sp = min(max(u[k0] + off, -umax), umax)
            spr = 0.0
            for k in range(k0, k1):
                out[j, k, 0] = pl
                out[j, k, 1] = pr
                if k + 1 >= k1:
                    break
                uc = min(max(u[k] + off, -umax), umax)
                xa = xs[k]
                v = (xs[k + 1] - xa) / dt
                for i in range(n_sub):
                    x = xa + v * h * i
                    xm = x + 0.5 * h * v
                    xe = x + h * v
                    a = _prhs(pl, pr, sp, spr, x, v, uc, p)
                    b = _prhs(pl + 0.5 * h * a[0], pr + 0.5 * h * a[1], sp + 0.5 * h * a[2],
                              spr + 0.5 * h * a[3], xm, v, uc, p)
                    c = _prhs(pl + 0.5 * h * b[0], pr + 0.5 * h * b[1], sp + 0.5 * h * b[2],
                              spr + 0.5 * h * b[3], xm, v, uc, p)
                    d = _prhs(pl + h * c[0], pr + h * c[1], sp + h * c[2], spr + h * c[3], xe, v, uc, p)
                    pl += h / 6.0 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0])
                    pr += h / 6.0 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1])
                    sp += h / 6.0 * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2])
                    spr += h / 6.0 * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3])
                    sp, spr = K.spool_stop(sp, spr, uc, umax, order)
                    if pl < 0.0:
                        pl = 0.0
                    if pr < 0.0:
                        pr = 0.0


@njit(cache=True, parallel=True, error_model="numpy")
def window_replay(params: np.ndarray, offset: np.ndarray, u: np.ndarray, windows: np.ndarray,
                  x0: np.ndarray, v0: np.ndarray, pl0: np.ndarray, pr0: np.ndarray, out: np.ndarray) -> None:
    """The full plant open loop over each window, from the measured state, every parameter row.

    ``windows`` (n_win, 2): [first row, end row) of each window in ``u``; ``x0``, ``v0``,
    ``pl0``, ``pr0`` (n_win,): the state at each window's first row (smoothed measurement);
    ``out`` (n_rows, N, 3): replayed P_l, P_r [Pa] and x [m] at the windows' rows.  The LuGre
    state starts in equilibrium: sliding (|v| > 2 mm/s) at its steady-state deflection, at rest
    holding the net pneumatic force (up to the breakaway level).  The spool starts at the previous
    row's command, at rest.
    """
    n_rows = params.shape[0]
    n_win = windows.shape[0]
    for j in prange(n_rows):
        p = params[j]
        off = offset[j]
        umax = p[K.P_UMAX]
        s = np.zeros(K.N_STATE)
        for w in range(n_win):
            k0 = windows[w, 0]
            k1 = windows[w, 1]
            for i in range(K.N_STATE):
                s[i] = 0.0
            s[K.S_X] = x0[w]
            s[K.S_V] = v0[w]
            s[K.S_PL] = pl0[w]
            s[K.S_PR] = pr0[w]
            fc = p[K.P_FC]
            vs = p[K.P_VS]
            v = v0[w]
            phi = fc + (p[K.P_FS] - fc) * math.exp(-(v / vs) * (v / vs))
            if abs(v) > 2e-3:
                s[K.S_Z] = math.copysign(phi, v) / p[K.P_S0]
            else:
                f = p[K.P_SL] * pl0[w] - p[K.P_SR] * pr0[w]
                s[K.S_Z] = min(max(f, -phi), phi) / p[K.P_S0]
            kp = k0 - 1 if k0 > 0 else k0
            s[K.S_SP] = min(max(u[kp] + off, -umax), umax)
            for k in range(k0, k1):
                out[j, k, 0] = s[K.S_PL]
                out[j, k, 1] = s[K.S_PR]
                out[j, k, 2] = s[K.S_X]
                if k + 1 < k1:
                    K.rk4_period(s, min(max(u[k] + off, -umax), umax), p)
