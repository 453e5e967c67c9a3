"""The emulated rig: the simulation model in a separate process, behind the driver protocol.

:class:`EmulatedRig` starts a child process (``python -m pneumatic_env.hardware.emulator``,
a fresh interpreter: no inherited threads or locks, and unlike multiprocessing's "spawn" it
does not re-import the user's ``__main__``, so it works from any script, REPL or notebook)
that runs the jitted plant (:func:`pneumatic_env.kernel.rk4_period`) and talks to the parent
through a ``multiprocessing.connection`` (a Unix socket or Windows named pipe, random
auth key).  The
child behaves like the wires of the rig: it takes a valve set point in volts (converted to a
spool command with the valve calibration) and answers a sensor read with volts (noisy,
quantized, saturated to the sensors' output range, through the inverse sensor calibration).  The whole hardware stack above it, timing, safety, shutdown, runs
unchanged on any machine.

Timing (``emulator.mode``):

* ``realtime`` (default): the plant follows the wall clock.  Before it handles each message
  (and at least every 2 ms while idle) the child integrates the plant, with the command it
  holds, up to the current ``time.perf_counter()``, on its own RK4 grid
  (``integration_period``, 100 us by default).  A late control period on the parent side is
  therefore a late period for the plant too, as on a real rig.  The price: on a loaded
  machine the plant sees the jitter of the host.
* ``lockstep``: the plant advances exactly one control period per loop period (on the
  driver's :meth:`~EmulatedRig.wait_period`), whatever the wall clock did.  The loop still
  runs its real-time pacing and safety, but the plant's trajectory no longer depends on the
  host's load: for reproducible tests.

Real time at 100 us in Python is not reachable on a shared machine; the emulated rig's control
period is configurable (``control_period``, 1 ms by default) while the plant inside keeps its
100 us RK4 grid.

The child dies cleanly: on a ``close`` message (valve to neutral first), when the parent's end
of the connection closes (the parent died, even by SIGKILL), or when its parent process
changes.
It ignores SIGINT, so Ctrl-C reaches the parent, which then drives it to neutral.  Like an NI
card's hardware watchdog timer, it puts its valve to neutral by itself when a non-neutral set
point is not refreshed for ``watchdog_timeout`` (``safety.watchdog_timeout``; counted in
``status()["n_watchdog_expired"]``): a parent that hangs or is stopped cannot hold the valve open.
"""

from __future__ import annotations

import math
import os
import secrets
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict
from multiprocessing.connection import Client, Listener
from pathlib import Path
from typing import Any

import numpy as np

from .. import kernel as K
from ..exceptions import ConfigError, HardwareError
from ..params import PlantParams
from .driver import BaseDriver, Calibration, PlantTruth, SensorCalibration, ValveCalibration

__all__ = ["EmulatedRig", "advance_plant"]

_IDLE_POLL = 0.002  # s
_AUTH_ENV = "PNEUMATIC_EMULATOR_AUTHKEY"


def advance_plant(s: np.ndarray, p: np.ndarray, u: float, n: int) -> None:
    """Integrate plant row ``s`` over ``n`` control periods of ``p``, spool command ``u`` [m] held.

    A Python loop over the jitted :func:`kernel.rk4_period` (a few us per call), not a cached
    jitted wrapper: numba's cache does not notice when a *called* function changes, so a
    cached wrapper could keep running an old plant.
    """
    umax = p[K.P_UMAX]
    u = min(max(float(u), -umax), umax)
    for _ in range(int(n)):
        K.rk4_period(s, u, p)


def _calibration_from_dict(d: dict[str, Any]) -> Calibration:
    return Calibration(
        p_left=SensorCalibration(**d["p_left"]),
        p_right=SensorCalibration(**d["p_right"]),
        x=SensorCalibration(**d["x"]),
        valve=ValveCalibration(**d["valve"]),
    )


