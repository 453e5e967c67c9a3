"""The hardware environment: interface parity with the simulation, the emulated rig, the
NI-DAQmx backend against a fake of the nidaqmx task API, and the safety layer under injected
faults.  Tests that start the emulator process keep their episodes to about a second.
"""

from __future__ import annotations

import enum
import inspect
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from recording_rig import RECORDING_RIG, assert_opened_then_neutral, run_rig

import pneumatic_env  # noqa: F401 - registers the ids
from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as K
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.env import INFO_KEYS, PneumaticForceEnv, check_action
from pneumatic_env.exceptions import ActionError, ConfigError, HardwareError, SafetyFault
from pneumatic_env.hardware import make_driver
from pneumatic_env.hardware.config import load_hardware_config, make_hardware_config
from pneumatic_env.hardware.driver import (
    BaseDriver,
    Calibration,
    LoopTimer,
    PlantTruth,
    SensorCalibration,
    ValveCalibration,
)
from pneumatic_env.hardware.emulator import EmulatedRig, advance_plant
from pneumatic_env.hardware.env import HARDWARE_INFO_KEYS, PneumaticForceHardwareEnv
from pneumatic_env.hardware.loop import HARDWARE_INFO_EXTRAS, ingest_sample
from pneumatic_env.hardware.nidaq import DAQMX_READ_TIMEOUT, NiDaqDriver
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceEnv
from pneumatic_env.rollout import simulate

ROOT = Path(__file__).resolve().parents[1]
NEUTRAL = 5.0
SINE = Reference(kind="sine", amplitude=90.0, frequency=1.0)


# ---------------------------------------------------------------------------------------
# fakes
class FakeRig(BaseDriver):
    """The plant in-process behind the driver protocol, lock-step, with fault injection.

    ``writes`` records every raw set point that reached the "valve"; ``read_error`` (an
    exception) is raised by the next read; ``volts_override`` {channel index: volts} replaces
    readings; ``read_delay`` [s] makes each read slow (loop overruns).
    """

    def __init__(self, hw: Any, seed: int = 0) -> None:
        super().__init__(hw.calibration, hw.control_period, spin=hw.timer_spin)
        self.plant = hw.emulated_plant()
        self.p = self.plant.to_array()
        self.s = np.zeros(K.N_STATE)
        K.reset_state(self.s, self.p, 0.0, 0.0, 0.0)
        self.n_per = round(hw.control_period / self.plant.control_period)
        self.u = 0.0
        self.writes: list[float] = []
        self.rng = np.random.default_rng(seed)
        self.read_error: BaseException | None = None
        self.volts_override: dict[int, float] = {}
        self.read_delay = 0.0
        self.n_close = 0
        self.t0 = 0.0
        self.k = 0

    def _open(self) -> None:
        pass

    def _close(self) -> None:
        self.n_close += 1

    def _write_raw(self, volts: float) -> None:
        self.writes.append(volts)
        self.u = self.calibration.valve.spool(volts)

    def _tick(self) -> None:
        advance_plant(self.s, self.p, self.u, self.n_per)

    def start_clock(self) -> float:
        self.t0 = super().start_clock()
        self.k = 0
        return self.t0

    def wait_period(self) -> tuple[float, float]:
        out = super().wait_period()
        self.k += 1
        return out

    def _sample_time(self, t_before: float, truth: PlantTruth | None) -> float:
        return self.t0 + self.k * self.period

    def _read_raw(self) -> tuple[tuple[float, float, float], PlantTruth | None]:
        if self.read_error is not None:
            exc, self.read_error = self.read_error, None
            raise exc
        if self.read_delay:
            time.sleep(self.read_delay)
        s, p, c = self.s, self.p, self.calibration
        nz = self.rng.standard_normal(3)
        K.measure(s, p, nz[0], nz[1], nz[2], True)
        v = [c.p_left.to_volts(s[K.S_PLM]), c.p_right.to_volts(s[K.S_PRM]), c.x.to_volts(s[K.S_XM])]
        for i, val in self.volts_override.items():
            v[i] = val
        truth = PlantTruth(s[K.S_T], s[K.S_PL], s[K.S_PR], s[K.S_X], s[K.S_V], s[K.S_SP],
                           s[K.S_ALPHA_T], s[K.S_BETA_T], p[K.P_SL] * s[K.S_PL] - p[K.P_SR] * s[K.S_PR])
        return (v[0], v[1], v[2]), truth

    def reset_plant(self, seed: int | None = None) -> bool:
        K.reset_state(self.s, self.p, 0.0, 0.0, 0.0)
        self.rng = np.random.default_rng(seed)
        return True


class FakeDaqError(Exception):
    """Mirrors ``nidaqmx.errors.DaqError(message, error_code, task_name='')``."""

    def __init__(self, message: str, error_code: int, task_name: str = "") -> None:
        super().__init__(message)
        self.error_code = error_code


TerminalConfiguration = enum.Enum("TerminalConfiguration",
                                  {"RSE": 10083, "NRSE": 10078, "DIFF": 10106, "PSEUDO_DIFF": 12529, "DEFAULT": -1})


class _FakeAI:
    def __init__(self, task: FakeTask) -> None:
        self.task = task

    def add_ai_voltage_chan(self, physical_channel: str, name_to_assign_to_channel: str = "",
                            terminal_config: Any = TerminalConfiguration.DEFAULT, min_val: float = -5.0,
                            max_val: float = 5.0, units: Any = None, custom_scale_name: str = "") -> None:
        self.task.ai.append(dict(physical_channel=physical_channel, terminal_config=terminal_config,
                                 min_val=min_val, max_val=max_val))


class _FakeAO:
    def __init__(self, task: FakeTask) -> None:
        self.task = task

    def add_ao_voltage_chan(self, physical_channel: str, name_to_assign_to_channel: str = "",
                            min_val: float = -10.0, max_val: float = 10.0, units: Any = None,
                            custom_scale_name: str = "") -> None:
        self.task.ao.append(dict(physical_channel=physical_channel, min_val=min_val, max_val=max_val))


