"""The rig driver protocol: read the sensors, write the valve, keep the loop's time.

A driver speaks **volts**, like the wires of the rig: three analog inputs (two pressure
sensors, one position sensor) and one analog output (the servovalve's 0..10 V set point).
:class:`Calibration` turns volts into SI values (Pa absolute, m) and a spool command [m]
into volts, so the environment above works in the simulation's units and the driver below
works in the DAQ's.

Two backends implement the protocol (:class:`RigDriver`) on top of :class:`BaseDriver`:

* :class:`pneumatic_env.hardware.nidaq.NiDaqDriver`: an NI-DAQmx card (official ``nidaqmx``
  package, the ``hardware`` extra);
* :class:`pneumatic_env.hardware.emulator.EmulatedRig`: the simulation model running in a
  separate process in real time, answering in volts like the real sensors.

:class:`BaseDriver` holds what both share and what must not depend on a backend being
correct: the valve output is clamped to the valve's voltage range and a non-finite command is
never written (neutral is written instead and :class:`HardwareError` raised); every raw call
is serialised by one lock, so the watchdog thread can drive the valve to neutral while the
control loop runs; the loop clock (:class:`LoopTimer`) paces control periods with
``time.perf_counter``.
"""

from __future__ import annotations

import math
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from ..exceptions import ConfigError, HardwareError

__all__ = [
    "SensorCalibration",
    "ValveCalibration",
    "Calibration",
    "PlantTruth",
    "SensorSample",
    "RigDriver",
    "BaseDriver",
    "LoopTimer",
    "SENSOR_CHANNELS",
]

#: Analog input channels, in the order of :attr:`SensorSample.volts`.
SENSOR_CHANNELS: tuple[str, str, str] = ("p_left", "p_right", "x")


def _num(where: str, name: str, val: Any) -> float:
    if isinstance(val, bool) or not isinstance(val, int | float) or not math.isfinite(float(val)):
        raise ConfigError(f"{where}.{name}={val!r}: must be a finite number")
    return float(val)


@dataclass(frozen=True)
class SensorCalibration:
    """A linear sensor: ``value = gain * V + offset`` (SI units) for V in [v_min, v_max] volts.

    ``tolerance`` [V]: a reading farther than this outside [v_min, v_max] cannot come from a
    working sensor (broken wire, short, unpowered sensor) and trips the safety latch.
    Examples: FESTO SDE-10 (0..10 bar gauge -> 0..10 V): gain 1e5 Pa/V, offset P_atm [Pa], so
    the value is an *absolute* pressure; MLD-POT-500 (0..0.5 m -> 0..10 V): gain 0.05 m/V.
    """

    gain: float
    offset: float = 0.0
    v_min: float = 0.0
    v_max: float = 10.0
    tolerance: float = 0.25

    def __post_init__(self) -> None:
        for name in ("gain", "offset", "v_min", "v_max", "tolerance"):
            object.__setattr__(self, name, _num("calibration", name, getattr(self, name)))
        if self.gain == 0.0:
            raise ConfigError("calibration.gain must be non-zero (SI units per volt)")
        if not self.v_min < self.v_max:
            raise ConfigError(f"calibration: v_min={self.v_min} V must be < v_max={self.v_max} V")
        if self.tolerance < 0:
            raise ConfigError("calibration.tolerance must be >= 0 V")

    def to_si(self, volts: float) -> float:
        """SI value of a reading in volts (not clipped: the safety monitor judges the range)."""
        return self.gain * volts + self.offset

    def to_volts(self, value: float) -> float:
        """Return the sensor's output [V] for an SI value, saturated to [v_min, v_max] like a real one."""
        v = (value - self.offset) / self.gain
        return min(max(v, self.v_min), self.v_max)

    def plausible(self, volts: float) -> bool:
        """Whether ``volts`` can come from a working sensor (range +- tolerance)."""
        return self.v_min - self.tolerance <= volts <= self.v_max + self.tolerance


