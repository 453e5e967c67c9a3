"""The anticipation rule: push toward a jump of the reference ahead so that the error is split.

The privileged ``anticipate`` teacher of :mod:`agents.distill` (it reads the true plant's
state) and the building block of the MPC teacher's candidates (:mod:`agents.mpc`) and of the
hand-written rule on a rig's model (``scripts/anticipation.py``).  Jitted, framework free.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pneumatic_env import kernel as K
from pneumatic_env import laws as L
from pneumatic_env.preview import next_jump_cached, push_toward_jump, valve_lag
from pneumatic_env.references import JUMP_DT, JUMP_MIN, next_jump, ref_eval

__all__ = ["anticipate_row", "N_SCAN"]

#: slots per row of the incremental scan's state (:func:`pneumatic_env.preview.next_jump_cached`)
N_SCAN = 5


@njit(cache=True)
def _anticipate(S: np.ndarray, P: np.ndarray, R: np.ndarray, horizon: float, period: float,
                out: np.ndarray, jmin: float = 2.0) -> None:
    """The anticipation teacher's action per row (module docstring): push toward a jump ahead.

    The next jump J [N] of the reference within ``horizon`` [s] (the policy's preview), at
    time-to-go t_j [s], is met half-way: the force starts to move toward the new level at the
    full spool stroke when t_j <= T = lag + |J| / (2 R), so that the error at the jump is
    about |J| / 2 on either side instead of |J| after it.  R [N/s] is the true plant's force
    rate at full stroke toward the jump, relative to the reference's own rate, at the current
    state: beta h(d) u_max - d alpha g - d dF_d/dt (d = sgn J; h, g of eqs. 9-10 from the true
    pressures, position and velocity); lag [s] is the valve's (2 zeta / omega for a second-order
    valve, 1 / omega for a first-order one).  The action is d in the agent period that starts
    the push and after it, d times the fraction of the period past T in the period before
    (a v residual's effect on the force is its integral over the period), 0 without a jump ahead
    or with R <= 0.  It is also 0 once the measured force is already |J| / 2 or more beyond
    the current reference toward the jump: a push that started early (the student's, in the
    DAgger rounds) is held there instead of running on, so the student learns to stop too.
    Only jumps larger than ``jmin`` [N] count (the env's ``jump_min``, what its
    ``jump_preview`` observation shows).
    """
    for i in range(S.shape[0]):
        out[i] = anticipate_row(S[i], P[i], R[i], horizon, period, jmin)


@njit(cache=True)
def anticipate_row(s: np.ndarray, p: np.ndarray, r: np.ndarray, horizon: float, period: float,
                   jmin: float = 2.0) -> float:
    """:func:`_anticipate`'s action for one row (state ``s``, plant ``p``, reference ``r``)."""
    jump, tj, dfd = next_jump(r, s[K.S_T], horizon, jmin)
    return _push(s, p, jump, tj, dfd, period)


@njit(cache=True)
def _push(s: np.ndarray, p: np.ndarray, jump: float, tj: float, dfd: float, period: float) -> float:
    """The rule's action for one row given its next jump (``jump`` [N], 0: none; ``tj`` [s]; ``dfd`` [N/s])."""
    if jump == 0.0:
        return 0.0
    d = 1.0 if jump > 0.0 else -1.0
    h = K.force_h(s[K.S_PL], s[K.S_PR], s[K.S_X], d, p)
    g = K.force_g(s[K.S_PL], s[K.S_PR], s[K.S_X], s[K.S_V], p)
    return push_toward_jump(jump, tj, dfd, s[K.S_BETA_T] * h * p[K.P_UMAX] - d * s[K.S_ALPHA_T] * g,
                            valve_lag(p), s[L.X_ERR], period)


@njit(cache=True)
def _anticipate_scanned(S: np.ndarray, P: np.ndarray, R: np.ndarray, horizon: float, period: float,
                        out: np.ndarray, jmin: float, scan: np.ndarray) -> None:
    """:func:`_anticipate`, the same numbers, with the reference's horizon mostly not rescanned.

    :func:`_anticipate` evaluates the whole horizon of the reference at every call
    (``horizon / JUMP_DT`` samples per row: 400 for 40 ms).  Here each row keeps an incremental
    scan (:func:`pneumatic_env.preview.next_jump_cached`, state ``scan[i]``, :data:`N_SCAN`
    zeros at an episode start: reset a row's whenever its plant or reference is reset; one call
    per agent step at non-decreasing times) over the horizon and two samples either side.  It samples the
    grid t_0 + k JUMP_DT of its first call, so it only says *where* a jump may be: without
    one the action is 0; with one, :func:`pneumatic_env.references.next_jump`'s own scan (on
    the grid t + j JUMP_DT) is run from three samples before it, so jump, time to go and
    action are those of :func:`_anticipate` (a jump the coarse scan found on its grid but
    that lies just beyond the horizon on the exact one gives 0, as there).  A ``jmin`` below
    the scan's floor ``JUMP_MIN`` falls back to the full scan.
    """
    n = int(horizon / JUMP_DT + 0.5)
    for i in range(S.shape[0]):
        s, r = S[i], R[i]
        t = s[K.S_T]
        if jmin < JUMP_MIN:
            jump, tj, dfd = next_jump(r, t, horizon, jmin)
            out[i] = _push(s, P[i], jump, tj, dfd, period)
            continue
        # the coarse scan's window (t - 2 dt, t + horizon + 2 dt] holds the exact one (t, t + horizon]
        jc, tjc = next_jump_cached(r, t - 2.0 * JUMP_DT, horizon + 4.0 * JUMP_DT, jmin, scan[i])
        if jc == 0.0:
            out[i] = 0.0
            continue
        j0 = max(1, int(tjc / JUMP_DT) - 4)  # tjc counts from t - 2 dt: three samples before its jump
        prev, _ = ref_eval(r, t + (j0 - 1) * JUMP_DT)
        jump, tj = 0.0, horizon
        for j in range(j0, n + 1):
            f, _ = ref_eval(r, t + j * JUMP_DT)
            if abs(f - prev) > jmin:
                jump, tj = f - prev, (j - 0.5) * JUMP_DT
                break
            prev = f
        if jump == 0.0:
            out[i] = 0.0
            continue
        _, dfd = ref_eval(r, t)
        out[i] = _push(s, P[i], jump, tj, dfd, period)
