"""An excitation recipe for identification: ``pneumatic-force hardware excite``.

The recipe is a sequence of short **segments**, each chosen to make some of the uncertain
plant parameters visible in the logged pressures and position, run on a rig through the
driver protocol (:class:`~pneumatic_env.hardware.driver.RigDriver`: the emulated rig and the
NI-DAQmx card alike).  Every segment starts with the valve at neutral (``PRE_NEUTRAL`` seconds,
logged: the segment's initial state at rest), and the valve goes back to neutral when it ends.
Between segments the valve stays at neutral, unlogged, until the piston has come to rest
(``SETTLE_*``; at most ``SETTLE_MAX`` seconds, the time taken is ``settle_s`` in the manifest):
a segment whose log starts with the piston still coasting from the previous one would give
the identifier no sealed chamber at rest to take its initial pressures from.

==============  =========================================================  ====================================
kind            what the rig does                                          what it shows
==============  =========================================================  ====================================
``hold``        valve at neutral, piston at rest                           sensor noise (pressures, position)
``move``        closed-loop move to a position (0.2 m/s ramp)              friction (breakaway), positioning
``steps``       piston held near a position by a position loop; random     flow coefficient beta, dead volume
                spool steps added to the command                           of the small chamber, valve null
``chirp``       the same hold with a swept sine (2 -> 60 Hz) added         valve frequency and damping, beta
``ramp``        closed-loop constant-velocity move out and back            alpha (compression), Coulomb and
                (several speeds, slow to fast)                             static friction, viscous term,
                                                                           Stribeck velocity
``free``        open-loop spool pulses, piston free                        moving mass (fitted when asked)
==============  =========================================================  ====================================

The valve steps and chirps run near each end of the stroke (where a chamber is small and its
dead volume is a large part of it) and at mid-stroke.  A rig without a clamp cannot block its
piston, so the "blocked piston" of the textbook test is a position loop here: the piston moves
a little and the identifier replays the pressures with the *measured* motion imposed.

Safety: the rig's own :class:`~pneumatic_env.hardware.safety.SafetyLimits` (its preset's
``safety:`` block) are checked on every sample before a command is written, by the same
:class:`~pneumatic_env.hardware.safety.SafetyMonitor` as the control loop, with the same
watchdog and shutdown hooks; a violation writes neutral and stops the recipe (the segments
already finished are kept, the manifest says where it stopped).  On top, the recipe keeps its
position references ``GUARD`` metres inside the stroke margin and drops the added excitation
for any period in which the measured force exceeds ``FORCE_GUARD`` of ``force_max``.

Output (``--output DIR``): one CSV per segment in the replay format that ``pneumatic-force
simulate --input`` reads (``t_s`` from 0, ``u_m`` the spool command written [m]) plus the
measured signals ``p_left_measured_Pa``, ``p_right_measured_Pa``, ``x_measured_m``, the raw
``valve_V`` and ``t_clock_s`` (the sample's own clock, for a software-timed loop's jitter), and
``manifest.json``: the rig, the period, every segment's file, kind, purpose, parameters it
informs, duration, rows and whether the identifier should hold it out for validation.  Files
are written atomically; the manifest last, so a folder without one is an interrupted run.

On the emulated rig the plant runs in lock-step with the loop (``emulator.mode: lockstep``),
so that the log's time grid is the plant's; ``--unpaced`` (emulated rig only) also drops the
wall-clock pacing: the same trajectory, as fast as the machine goes.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import ConfigError, HardwareError, SafetyFault
from ..outdir import atomic_write
from .config import HardwareConfig, make_hardware_config
from .driver import RigDriver
from .inprocess import FreeRunTimer, InProcessRig
from .safety import SafetyMonitor, Watchdog, register_for_shutdown, unregister_for_shutdown

__all__ = [
    "Segment",
    "InProcessRig",
    "default_recipe",
    "run_recipe",
    "excite",
    "SEGMENT_COLUMNS",
    "MANIFEST",
    "PRE_NEUTRAL",
    "SETTLE_MAX",
    "FORMAT_VERSION",
]

#: columns of a segment CSV (SI units); ``t_s`` and ``u_m`` are what ``simulate --input`` reads
SEGMENT_COLUMNS: tuple[str, ...] = ("t_s", "u_m", "valve_V", "p_left_measured_Pa", "p_right_measured_Pa",
                                    "x_measured_m", "t_clock_s")
MANIFEST = "manifest.json"
FORMAT_VERSION = 1
#: seconds of neutral valve logged at the start of every segment
PRE_NEUTRAL = 0.1
#: before a segment's logged neutral start, the valve stays at neutral (unlogged) until the piston
#: is at rest: the mean position of the last ``SETTLE_WINDOW`` seconds' halves differs by less
#: than ``SETTLE_DX`` metres (about 2 mm/s; a mean over 25 samples sees through the sensor's
#: noise where the differentiated velocity cannot), for at most ``SETTLE_MAX`` seconds
SETTLE_WINDOW = 0.05
SETTLE_DX = 5e-5
SETTLE_MAX = 1.0
#: metres kept inside the safety stroke margin by every position reference
GUARD = 0.02
#: fraction of ``safety.force_max`` above which the added excitation is dropped for the period
FORCE_GUARD = 0.75
#: speed of the ``move`` segments' ramp [m/s]
MOVE_SPEED = 0.2
#: the position loop, in units of the rig's flow gain ``kff`` (the spool opening [m] that moves
#: the piston at 1 m/s against mid-range pressure, from the preset's geometry and supply):
#: crossover of the position loop [rad/s] and velocity-error gain [-]
LOOP_BANDWIDTH = 30.0
VELOCITY_GAIN = 0.3
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Segment:
    """One segment of the recipe (SI units).

    ``kind``: hold | move | steps | chirp | ramp | free (module docstring); ``duration`` [s]
    after the neutral start; ``x`` [m]: the position held (steps, chirp) or reached (move);
    ``speed`` [m/s] and ``distance`` [m]: a ramp's; ``amplitude``: the added spool excitation as
    a fraction of u_max; ``holdout``: kept out of the fit, used to validate it.
    """

    name: str
    kind: str
    duration: float
    purpose: str
    informs: tuple[str, ...]
    x: float = math.nan
    speed: float = 0.0
    distance: float = 0.0
    amplitude: float = 0.0
    holdout: bool = False
    seed: int = 0


def default_recipe(stroke: float, margin: float, seconds: float | None = None) -> list[Segment]:
    """The default recipe for a stroke [m] and safety stroke margin [m] (about 44 s of rig time).

    ``seconds``: scale every duration (and ramp distance) so the whole recipe, neutral starts
    included, takes about that long (a short run for CI; the fit is then less precise).
    """
    lo, hi = margin + GUARD, stroke - margin - GUARD
    if hi - lo < 0.05:
        raise ConfigError(f"stroke {stroke} m with a safety margin of {margin} m leaves less than 5 cm "
                          "for the excitation")
    x_l, x_r, x_m = lo + 0.04 * stroke / 0.5, hi - 0.04 * stroke / 0.5, 0.5 * stroke
    valve = ("beta", "dead_volume_left", "dead_volume_right", "valve_null_offset")
    dyn = ("valve_frequency", "valve_damping", "beta")
    fric = ("alpha", "coulomb_friction", "static_friction", "viscous_friction", "stribeck_velocity")
    segs = [
        Segment("hold", "hold", 2.0, "valve centred, piston at rest: sensor noise",
                ("pressure_noise", "position_noise")),
        Segment("move_left", "move", 1.5, "closed-loop move near the left end", ("static_friction",), x=x_l),
        Segment("steps_left", "steps", 3.0, "spool steps, left chamber small", valve, x=x_l, amplitude=0.15, seed=1),
        Segment("chirp_left", "chirp", 2.5, "spool chirp, left chamber small", dyn, x=x_l, amplitude=0.08),
        Segment("move_right", "move", 2.0, "closed-loop move near the right end", ("static_friction",), x=x_r),
        Segment("steps_right", "steps", 3.0, "spool steps, right chamber small", valve, x=x_r, amplitude=0.15, seed=2),
        Segment("chirp_right", "chirp", 2.5, "spool chirp, right chamber small", dyn, x=x_r, amplitude=0.08),
        Segment("move_mid", "move", 1.5, "closed-loop move to mid-stroke", ("static_friction",), x=x_m),
        Segment("steps_mid", "steps", 2.5, "spool steps at mid-stroke (validation)", valve, x=x_m,
                amplitude=0.15, holdout=True, seed=3),
        Segment("chirp_mid", "chirp", 2.0, "spool chirp at mid-stroke (validation)", dyn, x=x_m,
                amplitude=0.08, holdout=True),
    ]
    for v in (0.01, 0.02, 0.05, 0.1, 0.2):
        d = min(0.3 * stroke / 0.5, v * 1.5, hi - lo - 0.02)
        t_leg = d / v
        segs.append(Segment(f"ramp_{v * 1e3:g}mm_s", "ramp", 2 * t_leg + 0.6,
                            f"constant-velocity move out and back at {v:g} m/s", fric, speed=v, distance=d,
                            holdout=(v == 0.05)))
    segs.append(Segment("free", "free", 1.5, "open-loop spool pulses, piston free", ("mass",), x=x_m,
                        amplitude=0.12))
    if seconds is not None:
        total = sum(s.duration + PRE_NEUTRAL for s in segs)
        if not seconds > 0:
            raise ConfigError(f"--seconds={seconds}: must be > 0")
        k = min(1.0, (seconds - PRE_NEUTRAL * len(segs)) / (total - PRE_NEUTRAL * len(segs)))
        if k <= 0.05:
            raise ConfigError(f"--seconds={seconds}: too short for {len(segs)} segments "
                              f"(at least {PRE_NEUTRAL * len(segs) + 0.05 * (total - PRE_NEUTRAL * len(segs)):.1f} s)")
        segs = [Segment(**{**asdict(s), "duration": s.duration * k, "distance": s.distance * k,
                           "informs": s.informs}) for s in segs]
    return segs


@dataclass
class _Log:
    rows: list[tuple[float, ...]] = field(default_factory=list)


class _Excitation:
    """The command rule of one segment: spool command [m] from the time in the segment and the
    measured position and velocity (position loop + added excitation).
    """

    def __init__(self, seg: Segment, x0: float, umax: float, period: float, lo: float, hi: float,
                 kff: float) -> None:
        self.seg = seg
        self.kff = kff
        self.x0 = x0
        self.umax = umax
        self.lo, self.hi = lo, hi
        self.rng = np.random.default_rng(seg.seed)
        self.level = 0.0
        self.t_next = 0.0
        self.sign = 1.0 if x0 + seg.distance <= hi else -1.0
        self.target = min(max(seg.x, lo), hi) if math.isfinite(seg.x) else x0
        self.phase = 0.0
        self.period = period

    def _ref(self, t: float) -> tuple[float, float]:
        """Position reference [m] and its velocity [m/s]."""
        seg = self.seg
        if seg.kind in ("move", "steps", "chirp"):  # a rate-limited approach to the target, then hold
            d = self.target - self.x0
            v = MOVE_SPEED
            tm = abs(d) / v
            if t >= tm:
                return self.target, 0.0
            return self.x0 + math.copysign(v * t, d), math.copysign(v, d)
        if seg.kind == "ramp":
            v, d = seg.speed, seg.distance
            t_leg = d / v
            pause = 0.3
            if t < t_leg:
                return self.x0 + self.sign * v * t, self.sign * v
            if t < t_leg + pause:
                return self.x0 + self.sign * d, 0.0
            if t < 2 * t_leg + pause:
                return self.x0 + self.sign * (d - v * (t - t_leg - pause)), -self.sign * v
            return self.x0, 0.0
        return self.target, 0.0  # pragma: no cover - every kind with a reference is handled above

    def command(self, t: float, x: float, v: float, force_ok: bool) -> float:
        seg = self.seg
        if seg.kind == "hold":
            return 0.0
        if seg.kind == "free":
            # a pulse pair every 0.5 s: +a for 25 ms, -a for 25 ms, neutral else
            tc = t % 0.5
            a = seg.amplitude * self.umax
            if x > self.hi - 0.03 or x < self.lo + 0.03:
                return 0.0
            return a if tc < 0.025 else (-a if tc < 0.05 else 0.0)
        xr, vr = self._ref(t)
        xr = min(max(xr, self.lo), self.hi)
        k = self.kff
        u = k * (LOOP_BANDWIDTH * (xr - x) + VELOCITY_GAIN * (vr - v) + vr)
        extra = 0.0
        if seg.kind == "steps":
            if t >= self.t_next:
                self.level = float(self.rng.choice([-1.0, 1.0]) * self.rng.uniform(0.3, 1.0))
                self.t_next = t + float(self.rng.uniform(0.04, 0.12))
            extra = self.level * seg.amplitude * self.umax
        elif seg.kind == "chirp":
            f0, f1 = 2.0, 60.0
            T = max(seg.duration, 1e-3)
            f = f0 * (f1 / f0) ** min(t / T, 1.0)
            self.phase += _TWO_PI * f * self.period
            extra = seg.amplitude * self.umax * math.sin(self.phase)
        if force_ok:
            u += extra
        return min(max(u, -self.umax), self.umax)


def flow_gain(plant: Any) -> float:
    """Spool opening [m] per m/s of piston velocity at mid-range pressure (steady flow balance).

    A chamber at P_m = (P_s + P_e) / 2 growing at S v needs the mass flow P_m S v / (R T_a); the
    valve passes (beta / alpha) W |u| P_s C1 / sqrt(R T_a) (choked inflow).  Used to scale the
    recipe's position loop to the rig.
    """
    from ..params import flow_constants

    c1 = flow_constants(plant.zeta)[0]
    pm = 0.5 * (plant.supply_pressure + plant.exhaust_pressure)
    s = 0.5 * (plant.area_left + plant.area_right)
    sqrt_rt = math.sqrt(plant.gas_constant * plant.ambient_temperature)
    return s * pm * plant.alpha / (sqrt_rt * plant.beta * plant.port_width * plant.supply_pressure * c1)


def _write_csv_atomic(path: Path, rows: np.ndarray, columns: tuple[str, ...]) -> str:
    """Write ``rows`` as CSV (atomic: :func:`pneumatic_env.outdir.atomic_write`); return its sha256."""
    with atomic_write(path, "w", newline="") as fh:
        np.savetxt(fh, rows + 0.0, fmt="%.12g", delimiter=",", header=",".join(columns), comments="")
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_json_atomic(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON (atomic: :func:`pneumatic_env.outdir.atomic_write`)."""
    with atomic_write(path, "w") as fh:
        json.dump(obj, fh, indent=2, sort_keys=False, allow_nan=False)
        fh.write("\n")