class FakeTask:
    """The subset of ``nidaqmx.Task`` the backend uses, recording every call."""

    instances: list[FakeTask] = []
    volts = [2.5, 2.5, 5.0]  # what the AI channels read [V]
    read_error: BaseException | None = None

    def __init__(self, new_task_name: str = "") -> None:
        self.name = new_task_name
        self.ai: list[dict] = []
        self.ao: list[dict] = []
        self.written: list[float] = []
        self.calls: list[str] = []
        self.read_timeouts: list[float] = []
        self.ai_channels = _FakeAI(self)
        self.ao_channels = _FakeAO(self)
        FakeTask.instances.append(self)

    def start(self) -> None:
        self.calls.append("start")

    def stop(self) -> None:
        self.calls.append("stop")

    def close(self) -> None:
        self.calls.append("close")

    def read(self, number_of_samples_per_channel: Any = None, timeout: float = 10.0) -> list[float]:
        self.read_timeouts.append(timeout)
        if FakeTask.read_error is not None:
            exc, FakeTask.read_error = FakeTask.read_error, None
            raise exc
        return list(FakeTask.volts)

    def write(self, data: Any, auto_start: Any = None, timeout: float = 10.0) -> int:
        if "close" in self.calls:
            raise FakeDaqError("task closed", -200088)
        self.written.append(float(data))
        for ch in self.ao:
            FakeWatchdogTask.outputs[ch["physical_channel"]] = float(data)
        return 1


class FakeAOExpirationState:
    """Mirrors ``nidaqmx.system.watchdog.AOExpirationState``."""

    def __init__(self, physical_channel: str, expiration_state: float, output_type: Any) -> None:
        self.physical_channel = physical_channel
        self.expiration_state = expiration_state
        self.output_type = output_type


WatchdogAOExpirState = enum.Enum("WatchdogAOExpirState", {"VOLTAGE": 10322, "CURRENT": 10134, "NO_CHANGE": 10160})


class FakeWatchdogTask:
    """A DAQmx watchdog timer: if not reset within ``timeout`` after start, it expires and sets
    every configured analog output to its expiration state (on the card, without the host).

    The fake evaluates the timer when it is looked at (``expired``, :meth:`poll`), which is
    when a test or the driver observes the output.  ``supported = False`` models a device
    without a watchdog timer (E-series): the constructor raises a DaqError.
    """

    instances: list[FakeWatchdogTask] = []
    outputs: dict[str, float] = {}  # what each AO channel puts out [V]
    supported = True

    def __init__(self, device_name: str, task_name: str = "", timeout: float = 10, grpc_options: Any = None) -> None:
        if not FakeWatchdogTask.supported:
            raise FakeDaqError(f"device {device_name} has no watchdog timer (fake)", -200000)
        self.device_name, self.timeout = device_name, float(timeout)
        self.states: list[FakeAOExpirationState] = []
        self.calls: list[str] = []
        self._started = False
        self._expired = False
        self._last = time.perf_counter()
        FakeWatchdogTask.instances.append(self)

    def cfg_watchdog_ao_expir_states(self, expiration_states: list) -> list:
        self.states = list(expiration_states)
        return self.states

    def start(self) -> None:
        self.calls.append("start")
        self._started, self._last = True, time.perf_counter()

    def reset_timer(self) -> None:
        self.poll()
        self._last = time.perf_counter()

    def poll(self) -> None:
        if self._started and not self._expired and time.perf_counter() - self._last > self.timeout:
            self._expired = True
            for st in self.states:
                FakeWatchdogTask.outputs[st.physical_channel] = st.expiration_state

    @property
    def expired(self) -> bool:
        self.poll()
        return self._expired

    def clear_expiration(self) -> None:
        self.calls.append("clear_expiration")
        self._expired = False
        self._last = time.perf_counter()

    def stop(self) -> None:
        self.calls.append("stop")
        self._started = False

    def close(self) -> None:
        self.calls.append("close")
        self._started = False


def fake_nidaqmx() -> SimpleNamespace:
    """A module object with the nidaqmx names the backend uses."""
    FakeTask.instances = []
    FakeTask.volts = [2.5, 2.5, 5.0]
    FakeTask.read_error = None
    FakeWatchdogTask.instances, FakeWatchdogTask.outputs, FakeWatchdogTask.supported = [], {}, True
    return SimpleNamespace(Task=FakeTask,
                           constants=SimpleNamespace(TerminalConfiguration=TerminalConfiguration,
                                                     WatchdogAOExpirState=WatchdogAOExpirState),
                           errors=SimpleNamespace(DaqError=FakeDaqError),
                           system=SimpleNamespace(WatchdogTask=FakeWatchdogTask,
                                                  watchdog=SimpleNamespace(AOExpirationState=FakeAOExpirationState)))


def _tasks() -> tuple[FakeTask, FakeTask]:
    ao = next(t for t in FakeTask.instances if t.ao)
    ai = next(t for t in FakeTask.instances if t.ai)
    return ai, ao


def fake_env(base: Any = None, **overrides: Any) -> tuple[PneumaticForceHardwareEnv, FakeRig]:
    """The hardware env on a :class:`FakeRig`.  The watchdog waits 1 s unless a test sets it:
    a shared, loaded host can stall a test for more than the preset's 50 ms.
    """
    safety = {"watchdog_timeout": 1.0, **overrides.pop("safety", {})}
    hw = make_hardware_config("emulated", safety=safety, **overrides)
    drv = FakeRig(hw)
    return PneumaticForceHardwareEnv(hw, driver=drv, base=base), drv


