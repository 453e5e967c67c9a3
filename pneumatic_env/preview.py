"""Preview (anticipative) control terms on Design 1's model: the jump rule and the ZPETC feedforward.

Framework free and jitted (numba only).  Two classical terms that use what a controller with a
preview of the reference knows, and only that (the reference ahead, the controller's nominal
model and the loop's online estimate; never the true plant):

* the **jump rule** :func:`push_toward_jump`: with a jump J of the reference ahead, push the
  force toward the new level at full stroke from ``lag + |J| / (2 R)`` before it (R the force
  rate at full stroke toward the jump, ``lag`` the valve's, :func:`valve_lag`), so that the
  error is split around the jump (about |J| / 2 either side, the floor of any controller)
  instead of |J| after it.  The same rule is the anticipation teacher of
  :mod:`agents.distill` (there on the true plant's R) and ``design1_preview``'s push (on the
  corrected model's R, :func:`pneumatic_env.laws.full_stroke_rates`);
* the **ZPETC feedforward** :func:`zpetc_taps` (zero-phase-error tracking, Tomizuka 1987) of
  ``design1_preview_ff``: Design 1's virtual input v is a force rate; through the valve's
  dynamics the force rate lags v.  The taps invert the model valve's discrete transfer at the
  control period, with its sampling zero (near -1) replaced by its zero-phase counterpart, so
  the force rate follows the reference's rate with no phase error: v's feedforward term
  dF_d/dt(t) becomes ``sum_j w_j dF_d/dt(t + (j0 + j) T)`` over a few samples around t
  (docs/controllers.md, "Preview controllers", gives the derivation).

:func:`next_jump_cached` finds the next jump incrementally (one new reference sample per
control period instead of a scan of the whole horizon).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import kernel as K
from .references import JUMP_DT, JUMP_MIN, ref_eval

__all__ = ["valve_lag", "push_toward_jump", "zpetc_taps", "next_jump_cached", "N_FF_MAX"]

#: the most ZPETC taps a controller vector holds (a second-order valve needs 4)
N_FF_MAX = 6


@njit(cache=True)
def valve_lag(p: np.ndarray) -> float:
    """The valve's lag [s] of plant array ``p``: 2 zeta / omega (second order), 1 / omega (first)."""
    wn = 2.0 * math.pi * p[K.P_VF]
    return 2.0 * p[K.P_VZ] / wn if int(p[K.P_VORD]) == 2 else 1.0 / wn


@njit(cache=True)
def push_toward_jump(jump: float, tj: float, dfd: float, full_rate: float, lag: float, err: float,
                     period: float) -> float:
    """The anticipation rule for one row, from its inputs (module docstring).

    ``jump`` [N] at time to go ``tj`` [s], the reference's rate ``dfd`` [N/s], the force rate
    at full stroke toward the jump ``full_rate`` [N/s] (> 0), the valve's ``lag`` [s], the
    measured force error F - F_d ``err`` [N], the period ``period`` [s] over which the action
    is held; returns a in [-1, 1]: d = sgn J in the period that starts the push and after it,
    d times the fraction of the period past the start in the period before, 0 without a
    usable rate or once the force is already |J| / 2 beyond the reference toward the jump
    (held there instead of overshooting).
    """
    d = 1.0 if jump > 0.0 else -1.0
    rate = full_rate - d * dfd
    # already half-way (the force moved early, e.g. a student's push): hold, do not overshoot
    if rate <= 0.0 or d * err >= 0.5 * abs(jump):
        return 0.0
    frac = (lag + abs(jump) / (2.0 * rate) - tj + period) / period
    return d * min(1.0, max(0.0, frac))