def _emulator_main(conn: Any, plant: dict[str, Any], calib: dict[str, Any], hw_period: float,
                   mode: str, seed: int, watchdog_timeout: float = math.inf) -> None:  # pragma: no cover - runs in the child
    """Serve the connection in the child process until told to close or orphaned."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    ppid = os.getppid()
    params = PlantParams(**plant)
    p = params.to_array()
    cal = _calibration_from_dict(calib)
    dt = params.control_period
    n_hw = int(round(hw_period / dt))
    rng = np.random.default_rng(seed)
    s = np.zeros(K.N_STATE)
    K.reset_state(s, p, 0.0, 0.0, 0.0)
    v_neutral = cal.valve.v_neutral
    volts_in = v_neutral
    u = cal.valve.spool(volts_in)
    advance_plant(s, p, u, 1)  # compile / load from cache before reporting ready
    K.measure(s, p, 0.0, 0.0, 0.0, True)
    K.reset_state(s, p, 0.0, 0.0, 0.0)
    stats = {"n_writes": 0, "n_reads": 0, "n_nonfinite": 0, "n_out_of_range": 0,
             "v_min_seen": math.inf, "v_max_seen": -math.inf, "last_volts": volts_in,
             "n_watchdog_expired": 0}
    t_write = time.perf_counter()
    conn.send(("ready", os.getpid()))
    t0 = time.perf_counter()
    n_done = 0
    while True:
        try:
            msg = conn.recv() if conn.poll(_IDLE_POLL) else None
        except (EOFError, OSError):
            break  # the parent is gone
        if mode == "realtime":
            target = int((time.perf_counter() - t0) / dt)
            if target > n_done:
                advance_plant(s, p, u, target - n_done)
                n_done = target
        # the rig's own watchdog timer (as a DAQmx hardware watchdog): a non-neutral set point
        # not refreshed for watchdog_timeout goes neutral, whatever the parent is doing
        if volts_in != v_neutral and time.perf_counter() - t_write > watchdog_timeout:
            volts_in = v_neutral
            u = cal.valve.spool(v_neutral)
            stats["last_volts"] = v_neutral
            stats["n_watchdog_expired"] += 1
        if msg is None:
            if os.getppid() != ppid:
                break
            continue
        op = msg[0]
        try:
            if op == "w":
                v = float(msg[1])
                stats["n_writes"] += 1
                if not math.isfinite(v):
                    stats["n_nonfinite"] += 1  # an analog output cannot carry NaN: hold neutral
                    v = v_neutral
                if v < cal.valve.v_min or v > cal.valve.v_max:
                    stats["n_out_of_range"] += 1
                stats["v_min_seen"] = min(stats["v_min_seen"], v)
                stats["v_max_seen"] = max(stats["v_max_seen"], v)
                stats["last_volts"] = v
                volts_in = v
                t_write = time.perf_counter()
                u = cal.valve.spool(v)
            elif op == "r":
                stats["n_reads"] += 1
                nz = rng.standard_normal(3)
                K.measure(s, p, nz[0], nz[1], nz[2], True)
                volts = (cal.p_left.to_volts(s[K.S_PLM]), cal.p_right.to_volts(s[K.S_PRM]),
                         cal.x.to_volts(s[K.S_XM]))
                spool = s[K.S_SP] if params.valve_order > 0 else u
                truth = (s[K.S_T], s[K.S_PL], s[K.S_PR], s[K.S_X], s[K.S_V], spool,
                         s[K.S_ALPHA_T], s[K.S_BETA_T],
                         p[K.P_SL] * s[K.S_PL] - p[K.P_SR] * s[K.S_PR])
                conn.send(("r", msg[-1], volts, truth))
            elif op == "t":
                if mode == "lockstep":
                    advance_plant(s, p, u, n_hw)
            elif op == "reset":
                if msg[1] is not None:
                    rng = np.random.default_rng(int(msg[1]))
                K.reset_state(s, p, 0.0, 0.0, 0.0)
                t0 = time.perf_counter()
                n_done = 0
                conn.send(("reset", msg[-1]))
            elif op == "status":
                out = dict(stats)
                out.update(t_plant=s[K.S_T], x=s[K.S_X], p_left=s[K.S_PL], p_right=s[K.S_PR],
                           spool_command=u, n_stop_samples=s[K.S_NSTOP])
                conn.send(("status", msg[-1], out))
            elif op == "close":
                volts_in = v_neutral
                u = cal.valve.spool(v_neutral)
                stats["last_volts"] = v_neutral
                conn.send(("closed", msg[-1], dict(stats)))
                break
        except (BrokenPipeError, EOFError, OSError):
            break
    try:
        conn.close()
    except OSError:
        pass


class EmulatedRig(BaseDriver):
    """An emulated rig in a child process (see the module docstring).

    ``plant``: the emulated "true" plant (its ``control_period`` is the emulator's RK4 grid);
    ``calibration``: the sensors' and valve's volts maps (the child applies the inverse of the
    sensors' maps); ``period`` [s]: the hardware loop's control period; ``mode``:
    ``"realtime"`` or ``"lockstep"``; ``seed``: sensor noise; ``reply_timeout`` [s]: a read
    not answered within it raises :class:`HardwareError` (the emulated DAQ timeout);
    ``startup_timeout`` [s]; ``spin`` [s]: see :class:`~pneumatic_env.hardware.driver.LoopTimer`.
    """

    def __init__(self, plant: PlantParams, calibration: Calibration, period: float,
                 mode: str = "realtime", seed: int = 0, reply_timeout: float = 2.0,
                 startup_timeout: float = 120.0, spin: float = 1e-4,
                 watchdog_timeout: float = math.inf) -> None:
        super().__init__(calibration, period, spin)
        #: the emulated card's own watchdog timer [s] (math.inf: none), see _emulator_main
        self.watchdog_timeout = float(watchdog_timeout)
        n = period / plant.control_period
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise HardwareError(
                f"control period {period} s is not a multiple of the emulator's integration "
                f"period {plant.control_period} s"
            )
        if mode not in ("realtime", "lockstep"):
            raise HardwareError(f"emulator mode {mode!r}: 'realtime' or 'lockstep'")
        self.plant = plant
        self.mode = mode
        self.seed = int(seed)
        self.reply_timeout = float(reply_timeout)
        self.startup_timeout = float(startup_timeout)
        self._proc: Any = None
        self._conn: Any = None
        self.pid: int | None = None
        self.final_stats: dict[str, Any] | None = None
        self._seq = 0
        self._t_clock0 = 0.0
        self._n_ticks = 0
        self._plant_offset: float | None = None

    # ---- lifecycle -----------------------------------------------------------------------
    def _open(self) -> None:
        authkey = secrets.token_bytes(32)
        # the platform's local family (AF_UNIX socket / Windows named pipe): no Nagle delay,
        # unlike a TCP socket on 127.0.0.1 (tens of ms per small request)
        listener = Listener(authkey=authkey)
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])  # the directory holding pneumatic_env
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env[_AUTH_ENV] = authkey.hex()
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "pneumatic_env.hardware.emulator", str(listener.address)],
                env=env, stdin=subprocess.DEVNULL,
            )
        except OSError as exc:
            listener.close()
            raise HardwareError(f"could not start the emulator process: {exc}") from exc
        self.pid = self._proc.pid
        accepted: list[Any] = []

        def _accept() -> None:
            try:
                accepted.append(listener.accept())
            except Exception as exc:  # noqa: BLE001 - reported below
                accepted.append(exc)

        th = threading.Thread(target=_accept, daemon=True)
        th.start()
        deadline = time.perf_counter() + self.startup_timeout
        while th.is_alive() and time.perf_counter() < deadline and self._proc.poll() is None:
            th.join(0.05)
        listener.close()  # unblocks a pending accept
        th.join(1.0)
        conn = accepted[0] if accepted and not isinstance(accepted[0], BaseException) else None
        if conn is None:
            code = self._proc.poll()
            self._reap()
            raise HardwareError(
                "emulator process did not connect" + (f" (exit code {code})" if code is not None
                                                       else f" within {self.startup_timeout} s"))
        self._conn = conn
        calib = {
            "p_left": asdict(self.calibration.p_left),
            "p_right": asdict(self.calibration.p_right),
            "x": asdict(self.calibration.x),
            "valve": asdict(self.calibration.valve),
        }
        try:
            conn.send((self.plant.to_dict(), calib, self.period, self.mode, self.seed, self.watchdog_timeout))
            left = max(deadline - time.perf_counter(), 1.0)
            if not conn.poll(left):
                raise HardwareError(f"emulator process not ready within {self.startup_timeout} s")
            msg = conn.recv()
        except (EOFError, OSError) as exc:
            self._reap()
            raise HardwareError(f"emulator process died while starting (exit code {self._proc.poll()})") from exc
        except HardwareError:
            self._reap()
            raise
        if msg[0] != "ready":
            self._reap()
            raise HardwareError(f"emulator process sent {msg!r} instead of 'ready'")

    def _dead(self, what: str, exc: BaseException | None = None) -> HardwareError:
        code = self._proc.poll() if self._proc is not None else None
        alive = self._proc is not None and code is None
        state = "still running" if alive else f"exited with code {code}"
        return HardwareError(f"emulated rig: {what} ({state}, pid {self.pid})"
                             + (f": {type(exc).__name__}: {exc}" if exc else ""))

    def _send(self, msg: tuple) -> None:
        try:
            self._conn.send(msg)
        except (BrokenPipeError, ConnectionError, EOFError, OSError) as exc:
            raise self._dead("link to the emulator process lost", exc) from exc

    def _request(self, msg: tuple, tag: str, timeout: float) -> tuple:
        """Send ``msg`` with a sequence number; return the reply that carries it.

        Replies to requests abandoned by an exception (a timeout, Ctrl-C) arrive later and are
        dropped here, so a read never returns an older sample than the one it asked for.
        """
        self._seq += 1
        seq = self._seq
        self._send((*msg, seq))
        deadline = time.perf_counter() + timeout
        while True:
            try:
                left = deadline - time.perf_counter()
                if left <= 0 or not self._conn.poll(left):
                    raise self._dead(f"'{tag}' not answered within {timeout * 1e3:.0f} ms (DAQ timeout)")
                rep = self._conn.recv()
            except (EOFError, ConnectionError, OSError) as exc:
                raise self._dead("link to the emulator process lost", exc) from exc
            if rep[0] == tag and rep[1] == seq:
                return rep

    def _read_raw(self) -> tuple[tuple[float, float, float], PlantTruth | None]:
        rep = self._request(("r",), "r", self.reply_timeout)
        return tuple(rep[2]), PlantTruth(*rep[3])  # type: ignore[return-value]

    def _write_raw(self, volts: float) -> None:
        self._send(("w", float(volts)))

    def _tick(self) -> None:
        if self.mode == "lockstep":
            self._send(("t",))
            self._n_ticks += 1

    def start_clock(self) -> float:
        """Anchor the period clock (and the mapping of plant time to the parent's clock)."""
        t = super().start_clock()
        self._t_clock0 = t
        self._n_ticks = 0
        self._plant_offset = None
        return t

    def _sample_time(self, t_before: float, truth: PlantTruth | None) -> float:
        if self.mode == "lockstep":
            # the plant's clock: exactly one control period per tick, whatever the wall did
            return self._t_clock0 + self._n_ticks * self.period
        # the state read is exactly the plant's state at t_plant; stamping it with the plant
        # clock (mapped once onto perf_counter) keeps dt between samples exact even when this
        # process is pre-empted between the child's answer and the stamp
        assert truth is not None
        if self._plant_offset is None:
            self._plant_offset = t_before - truth.t_plant
        return truth.t_plant + self._plant_offset

    def reset_plant(self, seed: int | None = None) -> bool:
        """Put the emulated plant back to its initial state (and reseed its noise).

        ``seed``: None (keep the noise stream) or an int in [0, 2**63); anything else is a
        :class:`ConfigError` before the child hears of it (a bad seed must not kill it).
        """
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                                 or not 0 <= int(seed) < 2**63):
            raise ConfigError(f"emulated rig: noise seed {seed!r} must be None or an int in [0, 2**63)")
        with self._lock:
            self._require_open()
            self._request(("reset", seed), "reset", max(self.reply_timeout, 2.0))
            self.last_volts = self.calibration.valve.v_neutral
        return True

    def status(self) -> dict[str, Any]:
        """Return the child's counters and state.

        Writes, reads, non-finite and out-of-range set points received, min/max/last volts
        received, plant time [s], true position [m] and pressures [Pa].
        """
        with self._lock:
            self._require_open()
            return dict(self._request(("status",), "status", max(self.reply_timeout, 2.0))[2])

    def _close(self) -> None:
        if self._proc is None:
            return
        try:
            if self._conn is not None and self._proc.poll() is None:
                rep = self._request(("close",), "closed", 2.0)
                self.final_stats = dict(rep[2])
        except HardwareError:
            pass
        self._reap()

    def _reap(self) -> None:
        """Wait for the child; terminate, then kill it if it does not exit."""
        proc = self._proc
        if proc is None:
            return
        try:
            proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            proc.terminate()
            try:
                proc.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5.0)
        if self._conn is not None:
            try:
                self._conn.close()
            except OSError:
                pass

    @property
    def process_alive(self) -> bool:
        """Whether the child process is running."""
        return self._proc is not None and self._proc.poll() is None


def _child_main(argv: list[str]) -> None:  # pragma: no cover - runs in the child
    authkey = bytes.fromhex(os.environ.pop(_AUTH_ENV))
    conn = Client(argv[0], authkey=authkey)
    plant, calib, hw_period, mode, seed, watchdog_timeout = conn.recv()
    _emulator_main(conn, plant, calib, hw_period, mode, seed, watchdog_timeout)


if __name__ == "__main__":  # pragma: no cover - the child process
    from pneumatic_env.hardware.emulator import _child_main as _main  # the package's copy

    _main(sys.argv[1:])