def _pid_gone(pid: int) -> bool:
    """True when ``pid`` no longer runs (gone, or a zombie nobody reaped yet)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] in ("Z", "X")
    except FileNotFoundError:
        return True


def _emulator_children() -> list[int]:
    """Pids of live emulator processes whose parent is this test process (Linux /proc)."""
    out = []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            stat = (d / "stat").read_text()
            cmd = (d / "cmdline").read_bytes()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[-1].split()
        if int(fields[1]) == os.getpid() and b"pneumatic_env.hardware.emulator" in cmd and fields[0] != "Z":
            out.append(int(d.name))
    return out


@pytest.fixture(autouse=True, scope="module")
def _no_emulator_left_behind() -> Any:
    """Every test of this module must leave no emulator process running."""
    yield
    if Path("/proc/self/stat").exists():
        deadline = time.time() + 5.0
        while _emulator_children() and time.time() < deadline:
            time.sleep(0.05)
        assert _emulator_children() == []


# ---------------------------------------------------------------------------------------
# interface parity with the simulation
def test_spaces_and_info_keys_identical_to_the_simulation() -> None:
    sim = PneumaticForceEnv("paper_rig")
    res = ResidualForceEnv("paper_rig")
    hw, _ = fake_env()
    hwr, _ = fake_env(base="design1")
    try:
        assert hw.action_space == sim.action_space
        assert hw.observation_space == sim.observation_space
        assert hwr.action_space == res.action_space
        assert hwr.observation_space == res.observation_space
        _, si = sim.reset(seed=0)
        so = sim.step(np.zeros(1, np.float32))[4]
        _, ri = hw.reset(seed=0)
        step_info = hw.step(np.zeros(1, np.float32))[4]
        assert tuple(step_info) == HARDWARE_INFO_KEYS
        assert set(so) == set(INFO_KEYS)
        assert set(INFO_KEYS) <= set(step_info)
        assert set(step_info) - set(INFO_KEYS) == set(HARDWARE_INFO_EXTRAS)
        assert set(si) - set(INFO_KEYS) == set(ri) - set(HARDWARE_INFO_KEYS) == {"plant", "reference"}
        for k in INFO_KEYS:  # same kind of value under every shared key
            assert isinstance(step_info[k], bool) == isinstance(so[k], bool), k
            assert isinstance(float(step_info[k]), float)
        assert gym.spec("PneumaticForceHardware-v0").nondeterministic is True
    finally:
        for e in (sim, res, hw, hwr):
            e.close()


def test_observation_reuses_fill_obs_and_residual_layout() -> None:
    env, drv = fake_env(base="design1")
    try:
        obs, info = env.reset(seed=0, options={"reference": SINE})
        for _ in range(30):
            obs, _, _, _, info = env.step(np.zeros(1, np.float32))
        cfg = env.config
        assert obs[0] == pytest.approx(info["force_measured"] / cfg.force_scale, abs=1e-6)
        assert obs[1] == pytest.approx(info["force_ref"] / cfg.force_scale, abs=1e-6)
        assert obs[5] == pytest.approx(info["p_left_measured"] / cfg.pressure_scale, abs=1e-6)
        assert obs[7] == pytest.approx(2 * info["x_measured"] / env.plant.stroke - 1, abs=1e-6)
        assert obs[10] == pytest.approx(info["u_base"] / env.plant.spool_max, abs=1e-6)
        assert info["u_base"] != 0.0 and info["u_residual"] == 0.0
        assert info["u_applied"] == pytest.approx(info["u_base"])
        # the emulated truth is reported; the measured force sits within the sensor noise
        assert abs(info["force_true"] - info["force_measured"]) < 5.0
    finally:
        env.close()


def test_real_rig_reports_nan_for_the_true_values() -> None:
    env, _ = _ni_env()
    try:
        _, info = env.reset(seed=0)
        for k in ("force_true", "p_left", "p_right", "x", "v", "spool", "alpha", "beta"):
            assert math.isnan(info[k]), k
        for k in ("force_measured", "p_left_measured", "x_measured", "v_filtered"):
            assert math.isfinite(info[k]), k
    finally:
        env.close()


def test_velocity_filter_matches_kernel_measure() -> None:
    hw = make_hardware_config("emulated")
    p = hw.plant.replace(pressure_noise=0.0, position_noise=0.0, pressure_quantum=0.0,
                         position_quantum=0.0).to_array()
    r = SINE.to_array()
    a, b = np.zeros(40), np.zeros(40)
    xs = 0.25 + 0.01 * np.sin(np.linspace(0, 3, 30))
    a[K.S_X] = xs[0]
    K.measure(a, p, 0.0, 0.0, 0.0, True)
    a[K.S_VF] = 0.0
    ingest_sample(b, p, r, 3e5, 3e5, xs[0], 0.0, hw.control_period, True)
    for x in xs[1:]:
        a[K.S_X] = x
        K.measure(a, p, 0.0, 0.0, 0.0, False)
        ingest_sample(b, p, r, 3e5, 3e5, x, 0.0, hw.control_period, False)
        assert b[K.S_VF] == pytest.approx(a[K.S_VF], rel=1e-12, abs=1e-15)


def test_check_action_matches_the_simulation() -> None:
    """The hardware loop applies the simulation's one action rule (the same function)."""
    from pneumatic_env.env import check_action as sim_check_action

    assert check_action is sim_check_action
    for a, want in ((np.array([0.3], np.float32), (float(np.float32(0.3)), False)), (0.5, (0.5, False)),
                    ([2.0], (1.0, True)), (np.array([-3.0]), (-1.0, True)), (np.float32(1.0), (1.0, False))):
        assert check_action(a) == want
    for bad in (np.array([np.nan]), [np.inf], np.zeros(2), [[0.1]]):
        with pytest.raises(ActionError):
            check_action(bad)


def test_gymnasium_and_sb3_checkers() -> None:
    from gymnasium.utils import env_checker as C
    from gymnasium.utils.passive_env_checker import (
        env_reset_passive_checker,
        env_step_passive_checker,
    )
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env, _ = fake_env()
    try:
        C.check_reset_return_type(env)
        C.check_reset_seed_determinism(env)
        C.check_reset_options(env)
        env_reset_passive_checker(env)
        env_step_passive_checker(env, env.action_space.sample())
        C.check_returned_data_not_reused(env)
        sb3_check(env)
    finally:
        env.close()


