"""Timing of the hardware loop (PneumaticForceHardware-v0) on the emulated rig.

For each control period in ``--periods`` and each emulator mode (``realtime``: the plant in
the child process follows the wall clock; ``lockstep``: one control period per loop period),
one row runs Design 1 through the env exactly as a user would (``ControllerState.action(info)``
every step, ``frame_skip = 1``) on the paper's 90 N, 1 Hz sine for ``--seconds``, and reports:

* ``median``/``p99``/``max`` of the achieved control period [ms] (``info["period_achieved"]``);
* ``overrun %``: periods late by more than half a period (the safety layer's default);
* ``busy``: median time [us] one step spends outside the period wait (write + read round trip
  to the emulator, state update, safety checks, observation, info, the controller), i.e. the
  shortest period this host could hold;
* ``rms``: force error [N] for t >= 0.5 s;
* ``faults``: runs stopped by the safety layer (a host stall long enough to run the plant out
  of the envelope; the run's figures up to the fault are kept).

Each repeat runs every row in turn (background load hits all rows alike); the table gives the
median over ``--repeats``.  The watchdog is relaxed to 1 s and the overrun limit removed, so a
stall of the host shows in the figures instead of stopping the run.  Run::

    python scripts/bench_hardware_loop.py                  # 3 repeats, 1.5 s
    python scripts/bench_hardware_loop.py --periods 5e-4 1e-3 --repeats 5
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pneumatic_env.controllers.design1 import Design1  # noqa: E402
from pneumatic_env.exceptions import PneumaticForceError  # noqa: E402
from pneumatic_env.hardware.env import PneumaticForceHardwareEnv  # noqa: E402
from pneumatic_env.references import Reference  # noqa: E402

__all__ = ["main", "run_row"]

SINE = Reference(kind="sine", amplitude=90.0, frequency=1.0)


def run_row(period: float, mode: str, seconds: float) -> dict[str, float]:
    """One run; returns the figures of the table (SI units, see the module docstring)."""
    env = PneumaticForceHardwareEnv("emulated", control_period=period, emulator={"mode": mode},
                                    safety={"watchdog_timeout": 1.0, "max_overruns": 10**9})
    try:
        _, info = env.reset(seed=0, options={"reference": SINE})
        ctrl = Design1(nominal=env.plant).controller()
        n = int(round(seconds / period))
        per, busy, err, t = [], [], [], []
        wait = env.driver.wait_period
        waited = [0.0]

        def timed_wait() -> tuple[float, float]:
            t0 = time.perf_counter()
            out = wait()
            waited[0] += time.perf_counter() - t0
            return out

        env.driver.wait_period = timed_wait  # type: ignore[method-assign]
        fault = ""
        for _ in range(n):
            waited[0] = 0.0
            t0 = time.perf_counter()
            try:
                _, _, _, _, info = env.step(ctrl.action(info))
            except PneumaticForceError as exc:  # a host stall ran the plant out of the envelope
                fault = str(exc)
                break
            busy.append(time.perf_counter() - t0 - waited[0])
            per.append(info["period_achieved"])
            err.append(info["force_error"])
            t.append(info["time"])
        overruns = info["overruns"]
    finally:
        env.close()
    if fault:
        print(f"  fault after {len(per)} periods: {fault}", file=sys.stderr, flush=True)
    per_a = np.array(per[1:] or [np.nan])
    e = np.array(err)[np.array(t) >= 0.5]
    return {
        "faults": 1.0 if fault else 0.0,
        "median": float(np.median(per_a)),
        "p99": float(np.percentile(per_a, 99)),
        "max": float(per_a.max()),
        "overrun_pct": 100.0 * overruns / max(1, len(per) - 1),
        "busy": float(np.median(busy)),
        "rms": float(np.sqrt(np.mean(e * e))) if e.size else float("nan"),
    }


def main(argv: list[str] | None = None) -> int:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=float, nargs="+", default=[2e-4, 5e-4, 1e-3],
                    help="control periods [s] (multiples of the emulator's 100 us grid)")
    ap.add_argument("--modes", nargs="+", default=["realtime", "lockstep"])
    ap.add_argument("--seconds", type=float, default=1.5)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    rows = [(p, m) for p in a.periods for m in a.modes]
    res: dict[tuple[float, str], list[dict[str, float]]] = {r: [] for r in rows}
    load0 = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    for _ in range(a.repeats):
        for r in rows:
            print(f"  running {r[0] * 1e3:g} ms {r[1]}", file=sys.stderr, flush=True)
            res[r].append(run_row(r[0], r[1], a.seconds))
    load1 = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(f"hardware loop on the emulated rig, {a.seconds} s per run, median of {a.repeats} repeats; "
          f"cores {os.cpu_count()}, load avg (1 min) {load0[0]:.2f} -> {load1[0]:.2f}")
    print(f"{'period':>8s} {'mode':>9s} {'median ms':>10s} {'p99 ms':>8s} {'max ms':>8s} "
          f"{'overrun %':>10s} {'busy us':>8s} {'rms N':>7s} {'faults':>6s}")
    for (p, m) in rows:
        med = {k: statistics.median(d[k] for d in res[(p, m)]) for k in res[(p, m)][0]}
        n_faults = int(sum(d["faults"] for d in res[(p, m)]))
        print(f"{p * 1e3:6.2f}ms {m:>9s} {med['median'] * 1e3:10.3f} {med['p99'] * 1e3:8.3f} "
              f"{med['max'] * 1e3:8.2f} {med['overrun_pct']:10.2f} {med['busy'] * 1e6:8.1f} {med['rms']:7.2f} {n_faults:6d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
