"""The hardware side: the same environment interface on a real (or emulated) rig.

* :mod:`.driver`: the driver protocol (volts in, volts out, loop clock) and calibration;
* :mod:`.nidaq`: NI-DAQmx backend (optional ``nidaqmx`` package);
* :mod:`.emulator`: the simulation model in a separate real-time process, same protocol;
* :mod:`.safety`: envelope, fault latch, watchdog, neutral at exit and on SIGTERM;
* :mod:`.loop`: the control loop that fills the simulation's state row from the sensors;
* :mod:`.config`: YAML presets in ``configs/hardware/``;
* :mod:`.env`: ``PneumaticForceHardware-v0``.

Read ``docs/hardware.md`` before connecting a rig: software limits are no substitute for a
hardware emergency stop and a pressure relief valve.
"""

from __future__ import annotations

from typing import Any

from .config import HardwareConfig, load_hardware_config, make_hardware_config
from .driver import (
    BaseDriver,
    Calibration,
    LoopTimer,
    RigDriver,
    SensorCalibration,
    SensorSample,
    ValveCalibration,
)
from .safety import SafetyLimits

__all__ = [
    "BaseDriver",
    "Calibration",
    "HardwareConfig",
    "LoopTimer",
    "RigDriver",
    "SafetyLimits",
    "SensorCalibration",
    "SensorSample",
    "ValveCalibration",
    "load_hardware_config",
    "make_driver",
    "make_hardware_config",
]


def make_driver(hw: HardwareConfig, nidaqmx_module: Any = None) -> BaseDriver:
    """Build the driver ``hw.driver`` names, configured from ``hw`` (not opened yet)."""
    if hw.driver == "emulated":
        from .emulator import EmulatedRig

        e = hw.emulator
        return EmulatedRig(hw.emulated_plant(), hw.calibration, hw.control_period, mode=e.mode,
                           seed=e.seed, reply_timeout=e.reply_timeout,
                           startup_timeout=e.startup_timeout, spin=hw.timer_spin,
                           watchdog_timeout=hw.safety.watchdog_timeout)
    from .nidaq import NiDaqDriver

    return NiDaqDriver(hw.ni, hw.calibration, hw.control_period, spin=hw.timer_spin,
                       nidaqmx_module=nidaqmx_module, watchdog_timeout=hw.safety.watchdog_timeout)