# ---------------------------------------------------------------------------------------
# calibration and configuration
def test_calibration_maps() -> None:
    sde = SensorCalibration(1e5, 101325.0)
    assert sde.to_si(0.0) == 101325.0 and sde.to_si(10.0) == pytest.approx(1.101325e6)
    assert sde.to_volts(sde.to_si(3.7)) == pytest.approx(3.7)
    assert sde.to_volts(2e6) == 10.0 and sde.to_volts(0.0) == 0.0  # saturates like the sensor
    assert sde.plausible(10.2) and not sde.plausible(10.3) and not sde.plausible(-0.5)
    pot = SensorCalibration(0.05)
    assert pot.to_si(10.0) == pytest.approx(0.5)
    v = ValveCalibration(spool_max=0.002)
    assert v.volts(0.0) == 5.0 and v.volts(0.002) == 10.0 and v.volts(-0.002) == 0.0
    assert v.volts(0.001) == 7.5 and v.volts(1.0) == 10.0 and v.volts(-1.0) == 0.0
    for u in np.linspace(-0.002, 0.002, 9):
        assert v.spool(v.volts(u)) == pytest.approx(u, abs=1e-15)
    inv = ValveCalibration(spool_max=0.002, invert=True)
    assert inv.volts(0.002) == 0.0 and inv.spool(10.0) == -0.002
    asym = ValveCalibration(v_neutral=5.2, spool_max=0.002)
    assert asym.volts(0.0) == 5.2 and asym.volts(0.002) == 10.0 and asym.volts(-0.002) == 0.0
    with pytest.raises(HardwareError, match="not finite"):
        v.volts(math.nan)
    with pytest.raises(ConfigError):
        ValveCalibration(v_neutral=11.0)
    with pytest.raises(ConfigError):
        SensorCalibration(0.0)


def test_presets_load_and_bad_configs_are_refused(tmp_path: Path) -> None:
    emu = load_hardware_config("emulated")
    ni = load_hardware_config("paper_rig_ni")
    assert emu.driver == "emulated" and ni.driver == "ni"
    for hw in (emu, ni):
        assert hw.plant.control_period == hw.control_period == 1e-3
        assert hw.calibration.p_left.gain == 1e5 and hw.calibration.x.gain == 0.05
        assert hw.calibration.valve.v_neutral == 5.0
        assert hw.calibration.valve.spool_max == hw.plant.spool_max
    assert ni.ni.p_left == "Dev1/ai0" and ni.ni.valve == "Dev1/ao0"
    assert emu.emulated_plant().control_period == 1e-4
    with pytest.raises(ConfigError, match="unknown key"):
        make_hardware_config("emulated", safety={"pressure_mx": 1.0})
    with pytest.raises(ConfigError, match="unknown hardware env argument"):
        make_hardware_config("emulated", bogus=1)
    with pytest.raises(ConfigError, match="integration_period"):
        make_hardware_config("emulated", control_period=1.05e-3)
    with pytest.raises(ConfigError, match="watchdog_action"):
        make_hardware_config("emulated", safety={"watchdog_action": "ignore"})
    bad = tmp_path / "bad.yaml"
    bad.write_text("default:\n  driver: emulated\n  calibration:\n    p_left: {gain: '1e5'}\n")
    with pytest.raises(ConfigError, match="gain"):
        load_hardware_config(bad)
    bad.write_text("default:\n  randomize: {mass: [0.2, 0.4]}\n")
    with pytest.raises(ConfigError, match="cannot be randomized"):
        load_hardware_config(bad)
    with pytest.raises(ConfigError, match="no such file"):
        load_hardware_config("no_such_rig")


def test_loop_timer_paces_and_reanchors() -> None:
    t = LoopTimer(2e-3, spin=2e-4)
    t0 = t.start()
    ticks = [t.wait()[0] for _ in range(5)]
    assert ticks[0] - t0 >= 2e-3 and ticks[-1] - t0 >= 10e-3
    time.sleep(0.01)
    tick, late = t.wait()
    assert late > 5e-3  # reported once...
    tick2, late2 = t.wait()
    assert tick2 - tick >= 2e-3 - 1e-9  # ...then the schedule restarts from the late tick


# ---------------------------------------------------------------------------------------
# safety: command guards
def test_nan_and_out_of_range_commands_never_reach_the_valve() -> None:
    env, drv = fake_env()
    try:
        env.reset(seed=0)
        env.step(np.array([0.4], np.float32))
        assert drv.writes[-1] == pytest.approx(7.0)
        for bad in (np.array([np.nan], np.float32), np.array([np.inf]), np.array([-np.inf])):
            with pytest.raises(ActionError):
                env.step(bad)
            assert drv.writes[-1] == NEUTRAL  # an invalid action drives the valve to neutral
        _, _, _, _, info = env.step(np.array([7.0], np.float32))
        assert info["action_clipped"] and drv.writes[-1] == 10.0 and info["valve_volts"] == 10.0
        _, _, _, _, info = env.step(np.array([-7.0], np.float32))
        assert drv.writes[-1] == 0.0 and info["u_applied"] == -env.plant.spool_max
        # the driver's own guard, whatever calls it
        with pytest.raises(HardwareError, match="non-finite"):
            drv.write_volts(math.nan)
        assert drv.writes[-1] == NEUTRAL
        assert drv.write_volts(1e9) == 10.0 and drv.write_volts(-3.0) == 0.0
        assert all(math.isfinite(v) and 0.0 <= v <= 10.0 for v in drv.writes)
    finally:
        env.close()


def test_residual_command_is_clipped_to_the_valve_range() -> None:
    env, drv = fake_env(base="design1")
    try:
        env.reset(seed=0, options={"reference": SINE})
        for _ in range(20):
            _, _, _, _, info = env.step(np.array([1.0], np.float32))
            assert abs(info["u_applied"]) <= env.plant.spool_max
            assert info["u_residual"] == pytest.approx(0.2 * env.plant.spool_max)
        assert all(0.0 <= v <= 10.0 for v in drv.writes)
    finally:
        env.close()


