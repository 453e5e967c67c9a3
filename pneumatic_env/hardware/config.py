"""Hardware configuration: one YAML file per rig, loaded into typed, validated dataclasses.

A file in ``configs/hardware/`` has a ``default:`` block with these sections (every key is
checked; unknown keys raise :class:`~pneumatic_env.exceptions.ConfigError`)::

    driver: emulated | ni          # which backend
    control_period: 1.0e-3         # s, period of the hardware loop
    timer_spin: 1.0e-4             # s, busy-wait at the end of each period (timing accuracy)
    settle_time: 0.0               # s, valve at neutral at every reset before the first sample
    plant: {...}                   # the rig's nominal model (PlantParams fields): geometry for
                                   #   the observation, the base controller's model, the emulator
    reference: {...}               # as in the simulation presets
    env: {...}                     # EnvConfig fields (frame_skip, scales, preview, reward)
    calibration: {p_left: {gain, offset, v_min, v_max, tolerance}, p_right: ..., x: ...,
                  valve: {v_min, v_max, v_neutral, invert}}
    safety: {pressure_min, pressure_max, force_max, velocity_max, stroke_margin,
             watchdog_timeout, watchdog_action, overrun_tolerance, max_overruns}
    emulator: {mode, seed, reset_plant, integration_period, substeps, reply_timeout,
               startup_timeout, plant: {PlantParams overrides of the emulated "true" plant}}
    ni: {p_left, p_right, x, valve, terminal, ai_min, ai_max, read_timeout, watchdog,
         watchdog_device}

The ``plant``/``reference``/``env`` sections are read by
:func:`pneumatic_env.config.config_from_dict`, exactly as for the simulation.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import (
    CONFIG_DIR,
    EnvConfig,
    config_from_dict,
    preset_path,
    read_block,
    resolve_config,
    split_overrides,
)
from ..exceptions import ConfigError
from ..params import PlantParams
from .driver import Calibration
from .safety import SafetyLimits

__all__ = [
    "HardwareConfig",
    "EmulatorOptions",
    "NiChannels",
    "load_hardware_config",
    "make_hardware_config",
    "HARDWARE_CONFIG_DIR",
    "DRIVERS",
    "EMULATOR_MODES",
]

HARDWARE_CONFIG_DIR = CONFIG_DIR / "hardware"
DRIVERS = ("emulated", "ni")
#: ``realtime``: the emulated plant follows the wall clock; ``lockstep``: it advances exactly
#: one control period per loop period, whatever the wall clock did.
EMULATOR_MODES = ("realtime", "lockstep")


#: upper bounds of settings that only make a fault slower to notice
MAX_READ_TIMEOUT = 1.0  # s, ni.read_timeout
MAX_REPLY_TIMEOUT = 60.0  # s, emulator.reply_timeout
MAX_STARTUP_TIMEOUT = 3600.0  # s, emulator.startup_timeout
_CHANNEL = re.compile(r"^(?P<dev>[A-Za-z][A-Za-z0-9_-]*)/(?P<kind>ai|ao|port|ctr|di|do)(?P<num>[0-9]+)$")


def _check_channel(name: str, chan: str, kind: str) -> None:
    """One NI physical channel ``<device>/<kind><n>`` of the right direction (ai in, ao out)."""
    if any(c in chan for c in ":,"):
        raise ConfigError(f"ni.{name}={chan!r}: a channel range or list; give one physical channel, e.g. "
                          f"Dev1/{kind}0")
    m = _CHANNEL.match(chan.strip())
    if m is None:
        raise ConfigError(f"ni.{name}={chan!r}: not an NI physical channel name <device>/{kind}<n> "
                          f"(e.g. Dev1/{kind}0, cDAQ1Mod1/{kind}0)")
    if m.group("kind") != kind:
        what = "an analog input (ai)" if kind == "ai" else "an analog output (ao)"
        raise ConfigError(f"ni.{name}={chan!r}: must be {what}, got a {m.group('kind')} channel"
                          + (" (the valve is driven by an analog output)" if kind == "ao" else
                             " (the sensors are read by analog inputs)"))


def _pos(where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
        raise ConfigError(f"{where}={v!r}: must be a finite number > 0")
    return float(v)


@dataclass(frozen=True)
class EmulatorOptions:
    """The emulated rig (``driver: emulated``).

    ``mode``: ``realtime`` or ``lockstep`` (:data:`EMULATOR_MODES`).  ``seed``: sensor-noise
    seed at start-up (``reset(seed=...)`` reseeds).  ``reset_plant``: every ``env.reset()``
    puts the emulated piston back to its initial state (a real rig cannot).
    ``integration_period`` [s] / ``substeps``: the plant's RK4 grid inside the emulator.
    ``reply_timeout`` [s]: a sensor read not answered in time is a DAQ timeout.
    ``startup_timeout`` [s]: the emulator process must be ready within it (includes numba's
    first compilation).  ``plant``: PlantParams overrides that make the emulated "true" plant
    differ from the nominal model the controllers use.
    """

    mode: str = "realtime"
    seed: int = 0
    reset_plant: bool = True
    integration_period: float = 1e-4
    substeps: int = 4
    reply_timeout: float = 2.0
    startup_timeout: float = 120.0
    plant: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.mode not in EMULATOR_MODES:
            raise ConfigError(f"emulator.mode={self.mode!r}: one of {EMULATOR_MODES}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ConfigError(f"emulator.seed={self.seed!r}: must be an integer")
        if not isinstance(self.reset_plant, bool):
            raise ConfigError("emulator.reset_plant must be true or false")
        for name in ("integration_period", "reply_timeout", "startup_timeout"):
            object.__setattr__(self, name, _pos(f"emulator.{name}", getattr(self, name)))
        for name, top in (("reply_timeout", MAX_REPLY_TIMEOUT), ("startup_timeout", MAX_STARTUP_TIMEOUT)):
            if getattr(self, name) > top:
                raise ConfigError(f"emulator.{name}={getattr(self, name):g} s > {top:g} s: a hung emulator would "
                                  "go unnoticed that long")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int) or self.substeps < 1:
            raise ConfigError(f"emulator.substeps={self.substeps!r}: must be an integer >= 1")
        if not isinstance(self.plant, dict):
            raise ConfigError("emulator.plant must be a mapping of PlantParams overrides")


@dataclass(frozen=True)
class NiChannels:
    """NI-DAQmx physical channels and input settings (``driver: ni``).

    ``p_left``, ``p_right``, ``x``: analog inputs (e.g. ``Dev1/ai0``); ``valve``: the analog
    output to the servovalve (``Dev1/ao0``).  ``terminal``: input terminal configuration, a
    member name of ``nidaqmx.constants.TerminalConfiguration`` (RSE, NRSE, DIFF,
    PSEUDO_DIFF, DEFAULT).  ``ai_min``/``ai_max`` [V]: the input range DAQmx picks a gain for
    (keep it wider than the sensors' range, so a wiring fault reads as implausible instead of
    saturating silently).  ``read_timeout`` [s]: a read that takes longer is a DAQ timeout.
    ``watchdog``: the card's own **hardware watchdog timer** (DAQmx ``WatchdogTask``), which
    sets the valve output to ``v_neutral`` by itself when the program stops refreshing it for
    ``safety.watchdog_timeout`` (a crash, SIGKILL, a hung interpreter): ``auto`` (use it if the
    device has one, warn if not), ``on`` (refuse to open without it), ``off``.
    ``watchdog_device``: the device that owns the timer (default: the device part of
    ``valve``, ``Dev1`` for ``Dev1/ao0``; on CompactDAQ the chassis, e.g. ``cDAQ1``).
    """

    p_left: str = "Dev1/ai0"
    p_right: str = "Dev1/ai1"
    x: str = "Dev1/ai2"
    valve: str = "Dev1/ao0"
    terminal: str = "RSE"
    ai_min: float = -10.0
    ai_max: float = 10.0
    read_timeout: float = 0.01
    watchdog: str = "auto"
    watchdog_device: str = ""

    def __post_init__(self) -> None:
        if self.watchdog not in ("auto", "on", "off"):
            raise ConfigError(f"ni.watchdog={self.watchdog!r}: auto, on or off")
        if not isinstance(self.watchdog_device, str):
            raise ConfigError(f"ni.watchdog_device={self.watchdog_device!r}: must be a string (a device name)")
        for name in ("p_left", "p_right", "x", "valve", "terminal"):
            v = getattr(self, name)
            if not isinstance(v, str) or not v:
                raise ConfigError(f"ni.{name}={v!r}: must be a non-empty string")
        for name, kind in (("p_left", "ai"), ("p_right", "ai"), ("x", "ai"), ("valve", "ao")):
            _check_channel(name, getattr(self, name), kind)
        chans = [self.p_left, self.p_right, self.x]
        if len(set(chans)) != 3:
            raise ConfigError(f"ni: the three analog inputs must be distinct, got {chans}")
        if self.terminal not in ("RSE", "NRSE", "DIFF", "PSEUDO_DIFF", "DEFAULT"):
            raise ConfigError(f"ni.terminal={self.terminal!r}: RSE, NRSE, DIFF, PSEUDO_DIFF or DEFAULT")
        if not self.ai_min < self.ai_max:
            raise ConfigError("ni: ai_min must be < ai_max [V]")
        object.__setattr__(self, "read_timeout", _pos("ni.read_timeout", self.read_timeout))
        for name in ("ai_min", "ai_max"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or abs(v) > 10.0:
                raise ConfigError(f"ni.{name}={v!r} V: must be a number within +-10 V (an NI analog input's "
                                  "largest range)")
        if self.read_timeout > MAX_READ_TIMEOUT:
            raise ConfigError(f"ni.read_timeout={self.read_timeout:g} s > {MAX_READ_TIMEOUT:g} s: a sensor read "
                              "that may block this long holds the valve at its last command meanwhile; a "
                              "single-point read takes well under a millisecond")


@dataclass(frozen=True)
class HardwareConfig:
    """Everything that defines a hardware environment (see the module docstring).

    ``env.plant`` is the rig's nominal model with ``control_period`` set to the hardware
    loop's; the valve calibration's ``spool_max`` is the plant's.
    """

    driver: str = "emulated"
    control_period: float = 1e-3
    timer_spin: float = 1e-4
    settle_time: float = 0.0
    env: EnvConfig = field(default_factory=EnvConfig)
    calibration: Calibration = field(default_factory=Calibration)
    safety: SafetyLimits = field(default_factory=SafetyLimits)
    emulator: EmulatorOptions = field(default_factory=EmulatorOptions)
    ni: NiChannels = field(default_factory=NiChannels)

    def __post_init__(self) -> None:
        if self.driver not in DRIVERS:
            raise ConfigError(f"driver={self.driver!r}: one of {DRIVERS}")
        object.__setattr__(self, "control_period", _pos("control_period", self.control_period))
        if isinstance(self.timer_spin, bool) or not isinstance(self.timer_spin, int | float) or not (
                0 <= self.timer_spin < self.control_period):
            raise ConfigError(f"timer_spin={self.timer_spin!r}: must be in [0, control_period) s")
        if isinstance(self.settle_time, bool) or not isinstance(self.settle_time, int | float) or not (
                0 <= self.settle_time <= 60):
            raise ConfigError(f"settle_time={self.settle_time!r}: must be in [0, 60] s")
        if self.env.randomize:
            raise ConfigError("randomize: a real rig's plant cannot be randomized (leave it empty; "
                              "use emulator.plant to make the emulated plant differ)")
        plant = self.env.plant
        if plant.control_period != self.control_period:
            # keep the nominal model's RK4 substep (h = control_period / substeps) where it was:
            # the same model at a longer period, not a coarser (possibly unstable) integration
            sub = max(1, math.ceil(plant.substeps * self.control_period / plant.control_period - 1e-9))
            object.__setattr__(self, "env", dataclasses.replace(
                self.env, plant=plant.replace(control_period=self.control_period, substeps=sub)))
        valve = self.calibration.valve
        if valve.spool_max != self.env.plant.spool_max:
            object.__setattr__(self, "calibration", dataclasses.replace(
                self.calibration, valve=dataclasses.replace(valve, spool_max=self.env.plant.spool_max)))
        n = self.control_period / self.emulator.integration_period
        if self.driver == "emulated" and abs(n - round(n)) > 1e-6:
            raise ConfigError(
                f"emulator.integration_period={self.emulator.integration_period} s must divide "
                f"control_period={self.control_period} s"
            )
        from .checks import check_hardware_config

        check_hardware_config(self)  # the sections must make sense together (pneumatic_env.hardware.checks)

    @property
    def plant(self) -> PlantParams:
        """The rig's nominal plant (control_period = the hardware period)."""
        return self.env.plant

    def emulated_plant(self) -> PlantParams:
        """Return the emulator's "true" plant: nominal + ``emulator.plant``, on its RK4 grid."""
        kw = dict(self.emulator.plant)
        kw.setdefault("control_period", self.emulator.integration_period)
        kw.setdefault("substeps", self.emulator.substeps)
        return self.env.plant.replace(**kw)


