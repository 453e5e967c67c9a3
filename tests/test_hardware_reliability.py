"""Hardware reliability: a safe state that does not depend on the host
process, SIGHUP and worker-thread rigs, the config checked as a whole, rearm() that works or
says what to do, and the tests that need a real card (``-m hardware``).
"""

from __future__ import annotations

import os
import re
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from recording_rig import (
    IMPORTS,
    OPEN_FULLY,
    RECORDER,
    assert_opened_then_neutral,
    in_function,
    run_rig,
)
from test_hardware import (
    NEUTRAL,
    FakeTask,
    FakeWatchdogTask,
    WatchdogAOExpirState,
    fake_env,
    fake_nidaqmx,
)

from pneumatic_env.exceptions import ActionError, ConfigError, HardwareError, SafetyFault
from pneumatic_env.hardware.config import make_hardware_config
from pneumatic_env.hardware.env import PneumaticForceHardwareEnv

ROOT = Path(__file__).resolve().parent.parent
A = np.array([0.8], np.float32)


# ---- item 2: the card's own watchdog timer --------------------------------------------------
def _ni_env(**ni: object) -> PneumaticForceHardwareEnv:
    mod = fake_nidaqmx()
    return PneumaticForceHardwareEnv("paper_rig_ni", nidaqmx_module=mod, settle_time=0.0,
                                     safety={"watchdog_timeout": 0.2}, ni=ni) if ni else \
        PneumaticForceHardwareEnv("paper_rig_ni", nidaqmx_module=mod, settle_time=0.0, safety={"watchdog_timeout": 0.2})


def test_ni_configures_the_hardware_watchdog_with_a_neutral_expiration_state() -> None:
    env = _ni_env()
    try:
        (wd,) = FakeWatchdogTask.instances
        assert wd.device_name == "Dev1" and wd.timeout == 0.2 and wd.calls == ["start"]
        (st,) = wd.states
        assert (st.physical_channel, st.expiration_state, st.output_type) == ("Dev1/ao0", NEUTRAL,
                                                                               WatchdogAOExpirState.VOLTAGE)
        assert env.unwrapped.driver.hardware_watchdog
    finally:
        env.close()
    assert wd.calls[-2:] == ["stop", "close"]


def test_the_card_goes_neutral_when_the_program_stops_writing() -> None:
    """A hung/killed host: no software runs (the software watchdog is stopped too)."""
    env = _ni_env()
    try:
        env.reset(seed=0)
        env.step(A)
        assert FakeWatchdogTask.outputs["Dev1/ao0"] == pytest.approx(9.0)
        env.unwrapped.loop.watchdog.stop()  # the process hangs: nothing of ours runs any more
        time.sleep(0.35)
        FakeWatchdogTask.instances[0].poll()  # look at the output, as a voltmeter would
        assert FakeWatchdogTask.outputs["Dev1/ao0"] == NEUTRAL
        with pytest.raises(HardwareError, match="hardware watchdog expired"):
            env.step(A)  # the program wakes up: the stall is reported, the valve stays neutral
        assert FakeWatchdogTask.outputs["Dev1/ao0"] == NEUTRAL
        assert env.unwrapped.driver.hardware_watchdog_expiries >= 1  # (one may be an idle gap at neutral)
    finally:
        env.close()


def test_a_card_without_watchdog_warns_or_refuses() -> None:
    mod = fake_nidaqmx()
    FakeWatchdogTask.supported = False
    with pytest.warns(RuntimeWarning, match="no watchdog timer.*software watchdog only"):
        env = PneumaticForceHardwareEnv("paper_rig_ni", nidaqmx_module=mod, settle_time=0.0)
    assert not env.unwrapped.driver.hardware_watchdog
    env.close()
    mod = fake_nidaqmx()
    FakeWatchdogTask.supported = False
    with pytest.raises(HardwareError, match="hardware watchdog on Dev1"):
        PneumaticForceHardwareEnv("paper_rig_ni", nidaqmx_module=mod, settle_time=0.0, ni={"watchdog": "on"})
    assert all("close" in t.calls for t in FakeTask.instances)  # the tasks were released


