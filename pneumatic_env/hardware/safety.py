"""Software safety of the hardware loop.

**This is no substitute for a hardware emergency stop and a pressure relief valve.**  Software
can hang, be killed with SIGKILL, lose power or have a bug; the rig needs an e-stop that cuts
the valve's supply and the air, and a relief valve set below what the cylinder and the load can
take (see ``docs/hardware.md``).  What this module adds on top:

* :class:`SafetyLimits` / :class:`SafetyMonitor`: an envelope on the measured pressures, force,
  velocity, the stroke margin and the plausibility of every sensor voltage, checked at every
  control period *before* a command is written: a violation overrides the command with
  neutral and trips the latch.
* :class:`FaultLatch`: once tripped, ``step()`` and ``reset()`` raise
  :class:`~pneumatic_env.exceptions.SafetyFault` until an explicit ``rearm()``.
* :class:`Watchdog`: a thread that drives the valve to neutral when a non-neutral command
  has not been refreshed for ``watchdog_timeout`` seconds (the agent stopped stepping).
* :func:`register_for_shutdown` (from :mod:`pneumatic_env.shutdown`): neutral at interpreter
  exit (``atexit``) and on every terminating signal (:data:`SHUTDOWN_SIGNALS`: SIGTERM, SIGHUP,
  SIGQUIT, ...) for every open rig, whatever the program was doing.  The handlers are installed
  by ``import pneumatic_env`` from the main thread (Python runs handlers in the main thread
  only, and only the main thread may install them), so a rig built later in a worker thread
  is covered too.
"""

from __future__ import annotations

import math
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass

from ..exceptions import ConfigError, SafetyFault
from ..shutdown import (
    SHUTDOWN_SIGNALS,
    install_signal_handlers,
    register_for_shutdown,
    unregister_for_shutdown,
)
from .driver import SENSOR_CHANNELS, Calibration, SensorSample

__all__ = [
    "SafetyLimits",
    "SafetyMonitor",
    "FaultLatch",
    "Watchdog",
    "register_for_shutdown",
    "unregister_for_shutdown",
    "install_signal_handlers",
    "SHUTDOWN_SIGNALS",
    "WATCHDOG_ACTIONS",
]

#: what a watchdog trip does besides writing neutral: latch a fault, or only count it.
WATCHDOG_ACTIONS = ("fault", "neutral")


@dataclass(frozen=True)
class SafetyLimits:
    """Software limits (SI units).  Defaults suit the paper's rig (608 kPa supply, 0.5 m).

    ``pressure_min``/``pressure_max`` [Pa absolute] on each measured chamber pressure;
    ``force_max`` [N] on |F| from the measured pressures; ``velocity_max`` [m/s] on the
    filtered velocity; ``stroke_margin`` [m]: the measured position must stay this far from
    both end stops; ``watchdog_timeout`` [s]: how long a non-neutral command may go without a
    refresh; ``watchdog_action``: ``"fault"`` (latch) or ``"neutral"`` (neutral only, counted
    in ``info["watchdog_trips"]``); a control period whose tick is late by more than
    ``overrun_tolerance`` periods is an overrun; more than ``max_overruns`` in one episode
    end it (``terminated=True``, valve at neutral).
    """

    pressure_min: float = 50e3
    pressure_max: float = 650e3
    force_max: float = 200.0
    velocity_max: float = 1.0
    stroke_margin: float = 0.02
    watchdog_timeout: float = 0.05
    watchdog_action: str = "fault"
    overrun_tolerance: float = 0.5
    max_overruns: int = 200

    def __post_init__(self) -> None:
        for name in ("pressure_min", "pressure_max", "force_max", "velocity_max", "stroke_margin",
                     "watchdog_timeout", "overrun_tolerance"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"safety.{name}={v!r}: must be a finite number >= 0")
            object.__setattr__(self, name, float(v))
        if not self.pressure_min < self.pressure_max:
            raise ConfigError("safety: pressure_min must be < pressure_max [Pa absolute]")
        if self.force_max <= 0 or self.velocity_max <= 0 or self.watchdog_timeout <= 0:
            raise ConfigError("safety: force_max, velocity_max and watchdog_timeout must be > 0")
        if self.watchdog_action not in WATCHDOG_ACTIONS:
            raise ConfigError(f"safety.watchdog_action={self.watchdog_action!r}: one of {WATCHDOG_ACTIONS}")
        m = self.max_overruns
        if isinstance(m, bool) or not isinstance(m, int) or m < 0:
            raise ConfigError(f"safety.max_overruns={m!r}: must be an integer >= 0")