@dataclass(frozen=True)
class ValveCalibration:
    """The servovalve set point: ``v_neutral`` [V] centres the spool (FESTO MPYE-5: 5 V).

    Spool command u [m] in [-spool_max, +spool_max] maps linearly on each side of neutral:
    u = +spool_max <-> ``v_max``, u = -spool_max <-> ``v_min`` (``invert`` swaps the sides,
    for a valve whose ports 2/4 are tubed the other way round).  Positive u opens the left
    chamber to supply, as in the simulation.
    """

    v_min: float = 0.0
    v_max: float = 10.0
    v_neutral: float = 5.0
    spool_max: float = 0.002
    invert: bool = False

    def __post_init__(self) -> None:
        for name in ("v_min", "v_max", "v_neutral", "spool_max"):
            object.__setattr__(self, name, _num("calibration.valve", name, getattr(self, name)))
        if not self.v_min < self.v_neutral < self.v_max:
            raise ConfigError(
                f"calibration.valve: need v_min < v_neutral < v_max, got {self.v_min} < "
                f"{self.v_neutral} < {self.v_max} V"
            )
        if self.spool_max <= 0:
            raise ConfigError("calibration.valve.spool_max must be > 0 m")
        if not isinstance(self.invert, bool):
            raise ConfigError("calibration.valve.invert must be true or false")

    def clamp(self, volts: float) -> float:
        """``volts`` limited to [v_min, v_max]."""
        return min(max(volts, self.v_min), self.v_max)

    def volts(self, spool: float) -> float:
        """Set point [V] for a spool command [m], clamped to the valve's range.

        Raises :class:`HardwareError` for a non-finite command (callers never pass one on).
        """
        if not math.isfinite(spool):
            raise HardwareError(f"valve command {spool!r} m is not finite")
        r = spool / self.spool_max
        if self.invert:
            r = -r
        r = min(max(r, -1.0), 1.0)
        span = (self.v_max - self.v_neutral) if r >= 0 else (self.v_neutral - self.v_min)
        return self.clamp(self.v_neutral + r * span)

    def spool(self, volts: float) -> float:
        """Spool command [m] that a set point [V] asks for (inverse of :meth:`volts`)."""
        v = self.clamp(volts)
        if v >= self.v_neutral:
            r = (v - self.v_neutral) / (self.v_max - self.v_neutral)
        else:
            r = (v - self.v_neutral) / (self.v_neutral - self.v_min)
        return (-r if self.invert else r) * self.spool_max


@dataclass(frozen=True)
class Calibration:
    """The rig's analog front end: three sensors and the valve."""

    p_left: SensorCalibration = field(default_factory=lambda: SensorCalibration(1e5, 101325.0))
    p_right: SensorCalibration = field(default_factory=lambda: SensorCalibration(1e5, 101325.0))
    x: SensorCalibration = field(default_factory=lambda: SensorCalibration(0.05, 0.0))
    valve: ValveCalibration = field(default_factory=ValveCalibration)

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> Calibration:
        """From a YAML ``calibration:`` block (keys p_left, p_right, x, valve)."""
        d = dict(d or {})
        allowed = {"p_left", "p_right", "x", "valve"}
        bad = set(d) - allowed
        if bad:
            raise ConfigError(f"calibration: unknown key(s) {sorted(bad)}; allowed {sorted(allowed)}")
        kw: dict[str, Any] = {}
        for name in SENSOR_CHANNELS:
            if name in d:
                kw[name] = _build(SensorCalibration, f"calibration.{name}", d[name])
        if "valve" in d:
            kw["valve"] = _build(ValveCalibration, "calibration.valve", d["valve"])
        return cls(**kw)

    def sensors(self) -> tuple[SensorCalibration, SensorCalibration, SensorCalibration]:
        """Return the three sensor calibrations in :data:`SENSOR_CHANNELS` order."""
        return self.p_left, self.p_right, self.x


def _build(klass: type, where: str, d: Any) -> Any:
    if not isinstance(d, dict):
        raise ConfigError(f"{where}: must be a mapping")
    try:
        return klass(**d)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from exc


@dataclass(frozen=True)
class PlantTruth:
    """Ground truth that only an emulated rig can give (SI units); a real rig has none."""

    t_plant: float
    p_left: float
    p_right: float
    x: float
    v: float
    spool: float
    alpha: float
    beta: float
    force: float