def test_the_emulated_rig_has_its_own_watchdog_timer() -> None:
    env = PneumaticForceHardwareEnv("emulated", safety={"watchdog_timeout": 0.2, "max_overruns": 10**6},
                                    emulator={"mode": "lockstep"})
    try:
        env.reset(seed=0)
        env.step(A)
        drv = env.unwrapped.driver
        assert drv.status()["last_volts"] == pytest.approx(9.0)
        env.unwrapped.loop.watchdog.stop()  # the parent hangs
        time.sleep(0.6)
        st = drv.status()
        assert st["last_volts"] == NEUTRAL and st["n_watchdog_expired"] == 1
    finally:
        env.close()


# ---- item 2: signals ------------------------------------------------------------------------
def test_a_rig_built_in_a_worker_thread_goes_neutral_on_sighup(tmp_path: Path) -> None:
    """SIGHUP (a closed terminal) is handled like SIGTERM, also for a rig built in a worker thread."""
    code = IMPORTS + RECORDER + "import threading\ndef work():\n    global env\n" + in_function(OPEN_FULLY) + (
        "t = threading.Thread(target=work)\nt.start(); t.join()\nos.kill(os.getpid(), signal.SIGHUP)\ntime.sleep(5)\n")
    proc, lines = run_rig(tmp_path, code)
    assert_opened_then_neutral(proc, lines)
    assert proc.returncode == -signal.SIGHUP


#: a plain ``import pneumatic_env`` in the main thread, the rig made by gym.make in a worker
#: thread, then the signal of the second argument
_WORKER_THREAD_RIG = """\
import os, signal, sys, threading, time
import numpy as np
import gymnasium as gym
import pneumatic_env  # a plain import, in the main thread: nothing of the hardware package yet

assert "pneumatic_env.hardware" not in sys.modules

def work():
    global env
    from pneumatic_env.hardware.config import make_hardware_config
    from pneumatic_env.hardware.driver import BaseDriver
""" + in_function(RECORDER + OPEN_FULLY.replace(
    "PneumaticForceHardwareEnv(hw, ", 'gym.make("PneumaticForceHardware-v0", config=hw, ')) + """
t = threading.Thread(target=work)
t.start(); t.join()
os.kill(os.getpid(), getattr(signal, sys.argv[2]))
time.sleep(5)
"""


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1"])
def test_a_gym_made_rig_in_a_worker_thread_goes_neutral_on_terminating_signals(tmp_path: Path, sig: str) -> None:
    """After a plain ``import pneumatic_env``, a rig made in a worker thread goes neutral on each signal."""
    proc, lines = run_rig(tmp_path, _WORKER_THREAD_RIG, sig, cwd=tmp_path)
    assert_opened_then_neutral(proc, lines)
    assert proc.returncode == -getattr(signal, sig), proc.stderr
    assert "RuntimeWarning" not in proc.stderr


