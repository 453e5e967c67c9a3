"""Force references F_d(t) [N] with exact derivatives dF_d/dt [N/s].

A reference is a float64 vector ``r`` (layout ``R_*``), evaluated by the jitted
:func:`ref_eval` inside the simulation loop.  :class:`Reference` builds the vector;
:func:`random_reference` draws a randomized one from a ``numpy.random.Generator``.

Shapes (``t`` in s, phase offset ``phi`` in rad, all start at F_d(0) = offset rising):

* ``sine``:     offset + A sin(2 pi f t + phi)
* ``triangle``: offset + A tri(f t), slope +-4 A f
* ``tooth``:    (sawtooth) offset + A (2 frac(f t + 1/2) - 1), slope 2 A f, drop once a period
* ``step``:     offset + A for t >= t_step, else offset
* ``chirp``:    offset + A sin(2 pi (f t + (f1 - f) t^2 / (2 T))), linear sweep f -> f1 over
  T seconds, then held at f1
* ``random``:   offset + sum_k a_k sin(2 pi f_k t + phi_k), a smooth band-limited signal with
  sum |a_k| = A (so |F_d - offset| <= A)
* ``square``:   offset + A sgn(sin(2 pi f t + phi)) (+A at the zero crossings), dF_d/dt = 0: a
  jump of 2 A up and one down every period (the training draws' jumps in both directions)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .exceptions import ConfigError

__all__ = ["Reference", "REF_KINDS", "ref_eval", "N_REF", "random_reference", "next_jump", "JUMP_MIN", "JUMP_DT"]

REF_KINDS: dict[str, int] = {"sine": 0, "triangle": 1, "tooth": 2, "step": 3, "chirp": 4, "random": 5,
                             "square": 6}
R_KIND = 0
R_AMP = 1
R_FREQ = 2
R_OFFSET = 3
R_PHASE = 4
R_F1 = 5
R_T = 6
R_TSTEP = 7
R_NCOMP = 8
N_COMP_MAX = 16
R_A = 9
R_F = R_A + N_COMP_MAX
R_PH = R_F + N_COMP_MAX
N_REF = R_PH + N_COMP_MAX
_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def ref_eval(r: np.ndarray, t: float) -> tuple[float, float]:
    """(F_d(t) [N], dF_d/dt [N/s]) of reference vector ``r``."""
    kind = int(r[R_KIND])
    a = r[R_AMP]
    f = r[R_FREQ]
    off = r[R_OFFSET]
    if kind == 0:
        w = _TWO_PI * f
        arg = w * t + r[R_PHASE]
        return off + a * math.sin(arg), a * w * math.cos(arg)
    if kind == 1:
        ph = f * t + r[R_PHASE] / _TWO_PI + 0.25
        fr = ph - math.floor(ph)
        if fr < 0.5:
            return off + a * (1.0 - 4.0 * (0.5 - fr)), 4.0 * a * f
        return off + a * (1.0 - 4.0 * (fr - 0.5)), -4.0 * a * f
    if kind == 2:
        ph = f * t + r[R_PHASE] / _TWO_PI + 0.5
        fr = ph - math.floor(ph)
        return off + a * (2.0 * fr - 1.0), 2.0 * a * f
    if kind == 3:
        if t >= r[R_TSTEP]:
            return off + a, 0.0
        return off, 0.0
    if kind == 4:
        f1 = r[R_F1]
        tt = r[R_T]
        if t <= tt:
            arg = _TWO_PI * (f * t + 0.5 * (f1 - f) * t * t / tt)
            finst = f + (f1 - f) * t / tt
        else:
            arg = _TWO_PI * (f * tt + 0.5 * (f1 - f) * tt + f1 * (t - tt))
            finst = f1
        return off + a * math.sin(arg), a * _TWO_PI * finst * math.cos(arg)
    if kind == 6:
        if math.sin(_TWO_PI * f * t + r[R_PHASE]) >= 0.0:
            return off + a, 0.0
        return off - a, 0.0
    # random: sum of sines
    val = off
    der = 0.0
    for k in range(int(r[R_NCOMP])):
        w = _TWO_PI * r[R_F + k]
        arg = w * t + r[R_PH + k]
        val += r[R_A + k] * math.sin(arg)
        der += r[R_A + k] * w * math.cos(arg)
    return val, der


#: a change of the reference of more than JUMP_MIN [N] within one JUMP_DT [s] sample is a jump
#: (20 kN/s: the fastest smooth reference of the presets, a 150 N sine at 5 Hz, moves at most
#: 4.7 kN/s, i.e. 0.47 N per sample)
JUMP_MIN = 2.0
JUMP_DT = 1e-4


@njit(cache=True, error_model="numpy")
def next_jump(r: np.ndarray, t: float, horizon: float, jmin: float = JUMP_MIN) -> tuple[float, float, float]:
    """The first jump of reference ``r`` in (t, t + horizon]: (J [N], time to go [s], dF_d/dt at t [N/s]).

    A jump is a change of more than ``jmin`` [N] (at least :data:`JUMP_MIN`) within one
    :data:`JUMP_DT` sample; it lies between two samples and its time to go is their midpoint.
    Without a jump ahead: (0, ``horizon``, dF_d/dt at t).
    """
    prev, dfd = ref_eval(r, t)
    n = int(horizon / JUMP_DT + 0.5)
    for j in range(1, n + 1):
        f, _ = ref_eval(r, t + j * JUMP_DT)
        if abs(f - prev) > jmin:
            return f - prev, (j - 0.5) * JUMP_DT, dfd
        prev = f
    return 0.0, horizon, dfd


@dataclass(frozen=True)
class Reference:
    """A force reference: ``kind`` in :data:`REF_KINDS`, amplitude [N], frequency [Hz].

    ``offset`` [N]; ``phase`` [rad]; ``f1`` [Hz] and ``duration`` [s] for the chirp;
    ``t_step`` [s] for the step; for ``random``, the component amplitudes [N], frequencies
    [Hz] and phases [rad] (use :func:`random_reference` to draw them).
    """

    kind: str = "sine"
    amplitude: float = 90.0
    frequency: float = 1.0
    offset: float = 0.0
    phase: float = 0.0
    f1: float = 3.0
    duration: float = 3.0
    t_step: float = 0.1
    components: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in REF_KINDS:
            raise ConfigError(f"reference kind {self.kind!r}: must be one of {sorted(REF_KINDS)}")
        for name in ("amplitude", "frequency", "offset", "phase", "f1", "duration", "t_step"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
                raise ConfigError(f"reference {name}={v!r}: must be a finite number")
        if self.frequency < 0 or self.f1 < 0:
            raise ConfigError("reference frequencies must be >= 0 Hz")
        if self.duration <= 0:
            raise ConfigError("reference chirp duration must be > 0 s")
        if len(self.components) > N_COMP_MAX:
            raise ConfigError(f"random reference: at most {N_COMP_MAX} components")

    def to_array(self) -> np.ndarray:
        """Pack for :func:`ref_eval`."""
        r = np.zeros(N_REF)
        r[R_KIND] = REF_KINDS[self.kind]
        r[R_AMP] = self.amplitude
        r[R_FREQ] = self.frequency
        r[R_OFFSET] = self.offset
        r[R_PHASE] = self.phase
        r[R_F1] = self.f1
        r[R_T] = self.duration
        r[R_TSTEP] = self.t_step
        r[R_NCOMP] = len(self.components)
        for k, (a, f, ph) in enumerate(self.components):
            r[R_A + k], r[R_F + k], r[R_PH + k] = a, f, ph
        return r

    def __call__(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised evaluation at times ``t`` [s] (for plots and tests)."""
        r = self.to_array()
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.array([ref_eval(r, float(ti)) for ti in ts])
        return out[:, 0], out[:, 1]


def random_reference(
    rng: np.random.Generator,
    amplitude: float,
    f_max: float = 3.0,
    n_components: int = 6,
    offset: float = 0.0,
) -> Reference:
    """A smooth random reference: ``n_components`` sines at frequencies in (0.1, f_max) Hz.

    Amplitudes are drawn and scaled to sum to ``amplitude`` [N], so the signal stays within
    ``offset +- amplitude``.
    """
    if not 1 <= n_components <= N_COMP_MAX:
        raise ConfigError(f"random reference: n_components must be in [1, {N_COMP_MAX}]")
    a = rng.uniform(0.2, 1.0, n_components)
    a *= amplitude / a.sum()
    f = rng.uniform(0.1, f_max, n_components)
    ph = rng.uniform(-math.pi, math.pi, n_components)
    comps = tuple((float(ai), float(fi), float(pi)) for ai, fi, pi in zip(a, f, ph, strict=True))
    return Reference(kind="random", amplitude=amplitude, frequency=f_max, offset=offset, components=comps)