@dataclass(frozen=True)
class SensorSample:
    """One reading of the three analog inputs.

    ``t`` [s]: ``time.perf_counter()`` when the read was issued (the emulator: its plant's
    clock on the same origin); ``volts``: raw (p_left,
    p_right, x) [V]; ``p_left``/``p_right`` [Pa absolute] and ``x`` [m] calibrated;
    ``truth``: the emulator's ground truth, ``None`` on a real rig.
    """

    t: float
    volts: tuple[float, float, float]
    p_left: float
    p_right: float
    x: float
    truth: PlantTruth | None = None


@runtime_checkable
class RigDriver(Protocol):
    """What the hardware environment needs from a rig (all times from ``perf_counter``)."""

    calibration: Calibration
    period: float  #: nominal control period [s]

    @property
    def is_open(self) -> bool:
        """Whether :meth:`open` succeeded and :meth:`close` has not run."""
        ...

    def open(self) -> None:
        """Connect; the valve is at neutral when this returns."""
        ...

    def start_clock(self) -> float:
        """(Re)anchor the period clock at now; returns now [s]."""
        ...

    def wait_period(self) -> tuple[float, float]:
        """Block until the next period tick; returns (tick time [s], lateness [s] >= 0)."""
        ...

    def read(self) -> SensorSample:
        """Read the sensors (raises :class:`HardwareError` on a timeout or read error)."""
        ...

    def write_volts(self, volts: float) -> float:
        """Write a valve set point [V] (clamped); returns the volts written."""
        ...

    def neutral(self) -> bool:
        """Best effort: write the neutral set point; never raises; True if it was written."""
        ...

    def reset_plant(self, seed: int | None = None) -> bool:
        """Put an emulated plant back to its initial state; False where impossible (real rig)."""
        ...

    def close(self) -> None:
        """Neutral, then disconnect.  Idempotent."""
        ...


class LoopTimer:
    """Pace a loop at ``period`` [s] with ``time.perf_counter``.

    Sleep, then spin the last ``spin`` [s] (``time.sleep`` wakes up late by tens of
    microseconds on a general-purpose OS).  Small lateness is absorbed on the fixed grid.  A tick that comes too late does not try to catch up: the schedule re-anchors at the
    late tick, so one overrun is reported once instead of as a burst of zero-length periods.
    """

    def __init__(self, period: float, spin: float = 1e-4) -> None:
        if not period > 0:
            raise ConfigError(f"control period {period!r} s must be > 0")
        if spin < 0:
            raise ConfigError(f"timer spin {spin!r} s must be >= 0")
        self.period = float(period)
        self.spin = float(spin)
        self._next = time.perf_counter() + self.period

    def start(self) -> float:
        """Anchor the schedule at now; the first tick is one period later.  Returns now [s]."""
        now = time.perf_counter()
        self._next = now + self.period
        return now

    def wait(self) -> tuple[float, float]:
        """Block until the next tick; returns (tick time [s], lateness [s])."""
        now = time.perf_counter()
        remaining = self._next - now
        if remaining <= 0.0:
            self._next = now + self.period
            return now, -remaining
        if remaining > self.spin:
            time.sleep(remaining - self.spin)
        target = self._next
        while True:
            now = time.perf_counter()
            if now >= target:
                break
        self._next = target + self.period
        return now, now - target