def run_recipe(driver: RigDriver, hw: HardwareConfig, segments: list[Segment], out: Path,
               echo: Any = print) -> dict[str, Any]:
    """Run ``segments`` on an open-able ``driver``; write the CSVs and the manifest into ``out``.

    Returns the manifest (a dict).  The valve is at neutral when this returns or raises.
    """
    plant = hw.plant
    period = hw.control_period
    umax = plant.spool_max
    valve = driver.calibration.valve
    monitor = SafetyMonitor(hw.safety, driver.calibration, plant.stroke, plant.area_left, plant.area_right)
    watchdog = Watchdog(hw.safety.watchdog_timeout, lambda: driver.neutral())
    lo, hi = hw.safety.stroke_margin + GUARD, plant.stroke - hw.safety.stroke_margin - GUARD
    a_fv = 1.0 - math.exp(-_TWO_PI * plant.velocity_filter_frequency * period)
    fmax = hw.safety.force_max * FORCE_GUARD
    kff = flow_gain(plant)
    done: list[dict[str, Any]] = []
    stopped = ""

    class _Closer:  # what the shutdown hooks call (SIGTERM, interpreter exit)
        def emergency_close(self) -> None:
            driver.neutral()

    closer = _Closer()
    driver.open()
    watchdog.start()
    register_for_shutdown(closer)
    try:
        driver.start_clock()
        x_last = math.nan
        v_f = 0.0
        for seg in segments:
            settle = _settle(driver, monitor, watchdog, valve, period, seg.name) if done else 0.0
            x_last = math.nan
            v_f = 0.0
            n_pre = int(round(PRE_NEUTRAL / period))
            n = n_pre + int(round(seg.duration / period))
            rows = np.empty((n, len(SEGMENT_COLUMNS)))
            exc: _Excitation | None = None
            t0 = math.nan
            k = 0
            try:
                for k in range(n):
                    driver.wait_period()
                    smp = driver.read()
                    if not math.isfinite(t0):
                        t0 = smp.t
                    if math.isfinite(x_last):
                        v_f += a_fv * ((smp.x - x_last) / period - v_f)
                    x_last = smp.x
                    reason = monitor.check(smp, v_f)
                    if reason is not None:
                        driver.neutral()
                        raise SafetyFault(f"safety limit in segment {seg.name!r}: {reason}; valve at neutral")
                    if k < n_pre:
                        u = 0.0
                    else:
                        if exc is None:
                            exc = _Excitation(seg, smp.x, umax, period, lo, hi, kff)
                        force = plant.area_left * smp.p_left - plant.area_right * smp.p_right
                        u = exc.command((k - n_pre) * period, smp.x, v_f, abs(force) < fmax)
                    volts = driver.write_volts(valve.volts(u))
                    watchdog.kick(volts != valve.v_neutral)
                    rows[k] = (k * period, valve.spool(volts), volts, smp.p_left, smp.p_right, smp.x, smp.t - t0)
            finally:
                driver.neutral()
                watchdog.kick(False)
            sha = _write_csv_atomic(out / f"{len(done):02d}_{seg.name}.csv", rows, SEGMENT_COLUMNS)
            entry = {**asdict(seg), "x": seg.x if math.isfinite(seg.x) else None, "informs": list(seg.informs), "file": f"{len(done):02d}_{seg.name}.csv",
                     "rows": int(n), "neutral_rows": int(n_pre), "settle_s": settle, "sha256": sha,
                     "x_range_m": [float(rows[:, 5].min()), float(rows[:, 5].max())],
                     "max_abs_force_N": float(np.max(np.abs(plant.area_left * rows[:, 3]
                                                             - plant.area_right * rows[:, 4])))}
            done.append(entry)
            echo(f"  {entry['file']:24s} {seg.kind:6s} {n * period:5.2f} s  x {entry['x_range_m'][0] * 1e3:5.1f}"
                 f"..{entry['x_range_m'][1] * 1e3:5.1f} mm  |F| <= {entry['max_abs_force_N']:5.1f} N")
    except (SafetyFault, HardwareError, KeyboardInterrupt) as exc_:
        stopped = f"{type(exc_).__name__}: {exc_}"
        raise
    finally:
        watchdog.stop()
        try:
            driver.neutral()
        finally:
            driver.close()
            unregister_for_shutdown(closer)
        manifest = {
            "format": "pneumatic-force excitation logs",
            "format_version": FORMAT_VERSION,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "driver": hw.driver,
            "control_period_s": period,
            "columns": list(SEGMENT_COLUMNS),
            "spool_max_m": umax,
            "calibration": {k: asdict(getattr(driver.calibration, k)) for k in ("p_left", "p_right", "x", "valve")},
            "safety": asdict(hw.safety),
            "complete": not stopped and len(done) == len(segments),
            "stopped": stopped,
            "segments": done,
            "planned": [s.name for s in segments],
        }
        if done:
            write_json_atomic(out / MANIFEST, manifest)
    return manifest


