"""The hardware control loop: sample -> state row -> command -> valve, with the safety layer.

This is the hardware twin of :func:`pneumatic_env.closed_loop.step_row`.  It fills the same
state row (``kernel.S_*`` and ``closed_loop.X_*`` slots) from the driver's calibrated sensor
sample, so the observation is written by the very same :func:`closed_loop.fill_obs`, the base
controller is the very same jitted law (through
:class:`pneumatic_env.controllers.design1.ControllerState`), and ``info`` carries the same keys.

One control period (``period`` [s]):

1. check the fault latch; compute the command from the latest sample: base controller (if
   any) + residual, or the agent's action alone, clipped to +-u_max, by the simulation's
   jitted rule :func:`closed_loop.control_command` (spool or v residual space);
2. write it (volts through the valve calibration, clamped by the driver), kick the watchdog;
3. wait for the next period tick (overrun if late by more than ``overrun_tolerance``
   periods; not counted for the first period after ``reset()``, whose length is the
   caller's delay between ``reset()`` and ``step()``, not the loop's);
4. read the sensors; update the filtered velocity (differentiate + 1st-order filter, as
   :func:`kernel.measure`, with the *achieved* sample interval), the reference at the
   elapsed wall time, the force error and its integral;
5. check the envelope: a violation writes neutral, latches the fault and raises
   :class:`~pneumatic_env.exceptions.SafetyFault`.

Any exception on the way (DAQ timeout, dead emulator, Ctrl-C) writes neutral and latches
the fault before it propagates.  The loop is framework free (no gymnasium); the env wires it.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from pneumatic_env.controllers.factory import controller_state

from .. import closed_loop as CL
from .. import kernel as K
from ..exceptions import ActionError, ConfigError, HardwareError, SafetyFault
from ..references import Reference, ref_eval
from .config import HardwareConfig
from .driver import RigDriver, SensorSample
from .safety import (
    FaultLatch,
    SafetyMonitor,
    Watchdog,
    register_for_shutdown,
    unregister_for_shutdown,
)

__all__ = ["HardwareLoop", "ingest_sample", "HARDWARE_INFO_EXTRAS", "make_base_controller"]

#: ``info`` keys the hardware env adds to :data:`pneumatic_env.env.INFO_KEYS`.
HARDWARE_INFO_EXTRAS: tuple[str, ...] = (
    "period_achieved", "jitter", "overruns", "watchdog_trips", "fault", "valve_volts", "fallbacks", "fallback",
)
_TWO_PI = 2.0 * math.pi


def ingest_sample(s: np.ndarray, p: np.ndarray, r: np.ndarray, plm: float, prm: float, xm: float,
                  t: float, dt: float, first: bool) -> None:
    """Write a calibrated sample into state row ``s`` (layout ``closed_loop.N_ROW``).

    ``plm``, ``prm`` [Pa absolute], ``xm`` [m] measured at ``t`` [s] since reset, ``dt`` [s]
    after the previous sample.  The velocity filter is :func:`kernel.measure`'s (raw
    derivative of the position through a 1st-order low-pass at ``velocity_filter_frequency``)
    evaluated with the actual ``dt``; the reference, force and error slots as
    ``closed_loop._sample``; the error integral as in ``closed_loop.step_row``.  Plain Python
    around the jitted ``ref_eval`` (a cached jitted wrapper would not see changes in it).
    """
    s[K.S_T] = t
    s[K.S_PLM] = plm
    s[K.S_PRM] = prm
    if first:
        s[K.S_XM_PREV] = xm
        s[K.S_VF] = 0.0
    else:
        vraw = (xm - s[K.S_XM]) / dt
        a = 1.0 - math.exp(-_TWO_PI * p[K.P_FV] * dt)
        s[K.S_VF] += a * (vraw - s[K.S_VF])
        s[K.S_XM_PREV] = s[K.S_XM]
    s[K.S_XM] = xm
    fd, dfd = ref_eval(r, t)
    s[CL.X_FD] = fd
    s[CL.X_DFD] = dfd
    fm = p[K.P_SL] * plm - p[K.P_SR] * prm
    s[CL.X_FM] = fm
    s[CL.X_ERR] = fm - fd
    if not first:
        s[CL.X_IERR] += (fm - fd) * dt


def make_base_controller(base: Any, plant: Any, nominal: Any = None) -> Any:
    """The base controller's :class:`pneumatic_env.controllers.design1.ControllerState` on the rig's ``plant``
    (``None`` for ``base=None``): :func:`pneumatic_env.controllers.factory.controller_state`, the factory's
    rig face (gains kept, the hardware config's plant as the model, Table 2's alpha_n, beta_n,
    then the config's ``nominal`` block).
    """
    return controller_state(base, plant, nominal=nominal)


class HardwareLoop:
    """Control periods on a rig driver (see the module docstring).

    ``driver``: an open-able :class:`~pneumatic_env.hardware.driver.RigDriver`; ``hw``: the
    :class:`~pneumatic_env.hardware.config.HardwareConfig`; ``base``: ``None`` (the agent's
    action is the spool command) or a base controller spec (the residual setting:
    ``u = clip(u_base + residual_scale * u_max * a)`` in the ``"spool"`` residual space, or
    ``residual_scale * a`` [N/s] added to Design 1's virtual input in the ``"v"`` space; the
    rule of :func:`closed_loop.control_command`, as in the simulation).
    """

    def __init__(self, driver: RigDriver, hw: HardwareConfig, base: Any = None,
                 residual_scale: float = 0.2, residual_space: str = "spool") -> None:
        CL.residual_space_code(residual_space, residual_scale)
        if abs(driver.period - hw.control_period) > 1e-12:
            raise ConfigError(f"driver period {driver.period} s != control_period {hw.control_period} s")
        self.driver = driver
        self.hw = hw
        self.plant = hw.plant
        self.p = self.plant.to_array()
        self.period = hw.control_period
        self.valve = driver.calibration.valve
        self.limits = hw.safety
        self.monitor = SafetyMonitor(hw.safety, driver.calibration, self.plant.stroke,
                                     self.plant.area_left, self.plant.area_right)
        self.latch = FaultLatch()
        self.watchdog = Watchdog(hw.safety.watchdog_timeout, self._on_watchdog)
        self.controller = make_base_controller(base, self.plant, hw.env.nominal)
        self._kind = 0 if self.controller is None else int(self.controller.kind)
        self.rate_limits = False  # also write laws.rate_limits every period (set by an env with env.rate_limits)
        self._space = CL.residual_space_code(residual_space, residual_scale, self._kind or 1)
        self._pn0 = self.p.copy()
        self._c0 = np.zeros(CL.N_CTRL)
        self._cs0 = np.zeros(CL.N_CSTATE)
        self.residual_scale = float(residual_scale)
        self.residual_space = residual_space
        self.s = np.full(CL.N_ROW, 0.0)
        self._infobuf = np.empty(CL.N_INFO)
        self.r = np.zeros(1)
        self.umax = self.plant.spool_max
        self.valve_volts = self.valve.v_neutral
        self.overruns = 0
        self.watchdog_trips = 0
        self.fallbacks = 0  # agent steps of the episode whose residual fell back to the base controller
        self.fallback = ""  # why this step's did ('' if it did not)
        self.period_achieved = math.nan
        self.jitter = math.nan
        self.terminated_reason = ""
        self._t0 = 0.0
        self._t_last_tick = 0.0
        self._t_last_sample = 0.0
        self._first_period = True
        self._closed = False
        self._warm_up()

    def _warm_up(self) -> None:
        """Load the jitted functions now, not inside the first control periods."""
        s = np.zeros(CL.N_ROW)
        r = Reference().to_array()
        ingest_sample(s, self.p, r, 1e5, 1e5, 0.1, 0.0, self.period, True)
        ingest_sample(s, self.p, r, 1e5, 1e5, 0.1, self.period, self.period, False)
        if self.controller is not None:
            self.controller.command(3e5, 3e5, 0.25, 0.0, 0.0, 0.0)
            self.controller.reset()
        CL.control_command(s, r, 0.0, 0, 0, 0.0, self._pn0, self._c0, self._cs0, self.period, self.umax)
        # the env's step calls these right after the control periods: compiled now, a first
        # compilation there would stall the valve commands past the watchdog's timeout
        CL.info_dict(s, self.p, False, self._infobuf)
        CL.step_reward(0.0, 1.0, 1.0, 0.0, 0.0)

    # ---- lifecycle -----------------------------------------------------------------------
    def open(self) -> None:
        """Open the driver (valve at neutral), start the watchdog, register shutdown hooks."""
        self.driver.open()
        self.watchdog.start()
        register_for_shutdown(self)

    def close(self) -> None:
        """Neutral, stop the watchdog, close the driver.  Idempotent."""
        if self._closed:
            return
        self._closed = True
        self.watchdog.stop()
        try:
            self.driver.neutral()
        finally:
            self.driver.close()
            unregister_for_shutdown(self)

    def __del__(self) -> None:
        self.emergency_close()

    def emergency_close(self) -> None:
        """Exit/SIGTERM path: neutral and close, never raises."""
        try:
            self.close()
        except Exception:  # noqa: BLE001 - best effort at shutdown
            pass

    # ---- safety helpers ------------------------------------------------------------------
    def _on_watchdog(self) -> None:
        self.driver.neutral()
        self.valve_volts = self.valve.v_neutral
        self.watchdog_trips += 1
        if self.limits.watchdog_action == "fault":
            self.latch.trip(f"watchdog: no new valve command for {self.limits.watchdog_timeout * 1e3:.0f} ms "
                            "(the agent stopped stepping); valve driven to neutral")

    def _fail(self, exc: BaseException) -> None:
        """Neutral and latch, on the way out of an exception."""
        self.driver.neutral()
        self.valve_volts = self.valve.v_neutral
        self.watchdog.kick(False)
        if not isinstance(exc, ActionError):
            self.latch.trip(f"{type(exc).__name__}: {exc}")

    def neutral(self) -> None:
        """Drive the valve to neutral now (best effort)."""
        self.driver.neutral()
        self.valve_volts = self.valve.v_neutral
        self.watchdog.kick(False)

    def _write(self, u: float) -> None:
        volts = self.valve.volts(u)
        written = self.driver.write_volts(volts)
        self.watchdog.kick(written != self.valve.v_neutral)
        self.valve_volts = written
        self.s[K.S_UCMD] = self.valve.spool(written)

    def _ingest(self, sample: SensorSample, first: bool) -> None:
        s = self.s
        dt = sample.t - self._t_last_sample if not first else self.period
        if dt <= 0.0:
            dt = self.period
        self._t_last_sample = sample.t
        ingest_sample(s, self.p, self.r, sample.p_left, sample.p_right, sample.x,
                      sample.t - self._t0, dt, first)
        tr = sample.truth
        if tr is None:
            for i in (K.S_PL, K.S_PR, K.S_X, K.S_V, K.S_SP, K.S_ALPHA_T, K.S_BETA_T):
                s[i] = math.nan
        else:
            s[K.S_PL] = tr.p_left
            s[K.S_PR] = tr.p_right
            s[K.S_X] = tr.x
            s[K.S_V] = tr.v
            s[K.S_SP] = tr.spool
            s[K.S_ALPHA_T] = tr.alpha
            s[K.S_BETA_T] = tr.beta

    def _check(self, sample: SensorSample) -> None:
        reason = self.monitor.check(sample, self.s[K.S_VF])
        if reason is not None:
            self.neutral()
            self.latch.trip(reason)
            raise SafetyFault(f"safety limit: {reason}; valve driven to neutral, fault latched "
                              "(call env.unwrapped.rearm() once the cause is removed)")

    # ---- episode -------------------------------------------------------------------------
    def reset(self, reference: np.ndarray, seed: int | None = None) -> None:
        """Valve neutral, (emulator: plant back to its initial state), settle, first sample.

        Raises :class:`SafetyFault` if a fault is latched or the rig is outside the envelope.
        """
        self.latch.raise_if_tripped("reset()")
        try:
            self._write(0.0)
            if self.hw.driver == "emulated" and self.hw.emulator.reset_plant:
                self.driver.reset_plant(seed)
            if self.hw.settle_time > 0:
                time.sleep(self.hw.settle_time)
            if self.controller is not None:
                self.controller.reset()
            self.r = np.asarray(reference, dtype=np.float64).copy()
            self.s[:] = 0.0
            self._t0 = self.driver.start_clock()
            self._t_last_tick = self._t0
            sample = self.driver.read()
            self._t_last_sample = self._t0
            self._ingest(sample, True)
            self.s[K.S_UCMD] = self.valve.spool(self.valve_volts)
            self.overruns = 0
            self.fallbacks = 0
            self.fallback = ""
            self.period_achieved = math.nan
            self.jitter = math.nan
            self.terminated_reason = ""
            self._check(sample)
        except BaseException as exc:
            self._fail(exc)
            raise
        self._first_period = True

    def run(self, action: float, n: int) -> tuple[float, bool]:
        """Hold ``action`` (in [-1, 1], checked by the caller) for ``n`` control periods.

        Returns (sum of squared force errors [N^2], terminated by the overrun threshold).
        """
        self.latch.raise_if_tripped("step()")
        s = self.s
        umax = self.umax
        tol = self.limits.overrun_tolerance * self.period
        sse = 0.0
        sum_dt = 0.0
        max_dev = 0.0
        try:
            for _ in range(n):
                self.latch.raise_if_tripped("step()")  # the watchdog thread may have tripped it
                ctrl = self.controller
                if ctrl is not None:  # the base controller reads these: a non-finite one is a fault
                    meas = (s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[CL.X_FD], s[CL.X_DFD])
                    if not all(math.isfinite(q) for q in meas):
                        raise ValueError(f"non-finite measurement {meas}")
                    pn, c, cs, dt = ctrl.pn, ctrl.c, ctrl.cs, ctrl.dt
                else:
                    pn, c, cs, dt = self._pn0, self._c0, self._cs0, self.period
                # the simulation's residual rule (pneumatic_env.laws.control_command), not a copy
                u = CL.control_command(s, self.r, action, self._kind, self._space, self.residual_scale,
                                       pn, c, cs, dt, umax)
                if self.rate_limits and self._kind == 1:  # env.rate_limits: read by the observation only
                    CL.rate_limits(s, c, cs, pn)
                if not math.isfinite(u) or not math.isfinite(s[CL.X_UBASE]) or (
                        ctrl is not None and not math.isfinite(ctrl.cs[CL.CS_URAW])):
                    # the law maps a non-finite command to 0 (the simulation's split); on a rig
                    # that would hide a broken controller: a fault, valve neutral
                    raise HardwareError(f"base controller's command turned non-finite "
                                        f"({ctrl.cs[CL.CS_URAW] if ctrl is not None else u!r} m, measurements finite): "
                                        "its gains or model are broken; valve driven to neutral")
                self._write(u)
                t_tick, late = self.driver.wait_period()
                dt_tick = t_tick - self._t_last_tick
                self._t_last_tick = t_tick
                sum_dt += dt_tick
                max_dev = max(max_dev, abs(dt_tick - self.period))
                if late > tol and not self._first_period:
                    self.overruns += 1
                self._first_period = False
                sample = self.driver.read()
                self._ingest(sample, False)
                self._check(sample)
                e = s[CL.X_ERR]
                sse += e * e
        except BaseException as exc:
            self._fail(exc)
            raise
        self.period_achieved = sum_dt / n
        self.jitter = max_dev
        terminated = self.overruns > self.limits.max_overruns
        if terminated:
            self.neutral()
            self.terminated_reason = (f"{self.overruns} loop overruns (> max_overruns = "
                                      f"{self.limits.max_overruns}); valve at neutral")
        return sse, terminated

    def rearm(self, wait: float = 1.0) -> None:
        """Clear a latched fault once a fresh sample is inside the envelope (valve neutral).

        Samples the sensors for up to ``wait`` [s] and re-arms at the first sample inside the
        envelope; if none is, raises :class:`SafetyFault` naming the limit and what to do
        (:func:`rearm_hint`).  The episode must be restarted with ``reset()`` afterwards.
        """
        self.neutral()
        deadline = time.perf_counter() + max(float(wait), 0.0)
        while True:
            sample = self.driver.read()
            reason = self.monitor.check(sample, 0.0)
            if reason is None:
                break
            if time.perf_counter() >= deadline:
                raise SafetyFault(f"cannot re-arm: {reason} (still, after {wait:g} s at neutral). "
                                  f"{rearm_hint(reason)}")
            time.sleep(min(0.01, max(deadline - time.perf_counter(), 0.0)))
        self.latch.clear()

    # ---- outputs -------------------------------------------------------------------------
    @property
    def fault(self) -> str:
        """The latched fault or the termination reason ('' if none)."""
        return self.latch.reason or self.terminated_reason

    def info(self, clipped: bool) -> dict[str, Any]:
        """Return the simulation's ``info`` keys plus :data:`HARDWARE_INFO_EXTRAS`.

        True plant values come from the emulator; they are NaN on a real rig.
        """
        info = CL.info_dict(self.s, self.p, clipped, self._infobuf)
        # a rig's spool is its truth (the emulator's, NaN on a real rig) whatever the model's
        # valve order: the simulation's "the command when valve_order is 0" does not apply
        info["spool"] = self.s[K.S_SP]
        info.update(period_achieved=self.period_achieved, jitter=self.jitter, overruns=self.overruns,
                    watchdog_trips=self.watchdog_trips, fault=self.fault, valve_volts=self.valve_volts,
                    fallbacks=self.fallbacks, fallback=self.fallback)
        return info


def rearm_hint(reason: str) -> str:
    """What to do when the cause of a trip persists with the valve at neutral."""
    if reason.startswith(("force", "pressure")):
        return ("A centred valve seals both chambers, so their pressures (and the force) stay where they are: "
                "vent the chambers (the e-stop's vent valve, or the air off and the exhaust open) until the "
                "reading is inside the limits, or, if the limit is too tight for the task, raise it in the "
                "config's safety: block; then rearm()")
    if reason.startswith("position"):
        return ("Air off (e-stop), move the carriage by hand out of the stroke margin, air on, then rearm(); "
                "on the emulated rig, emulator.reset_plant: true puts the piston back at rearm()")
    if reason.startswith("sensor"):
        return "Check that sensor's wiring and supply (a broken wire reads out of range), then rearm()"
    if reason.startswith("velocity"):
        return "Wait until the carriage is at rest, then rearm()"
    return "Remove the cause, then rearm()"