# ---------------------------------------------------------------------------------------
# safety: envelope, latch, re-arm
def test_envelope_violation_neutral_latch_and_rearm() -> None:
    env, drv = fake_env()
    try:
        env.reset(seed=0)
        env.step(np.array([0.5], np.float32))
        drv.volts_override = {0: 6.0}  # 701 kPa in the left chamber > 650 kPa
        with pytest.raises(SafetyFault, match="pressure p_left"):
            env.step(np.array([0.5], np.float32))
        assert drv.writes[-1] == NEUTRAL
        n = len(drv.writes)
        with pytest.raises(SafetyFault, match="latched"):
            env.step(np.array([0.5], np.float32))
        with pytest.raises(SafetyFault, match="latched"):
            env.reset()
        assert len(drv.writes) == n  # a latched env writes nothing
        with pytest.raises(SafetyFault, match="cannot re-arm"):
            env.unwrapped.rearm()
        drv.volts_override = {}
        env.unwrapped.rearm()
        with pytest.raises(gym.error.ResetNeeded):
            env.step(np.zeros(1, np.float32))
        env.reset()
        env.step(np.array([0.1], np.float32))
        # implausible sensor voltage (broken wire), force limit, stroke margin
        for override, match in (({2: -1.0}, "sensor x"), ({0: 5.0, 1: 0.0}, "force"),
                                ({2: 0.2}, "stroke margin")):
            drv.volts_override = override
            with pytest.raises(SafetyFault, match=match):
                env.step(np.zeros(1, np.float32))
            assert drv.writes[-1] == NEUTRAL
            drv.volts_override = {}
            env.unwrapped.rearm()
            env.reset()
    finally:
        env.close()


def test_reset_refuses_a_rig_outside_the_envelope() -> None:
    env, drv = fake_env()
    try:
        drv.volts_override = {2: 9.9}  # 0.495 m: against the right end stop
        with pytest.raises(SafetyFault, match="stroke margin"):
            env.reset(seed=0)
        assert drv.writes[-1] == NEUTRAL
    finally:
        env.close()


# ---------------------------------------------------------------------------------------
# safety: watchdog and overruns
def test_watchdog_fires_when_the_agent_stops_stepping() -> None:
    env, drv = fake_env(safety={"watchdog_timeout": 0.05})
    try:
        env.reset(seed=0)
        time.sleep(0.15)  # neutral command: nothing is stale, no trip
        _, _, _, _, info = env.step(np.array([0.6], np.float32))
        assert info["watchdog_trips"] == 0 and drv.writes[-1] == pytest.approx(8.0)
        time.sleep(0.2)  # > watchdog_timeout = 50 ms
        assert drv.writes[-1] == NEUTRAL
        with pytest.raises(SafetyFault, match="watchdog"):
            env.step(np.array([0.6], np.float32))
        env.unwrapped.rearm()
        env.reset()
        _, _, _, _, info = env.step(np.array([0.6], np.float32))
        assert info["fault"] == "" and info["watchdog_trips"] == 1
    finally:
        env.close()


def test_watchdog_neutral_mode_counts_and_continues() -> None:
    env, drv = fake_env(safety={"watchdog_action": "neutral", "watchdog_timeout": 0.02})
    try:
        env.reset(seed=0)
        env.step(np.array([-0.6], np.float32))
        time.sleep(0.1)
        assert drv.writes[-1] == NEUTRAL
        _, _, _, _, info = env.step(np.array([-0.6], np.float32))
        assert info["watchdog_trips"] == 1 and info["fault"] == ""
    finally:
        env.close()


def test_overruns_are_counted_and_terminate_the_episode() -> None:
    env, drv = fake_env(safety={"max_overruns": 3, "overrun_tolerance": 2.0})
    try:
        env.reset(seed=0)
        env.step(np.zeros(1, np.float32))
        _, _, term, _, info = env.step(np.zeros(1, np.float32))
        assert not term and info["period_achieved"] > 0.0
        drv.read_delay = 5e-3  # each period now ends > 2 periods late
        terms = []
        for _ in range(6):
            _, _, term, _, info = env.step(np.array([0.3], np.float32))
            terms.append(term)
            if term:
                break
        assert terms[-1] and info["overruns"] == 4  # terminated as the count passed 3
        assert "overruns" in info["fault"] and drv.writes[-1] == NEUTRAL
        assert info["jitter"] > 3e-3 and info["period_achieved"] > 4e-3
        with pytest.raises(gym.error.ResetNeeded):
            env.step(np.zeros(1, np.float32))
        drv.read_delay = 0.0
        _, info = env.reset()
        assert info["overruns"] == 0 and info["fault"] == ""
    finally:
        env.close()


def test_any_exception_drives_neutral_and_latches() -> None:
    env, drv = fake_env(base="design1")
    try:
        env.reset(seed=0, options={"reference": SINE})
        env.step(np.array([0.5], np.float32))
        drv.read_error = KeyboardInterrupt()
        with pytest.raises(KeyboardInterrupt):
            env.step(np.array([0.5], np.float32))
        assert drv.writes[-1] == NEUTRAL
        with pytest.raises(SafetyFault, match="KeyboardInterrupt"):
            env.step(np.zeros(1, np.float32))
    finally:
        env.close()


def test_close_is_idempotent_and_final() -> None:
    env, drv = fake_env()
    env.reset(seed=0)
    env.step(np.array([0.5], np.float32))
    env.close()
    env.close()
    assert drv.writes[-1] == NEUTRAL and drv.n_close == 1 and not drv.is_open
    with pytest.raises(HardwareError, match="not open"):
        env.step(np.array([0.5], np.float32))
    assert drv.writes[-1] == NEUTRAL