def _settle(driver: RigDriver, monitor: SafetyMonitor, watchdog: Watchdog, valve: Any, period: float,
            name: str) -> float:
    """Hold the valve at neutral until the piston is at rest (``SETTLE_*``); the seconds it took.

    A piston still coasting from the previous segment would start the next one's log moving,
    and the identifier could then not take its initial pressures from a sealed chamber at rest.
    The safety monitor checks every sample (velocity from the position difference of the window).
    """
    m = max(4, int(round(SETTLE_WINDOW / period)))
    h = m // 2
    xs: list[float] = []
    n_max = int(round(SETTLE_MAX / period))
    for k in range(n_max):
        driver.wait_period()
        smp = driver.read()
        xs.append(smp.x)
        rest = math.inf
        v = 0.0
        if len(xs) >= m:
            w = xs[-m:]
            rest = abs(sum(w[h:]) / (m - h) - sum(w[:h]) / h)  # [m] between the window's halves
            v = rest / (h * period)
        reason = monitor.check(smp, v)
        if reason is not None:
            driver.neutral()
            raise SafetyFault(f"safety limit while settling before segment {name!r}: {reason}; valve at neutral")
        driver.write_volts(valve.v_neutral)
        watchdog.kick(False)
        if rest < SETTLE_DX:
            return (k + 1) * period
    return n_max * period


