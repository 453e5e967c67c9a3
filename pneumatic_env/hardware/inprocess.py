"""An in-process emulated rig: the emulator's plant and protocol without its child process.

:class:`InProcessRig` answers the driver protocol of
:class:`~pneumatic_env.hardware.driver.RigDriver` like
:class:`~pneumatic_env.hardware.emulator.EmulatedRig` in ``lockstep`` mode, in this process and
without wall-clock pacing (:class:`FreeRunTimer`): for tests, benchmarks and ``hardware excite
--in-process``.
"""

from __future__ import annotations

import time

import numpy as np

from .. import kernel as K
from ..exceptions import HardwareError
from ..params import PlantParams
from .driver import BaseDriver, Calibration, PlantTruth

__all__ = ["FreeRunTimer", "InProcessRig"]


class FreeRunTimer:
    """A loop clock that never waits (a lock-step plant's time is the tick count)."""

    def __init__(self, period: float) -> None:
        self.period = period

    def start(self) -> float:
        """Return now [s]."""
        return time.perf_counter()

    def wait(self) -> tuple[float, float]:
        """Return (now [s], lateness 0) at once."""
        return time.perf_counter(), 0.0


class InProcessRig(BaseDriver):
    """The emulated rig's plant in this process, in lock-step and unpaced (tests, benchmarks).

    The same volts-level protocol as :class:`~pneumatic_env.hardware.emulator.EmulatedRig` in
    ``lockstep`` mode (valve volts through the calibration, noisy quantized sensors answered in
    volts, saturated to the sensors' range), without the child process and the wall clock: one
    ``wait_period`` advances the plant by one control period.  ``plant`` is the "true" plant
    (its ``control_period`` the RK4 grid, a divisor of ``period``).
    """

    def __init__(self, plant: PlantParams, calibration: Calibration, period: float, seed: int = 0) -> None:
        super().__init__(calibration, period, 0.0)
        n = period / plant.control_period
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise HardwareError(f"period {period} s is not a multiple of the plant's {plant.control_period} s")
        self.plant = plant
        self._p = plant.to_array()
        self._s = np.zeros(K.N_STATE)
        self._n = int(round(n))
        self._rng = np.random.default_rng(seed)
        self._u = 0.0
        self._t = 0.0
        self.timer = FreeRunTimer(period)  # type: ignore[assignment]
        K.reset_state(self._s, self._p, 0.0, 0.0, 0.0)

    def _open(self) -> None:
        K.reset_state(self._s, self._p, 0.0, 0.0, 0.0)

    def _close(self) -> None:
        pass

    def _write_raw(self, volts: float) -> None:
        self._u = self.calibration.valve.spool(volts)

    def _tick(self) -> None:
        umax = self._p[K.P_UMAX]
        u = min(max(self._u, -umax), umax)
        for _ in range(self._n):
            K.rk4_period(self._s, u, self._p)
        self._t += self.period

    def _read_raw(self) -> tuple[tuple[float, float, float], PlantTruth | None]:
        s, p, c = self._s, self._p, self.calibration
        nz = self._rng.standard_normal(3)
        K.measure(s, p, nz[0], nz[1], nz[2], True)
        volts = (c.p_left.to_volts(s[K.S_PLM]), c.p_right.to_volts(s[K.S_PRM]), c.x.to_volts(s[K.S_XM]))
        spool = s[K.S_SP] if self.plant.valve_order > 0 else self._u
        truth = PlantTruth(s[K.S_T], s[K.S_PL], s[K.S_PR], s[K.S_X], s[K.S_V], spool, s[K.S_ALPHA_T],
                           s[K.S_BETA_T], p[K.P_SL] * s[K.S_PL] - p[K.P_SR] * s[K.S_PR])
        return volts, truth

    def _sample_time(self, t_before: float, truth: PlantTruth | None) -> float:
        return self._t