# ---------------------------------------------------------------------------------------
# the NI-DAQmx backend against a fake of the nidaqmx Task API
def _ni_env(**overrides: Any) -> tuple[PneumaticForceHardwareEnv, SimpleNamespace]:
    ni = fake_nidaqmx()
    env = PneumaticForceHardwareEnv("paper_rig_ni", nidaqmx_module=ni, settle_time=0.0, **overrides)
    return env, ni


def test_ni_backend_channels_calibration_and_close() -> None:
    env, _ = _ni_env()
    try:
        ai, ao = _tasks()
        assert [c["physical_channel"] for c in ai.ai] == ["Dev1/ai0", "Dev1/ai1", "Dev1/ai2"]
        assert all(c["terminal_config"] is TerminalConfiguration.RSE for c in ai.ai)
        assert all((c["min_val"], c["max_val"]) == (-10.0, 10.0) for c in ai.ai)
        assert ao.ao == [dict(physical_channel="Dev1/ao0", min_val=0.0, max_val=10.0)]
        assert "start" in ai.calls and "start" in ao.calls
        assert ao.written and ao.written[0] == NEUTRAL  # neutral is the first value ever written
        FakeTask.volts = [3.0, 2.0, 5.0]
        _, info = env.reset(seed=0)
        assert info["p_left_measured"] == pytest.approx(3e5 + 101325.0)
        assert info["p_right_measured"] == pytest.approx(2e5 + 101325.0)
        assert info["x_measured"] == pytest.approx(0.25)
        assert info["force_measured"] == pytest.approx(4.9e-4 * 1e5)
        _, _, _, _, info = env.step(np.array([-0.5], np.float32))
        assert ao.written[-1] == pytest.approx(2.5) and info["valve_volts"] == pytest.approx(2.5)
        assert ai.read_timeouts[-1] == 0.01
    finally:
        env.close()
    assert ao.written[-1] == NEUTRAL
    assert ai.calls[-2:] == ["stop", "close"] and ao.calls[-2:] == ["stop", "close"]
    env.close()  # idempotent: no second write to a closed task
    assert ao.written[-1] == NEUTRAL


def test_ni_read_timeout_drives_neutral_and_raises_clearly() -> None:
    env, _ = _ni_env()
    try:
        ai, ao = _tasks()
        env.reset(seed=0)
        env.step(np.array([0.8], np.float32))
        assert ao.written[-1] == pytest.approx(9.0)
        FakeTask.read_error = FakeDaqError("Some or all of the samples requested have not yet been acquired.",
                                           DAQMX_READ_TIMEOUT)
        with pytest.raises(HardwareError, match=r"DAQ read timeout.*-200284"):
            env.step(np.array([0.8], np.float32))
        assert ao.written[-1] == NEUTRAL
        with pytest.raises(SafetyFault, match="timeout"):
            env.step(np.array([0.8], np.float32))
        FakeTask.read_error = FakeDaqError("device removed", -50405)
        with pytest.raises(HardwareError, match="-50405"):
            env.unwrapped.rearm()
        env.unwrapped.rearm()
        env.reset()
        env.step(np.array([0.8], np.float32))
        assert ao.written[-1] == pytest.approx(9.0)
    finally:
        env.close()


def test_ni_malformed_read_is_a_hardware_error() -> None:
    env, _ = _ni_env()
    try:
        ai, ao = _tasks()
        env.reset(seed=0)
        FakeTask.volts = [1.0, math.nan, 2.0]
        with pytest.raises(HardwareError, match="non-finite"):
            env.step(np.array([0.2], np.float32))
        assert ao.written[-1] == NEUTRAL
    finally:
        env.close()


def test_ni_missing_package_gives_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "nidaqmx", None)
    hw = load_hardware_config("paper_rig_ni")
    drv = NiDaqDriver(hw.ni, hw.calibration, hw.control_period)
    with pytest.raises(HardwareError, match=r"pip install"):
        drv.open()
    drv.close()


def test_fake_matches_the_real_nidaqmx_signatures() -> None:
    nidaqmx = pytest.importorskip("nidaqmx")
    from nidaqmx.task.collections import AIChannelCollection, AOChannelCollection

    def names(f: Any) -> list[str]:
        return list(inspect.signature(f).parameters)

    assert names(_FakeAI.add_ai_voltage_chan) == names(AIChannelCollection.add_ai_voltage_chan)
    assert names(_FakeAO.add_ao_voltage_chan) == names(AOChannelCollection.add_ao_voltage_chan)
    for m in ("read", "write", "start", "stop", "close"):
        assert names(getattr(FakeTask, m)) == names(getattr(nidaqmx.Task, m)), m
    assert names(FakeDaqError.__init__) == names(nidaqmx.errors.DaqError.__init__)
    assert {m.name for m in TerminalConfiguration} == {m.name for m in nidaqmx.constants.TerminalConfiguration}
    # the hardware watchdog timer the NI backend configures (nidaqmx.system.WatchdogTask)
    from nidaqmx.system.watchdog import AOExpirationState, WatchdogTask

    for m in ("__init__", "cfg_watchdog_ao_expir_states", "start", "reset_timer", "clear_expiration", "stop", "close"):
        assert names(getattr(FakeWatchdogTask, m)) == names(getattr(WatchdogTask, m)), m
    assert isinstance(WatchdogTask.expired, property) and isinstance(FakeWatchdogTask.expired, property)
    assert names(FakeAOExpirationState) == names(AOExpirationState)
    assert WatchdogAOExpirState.VOLTAGE.value == nidaqmx.constants.WatchdogAOExpirState.VOLTAGE.value
    assert nidaqmx.system.WatchdogTask is WatchdogTask and nidaqmx.system.watchdog.AOExpirationState is AOExpirationState