class BaseDriver(ABC):
    """Shared part of the backends: clamping, the NaN guard, locking, the loop clock.

    Subclasses implement :meth:`_open`, :meth:`_read_raw`, :meth:`_write_raw` and
    :meth:`_close`, and raise :class:`HardwareError` for every failure of the link.
    """

    def __init__(self, calibration: Calibration, period: float, spin: float = 1e-4) -> None:
        self.calibration = calibration
        self.period = float(period)
        self.timer = LoopTimer(period, spin)
        self._lock = threading.RLock()
        self._open_flag = False
        self._closed = False
        self.last_volts = calibration.valve.v_neutral
        self.n_writes = 0
        self.n_clamped = 0

    # ---- backend hooks -------------------------------------------------------------------
    @abstractmethod
    def _open(self) -> None:
        """Connect to the rig."""

    @abstractmethod
    def _read_raw(self) -> tuple[tuple[float, float, float], PlantTruth | None]:
        """Raw (p_left, p_right, x) volts and, for an emulator, the ground truth."""

    @abstractmethod
    def _write_raw(self, volts: float) -> None:
        """Put ``volts`` (finite, within the valve range) on the valve's analog output."""

    @abstractmethod
    def _close(self) -> None:
        """Disconnect (the valve was set to neutral just before)."""

    def _tick(self) -> None:  # noqa: B027 - an optional hook, empty by default
        """Run once per control period before the wait (the lock-step emulator advances)."""

    def _sample_time(self, t_before: float, truth: PlantTruth | None) -> float:
        """Time stamp [s] of the reading whose read call started at ``t_before``.

        An on-demand read converts when it is called, so the default is ``t_before`` (a
        pre-emption after the call returns then cannot corrupt the velocity estimate).  The
        emulator stamps readings with its plant clock instead.
        """
        return t_before

    # ---- protocol ------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        """Whether the driver is connected."""
        return self._open_flag and not self._closed

    def open(self) -> None:
        """Connect and write neutral.  A driver that was closed cannot be reopened."""
        with self._lock:
            if self._closed:
                raise HardwareError(f"{type(self).__name__} was closed; make a new driver")
            if self._open_flag:
                return
            self._open()
            self._open_flag = True
            self._write_raw(self.calibration.valve.v_neutral)
            self.last_volts = self.calibration.valve.v_neutral

    def _require_open(self) -> None:
        if not self.is_open:
            raise HardwareError(f"{type(self).__name__} is not open")

    def start_clock(self) -> float:
        """Anchor the period clock at now [s]."""
        return self.timer.start()

    def wait_period(self) -> tuple[float, float]:
        """Advance a lock-step backend, then wait for the next tick."""
        with self._lock:
            self._require_open()
            self._tick()
        return self.timer.wait()

    def read(self) -> SensorSample:
        """Read and calibrate the three inputs; a non-finite reading is a :class:`HardwareError`."""
        with self._lock:
            self._require_open()
            t_before = time.perf_counter()
            volts, truth = self._read_raw()
            t = self._sample_time(t_before, truth)
        if len(volts) != 3 or not all(math.isfinite(v) for v in volts):
            raise HardwareError(f"sensor read returned non-finite or malformed volts {volts!r}")
        c = self.calibration
        v = (float(volts[0]), float(volts[1]), float(volts[2]))
        return SensorSample(t, v, c.p_left.to_si(v[0]), c.p_right.to_si(v[1]), c.x.to_si(v[2]), truth)

    def write_volts(self, volts: float) -> float:
        """Write a set point [V], clamped to the valve range; return the volts written.

        A non-finite set point never reaches the valve: neutral is written and
        :class:`HardwareError` raised.
        """
        valve = self.calibration.valve
        with self._lock:
            self._require_open()
            v = float(volts)
            if not math.isfinite(v):
                self._write_raw(valve.v_neutral)
                self.last_volts = valve.v_neutral
                raise HardwareError(f"non-finite valve set point {volts!r} V refused; neutral written")
            c = valve.clamp(v)
            if c != v:
                self.n_clamped += 1
            self._write_raw(c)
            self.last_volts = c
            self.n_writes += 1
            return c

    def neutral(self) -> bool:
        """Best-effort neutral; never raises.  True if the write went through."""
        try:
            with self._lock:
                if not self.is_open:
                    return False
                self._write_raw(self.calibration.valve.v_neutral)
                self.last_volts = self.calibration.valve.v_neutral
                return True
        except Exception:  # noqa: BLE001 - emergency path: report, do not raise
            return False

    def reset_plant(self, seed: int | None = None) -> bool:
        """Return False: a real rig cannot be reset by software."""
        return False

    def close(self) -> None:
        """Neutral, then disconnect; safe to call any number of times."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if self._open_flag:
                try:
                    self._write_raw(self.calibration.valve.v_neutral)
                    self.last_volts = self.calibration.valve.v_neutral
                except Exception:  # noqa: BLE001 - the link may be the thing that failed
                    pass
            try:
                self._close()
            finally:
                self._open_flag = False

    def __enter__(self) -> BaseDriver:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