@njit(cache=True, error_model="numpy")
def next_jump_cached(r: np.ndarray, t: float, horizon: float, jmin: float, st: np.ndarray
                     ) -> tuple[float, float]:
    """The first jump of reference ``r`` in (t, t + horizon]: (J [N], time to go [s]); (0, horizon) if none.

    :func:`pneumatic_env.references.next_jump`'s rule (a change of more than ``jmin`` [N], at
    least ``JUMP_MIN``, between two samples ``JUMP_DT`` apart, at their midpoint), on the
    absolute sample grid t_0 + k JUMP_DT from the first call, scanned incrementally: ``st`` (5
    slots, zero before the first call) keeps [initialised, t_0, k of the last sample scanned,
    F_d there, pending jump J (0: none)]; the pending jump's time is its midpoint.
    """
    jmin = max(jmin, JUMP_MIN)
    if st[0] == 0.0:
        st[0] = 1.0
        st[1] = t
        st[2] = 0.0
        st[3], _ = ref_eval(r, t)
        st[4] = 0.0
    t0 = st[1]
    if st[4] != 0.0 and t0 + (st[2] - 0.5) * JUMP_DT <= t:
        st[4] = 0.0  # the pending jump has passed: scan on from it
    while st[4] == 0.0 and t0 + (st[2] + 1.0) * JUMP_DT <= t + horizon + 1e-12:
        k = st[2] + 1.0
        f, _ = ref_eval(r, t0 + k * JUMP_DT)
        if abs(f - st[3]) > jmin:
            st[4] = f - st[3]
        st[2] = k
        st[3] = f
    if st[4] != 0.0:
        return st[4], t0 + (st[2] - 0.5) * JUMP_DT - t
    return 0.0, horizon


def zpetc_taps(order: int, frequency: float, damping: float, period: float) -> tuple[int, np.ndarray]:
    """ZPETC feedforward taps of the valve ``order`` (0, 1, 2) at ``frequency`` [Hz], ``damping`` [-].

    Returns ``(j0, w)``: the feedforward force rate at sample k is
    ``sum_j w[j] y_d(k + j0 + j)`` with y_d the reference's rate; ``sum(w) == 1`` (unit DC
    gain).  The valve's transfer from the spool command to the spool, with a zero-order hold at
    ``period`` [s] (the control period), is z^-1 B(z^-1) / A(z^-1); every zero of B is taken
    as uncancellable (for a second-order valve the single sampling zero lies near -1, whose
    inverse rings at the Nyquist frequency), so Tomizuka's feedforward is

        u(k) = A(z^-1) B(z) / B(1)^2  y_d(k + 1)

    (B(z): B with z^-1 replaced by z, a forward shift): zero phase at every frequency and a
    gain error of order (omega T)^2.  A valve without dynamics (order 0) gives ``(0, [1.0])``.
    """
    import scipy.signal as sg

    if order == 0:
        return 0, np.array([1.0])
    if not (math.isfinite(frequency) and frequency > 0 and math.isfinite(period) and period > 0):
        raise ValueError(f"zpetc_taps: frequency {frequency} Hz and period {period} s must be > 0")
    wn = 2.0 * math.pi * frequency
    sys = ([wn], [1.0, wn]) if order == 1 else ([wn * wn], [1.0, 2.0 * damping * wn, wn * wn])
    num, den, _ = sg.cont2discrete(sys, period, method="zoh")
    b = np.trim_zeros(np.asarray(num, dtype=float).ravel(), "f")  # B(z^-1) after the delay z^-1
    a = np.asarray(den, dtype=float).ravel()
    if len(a) - len(b) != 1:
        raise ValueError(f"zpetc_taps: valve of order {order}: expected a one-step delay, got num {b}, den {a}")
    bsum = float(b.sum())
    # A(q^-1) (coefficients of q^0, q^-1, ...) times B(q) (coefficients of q^0, q^1, ...):
    # the product's coefficient of q^m, m from -(len(a) - 1) to len(b) - 1, applied to y_d(k + 1)
    m_lo = -(len(a) - 1)
    w = np.zeros(len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            w[(j - i) - m_lo] += ai * bj
    w /= bsum * bsum
    if len(w) > N_FF_MAX:
        raise ValueError(f"zpetc_taps: {len(w)} taps, more than N_FF_MAX = {N_FF_MAX}")
    return m_lo + 1, w