# ---------------------------------------------------------------------------------------
# the emulated rig (a separate process)
def _track_sine_with_design1(mode: str) -> tuple[float, dict, EmulatedRig, dict]:
    env = gym.make("PneumaticForceHardware-v0", config="emulated", emulator={"mode": mode},
                   safety={"max_overruns": 10**6, "watchdog_timeout": 1.0})
    drv = env.unwrapped.driver
    try:
        _, info = env.reset(seed=0, options={"reference": SINE})
        ctrl = Design1(nominal=env.unwrapped.plant).controller()
        errs, t = [], []
        for _ in range(1500):
            _, _, term, _, info = env.step(ctrl.action(info))
            assert not term
            errs.append(info["force_error"])
            t.append(info["time"])
        st = drv.status()
    finally:
        env.close()
        env.close()
    e = np.array(errs)[np.array(t) >= 0.5]
    return float(np.sqrt(np.mean(e**2))), info, drv, st


def _check_emulator_after(info: dict, drv: EmulatedRig, st: dict) -> None:
    assert abs(info["force_true"] - info["force_measured"]) < 5.0
    assert st["n_nonfinite"] == 0 and st["n_out_of_range"] == 0
    assert 0.0 <= st["v_min_seen"] and st["v_max_seen"] <= 10.0
    assert not drv.process_alive and drv.final_stats is not None
    assert drv.final_stats["last_volts"] == NEUTRAL
    assert _pid_gone(drv.pid)


def test_design1_tracks_a_sine_on_the_emulated_rig() -> None:
    """Design 1, unchanged (its ControllerState reads the measured info keys), on the emulated
    rig in lock-step: the loop, volts, calibration and safety run in real time, the plant
    advances one period per loop period (so a loaded host cannot wreck the trajectory).
    """
    rms, info, drv, st = _track_sine_with_design1("lockstep")
    # Design 1 in simulation at 1 ms: 0.75 N rms; no control at all: ~64 N rms
    assert rms < 1.5, rms
    assert st["t_plant"] == pytest.approx(1.5, abs=1e-6)
    _check_emulator_after(info, drv, st)


@pytest.mark.slow
def test_design1_tracks_a_sine_on_the_realtime_emulated_rig() -> None:
    """The same in real time: the plant follows the wall clock.  Marked slow because it needs
    a host that is not overloaded (a stall of hundreds of ms with the valve open is a real
    runaway, which the safety layer then stops).
    """
    rms, info, drv, st = _track_sine_with_design1("realtime")
    assert rms < 5.0, rms
    assert st["t_plant"] == pytest.approx(info["time"], abs=0.2)  # the plant follows the wall clock
    _check_emulator_after(info, drv, st)


def test_lockstep_emulator_reproduces_the_simulation() -> None:
    """The whole hardware stack on a lock-step, noise-free emulator gives the trajectory of
    ``simulate()`` with the same plant at the same 1 ms period (base Design 1, zero residual).
    """
    quiet = {"pressure_noise": 0.0, "position_noise": 0.0}
    env = PneumaticForceHardwareEnv("emulated", base="design1",
                                    emulator={"mode": "lockstep", "plant": quiet},
                                    safety={"max_overruns": 10**6, "watchdog_timeout": 1.0})
    try:
        env.reset(seed=0, options={"reference": SINE})
        fm = [env.step(np.zeros(1, np.float32))[4]["force_measured"] for _ in range(800)]
    finally:
        env.close()
    plant = env.hw.plant.replace(**quiet, substeps=40)
    run = simulate(plant, SINE, Design1(nominal=env.hw.plant), duration=0.8, noise=False)
    ref = run.column("force_measured")
    assert np.max(np.abs(np.array(fm) - ref)) < 1e-6  # measured: identical to the last bit


def test_killed_emulator_makes_step_raise_and_leaves_no_orphan() -> None:
    env = PneumaticForceHardwareEnv("emulated", safety={"max_overruns": 10**6, "watchdog_timeout": 0.1})
    drv = env.driver
    assert isinstance(drv, EmulatedRig)
    try:
        env.reset(seed=0)
        env.step(np.array([0.5], np.float32))
        # the watchdog reaches the emulated valve too
        time.sleep(0.2)
        assert drv.status()["last_volts"] == NEUTRAL
        env.unwrapped.rearm()
        env.reset()
        env.step(np.zeros(1, np.float32))  # neutral: a host stall cannot trip the watchdog here
        # a reply to an abandoned request (e.g. a read interrupted by Ctrl-C) is never taken
        # for the answer to a later one
        t_now = drv.status()["t_plant"]
        drv._send(("r", -1))
        time.sleep(0.1)
        assert drv.read().truth.t_plant >= t_now + 0.09
        pid = drv.pid
        os.kill(pid, signal.SIGKILL)
        drv._proc.wait(timeout=5)
        with pytest.raises(HardwareError, match="emulat"):
            env.step(np.array([0.2], np.float32))
        with pytest.raises(SafetyFault, match="latched"):
            env.step(np.array([0.2], np.float32))
    finally:
        env.close()
        env.close()
    assert _pid_gone(pid) and not drv.process_alive


def test_emulator_exits_when_its_parent_is_killed() -> None:
    code = """
        import sys, time
        from pneumatic_env.hardware.env import PneumaticForceHardwareEnv
        env = PneumaticForceHardwareEnv("emulated")
        print(env.driver.pid, flush=True)
        time.sleep(60)
    """
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT)
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], env=env, stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        child = int(line)
        assert not _pid_gone(child)
        proc.kill()
        proc.wait(timeout=10)
        deadline = time.time() + 10
        while not _pid_gone(child) and time.time() < deadline:
            time.sleep(0.05)
        assert _pid_gone(child)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.parametrize("ending", ["sigterm", "exit"])
def test_neutral_on_sigterm_and_at_exit(tmp_path: Path, ending: str) -> None:
    end = "os.kill(os.getpid(), signal.SIGTERM)\ntime.sleep(5)\n" if ending == "sigterm" else "print('bye')\n"
    proc, lines = run_rig(tmp_path, RECORDING_RIG + end)
    assert_opened_then_neutral(proc, lines)
    if ending == "sigterm":
        assert proc.returncode == -signal.SIGTERM
    else:
        assert proc.returncode == 0


