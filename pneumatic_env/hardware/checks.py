"""Whole-config checks of a hardware config: the sections must make sense together.

Each section validates itself (types, signs); :func:`check_hardware_config` adds the rules
that involve several of them, run by :class:`~pneumatic_env.hardware.config.HardwareConfig`
on construction. Every refusal is a :class:`~pneumatic_env.exceptions.ConfigError` naming the
values and the rule:

* **watchdog vs period**: ``safety.watchdog_timeout >= 2 * control_period`` (the loop refreshes
  the valve once per period; a shorter timeout trips on every step);
* **protection that cannot act** (on a real rig, ``driver: ni``; the emulated rig may switch
  them off for tests on a loaded host): ``watchdog_timeout <= stroke / velocity_max`` (a stale
  command held longer lets the piston cross the whole stroke at the velocity limit before the
  watchdog acts); ``overrun_tolerance * control_period < watchdog_timeout`` (a period late by
  more than the watchdog timeout must count as an overrun); ``max_overruns <= 10000``;
  ``force_max`` no larger than what the supply can push (``max(S_l, S_r) (P_s - P_e)``) and
  ``pressure_max`` no more than 10 % above the supply (larger limits never trip: they are off);
* **NI inputs** (``driver: ni``): channel names are one physical channel of the right
  direction (checked by :class:`~pneumatic_env.hardware.config.NiChannels`: ``ai`` for the
  sensors, ``ao`` for the valve, no range or list); ``[ai_min, ai_max]`` covers every sensor's
  ``[v_min, v_max]`` (else its readings saturate at the input range); ``read_timeout <
  watchdog_timeout``; a sensor ``tolerance`` at most half
  its range;
* **calibration sanity**: each pressure sensor reads at most ``P_e + 10 % (P_s - P_e)`` at its
  lowest voltage and at least ``P_s`` at its highest (absolute Pa: a gauge offset forgotten, a
  kPa/Pa slip or a sensor whose range ends below the supply fail this); the position sensor's
  range covers the stroke and spans at most 4 strokes (a mm/m slip fails it); the valve's
  neutral lies within 10 % of the span from the middle of [v_min, v_max] (the MPYE-5 nulls
  within a few tenths of a volt of 5 V).
"""

from __future__ import annotations

from typing import Any

from ..exceptions import ConfigError

__all__ = ["check_hardware_config", "MAX_OVERRUNS"]

MAX_OVERRUNS = 10_000


def check_hardware_config(hw: Any) -> None:
    """Raise :class:`ConfigError` if the sections of ``hw`` (a HardwareConfig) contradict each other."""
    s = hw.safety
    period = hw.control_period
    if s.watchdog_timeout < 2 * period:
        raise ConfigError(f"safety.watchdog_timeout={s.watchdog_timeout:g} s is shorter than 2 control periods "
                          f"(control_period={period:g} s): the valve is refreshed once per period, so the "
                          "watchdog would trip on every step. Use at least 2 periods, and more than your "
                          "agent's computing time per step")
    if hw.driver == "ni":
        _check_protection_can_act(hw)
        _check_ni_inputs(hw)
    _check_calibration(hw)


def _check_ni_inputs(hw: Any) -> None:
    """The NI input range covers every sensor's range; reads end before the watchdog; tolerances can trip."""
    ni, cal = hw.ni, hw.calibration
    for name in ("p_left", "p_right", "x"):
        c = getattr(cal, name)
        if c.v_min < ni.ai_min or c.v_max > ni.ai_max:
            raise ConfigError(f"ni.ai_min/ai_max=[{ni.ai_min:g}, {ni.ai_max:g}] V does not cover calibration.{name}'s "
                              f"range [{c.v_min:g}, {c.v_max:g}] V: its readings would saturate at the input range "
                              "(a pressure or position beyond it reads as the edge); widen the input range "
                              "(e.g. -10..10 V) or fix v_min/v_max")
    if ni.read_timeout >= hw.safety.watchdog_timeout:
        raise ConfigError(f"ni.read_timeout={ni.read_timeout:g} s is not below safety.watchdog_timeout="
                          f"{hw.safety.watchdog_timeout:g} s: a hanging read would outlast the watchdog")
    for name in ("p_left", "p_right", "x"):
        c = getattr(cal, name)
        if c.tolerance > 0.5 * (c.v_max - c.v_min):
            raise ConfigError(f"calibration.{name}.tolerance={c.tolerance:g} V is more than half the sensor's "
                              f"range ({c.v_min:g}..{c.v_max:g} V): the plausibility check would pass readings no working "
                              "sensor gives (a short to a supply rail, a wrong sensor)")