_TOP = {"driver", "control_period", "timer_spin", "settle_time", "plant", "randomize", "reference",
        "env", "calibration", "safety", "emulator", "ni"}


def _section(klass: type, where: str, d: Any) -> Any:
    if d is None:
        return klass()
    if not isinstance(d, dict):
        raise ConfigError(f"{where}: must be a mapping")
    allowed = {f.name for f in dataclasses.fields(klass)}
    bad = set(d) - allowed
    if bad:
        raise ConfigError(f"{where}: unknown key(s) {sorted(bad)}; allowed {sorted(allowed)}")
    return klass(**d)


def hardware_config_from_dict(d: dict[str, Any] | None) -> HardwareConfig:
    """Build a :class:`HardwareConfig` from a ``default:``-style block."""
    d = dict(d or {})
    bad = set(d) - _TOP
    if bad:
        raise ConfigError(f"hardware config: unknown section(s) {sorted(bad)}; allowed {sorted(_TOP)}")
    env = config_from_dict({k: d[k] for k in ("plant", "randomize", "reference", "env") if k in d})
    emu = _section(EmulatorOptions, "emulator", d.get("emulator"))
    if emu.plant:
        try:
            env.plant.replace(**emu.plant)
        except (ConfigError, TypeError) as exc:
            raise ConfigError(f"emulator.plant: {exc}") from exc
    kw: dict[str, Any] = {k: d[k] for k in ("driver", "control_period", "timer_spin", "settle_time") if k in d}
    cal = d.get("calibration") or {}
    if isinstance(cal, dict) and isinstance(cal.get("valve"), dict) and "spool_max" in cal["valve"]:
        raise ConfigError("calibration.valve.spool_max: not settable, it is plant.spool_max")
    return HardwareConfig(
        env=env,
        calibration=Calibration.from_dict(cal),
        safety=_section(SafetyLimits, "safety", d.get("safety")),
        emulator=emu,
        ni=_section(NiChannels, "ni", d.get("ni")),
        **kw,
    )


