"""``pneumatic-force hardware``: sensor read-out for calibration, and a first safe closed-loop run.

* ``read``: valve at neutral, sample the three inputs for ``--seconds`` and print mean and
  standard deviation in volts and in SI units (the calibration procedure of
  ``docs/hardware.md`` uses it);
* ``excite``: the identification recipe of :mod:`.excite` (segment logs + manifest in ``--output``);
* ``run``: a short force-tracking run with Design 1 (or Design 2) through
  ``PneumaticForceHardware-v0``; prints the tracking error and the loop's timing; the valve
  is at neutral when it returns, whatever happened.

**Dry run on the emulated rig** (``driver: emulated``): by default ``run`` puts the emulated
plant in lock-step (one control period of plant per loop period, whatever the host did) and
measures the loop's timing without enforcing it (overruns and watchdog trips are counted and
reported against the config's limits, not faulted), so the first run succeeds on a loaded
PC and says whether the real rig would hold the period. ``--strict-timing`` runs the config as
written (its ``emulator.mode``, ``max_overruns`` and watchdog), as the real rig would.

Works on the emulated rig (``--config emulated``, the default) and on a real one
(``--config paper_rig_ni`` or a YAML path).  Provides ``add_arguments(parser)`` and
``main(args) -> int`` for :mod:`pneumatic_env.cli`; run alone as
``python -m pneumatic_env.hardware.cli {read,run} ...``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from pneumatic_env.controllers.factory import controller_state, make_controller
from pneumatic_env.references import Reference

from ..exceptions import ConfigError, SafetyFault
from ..outdir import add_output_arguments
from .env import PneumaticForceHardwareEnv

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``read`` and ``run`` actions and their options."""
    parser.add_argument("action", choices=["read", "run", "excite"],
                        help="read: sensor read-out; run: first safe run; excite: the identification "
                             "recipe (pneumatic_env.hardware.excite), logs into --output DIR")
    parser.add_argument("--preset", "--config", dest="config", default="emulated", metavar="PRESET",
                        help="hardware preset in configs/hardware/ or a YAML path (default: emulated; "
                             "--config is the old spelling)")
    parser.add_argument("--seconds", type=float, default=None,
                        help="duration [s] (default: read 2, run 5)")
    parser.add_argument("--controller", choices=["design1", "design2"], default="design1",
                        help="run: the classical controller (default: design1)")
    parser.add_argument("--model", default=None, metavar="PRESET",
                        help="run: the controller's nominal model from this simulation preset (its nominal: block, "
                             "e.g. OUT/identified.yaml of `identify`); default: the hardware preset's plant with "
                             "Table 2's alpha_n, beta_n")
    parser.add_argument("--amplitude", type=float, default=None,
                        help="run: sine amplitude [N] (default: the config's reference)")
    parser.add_argument("--frequency", type=float, default=None, help="run: sine frequency [Hz]")
    parser.add_argument("--offset", type=float, default=0.0, help="run: sine offset [N]")
    parser.add_argument("--t-start", type=float, default=1.0,
                        help="run: error metrics from this time on [s] (default: 1)")
    parser.add_argument("--strict-timing", action="store_true",
                        help="run: on the emulated rig, enforce the config's timing limits (emulator.mode, "
                             "max_overruns, watchdog) as on a real rig; default: a lock-step dry run that "
                             "reports the timing without ending the run")
    add_output_arguments(parser, "run: write the trace (SI units) to this CSV file (--csv is the old spelling); "
                         "excite: the folder of the segment logs and their manifest", dest="csv", old="--csv",
                         overwrite_help="excite: replace the logs of an earlier run in --output")
    parser.add_argument("--unpaced", action="store_true",
                        help="excite, emulated rig only: no wall-clock pacing (the lock-step plant gives the "
                             "same logs, faster)")
    parser.add_argument("--in-process", action="store_true",
                        help="excite, emulated rig only: run the emulated plant in this process (same protocol, no "
                             "child process; implies --unpaced)")
    parser.add_argument("--seed", type=int, default=None, help="excite, emulated rig: sensor-noise seed")


