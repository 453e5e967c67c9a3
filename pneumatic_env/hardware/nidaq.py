"""NI-DAQmx backend on the official ``nidaqmx`` package (``pip install pneumatic-force[hardware]``).

Two on-demand (software-timed) tasks: one analog-input task with the three sensor channels
(``task.ai_channels.add_ai_voltage_chan``), read one sample per channel per control period
with ``task.read(timeout=...)``; one analog-output task with the valve channel
(``task.ao_channels.add_ao_voltage_chan``, range = the valve calibration's [v_min, v_max]),
written with ``task.write(volts)``.  Both tasks are started once, so each read/write is a
single driver call.  The loop is paced in software (:class:`~.driver.LoopTimer`): the
``nidaqmx`` Python API offers no wait-for-next-sample-clock for a hardware-timed
single-point loop, and a general-purpose OS gives no hard real-time guarantee anyway (the
paper ran its 100 us loop on an xPC Target real-time kernel).  Expect a usable loop at
about 1 ms on a quiet PC and watch ``info["period_achieved"]``, ``info["jitter"]`` and
``info["overruns"]``.

Every DAQmx error (including a read timeout, DAQmx error -200284) becomes a
:class:`~pneumatic_env.exceptions.HardwareError` naming the channel and the DAQmx code; the
environment then drives the valve to neutral and latches the fault.

Note on neutral: the MPYE-5's neutral is **5 V, not 0 V**.  The analog output keeps its last
value when the task closes (this driver writes neutral first), but at power-up or device reset
an NI analog output is typically 0 V: the valve fully open one way.  Power the valve only
after the driver is open, through the e-stop circuit (``docs/hardware.md``).
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from ..exceptions import HardwareError
from .config import NiChannels
from .driver import BaseDriver, Calibration, PlantTruth

__all__ = ["NiDaqDriver", "import_nidaqmx"]

#: DAQmx error code of a read timeout ("Some or all of the samples requested have not yet
#: been acquired").
DAQMX_READ_TIMEOUT = -200284


def import_nidaqmx() -> ModuleType:
    """Import ``nidaqmx`` or raise a :class:`HardwareError` that says how to install it."""
    try:
        import nidaqmx
    except ImportError as exc:
        raise HardwareError(
            "the NI backend needs the official 'nidaqmx' package: pip install 'pneumatic-force[hardware]' "
            "(or pip install nidaqmx), and the NI-DAQmx driver from NI on the rig's PC"
        ) from exc
    return nidaqmx


class NiDaqDriver(BaseDriver):
    """An NI-DAQmx card: three analog inputs (p_left, p_right, x) and one analog output (valve).

    ``channels``: physical channel names and input settings; ``calibration``: volts maps;
    ``period`` [s]: control period; ``spin`` [s]: timer busy-wait; ``nidaqmx_module``: the
    module to use (default: ``import nidaqmx``; tests pass a fake with the same Task API).
    """

    def __init__(self, channels: NiChannels, calibration: Calibration, period: float,
                 spin: float = 1e-4, nidaqmx_module: ModuleType | Any | None = None) -> None:
        super().__init__(calibration, period, spin)
        self.channels = channels
        self._nidaqmx = nidaqmx_module
        self._ai: Any = None
        self._ao: Any = None
        self._daq_error: type[BaseException] = Exception

    def _error(self, what: str, exc: BaseException) -> HardwareError:
        code = getattr(exc, "error_code", None)
        if code == DAQMX_READ_TIMEOUT:
            what = f"{what}: DAQ read timeout after {self.channels.read_timeout * 1e3:.1f} ms"
        tag = f" (DAQmx error {code})" if code is not None else ""
        return HardwareError(f"NI-DAQmx {what}{tag}: {exc}")

    def _open(self) -> None:
        ni = self._nidaqmx if self._nidaqmx is not None else import_nidaqmx()
        self._daq_error = getattr(getattr(ni, "errors", None), "DaqError", Exception)
        ch = self.channels
        valve = self.calibration.valve
        try:
            term = ni.constants.TerminalConfiguration[ch.terminal]
            self._ao = ni.Task("pneumatic_force_valve")
            self._ao.ao_channels.add_ao_voltage_chan(ch.valve, min_val=valve.v_min, max_val=valve.v_max)
            self._ao.start()
            self._ao.write(valve.v_neutral)
            self._ai = ni.Task("pneumatic_force_sensors")
            for phys in (ch.p_left, ch.p_right, ch.x):
                self._ai.ai_channels.add_ai_voltage_chan(phys, terminal_config=term,
                                                         min_val=ch.ai_min, max_val=ch.ai_max)
            self._ai.start()
        except Exception as exc:  # noqa: BLE001 - any DAQmx/config failure: clean up, report
            self._close()
            raise self._error("could not open the tasks", exc) from exc

    def _read_raw(self) -> tuple[tuple[float, float, float], PlantTruth | None]:
        try:
            data = self._ai.read(timeout=self.channels.read_timeout)
        except Exception as exc:  # noqa: BLE001 - DaqError or a driver crash
            raise self._error(f"read of {self.channels.p_left}, {self.channels.p_right}, {self.channels.x}", exc) from exc
        try:
            v = tuple(float(x) for x in data)
        except (TypeError, ValueError) as exc:
            raise HardwareError(f"NI-DAQmx read returned {data!r}, expected 3 voltages") from exc
        if len(v) != 3:
            raise HardwareError(f"NI-DAQmx read returned {len(v)} values, expected 3 (p_left, p_right, x)")
        return v, None  # type: ignore[return-value]

    def _write_raw(self, volts: float) -> None:
        try:
            self._ao.write(float(volts))
        except Exception as exc:  # noqa: BLE001
            raise self._error(f"write of {volts:.3f} V to {self.channels.valve}", exc) from exc

    def _close(self) -> None:
        for task in (self._ai, self._ao):
            if task is None:
                continue
            for op in ("stop", "close"):
                try:
                    getattr(task, op)()
                except Exception:  # noqa: BLE001, S110 - close every task whatever happens
                    pass
        self._ai = self._ao = None