def test_make_driver_picks_the_backend() -> None:
    emu = make_driver(load_hardware_config("emulated"))
    ni = make_driver(load_hardware_config("paper_rig_ni"), nidaqmx_module=fake_nidaqmx())
    assert isinstance(emu, EmulatedRig) and isinstance(ni, NiDaqDriver)
    assert not emu.is_open and not ni.is_open
    emu.close()
    ni.close()
    assert isinstance(Calibration(), Calibration)


def test_cli_read_and_first_run_on_the_emulated_rig(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    import argparse

    import yaml

    from pneumatic_env.hardware import cli

    data = yaml.safe_load((ROOT / "configs" / "hardware" / "emulated.yaml").read_text())
    data["default"]["emulator"]["mode"] = "lockstep"
    data["default"]["safety"]["watchdog_timeout"] = 1.0
    data["default"]["safety"]["max_overruns"] = 10**6
    cfg = tmp_path / "rig.yaml"
    cfg.write_text(yaml.safe_dump(data))
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    assert cli.main(parser.parse_args(["read", "--config", str(cfg), "--seconds", "0.2"])) == 0
    out = capsys.readouterr().out
    assert "200 samples" in out and "envelope: OK" in out and "354." in out  # 354.5 kPa at rest
    csv = tmp_path / "run.csv"
    args = parser.parse_args(["run", "--config", str(cfg), "--seconds", "1.2", "--amplitude", "40",
                              "--t-start", "0.5", "--csv", str(csv)])
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    rms = float(out.split("rms ")[1].split(" N")[0])
    assert rms < 1.5, out
    tr = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert tr.shape == (1200, 8) and np.all((tr[:, 4] >= 0) & (tr[:, 4] <= 10))
    with pytest.raises(ConfigError, match="seconds"):
        cli.main(parser.parse_args(["run", "--config", str(cfg), "--seconds", "0"]))


def test_frame_skip_reward_and_render() -> None:
    """An agent step holds its action for ``frame_skip`` periods; the reward is the
    simulation's formula; ``render`` draws the trace.
    """
    env, drv = fake_env(frame_skip=5, action_rate_penalty=0.5)
    env.render_mode = "rgb_array"
    try:
        _, info0 = env.reset(seed=0, options={"reference": SINE})
        n0 = len(drv.writes)
        _, r, _, _, info = env.step(np.array([0.2], np.float32))
        assert info["time"] - info0["time"] == pytest.approx(5e-3, abs=1e-9)  # the fake's clock
        assert drv.writes[n0:] == [pytest.approx(6.0)] * 5
        assert r < 0
        img = env.render()
        assert img is not None and img.ndim == 3 and img.shape[2] == 3
    finally:
        env.close()
    env, _ = fake_env(action_rate_penalty=0.5)
    try:
        env.reset(seed=0, options={"reference": SINE})
        _, r, _, _, info = env.step(np.array([0.2], np.float32))
        a = float(np.float32(0.2))
        assert r == pytest.approx(-(info["force_error"] ** 2) / 10.0**2 - 0.5 * a * a, rel=1e-12)
    finally:
        env.close()


def test_model_rate_and_beta_estimate_reach_the_hardware_observation() -> None:
    """env.base_obs='model_rate' and env.beta_estimate run on the rig through the same loop rule:
    obs[10] is Design 1's model force rate, the last entry the online estimate; a Design 2
    base is refused for them.
    """
    env, _ = fake_env(base="design1", base_obs="model_rate", beta_estimate=True,
                      safety={"max_overruns": 10**6})  # a loaded host overruns; not what is tested
    try:
        assert env.observation_space.shape == (12,)
        assert env.observation_names[10] == "model_force_rate" and env.observation_names[-1] == "beta_ratio_estimate"
        obs, info = env.reset(seed=0, options={"reference": SINE})
        est = []
        for _ in range(400):
            obs, _, _, _, info = env.step(np.zeros(1, np.float32))
            est.append(float(obs[-1]))
        s = env.loop.s
        assert obs[10] == pytest.approx(s[CL.X_RMODEL] / env.config.force_rate_scale, abs=1e-6)
        assert obs[-1] == pytest.approx(s[CL.X_BRATIO], abs=1e-6) and s[CL.X_RMODEL] != 0.0
        assert len(set(est)) > 10 and all(math.log10(0.1) <= e <= 1.0 for e in est)
    finally:
        env.close()
    with pytest.raises(ConfigError, match="Design 1"):
        fake_env(base="design2", beta_estimate=True)


def test_rate_limits_and_the_next_jump_reach_the_hardware_observation() -> None:
    """env.rate_limits and env.jump_preview on the rig: the loop's laws.rate_limits slots, then
    the next jump (none on a sine); the rate limits are refused on a Design 2 base.
    """
    env, _ = fake_env(base="design1", beta_estimate=True, rate_limits=True, jump_preview=0.04,
                      safety={"max_overruns": 10**6})  # a loaded host overruns; not what is tested
    try:
        assert env.observation_names[-4:] == ("force_rate_up_max", "force_rate_down_max", "next_jump", "next_jump_time")
        obs, _ = env.reset(seed=0, options={"reference": SINE})
        for _ in range(200):
            obs, *_ = env.step(np.zeros(1, np.float32))
        s = env.loop.s
        ds = env.config.force_rate_scale
        assert obs[-4] == pytest.approx(s[CL.X_RUP] / ds, rel=1e-5) and obs[-3] == pytest.approx(s[CL.X_RDN] / ds, rel=1e-5)
        assert obs[-4] > 0 and obs[-3] > 0 and obs[-5] == pytest.approx(s[CL.X_BRATIO], abs=1e-6)
        assert obs[-2] == 0.0 and obs[-1] == 1.0                       # a sine: no jump ahead
    finally:
        env.close()
    with pytest.raises(ConfigError, match="rate_limits"):
        fake_env(base="design2", rate_limits=True)