def load_hardware_config(name_or_path: str | Path = "emulated", block: str = "default") -> HardwareConfig:
    """Load block ``block`` of a hardware preset (name in ``configs/hardware/``) or YAML file."""
    path = preset_path(name_or_path, HARDWARE_CONFIG_DIR, "hardware config")
    data = read_block(path, block)
    try:
        return hardware_config_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc


_HW_FIELDS = {"driver", "control_period", "timer_spin", "settle_time"}
_ENV_FIELDS = {f.name for f in dataclasses.fields(EnvConfig)} - {"plant", "randomize", "reference"}


def make_hardware_config(config: str | Path | HardwareConfig | dict | None = None,
                         **overrides: Any) -> HardwareConfig:
    """Resolve ``config`` (preset name, path, dict block or HardwareConfig), apply overrides.

    Overrides: the top-level fields (``control_period``, ``driver``, ``timer_spin``,
    ``settle_time``), EnvConfig fields (``frame_skip``, ``preview_steps``, ...), or whole
    sections as dicts (``safety={...}``, ``emulator={...}``, ``calibration={...}``), which
    are merged key by key into the loaded ones.
    """
    base = resolve_config(config, HardwareConfig, "emulated", hardware_config_from_dict, load_hardware_config)
    if not overrides:
        return base
    groups = split_overrides(overrides, {"hw": _HW_FIELDS, "env": _ENV_FIELDS,
                                         "sections": ("safety", "emulator", "ni", "calibration")},
                             "unknown hardware env argument(s) {names}")
    hw, env_kw, sections = groups["hw"], groups["env"], groups["sections"]
    kw: dict[str, Any] = dict(hw)
    if env_kw:
        kw["env"] = dataclasses.replace(base.env, **env_kw)
    for name, val in sections.items():
        if not isinstance(val, dict):
            raise ConfigError(f"{name}=...: pass a dict of the fields to change")
        if name == "calibration":
            cur = {k: dataclasses.asdict(getattr(base.calibration, k)) for k in ("p_left", "p_right", "x", "valve")}
            cur["valve"].pop("spool_max")
            for k, v in val.items():
                if k not in cur or not isinstance(v, dict):
                    raise ConfigError(f"calibration.{k}: unknown channel or not a mapping")
                cur[k].update(v)
            kw[name] = Calibration.from_dict(cur)
        else:
            cur_obj = getattr(base, name)
            allowed = {f.name for f in dataclasses.fields(cur_obj)}
            bad = set(val) - allowed
            if bad:
                raise ConfigError(f"{name}: unknown key(s) {sorted(bad)}; allowed {sorted(allowed)}")
            kw[name] = dataclasses.replace(cur_obj, **val)
    return dataclasses.replace(base, **kw)