# ---- item 7: the config as a whole ------------------------------------------------------------
@pytest.mark.parametrize(("preset", "changes", "match"), [
    ("emulated", {"safety": {"watchdog_timeout": 0.001}}, r"shorter than 2 control periods"),
    ("paper_rig_ni", {"safety": {"watchdog_timeout": 5.0}}, r"cross the stroke at velocity_max"),
    ("paper_rig_ni", {"safety": {"overrun_tolerance": 60.0}}, r"not below watchdog_timeout"),
    ("paper_rig_ni", {"safety": {"max_overruns": 10**6}}, r"never end an episode"),
    ("paper_rig_ni", {"safety": {"force_max": 1e4}}, r"can never trip"),
    ("paper_rig_ni", {"safety": {"pressure_max": 5e6}}, r"above the supply"),
    ("emulated", {"calibration": {"p_left": {"gain": 1e5, "offset": 1.01e6}}}, r"calibration.p_left: reads .* at the bottom"),
    ("emulated", {"calibration": {"p_right": {"gain": 100.0, "offset": 101e3}}}, r"below the supply"),
    ("emulated", {"calibration": {"x": {"gain": 50.0}}}, r"calibration.x.*span at most 4 strokes"),
    ("emulated", {"calibration": {"valve": {"v_neutral": 2.0}}}, r"v_neutral=2 V"),
    ("paper_rig_ni", {"ni": {"valve": "Dev1/ai3"}}, r"ni.valve='Dev1/ai3': must be an analog output"),
    ("paper_rig_ni", {"ni": {"x": "Dev1/ao1"}}, r"ni.x='Dev1/ao1': must be an analog input"),
    ("paper_rig_ni", {"ni": {"p_left": "Dev1/ai0:2"}}, r"a channel range or list"),
    ("paper_rig_ni", {"ni": {"p_right": "Dev1/ai1,Dev1/ai4"}}, r"a channel range or list"),
    ("paper_rig_ni", {"ni": {"p_left": "ai0"}}, r"not an NI physical channel name"),
    ("paper_rig_ni", {"ni": {"ai_max": 5.0}}, r"does not cover calibration.p_left's range \[0, 10\] V"),
    ("paper_rig_ni", {"ni": {"ai_min": -1e6}}, r"ni.ai_min=-1000000.0 V: must be a number within \+-10 V"),
    ("paper_rig_ni", {"ni": {"read_timeout": 5.0}}, r"read_timeout=5 s > 1 s"),
    ("paper_rig_ni", {"ni": {"read_timeout": 0.2}}, r"not below safety.watchdog_timeout"),
    ("paper_rig_ni", {"calibration": {"x": {"tolerance": 6.0}}}, r"more than half the sensor's range"),
    ("emulated", {"emulator": {"reply_timeout": 1e9}}, r"reply_timeout=1e\+09 s > 60 s"),
    ("emulated", {"emulator": {"startup_timeout": 1e7}}, r"startup_timeout=1e\+07 s > 3600 s"),
])
def test_inconsistent_hardware_configs_are_refused(preset: str, changes: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        make_hardware_config(preset, **changes)


def test_the_emulated_rig_may_switch_loose_limits_off_for_tests() -> None:
    make_hardware_config("emulated", safety={"watchdog_timeout": 30.0, "max_overruns": 10**6})


# ---- item 7: rearm ----------------------------------------------------------------------------
def _tripped_by_force() -> tuple[PneumaticForceHardwareEnv, object]:
    env, drv = fake_env(emulator={"reset_plant": False}, safety={"force_max": 100.0})
    env.reset(seed=0)
    drv.volts_override = {0: 5.0, 1: 2.0}  # 3 bar difference: 147 N
    with pytest.raises(SafetyFault, match="force"):
        env.step(A)
    return env, drv


def test_rearm_says_what_to_do_when_the_cause_persists() -> None:
    env, drv = _tripped_by_force()
    try:
        t0 = time.perf_counter()
        with pytest.raises(SafetyFault, match=r"cannot re-arm: force.*after 0.2 s at neutral.*vent the chambers"):
            env.unwrapped.rearm(wait=0.2)
        assert time.perf_counter() - t0 >= 0.2
        assert drv.writes[-1] == NEUTRAL
    finally:
        env.close()


def test_rearm_works_once_the_condition_clears() -> None:
    env, drv = _tripped_by_force()
    try:
        threading.Timer(0.15, lambda: drv.volts_override.clear()).start()  # the operator vents
        env.unwrapped.rearm(wait=3.0)
        env.reset()
        env.step(np.array([0.0], np.float32))
    finally:
        env.close()


# ---- item 8: what needs a real card -------------------------------------------------------------
@pytest.mark.hardware
def test_real_card_opens_reads_and_goes_neutral() -> None:
    """Needs an NI card wired as docs/hardware.md and PNEUMATIC_FORCE_RIG=<your config.yaml>;
    the valve's 24 V off (e-stop pressed) for safety.  Run with ``python -m pytest -m hardware``.
    """
    cfg = os.environ.get("PNEUMATIC_FORCE_RIG")
    if not cfg:
        pytest.fail("set PNEUMATIC_FORCE_RIG to your rig's hardware config (driver: ni)")
    env = PneumaticForceHardwareEnv(cfg)
    try:
        assert env.unwrapped.hw.driver == "ni"
        drv = env.unwrapped.driver
        s = drv.read()
        assert all(np.isfinite(s.volts))
        assert drv.hardware_watchdog or drv.hardware_watchdog_error
        drv.write_volts(drv.calibration.valve.v_neutral)
    finally:
        env.close()
    assert drv.last_volts == drv.calibration.valve.v_neutral


# ---- the rig's faults: a broken base controller, a bad reset ------------------------------------
def test_a_base_command_turning_non_finite_is_a_fault_not_a_zero_command() -> None:
    """The law maps a non-finite command to 0 (the simulation's split); on the rig it is a fault."""
    from pneumatic_env import closed_loop as CL

    env, drv = fake_env(base="design1")
    try:
        env.reset(seed=0)
        env.step(np.array([0.0], np.float32))
        env.unwrapped.loop.controller.c[CL.C_BETA_N] = 0.0  # a broken model: u = num / 0
        with pytest.raises(HardwareError, match="base controller's command turned non-finite"):
            env.step(np.array([0.0], np.float32))
        assert drv.writes[-1] == NEUTRAL
        with pytest.raises(SafetyFault):
            env.step(np.array([0.0], np.float32))  # latched
    finally:
        env.close()


@pytest.mark.parametrize("seed", [-1, 2**64, True, 1.5])
def test_a_bad_noise_seed_is_refused_and_the_emulator_lives_on(seed: object) -> None:
    env = PneumaticForceHardwareEnv("emulated", safety={"watchdog_timeout": 1.0, "max_overruns": 10**6},
                                    emulator={"mode": "lockstep"})
    try:
        env.reset(seed=0)
        with pytest.raises(ConfigError, match="noise_seed"):
            env.reset(options={"noise_seed": seed})
        with pytest.raises(ConfigError, match="noise seed"):
            env.unwrapped.driver.reset_plant(seed)
        env.reset(options={"noise_seed": 3})  # the child still answers
        env.step(A)
        assert env.unwrapped.driver.status()["n_writes"] > 0
    finally:
        env.close()


# ---- the emulated dry run of docs/hardware.md on a loaded PC -------------------------------------
def _overrunning(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every loop tick reported 2 periods late: what a PC at load 10 does to a 1 ms loop."""
    from pneumatic_env.hardware.driver import LoopTimer

    orig = LoopTimer.wait
    monkeypatch.setattr(LoopTimer, "wait", lambda self: (orig(self)[0], 2.0 * self.period))


def _cli_run(*extra: str) -> int:
    import argparse

    from pneumatic_env.hardware import cli

    p = argparse.ArgumentParser()
    cli.add_arguments(p)
    return cli.main(p.parse_args(["run", "--seconds", "0.4", "--t-start", "0.1", *extra]))


def test_the_emulated_dry_run_succeeds_and_reports_overruns(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    _overrunning(monkeypatch)
    assert _cli_run("-o", str(tmp_path / "first.csv")) == 0
    out = capsys.readouterr().out
    rows = (tmp_path / "first.csv").read_text().splitlines()
    assert rows[0].startswith("t,force_measured") and len(rows) > 300
    assert all(len(v.lstrip("-").split("e")[0].replace(".", "").lstrip("0")) <= 9 for v in rows[5].split(","))  # %.9g
    assert re.search(r"timing \(lock-step dry run.*\): 39\d of 400 periods overran", out), out
    assert "timing NOT OK for a real rig" in out and "What to do" in out


def test_the_strict_dry_run_ends_on_overruns_as_the_rig_would(monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    _overrunning(monkeypatch)
    assert _cli_run("--strict-timing", "--seconds", "0.4") == 1
    out = capsys.readouterr().out
    # the rig's limits end it: the overrun count, or on a PC that stalls for 50 ms the watchdog
    # (latched between two steps, reported as the run's end, not raised)
    assert "loop overruns (> max_overruns = 200)" in out or "watchdog: no new valve command" in out, out
    assert "episode terminated" in out


def test_a_fault_latched_between_steps_ends_the_run_with_its_reason(monkeypatch: pytest.MonkeyPatch,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A fault latched while the agent was not stepping (the watchdog of a stalled PC) makes the
    next step() raise SafetyFault: `hardware run` reports it as the run's end (exit 1), no traceback.
    """
    from pneumatic_env.exceptions import SafetyFault
    from pneumatic_env.hardware.env import PneumaticForceHardwareEnv as Env

    orig, calls = Env.step, []

    def step(self, action):
        calls.append(1)
        if len(calls) == 5:
            raise SafetyFault("step() refused: safety fault latched (watchdog: no new valve command for 50 ms)")
        return orig(self, action)

    monkeypatch.setattr(Env, "step", step)
    assert _cli_run() == 1
    out = capsys.readouterr().out
    assert "episode terminated: step() refused: safety fault latched (watchdog" in out


# ---- a residual that falls back to its base controller on the rig -------------------------------
def _residual_rig() -> PneumaticForceHardwareEnv:
    return PneumaticForceHardwareEnv("emulated", base="design1", residual_scale=0.2,
                                     emulator={"mode": "lockstep"},
                                     safety={"watchdog_timeout": 1.0, "max_overruns": 10**6})


def _hog(seconds: float) -> None:
    """A CPU hog inside the inference: busy for ``seconds`` of wall time."""
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        pass


@pytest.mark.parametrize(("policy", "kind"), [
    (lambda obs: np.array([np.nan]), "non-finite"),
    (lambda obs: np.array([np.inf]), "non-finite"),
    (lambda obs: None, "flagged"),
    (lambda obs: (np.array([0.9]), "out of distribution"), "flagged"),
    (lambda obs: (_hog(0.004), np.array([0.9]))[1], "late"),      # 4 ms of CPU for a 1 ms period
    (lambda obs: (time.sleep(0.004), np.array([0.9]))[1], "late"),  # an injected delay
])
def test_a_bad_residual_falls_back_to_the_base_controller(policy: object, kind: str) -> None:
    from pneumatic_env.hardware.fallback import RigPolicy

    env = _residual_rig()
    try:
        runner = RigPolicy(policy, env)
        obs, _ = env.reset(seed=0, options={"reference": {"kind": "sine", "amplitude": 90.0, "frequency": 1.0}})
        with pytest.warns(RuntimeWarning, match=f"fell back to the base controller \\({kind}"):
            for _ in range(3):
                obs, _, term, _, info = runner.step(obs)
        assert not term and info["fault"] == ""
        assert info["fallbacks"] == 3 and info["fallback"].startswith(kind + ":")
        assert info["u_residual"] == 0.0 and info["u_applied"] == info["u_base"] != 0.0  # base, not neutral
        assert info["valve_volts"] != NEUTRAL
        env.reset(seed=0)
        assert env.unwrapped.loop.info(False)["fallbacks"] == 0  # counted per episode
    finally:
        env.close()


def test_a_good_residual_does_not_fall_back() -> None:
    from pneumatic_env.hardware.fallback import RigPolicy

    env = _residual_rig()
    try:
        runner = RigPolicy(lambda obs: np.array([0.5]), env, deadline=10.0)
        obs, _ = env.reset(seed=0)
        for _ in range(3):
            obs, _, _, _, info = runner.step(obs)
        assert info["fallbacks"] == 0 and info["fallback"] == "" and info["u_residual"] != 0.0
    finally:
        env.close()


def test_without_a_base_controller_a_fallback_is_neutral_and_an_error() -> None:
    env, drv = fake_env()
    try:
        env.reset(seed=0)
        env.step(A)
        with pytest.raises(ActionError, match="no base controller to fall back to"):
            env.step(None)
        assert drv.writes[-1] == NEUTRAL
    finally:
        env.close()
