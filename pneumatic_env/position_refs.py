"""Piston position references x_d(t) [m] with exact derivatives up to the jerk.

A reference is a float64 vector ``r`` (layout ``R_*``), evaluated by the jitted
:func:`pos_ref_eval` inside the simulation loop; it returns ``(x_d, v_d, a_d, j_d)`` in m,
m/s, m/s^2, m/s^3 (the cascade's feedforward needs the acceleration, and the derivative of
the force objective the jerk).  :class:`PositionReference` builds the vector;
:func:`sample_position_reference` draws one from a :class:`PositionTaskSpec`.

Shapes (``t`` in s; ``centre`` and all positions absolute, in [0, stroke]):

* ``sine``:   centre + A sin(2 pi f t + phase)
* ``step``:   centre for t < t_step, centre + A after (an ideal step: derivatives zero)
* ``moves``:  point-to-point moves through ``targets`` (from ``centre``): each a minimum-jerk
  move x = x0 + D (10 s^3 - 15 s^4 + 6 s^5), s = (t - t0) / T, with the shortest T that keeps
  |v| <= v_max and |a| <= a_max (peak velocity 1.875 D / T, peak acceleration
  5.7735 D / T^2), followed by a dwell of ``dwell`` s; held at the last target afterwards
* ``random``: centre + sum_k a_k sin(2 pi f_k t + phi_k), smooth, sum |a_k| = A
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from .exceptions import ConfigError

__all__ = [
    "PositionReference", "PositionTaskSpec", "POS_REF_KINDS", "pos_ref_eval", "N_PREF",
    "sample_position_reference", "MINJERK_VPEAK", "MINJERK_APEAK", "minjerk_duration",
]

POS_REF_KINDS: dict[str, int] = {"sine": 0, "step": 1, "moves": 2, "random": 3}
#: peak velocity and acceleration of a unit minimum-jerk move of unit duration [-]
MINJERK_VPEAK = 1.875
MINJERK_APEAK = 10.0 / math.sqrt(3.0)  # 5.7735
N_MAX = 16  # moves or sine components
R_KIND, R_AMP, R_FREQ, R_CENTRE, R_PHASE, R_TSTEP, R_N = range(7)
R_A = 7  # per item: amplitude / move start position
R_B = R_A + N_MAX  # frequency / move size D
R_C = R_B + N_MAX  # phase / move start time
R_D = R_C + N_MAX  # (moves) move duration
N_PREF = R_D + N_MAX
_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def pos_ref_eval(r: np.ndarray, t: float) -> tuple[float, float, float, float]:
    """(x_d [m], v_d [m/s], a_d [m/s^2], j_d [m/s^3]) of reference vector ``r`` at ``t`` [s]."""
    kind = int(r[R_KIND])
    c = r[R_CENTRE]
    if kind == 0:
        w = _TWO_PI * r[R_FREQ]
        a = r[R_AMP]
        arg = w * t + r[R_PHASE]
        sn = math.sin(arg)
        cs = math.cos(arg)
        return c + a * sn, a * w * cs, -a * w * w * sn, -a * w * w * w * cs
    if kind == 1:
        if t >= r[R_TSTEP]:
            return c + r[R_AMP], 0.0, 0.0, 0.0
        return c, 0.0, 0.0, 0.0
    n = int(r[R_N])
    if kind == 2:
        x = c
        for k in range(n):
            t0 = r[R_C + k]
            if t < t0:
                break
            x0 = r[R_A + k]
            d = r[R_B + k]
            tt = r[R_D + k]
            if t >= t0 + tt:
                x = x0 + d
                continue
            s = (t - t0) / tt
            s2 = s * s
            x = x0 + d * (10.0 * s2 * s - 15.0 * s2 * s2 + 6.0 * s2 * s2 * s)
            v = d / tt * (30.0 * s2 - 60.0 * s2 * s + 30.0 * s2 * s2)
            acc = d / (tt * tt) * (60.0 * s - 180.0 * s2 + 120.0 * s2 * s)
            jerk = d / (tt * tt * tt) * (60.0 - 360.0 * s + 360.0 * s2)
            return x, v, acc, jerk
        return x, 0.0, 0.0, 0.0
    x = c
    v = 0.0
    acc = 0.0
    jerk = 0.0
    for k in range(n):
        w = _TWO_PI * r[R_B + k]
        a = r[R_A + k]
        arg = w * t + r[R_C + k]
        sn = math.sin(arg)
        cs = math.cos(arg)
        x += a * sn
        v += a * w * cs
        acc -= a * w * w * sn
        jerk -= a * w * w * w * cs
    return x, v, acc, jerk


def minjerk_duration(distance: float, v_max: float, a_max: float) -> float:
    """Shortest duration [s] of a minimum-jerk move of ``distance`` [m] within the limits."""
    d = abs(distance)
    return max(MINJERK_VPEAK * d / v_max, math.sqrt(MINJERK_APEAK * d / a_max), 1e-3)


def _num(name: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating) or not math.isfinite(v):
        raise ConfigError(f"position reference {name}={v!r}: must be a finite number")
    return float(v)


@dataclass(frozen=True)
class PositionReference:
    """A piston position reference (see the module docstring for the shapes).

    ``kind`` in :data:`POS_REF_KINDS`; ``centre`` [m] (the start position); ``amplitude``
    [m] (sine amplitude, step size, random total amplitude); ``frequency`` [Hz];
    ``phase`` [rad]; ``t_step`` [s]; ``targets`` [m] and ``v_max`` [m/s], ``a_max``
    [m/s^2], ``dwell`` [s], ``t_start`` [s] for ``moves``; ``components`` ((a [m], f [Hz],
    phi [rad]), ...) for ``random``.  ``stroke`` [m]: the reference must stay inside
    [0, stroke] (checked).
    """

    kind: str = "sine"
    centre: float = 0.25
    amplitude: float = 0.1
    frequency: float = 0.5
    phase: float = 0.0
    t_step: float = 0.1
    targets: tuple[float, ...] = ()
    v_max: float = 0.5
    a_max: float = 5.0
    dwell: float = 0.5
    t_start: float = 0.1
    components: tuple[tuple[float, float, float], ...] = ()
    stroke: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in POS_REF_KINDS:
            raise ConfigError(f"position reference kind {self.kind!r}: must be one of {sorted(POS_REF_KINDS)}")
        for name in ("centre", "amplitude", "frequency", "phase", "t_step", "v_max", "a_max", "dwell",
                     "t_start", "stroke"):
            _num(name, getattr(self, name))
        object.__setattr__(self, "targets", tuple(_num("targets", v) for v in self.targets))
        if self.frequency < 0:
            raise ConfigError(f"position reference frequency={self.frequency}: must be >= 0 Hz")
        if not (self.v_max > 0 and self.a_max > 0):
            raise ConfigError("position reference v_max [m/s] and a_max [m/s^2] must be > 0")
        if self.dwell < 0 or self.t_start < 0:
            raise ConfigError("position reference dwell and t_start must be >= 0 s")
        if self.kind == "moves" and not 1 <= len(self.targets) <= N_MAX:
            raise ConfigError(f"position reference 'moves': 1 to {N_MAX} targets, got {len(self.targets)}")
        if len(self.components) > N_MAX:
            raise ConfigError(f"random position reference: at most {N_MAX} components")
        if self.kind == "random" and not self.components:
            raise ConfigError("random position reference: needs components (use sample_position_reference)")
        lo, hi = self.bounds()
        if lo < 0.0 or hi > self.stroke:
            raise ConfigError(
                f"position reference ({self.kind}) spans [{lo:.4g}, {hi:.4g}] m: outside the stroke "
                f"[0, {self.stroke}] m"
            )

    def bounds(self) -> tuple[float, float]:
        """(lowest, highest) position [m] the reference reaches."""
        c = self.centre
        if self.kind == "sine":
            return c - abs(self.amplitude), c + abs(self.amplitude)
        if self.kind == "step":
            return min(c, c + self.amplitude), max(c, c + self.amplitude)
        if self.kind == "moves":
            pts = (c, *self.targets)
            return min(pts), max(pts)
        a = sum(abs(k[0]) for k in self.components)
        return c - a, c + a

    def end_time(self) -> float:
        """Time [s] at which a ``moves`` reference reaches its last target (others: 0)."""
        if self.kind != "moves":
            return 0.0
        r = self.to_array()
        n = int(r[R_N])
        return float(r[R_C + n - 1] + r[R_D + n - 1])

    def to_array(self) -> np.ndarray:
        """Pack for :func:`pos_ref_eval`."""
        r = np.zeros(N_PREF)
        r[R_KIND] = POS_REF_KINDS[self.kind]
        r[R_AMP] = self.amplitude
        r[R_FREQ] = self.frequency
        r[R_CENTRE] = self.centre
        r[R_PHASE] = self.phase
        r[R_TSTEP] = self.t_step
        if self.kind == "moves":
            r[R_N] = len(self.targets)
            x0 = self.centre
            t0 = self.t_start
            for k, x1 in enumerate(self.targets):
                tt = minjerk_duration(x1 - x0, self.v_max, self.a_max)
                r[R_A + k], r[R_B + k], r[R_C + k], r[R_D + k] = x0, x1 - x0, t0, tt
                t0 += tt + self.dwell
                x0 = x1
        elif self.kind == "random":
            r[R_N] = len(self.components)
            for k, (a, f, ph) in enumerate(self.components):
                r[R_A + k], r[R_B + k], r[R_C + k] = a, f, ph
        return r

    def __call__(self, t: float | np.ndarray) -> tuple[np.ndarray, ...]:
        """Vectorised evaluation at ``t`` [s]: (x_d, v_d, a_d, j_d) arrays (plots, tests)."""
        r = self.to_array()
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.array([pos_ref_eval(r, float(ti)) for ti in ts])
        return out[:, 0], out[:, 1], out[:, 2], out[:, 3]


_Range = tuple[float, float]


def _range(name: str, val: Any) -> _Range:
    if isinstance(val, int | float) and not isinstance(val, bool):
        val = [val, val]
    if not isinstance(val, list | tuple) or len(val) != 2:
        raise ConfigError(f"reference.{name}={val!r}: must be a number or a [low, high] pair")
    lo, hi = _num(name, val[0]), _num(name, val[1])
    if lo > hi:
        raise ConfigError(f"reference.{name}={val!r}: low {lo} > high {hi}")
    return lo, hi


@dataclass(frozen=True)
class PositionTaskSpec:
    """How position references are drawn at reset (uniform in each range).

    ``kinds``: the shapes to choose from; ``amplitude`` [m] (sine amplitude, step size with
    a random sign, random-signal amplitude, move length); ``frequency`` [Hz] (sine; the upper
    band edge of ``random``); ``centre`` [m]; ``v_max`` [m/s], ``a_max`` [m/s^2], ``dwell``
    [s], ``n_moves`` for ``moves`` (targets alternate about the centre); ``step_time`` [s];
    ``random_components``.  Draws that would leave ``[margin, stroke - margin]`` are shrunk
    to fit.
    """

    kinds: tuple[str, ...] = ("sine", "step", "moves", "random")
    amplitude: _Range = (0.02, 0.15)
    frequency: _Range = (0.2, 1.0)
    centre: _Range = (0.2, 0.3)
    v_max: _Range = (0.2, 0.5)
    a_max: _Range = (2.0, 5.0)
    dwell: _Range = (0.3, 0.6)
    n_moves: int = 4
    step_time: float = 0.1
    random_components: int = 4
    margin: float = 0.02
    random_phase: bool = True

    def __post_init__(self) -> None:
        kinds = (self.kinds,) if isinstance(self.kinds, str) else tuple(self.kinds)
        if not kinds or any(k not in POS_REF_KINDS for k in kinds):
            raise ConfigError(f"reference.kinds={self.kinds!r}: each must be one of {sorted(POS_REF_KINDS)}")
        object.__setattr__(self, "kinds", kinds)
        for name in ("amplitude", "frequency", "centre", "v_max", "a_max", "dwell"):
            object.__setattr__(self, name, _range(name, getattr(self, name)))
        for name in ("n_moves", "random_components"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= N_MAX:
                raise ConfigError(f"reference.{name}={v!r}: must be an integer in [1, {N_MAX}]")
        if self.amplitude[0] < 0 or self.frequency[0] < 0 or self.dwell[0] < 0:
            raise ConfigError("reference amplitude [m], frequency [Hz] and dwell [s] must be >= 0")
        if self.v_max[0] <= 0 or self.a_max[0] <= 0:
            raise ConfigError("reference v_max [m/s] and a_max [m/s^2] must be > 0")
        if self.kinds != ("step",) and "random" in self.kinds and self.frequency[1] <= 0:
            raise ConfigError("reference.frequency: the random kind needs an upper frequency > 0 Hz")
        _num("step_time", self.step_time)
        _num("margin", self.margin)
        if not isinstance(self.random_phase, bool):
            raise ConfigError(f"reference.random_phase={self.random_phase!r}: must be true or false")

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> PositionTaskSpec:
        """From a YAML ``reference:`` block; unknown keys are refused by name."""
        d = dict(d or {})
        allowed = set(cls.__dataclass_fields__)
        bad = set(d) - allowed
        if bad:
            raise ConfigError(f"reference: unknown key(s) {sorted(bad)}; allowed {sorted(allowed)}")
        try:
            return cls(**d)
        except TypeError as exc:
            raise ConfigError(f"reference: {exc}") from exc


def sample_position_reference(spec: PositionTaskSpec, rng: np.random.Generator, stroke: float,
                              start: float | None = None) -> PositionReference:
    """Draw a reference from ``spec`` with ``rng``; ``start`` [m] pins the centre (initial position).

    The same number of random draws is made whatever the kind, so the stream stays aligned.
    """
    def u(rg: _Range) -> float:
        return float(rng.uniform(rg[0], rg[1])) if rg[1] > rg[0] else rg[0]

    kind = spec.kinds[int(rng.integers(len(spec.kinds)))] if len(spec.kinds) > 1 else spec.kinds[0]
    centre = u(spec.centre) if start is None else float(start)
    amp, freq = u(spec.amplitude), u(spec.frequency)
    vmax, amax, dwell = u(spec.v_max), u(spec.a_max), u(spec.dwell)
    sign = 1.0 if rng.uniform() < 0.5 else -1.0
    phase = float(rng.uniform(-math.pi, math.pi)) if spec.random_phase else 0.0
    ca = rng.uniform(0.2, 1.0, spec.random_components)
    cf = rng.uniform(0.05, 1.0, spec.random_components)
    cp = rng.uniform(-math.pi, math.pi, spec.random_components)
    lo, hi = spec.margin, stroke - spec.margin
    centre = min(max(centre, lo), hi)
    room = min(centre - lo, hi - centre)
    if kind == "sine":
        return PositionReference("sine", centre, min(amp, room), freq, phase, stroke=stroke)
    if kind == "step":
        a = sign * amp
        a = min(a, hi - centre) if a > 0 else max(a, lo - centre)
        return PositionReference("step", centre, a, t_step=spec.step_time, stroke=stroke)
    if kind == "moves":
        a = min(amp, room)
        targets = tuple(centre + (a if (k % 2 == 0) == (sign > 0) else -a) for k in range(spec.n_moves))
        return PositionReference("moves", centre, a, targets=targets, v_max=vmax, a_max=amax, dwell=dwell,
                                 t_start=spec.step_time, stroke=stroke)
    a = min(amp, room)
    ca = ca * (a / ca.sum())
    comps = tuple((float(x), float(freq * f), float(p)) for x, f, p in zip(ca, cf, cp, strict=True))
    return PositionReference("random", centre, a, freq, components=comps, stroke=stroke)