def _check_protection_can_act(hw: Any) -> None:
    """Limits so loose they never trip are refused on a real rig (``driver: ni``)."""
    s, plant = hw.safety, hw.env.plant
    period = hw.control_period
    t_cross = plant.stroke / s.velocity_max
    if s.watchdog_timeout > t_cross:
        raise ConfigError(f"safety.watchdog_timeout={s.watchdog_timeout:g} s exceeds the time the piston needs "
                          f"to cross the stroke at velocity_max ({plant.stroke:g} m / {s.velocity_max:g} m/s = "
                          f"{t_cross:.3g} s): the watchdog would act too late to protect anything")
    if s.overrun_tolerance * period >= s.watchdog_timeout:
        raise ConfigError(f"safety.overrun_tolerance={s.overrun_tolerance:g} periods ({s.overrun_tolerance * period:g} s) "
                          f"is not below watchdog_timeout={s.watchdog_timeout:g} s: a period late enough to trip the "
                          "watchdog would not even count as an overrun")
    if s.max_overruns > MAX_OVERRUNS:
        raise ConfigError(f"safety.max_overruns={s.max_overruns} > {MAX_OVERRUNS}: the overrun limit would never end an "
                          "episode (it is switched off); keep it at most a small fraction of an episode's periods")
    f_supply = max(plant.area_left, plant.area_right) * (plant.supply_pressure - plant.exhaust_pressure)
    if s.force_max > f_supply:
        raise ConfigError(f"safety.force_max={s.force_max:g} N exceeds the largest force the supply can make "
                          f"(max(area) x (supply - exhaust) = {f_supply:.4g} N): it can never trip")
    if s.pressure_max > 1.1 * plant.supply_pressure:
        raise ConfigError(f"safety.pressure_max={s.pressure_max:g} Pa is more than 10 % above the supply "
                          f"({plant.supply_pressure:g} Pa absolute): it can never trip")


def _check_calibration(hw: Any) -> None:
    """Sanity bounds of the sensor and valve calibrations against the rig's plant."""
    plant, cal = hw.env.plant, hw.calibration
    p_lo_max = plant.exhaust_pressure + 0.1 * (plant.supply_pressure - plant.exhaust_pressure)
    for name in ("p_left", "p_right"):
        c = getattr(cal, name)
        lo, hi = sorted((c.to_si(c.v_min), c.to_si(c.v_max)))
        if lo > p_lo_max or lo < -c.gain * c.tolerance - 1e3:
            raise ConfigError(f"calibration.{name}: reads {lo:.4g} Pa absolute at the bottom of its range; expected "
                              f"about ambient (0 .. {p_lo_max:.4g} Pa). Is the offset the ambient pressure in Pa "
                              "(an SDE-10 reads gauge pressure; offset = P_atm), and the gain in Pa/V?")
        if hi < plant.supply_pressure:
            raise ConfigError(f"calibration.{name}: its range ends at {hi:.4g} Pa absolute, below the supply "
                              f"pressure {plant.supply_pressure:g} Pa: readings would saturate (check gain [Pa/V] "
                              "and v_max)")
    c = cal.x
    lo, hi = sorted((c.to_si(c.v_min), c.to_si(c.v_max)))
    if lo > 0.05 * plant.stroke or hi < 0.95 * plant.stroke or hi - lo > 4 * plant.stroke:
        raise ConfigError(f"calibration.x: maps its {c.v_min:g}..{c.v_max:g} V range to {lo:.4g}..{hi:.4g} m; it must "
                          f"cover the stroke [0, {plant.stroke:g}] m and span at most 4 strokes (gain in m/V: "
                          "0.5 m over 10 V is 0.05; offset = -gain * V at x = 0)")
    v = cal.valve
    mid, span = 0.5 * (v.v_min + v.v_max), v.v_max - v.v_min
    if abs(v.v_neutral - mid) > 0.1 * span:
        raise ConfigError(f"calibration.valve.v_neutral={v.v_neutral:g} V is more than 10 % of the span from the "
                          f"middle of [{v.v_min:g}, {v.v_max:g}] V: a proportional valve centres near the middle "
                          "(MPYE-5: 5 V); recalibrate the null (docs/hardware.md, section 3)")
