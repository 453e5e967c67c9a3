"""The recording rig the hardware tests run in a child process (shared by their files).

A child process builds the emulated rig's env on :data:`RECORDER`, a driver that appends every
valve write (volts, one a line) and ``closed`` to the file named by its first argument; the
test ends the child (a signal, an exit) and reads the file back: the last two lines say whether
the valve went neutral (5 V) before the driver closed.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: the child's imports for :data:`RECORDER` and the env
IMPORTS = """\
import os, signal, sys, time
import numpy as np
from pneumatic_env.hardware.config import make_hardware_config
from pneumatic_env.hardware.driver import BaseDriver
from pneumatic_env.hardware.env import PneumaticForceHardwareEnv
"""
#: the recording driver and the emulated rig's config ``hw`` (a watchdog that never trips)
RECORDER = r"""
class Recorder(BaseDriver):
    def __init__(self, hw, path):
        super().__init__(hw.calibration, hw.control_period)
        self.f = open(path, "a", buffering=1)
    def _open(self): pass
    def _close(self): self.f.write("closed\n")
    def _write_raw(self, v): self.f.write(f"{v}\n")
    def _read_raw(self): return (2.5, 2.5, 5.0), None

hw = make_hardware_config("emulated", safety={"watchdog_timeout": 30.0})
"""
#: the env on the recorder, reset, one agent step fully open (10 V)
OPEN_FULLY = """\
env = PneumaticForceHardwareEnv(hw, driver=Recorder(hw, sys.argv[1]))
env.reset(seed=0)
env.step(np.array([1.0], np.float32))
"""
#: a whole child: the rig built in the main thread, the valve opened fully once
RECORDING_RIG = IMPORTS + RECORDER + OPEN_FULLY


def in_function(code: str) -> str:
    """``code`` indented as the body of a function (a rig built in a worker thread)."""
    return textwrap.indent(code, "    ")


def run_rig(tmp_path: Path, code: str, *args: str, **kwargs) -> tuple[subprocess.CompletedProcess, list[str]]:
    """Run ``code`` in a child (the repository on its path, the log file then ``args`` as its arguments).

    Returns the finished process and the lines the recorder wrote.
    """
    log = tmp_path / "writes.txt"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-c", code, str(log), *args], env=env, capture_output=True, text=True,
                          timeout=180, **kwargs)
    return proc, log.read_text().split()


def assert_opened_then_neutral(proc: subprocess.CompletedProcess, lines: list[str]) -> None:
    """The full-open command reached the valve, and neutral was the last word before closing."""
    assert "10.0" in lines, (lines, proc.stderr)
    assert lines[-2:] == ["5.0", "closed"], (lines, proc.stderr)