def _read(env: object, seconds: float) -> int:
    drv = env.driver  # type: ignore[attr-defined]
    loop = env.loop  # type: ignore[attr-defined]
    loop.neutral()
    n = max(1, int(round(seconds / drv.period)))
    drv.start_clock()
    rows = []
    for _ in range(n):
        drv.wait_period()
        s = drv.read()
        rows.append((*s.volts, s.p_left, s.p_right, s.x))
    a = np.array(rows)
    print(f"{n} samples at {drv.period * 1e3:.3g} ms, valve at neutral ({drv.calibration.valve.v_neutral} V)")
    print(f"{'channel':8s} {'mean V':>10s} {'std mV':>9s} {'mean SI':>14s} {'std SI':>10s}")
    for i, (name, unit, scale) in enumerate((("p_left", "kPa", 1e-3), ("p_right", "kPa", 1e-3), ("x", "mm", 1e3))):
        print(f"{name:8s} {a[:, i].mean():10.4f} {a[:, i].std() * 1e3:9.2f} "
              f"{a[:, 3 + i].mean() * scale:10.3f} {unit:3s} {a[:, 3 + i].std() * scale:10.4f}")
    reason = loop.monitor.check(s, 0.0)
    print("envelope: " + ("OK" if reason is None else f"VIOLATED: {reason}"))
    return 0 if reason is None else 1


def _run(env: object, args: argparse.Namespace, seconds: float) -> int:
    cfg = env.config  # type: ignore[attr-defined]
    spec = cfg.reference
    amp = args.amplitude if args.amplitude is not None else spec.amplitude[0]
    freq = args.frequency if args.frequency is not None else spec.frequency[0]
    ref = Reference(kind="sine", amplitude=amp, frequency=freq, offset=args.offset)
    plant = env.plant  # type: ignore[attr-defined]
    if getattr(args, "model", None):
        import dataclasses

        from ..controllers.nominal import nominal_model

        model = nominal_model(args.model)
        # the hardware loop's period and grid (the control law integrates its error on it)
        model = dataclasses.replace(model, plant=model.plant.replace(control_period=plant.control_period,
                                                                     substeps=plant.substeps))
        print(f"{args.controller}: nominal model {model.source} (alpha_n {model.alpha_n:.4g}, beta_n "
              f"{model.beta_n:.4g})")
        ctrl = make_controller(args.controller, model).controller()
    else:
        ctrl = controller_state(args.controller, plant, nominal=cfg.nominal)  # the config's model
    _, info = env.reset(seed=0, options={"reference": ref})  # type: ignore[attr-defined]
    ctrl.reset()
    n = int(round(seconds / (env.hw.control_period * cfg.frame_skip)))  # type: ignore[attr-defined]
    trace, periods, jitter = [], [], []
    term, fault = False, None
    for _ in range(n):
        try:
            _, _, term, _, info = env.step(ctrl.action(info))  # type: ignore[attr-defined]
        except SafetyFault as exc:  # latched between steps (e.g. the watchdog while the PC stalled)
            term, fault = True, str(exc)
            break
        trace.append((info["time"], info["force_measured"], info["force_ref"], info["u_applied"],
                      info["valve_volts"], info["p_left_measured"], info["p_right_measured"],
                      info["x_measured"]))
        periods.append(info["period_achieved"])
        jitter.append(info["jitter"])
        if term:
            break
    env.loop.neutral()  # type: ignore[attr-defined]
    if not trace:
        print(f"episode terminated before its first period: {fault}")
        return 1
    tr = np.array(trace)
    sel = tr[:, 0] >= args.t_start
    print(f"{args.controller}: sine {amp:g} N, {freq:g} Hz, {tr[-1, 0]:.2f} s")
    if sel.any():
        e = tr[sel, 1] - tr[sel, 2]
        print(f"force error for t >= {args.t_start:g} s: peak {np.max(np.abs(e)):.2f} N, "
              f"rms {np.sqrt(np.mean(e * e)):.2f} N")
    else:
        print(f"no samples after t = {args.t_start:g} s: no error metrics")
    print(f"period: median {np.median(periods) * 1e3:.3f} ms, max {np.max(periods) * 1e3:.3f} ms; "
          f"jitter max {np.max(jitter) * 1e3:.3f} ms; overruns {info['overruns']}; "
          f"watchdog trips {info['watchdog_trips']}")
    if getattr(env, "dry_run", None) is not None:
        _timing_verdict(env.dry_run, len(periods), info["overruns"], info["watchdog_trips"])  # type: ignore[attr-defined]
    print(f"valve set point range: {tr[:, 4].min():.2f} .. {tr[:, 4].max():.2f} V; "
          f"position range {tr[:, 7].min() * 1e3:.1f} .. {tr[:, 7].max() * 1e3:.1f} mm")
    if args.csv:
        header = "t,force_measured,force_ref,u_applied,valve_volts,p_left_measured,p_right_measured,x_measured"
        np.savetxt(args.csv, tr, delimiter=",", header=header, comments="", fmt="%.9g")
        print(f"trace written to {args.csv}")
    if term:
        print(f"episode terminated: {fault or info['fault']}")
        return 1
    return 0