class SafetyMonitor:
    """Checks one sample against :class:`SafetyLimits`; returns the reason of a violation."""

    def __init__(self, limits: SafetyLimits, calibration: Calibration, stroke: float,
                 area_left: float, area_right: float) -> None:
        if limits.stroke_margin * 2 >= stroke:
            raise ConfigError(f"safety.stroke_margin={limits.stroke_margin} m leaves no stroke of {stroke} m")
        self.limits = limits
        self.calibration = calibration
        self.stroke = stroke
        self.area_left = area_left
        self.area_right = area_right

    def check(self, sample: SensorSample, v_filtered: float = 0.0) -> str | None:
        """``None`` if ``sample`` is inside the envelope, else a sentence naming the limit."""
        lim = self.limits
        for name, cal, v in zip(SENSOR_CHANNELS, self.calibration.sensors(), sample.volts, strict=True):
            if not cal.plausible(v):
                return (f"sensor {name} reads {v:.3f} V, outside its range [{cal.v_min}, {cal.v_max}] V "
                        f"+- {cal.tolerance} V (wiring or sensor fault)")
        for name, p in (("p_left", sample.p_left), ("p_right", sample.p_right)):
            if not lim.pressure_min <= p <= lim.pressure_max:
                return (f"pressure {name} = {p / 1e3:.1f} kPa outside [{lim.pressure_min / 1e3:.1f}, "
                        f"{lim.pressure_max / 1e3:.1f}] kPa")
        force = self.area_left * sample.p_left - self.area_right * sample.p_right
        if abs(force) > lim.force_max:
            return f"force |{force:.1f}| N exceeds force_max = {lim.force_max:.1f} N"
        m = lim.stroke_margin
        if not m <= sample.x <= self.stroke - m:
            return (f"position x = {sample.x * 1e3:.1f} mm inside the stroke margin "
                    f"({m * 1e3:.1f} mm from an end of the {self.stroke * 1e3:.0f} mm stroke)")
        if abs(v_filtered) > lim.velocity_max:
            return f"velocity |{v_filtered:.3f}| m/s exceeds velocity_max = {lim.velocity_max} m/s"
        return None


class FaultLatch:
    """A tripped/not-tripped flag with the first reason; thread safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._reason: str | None = None
        self.n_trips = 0

    @property
    def tripped(self) -> bool:
        """Whether a fault is latched."""
        return self._reason is not None

    @property
    def reason(self) -> str:
        """The reason of the latched fault ('' if none)."""
        return self._reason or ""

    def trip(self, reason: str) -> None:
        """Latch ``reason`` (the first one is kept until :meth:`clear`)."""
        with self._lock:
            if self._reason is None:
                self._reason = reason
                self.n_trips += 1

    def clear(self) -> None:
        """Re-arm."""
        with self._lock:
            self._reason = None

    def raise_if_tripped(self, what: str) -> None:
        """Raise :class:`SafetyFault` if tripped."""
        if self._reason is not None:
            raise SafetyFault(
                f"{what} refused: safety fault latched ({self._reason}); the valve is at neutral. "
                "Remove the cause, then call env.unwrapped.rearm()"
            )


class Watchdog:
    """Stale-command watchdog thread.

    :meth:`kick` after every valve write, with ``armed=True`` if the command written is not
    neutral.  If an armed command is not refreshed within ``timeout`` [s], ``on_fire()`` runs
    once (from the watchdog thread) and the watchdog disarms until the next armed kick.
    The thread checks every ``timeout / 5``; it is a daemon and stops with :meth:`stop`.
    """

    def __init__(self, timeout: float, on_fire: Callable[[], None]) -> None:
        self.timeout = float(timeout)
        # a bound method is held weakly, so the thread does not keep its owner alive
        self._on_fire: Callable[[], Callable[[], None] | None] = (
            weakref.WeakMethod(on_fire) if hasattr(on_fire, "__self__") else (lambda: on_fire))  # type: ignore[arg-type]
        self._last = time.perf_counter()
        self._armed = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.n_fired = 0

    def start(self) -> None:
        """Start the thread (once)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="pneumatic-watchdog", daemon=True)
            self._thread.start()

    def kick(self, armed: bool) -> None:
        """Record that a command was just written; ``armed``: it is not neutral."""
        self._last = time.perf_counter()
        self._armed = armed

    def _run(self) -> None:
        while not self._stop.wait(self.timeout / 5):
            if self._on_fire() is None:
                return  # the owner is gone
            if self._armed and time.perf_counter() - self._last > self.timeout:
                self._armed = False
                fire = self._on_fire()
                if fire is None:
                    return  # the owner is gone
                self.n_fired += 1
                try:
                    fire()
                except Exception:  # noqa: BLE001 - the watchdog must survive its own action
                    pass

    def stop(self) -> None:
        """Stop and join the thread; idempotent."""
        self._stop.set()
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join(timeout=1.0)
        self._thread = None


# ---------------------------------------------------------------------------------------
# neutral at exit and on SIGTERM
