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

**Hardware watchdog.** Where the device has one (``ni.watchdog: auto`` or ``on``), a DAQmx
``WatchdogTask`` on the device is configured with the valve channel's expiration state =
``v_neutral`` volts and timeout = ``safety.watchdog_timeout``; every write resets its timer.
If the program stops writing (SIGKILL, a crash of the interpreter, a hang holding the GIL, a
PC that freezes but keeps the card powered), the *card* sets the valve to neutral, with no
software involved.  An expiry seen at the next write is cleared; if the loop was commanding a
non-neutral set point at the time, that write raises :class:`HardwareError` (the environment
latches a fault).  A power loss of the PC or card is not covered: the e-stop must act.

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
                 spin: float = 1e-4, nidaqmx_module: ModuleType | Any | None = None,
                 watchdog_timeout: float = 0.05) -> None:
        super().__init__(calibration, period, spin)
        self.channels = channels
        self._nidaqmx = nidaqmx_module
        self._ai: Any = None
        self._ao: Any = None
        self._wd: Any = None
        self._daq_error: type[BaseException] = Exception
        self.watchdog_timeout = float(watchdog_timeout)
        #: whether the card's hardware watchdog guards the valve output
        self.hardware_watchdog = False
        #: why it does not ('' when it does, or when ``ni.watchdog: off``)
        self.hardware_watchdog_error = ""
        #: hardware watchdog expiries seen (and cleared) so far
        self.hardware_watchdog_expiries = 0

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
            self._open_watchdog(ni)
            self._ai = ni.Task("pneumatic_force_sensors")
            for phys in (ch.p_left, ch.p_right, ch.x):
                self._ai.ai_channels.add_ai_voltage_chan(phys, terminal_config=term,
                                                         min_val=ch.ai_min, max_val=ch.ai_max)
            self._ai.start()
        except Exception as exc:  # noqa: BLE001 - any DAQmx/config failure: clean up, report
            self._close()
            raise self._error("could not open the tasks", exc) from exc

    def _open_watchdog(self, ni: Any) -> None:
        """Configure the device's watchdog timer: valve to v_neutral on expiry (see the module)."""
        ch = self.channels
        if ch.watchdog == "off":
            return
        device = ch.watchdog_device or ch.valve.split("/")[0]
        wd = None
        try:
            wd = ni.system.WatchdogTask(device, timeout=self.watchdog_timeout)
            state = ni.system.watchdog.AOExpirationState(
                physical_channel=ch.valve, expiration_state=self.calibration.valve.v_neutral,
                output_type=ni.constants.WatchdogAOExpirState.VOLTAGE)
            wd.cfg_watchdog_ao_expir_states([state])
            wd.start()
        except Exception as exc:  # noqa: BLE001 - a device without a watchdog timer, or a driver error
            if wd is not None:
                try:
                    wd.close()
                except Exception:  # noqa: BLE001, S110
                    pass
            err = self._error(f"hardware watchdog on {device} (timeout {self.watchdog_timeout * 1e3:.0f} ms)", exc)
            if ch.watchdog == "on":
                raise err from exc
            import warnings

            self.hardware_watchdog_error = str(err)
            warnings.warn(f"{err}; continuing with the software watchdog only: a killed or hung program "
                          "leaves the valve at its last command (set ni.watchdog: off to silence this)",
                          RuntimeWarning, stacklevel=3)
            return
        self._wd = wd
        self.hardware_watchdog = True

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
        wd = self._wd
        if wd is not None:
            try:
                expired = bool(wd.expired)
                if expired:
                    wd.clear_expiration()
            except Exception as exc:  # noqa: BLE001
                raise self._error("hardware watchdog status", exc) from exc
            if expired:
                self.hardware_watchdog_expiries += 1
                if self.last_volts != self.calibration.valve.v_neutral:
                    raise HardwareError(
                        f"hardware watchdog expired: the loop did not write the valve for "
                        f"{self.watchdog_timeout * 1e3:.0f} ms while it held {self.last_volts:.3f} V; the "
                        "card set it to neutral. Find the stall (a long agent step, a debugger, a hung "
                        "host), then rearm() and reset()")
        try:
            self._ao.write(float(volts))
            if wd is not None:
                wd.reset_timer()
        except Exception as exc:  # noqa: BLE001
            raise self._error(f"write of {volts:.3f} V to {self.channels.valve}", exc) from exc

    def _close(self) -> None:
        for task in (self._wd, self._ai, self._ao):
            if task is None:
                continue
            for op in ("stop", "close"):
                try:
                    getattr(task, op)()
                except Exception:  # noqa: BLE001, S110 - close every task whatever happens
                    pass
        self._ai = self._ao = self._wd = None