def excite(preset: str | Path | HardwareConfig, out: str | Path, seconds: float | None = None,
           unpaced: bool = False, seed: int | None = None, overwrite: bool = False,
           in_process: bool = False, echo: Any = print) -> dict[str, Any]:
    """Run the default recipe on the rig of hardware preset ``preset``; logs into ``out``.

    ``in_process`` (emulated rig only): run the emulated plant in this process
    (:class:`InProcessRig`) instead of the emulator's child process: the same protocol and
    plant, no inter-process round trip per sample.
    """
    from ..outdir import prepare_output_dir
    from . import make_driver

    hw = make_hardware_config(preset)
    if hw.driver == "emulated":
        emu: dict[str, Any] = {"mode": "lockstep"}
        if seed is not None:
            emu["seed"] = int(seed)
        hw = make_hardware_config(hw, emulator=emu)
    elif unpaced or in_process:
        raise ConfigError("--unpaced / --in-process: only on the emulated rig (a real rig runs in real time)")
    segs = default_recipe(hw.plant.stroke, hw.safety.stroke_margin, seconds)
    names = [f"{i:02d}_{s.name}.csv" for i, s in enumerate(segs)] + [MANIFEST]
    outp = prepare_output_dir(out, overwrite=overwrite, outputs=names)
    if in_process:
        driver: Any = InProcessRig(hw.emulated_plant(), hw.calibration, hw.control_period, seed=hw.emulator.seed)
    else:
        driver = make_driver(hw)
    if unpaced and not in_process:
        driver.timer = FreeRunTimer(hw.control_period)  # type: ignore[attr-defined]
    total = sum(s.duration + PRE_NEUTRAL for s in segs)
    echo(f"excite: {len(segs)} segments, {total:.1f} s of rig time (plus up to {SETTLE_MAX:g} s of settling before "
         f"each segment) on the {hw.driver} rig "
         f"({hw.control_period * 1e3:g} ms period) -> {outp}")
    t_wall = time.perf_counter()
    man = run_recipe(driver, hw, segs, outp, echo=echo)
    echo(f"excite: done in {time.perf_counter() - t_wall:.1f} s of wall time; manifest {outp / MANIFEST}")
    return man