def _timing_verdict(limits: object, periods: int, overruns: int, trips: int) -> None:
    """Say whether the real rig would have held the period (the dry run measured, not enforced)."""
    lim = limits  # the config's SafetyLimits
    print(f"timing (lock-step dry run: measured, not enforced): {overruns} of {periods} periods overran "
          f"({100.0 * overruns / max(periods, 1):.1f} %), {trips} watchdog trip(s)")
    bad = overruns > lim.max_overruns or (trips > 0 and lim.watchdog_action == "fault")  # type: ignore[attr-defined]
    if not bad:
        print("timing OK: within the config's limits (max_overruns = "
              f"{lim.max_overruns}, watchdog {lim.watchdog_timeout * 1e3:.0f} ms)")  # type: ignore[attr-defined]
        return
    print(f"timing NOT OK for a real rig: with max_overruns = {lim.max_overruns} and a "  # type: ignore[attr-defined]
          f"{lim.watchdog_timeout * 1e3:.0f} ms watchdog this run would have ended early. "  # type: ignore[attr-defined]
          "What to do: stop other load on the PC (a quiet PC, performance CPU governor), or raise "
          "control_period (e.g. 2.0e-3 s), and measure with scripts/bench_hardware_loop.py "
          "(docs/hardware.md, section 5); --strict-timing runs this check as the rig would")


def _dry_run_overrides(config: str, seconds: float) -> tuple[dict, object | None]:
    """Overrides of the lock-step dry run on an emulated config, and the config's own limits."""
    from .config import make_hardware_config

    hw = make_hardware_config(config)
    if hw.driver != "emulated":
        return {}, None
    n = int(seconds / hw.control_period) + 2
    return {"emulator": {"mode": "lockstep"},
            "safety": {"max_overruns": max(n, hw.safety.max_overruns), "watchdog_action": "neutral"}}, hw.safety


def main(args: argparse.Namespace) -> int:
    """Run the chosen action; the environment (and the valve) is closed on every path."""
    if args.action == "excite":
        from .excite import excite

        if not args.csv:
            raise ConfigError("hardware excite: --output DIR is required (the folder of the logs)")
        man = excite(args.config, args.csv, seconds=args.seconds, unpaced=args.unpaced, seed=args.seed,
                     overwrite=args.overwrite, in_process=args.in_process)
        return 0 if man["complete"] else 1
    seconds = args.seconds if args.seconds is not None else (2.0 if args.action == "read" else 5.0)
    if not (seconds > 0 and seconds <= 3600):
        raise ConfigError(f"--seconds={seconds}: must be in (0, 3600]")
    overrides, limits = ({}, None)
    if args.action == "run" and not getattr(args, "strict_timing", False):
        overrides, limits = _dry_run_overrides(args.config, seconds)
    env = PneumaticForceHardwareEnv(args.config, **overrides)
    env.dry_run = limits  # type: ignore[attr-defined]
    try:
        if args.action == "read":
            return _read(env, seconds)
        return _run(env, args, seconds)
    finally:
        env.close()


if __name__ == "__main__":
    p = argparse.ArgumentParser(prog="python -m pneumatic_env.hardware.cli", description=__doc__.splitlines()[0])
    add_arguments(p)
    sys.exit(main(p.parse_args()))
