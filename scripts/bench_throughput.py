"""Throughput of the envs, side by side in one run: medians of several interleaved repeats.

Rows (all with uniformly random actions in [-1, 1], drawn before the clock starts):

* single env through ``gymnasium.make("PneumaticForce-v0")`` (with its wrappers), steps/s;
* the residual env ``gymnasium.make("PneumaticForceResidual-v0")``, agent steps/s (1 ms each:
  10 control periods of Design 1 underneath);
* the native vector env ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``
  at N = 1, 64, 1024, 4096, env-steps/s (one env-step = one 100 us control period), with
  ``info`` filled; at N = 1024 also with ``step_info=False``, and the residual vector env;
* Gymnasium's own CartPole vector env (``CartPole-v1``, vector entry point) as a reference;
* the bare kernel: :func:`pneumatic_env.kernel.rk4_period` over a batch of 1024 plants in
  ``prange`` with the same random commands, the ceiling (control periods/s; substeps/s =
  4 x that).  Efficiency = vector env (N = 1024) / bare kernel.

Every repeat runs each row once, in turn, for about ``--seconds``; the table gives the median
over ``--repeats`` and the spread (min-max).  Interleaving means background load from other
processes hits all rows alike; the load average is printed.  The CPU column is the process's
CPU time (all its threads) per unit, which other processes on the machine disturb much less
than the wall-clock rate; "CPU vs bare" compares work per env-step with work per bare period.
Run:

    PYTHONPATH=. python scripts/bench_throughput.py --repeats 7
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np
from numba import njit, prange

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pneumatic_env  # noqa: E402,F401  (registers the ids)
from pneumatic_env import closed_loop as CL  # noqa: E402
from pneumatic_env import kernel as K  # noqa: E402
from pneumatic_env import vector as _vector  # noqa: E402,F401  (sets its OMP_WAIT_POLICY default first)
from pneumatic_env.params import PlantParams  # noqa: E402

__all__ = ["main"]

TARGETS = {
    "single": 80_000.0,
    "residual": 20_000.0,
    "vector_1024": 1_500_000.0,
    "efficiency": 0.70,
}


@njit(cache=True, parallel=True)
def _bare_kernel(S: np.ndarray, P: np.ndarray, U: np.ndarray) -> None:
    """``U.shape[0]`` control periods of rk4_period for every row, rows in parallel."""
    for i in prange(S.shape[0]):
        for k in range(U.shape[0]):
            K.rk4_period(S[i], U[k, i], P[i])


@njit(cache=True)
def _bare_kernel_serial(S: np.ndarray, P: np.ndarray, U: np.ndarray) -> None:
    """:func:`_bare_kernel` on one core (the parallel speed-up is the ratio of the two)."""
    for i in range(S.shape[0]):
        for k in range(U.shape[0]):
            K.rk4_period(S[i], U[k, i], P[i])


# ---- one runner per row: each returns a callable that runs ~n units and returns the count
def _single_runner(env_id: str, chunk: int) -> Callable[[], int]:
    env = gym.make(env_id)
    env.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (chunk, 1)).astype(np.float32)

    def run() -> int:
        step = env.step
        for k in range(chunk):
            _, _, term, trunc, _ = step(acts[k])
            if term or trunc:
                env.reset()
        return chunk

    return run


def _vector_runner(env_id: str, n: int, chunk: int, **kwargs: object) -> Callable[[], int]:
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    venv.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (chunk, n, 1)).astype(np.float32)

    def run() -> int:
        step = venv.step
        for k in range(chunk):
            step(acts[k])
        return chunk * n

    return run


def _residual_vector_runner(n: int, chunk: int) -> Callable[[], int]:
    from pneumatic_env.residual import ResidualForceVectorEnv

    venv = ResidualForceVectorEnv(num_envs=n)
    venv.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (chunk, n, 1)).astype(np.float32)

    def run() -> int:
        for k in range(chunk):
            venv.step(acts[k])
        return chunk * n

    return run


def _cartpole_runner(n: int, chunk: int) -> Callable[[], int]:
    venv = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    acts = np.random.default_rng(0).integers(0, 2, (chunk, n))

    def run() -> int:
        step = venv.step
        for k in range(chunk):
            step(acts[k])
        return chunk * n

    return run


def _bare_runner(n: int, chunk: int, parallel: bool = True) -> Callable[[], int]:
    p = PlantParams()
    P = np.tile(p.to_array(), (n, 1))
    S = np.zeros((n, CL.N_ROW))
    for i in range(n):
        K.reset_state(S[i], P[i], 0.0, 0.0, 0.0)
    U = np.random.default_rng(0).uniform(-1, 1, (chunk, n)) * p.spool_max
    kernel = _bare_kernel if parallel else _bare_kernel_serial
    kernel(S[:2].copy(), P[:2], U[:1, :2])  # compile

    def run() -> int:
        kernel(S, P, U)
        return chunk * n

    return run


def _step_batch_runner(n: int, chunk: int) -> Callable[[], int]:
    """closed_loop.step_batch (the closed loop without the env layer) on the vector env's rows."""
    from pneumatic_env.vector import PneumaticForceVectorEnv

    v = PneumaticForceVectorEnv(num_envs=n)
    v.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (chunk, n))
    sse = np.zeros(n)
    nolog = np.zeros((n, 0, CL.N_LOG))
    CL.step_batch(v._s, v._p, v._r, v._noise, acts[0], v._pn, v._c, v._cs, v._cfg, v._obs, sse, nolog, 0)

    def run() -> int:
        v._cfg[:, CL.G_K0] = 1.0  # stay inside the noise block (timing only)
        for k in range(chunk):
            CL.step_batch(v._s, v._p, v._r, v._noise, acts[k], v._pn, v._c, v._cs, v._cfg, v._obs, sse, nolog, 0)
        return chunk * n

    return run


def _calibrate(run: Callable[[], int], seconds: float) -> int:
    """Return how many calls of ``run`` take about ``seconds`` (after a warm-up call)."""
    run()
    t0 = time.perf_counter()
    run()
    dt = time.perf_counter() - t0
    return max(1, int(round(seconds / max(dt, 1e-9))))


def _layer() -> str:
    try:
        return str(numba.threading_layer())
    except ValueError:  # no parallel region has run yet
        return f"{numba.config.THREADING_LAYER} (not started)"


def _machine() -> dict[str, str]:
    import stable_baselines3

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_env_step import cpu_name

    cpu = cpu_name()

    return {
        "cpu": cpu,
        "cores (os.cpu_count)": str(os.cpu_count()),
        "numba threads / layer": f"{numba.config.NUMBA_NUM_THREADS} / {_layer()}",
        "OMP_WAIT_POLICY (after importing pneumatic_env.vector)": os.environ.get("OMP_WAIT_POLICY", "(unset)"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "gymnasium": gym.__version__,
        "stable-baselines3": stable_baselines3.__version__,
        "os": platform.platform(),
    }


def main(argv: list[str] | None = None) -> int:
    """Measure every row, print the machine, versions and a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="interleaved repeats (median reported)")
    ap.add_argument("--seconds", type=float, default=0.6, help="target duration of one measurement [s]")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024, 4096], help="vector env sizes")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures to this file")
    ap.add_argument("--threading-layer", default=None, choices=["default", "workqueue", "omp", "tbb"],
                    help="numba threading layer (default: numba's choice, or NUMBA_THREADING_LAYER)")
    args = ap.parse_args(argv)
    if args.threading_layer is not None:
        numba.config.THREADING_LAYER = args.threading_layer  # before the first parallel launch
    if args.repeats < 1 or args.seconds <= 0:
        ap.error("--repeats must be >= 1 and --seconds > 0")

    # name, unit, factory (chunk sizes keep Python loop overhead out of the timing)
    rows: list[tuple[str, str, Callable[[], Callable[[], int]]]] = [
        ("single env, gymnasium.make(PneumaticForce-v0)", "steps/s",
         lambda: _single_runner("PneumaticForce-v0", 2000)),
        ("residual env, gymnasium.make(PneumaticForceResidual-v0)", "agent steps/s",
         lambda: _single_runner("PneumaticForceResidual-v0", 500)),
    ]
    for n in args.sizes:
        rows.append((f"vector env, N = {n}", "env-steps/s",
                     lambda n=n: _vector_runner("PneumaticForce-v0", n, max(2, 4096 // n))))
    if 1024 in args.sizes:
        rows.append(("vector env, N = 1024, step_info=False", "env-steps/s",
                     lambda: _vector_runner("PneumaticForce-v0", 1024, 4, step_info=False)))
        rows.append(("residual vector env, N = 1024", "agent steps/s",
                     lambda: _residual_vector_runner(1024, 2)))
        rows.append(("closed_loop.step_batch, 1024 plants (closed loop, no env layer)", "env-steps/s",
                     lambda: _step_batch_runner(1024, 4)))
    rows.append(("Gymnasium CartPole-v1 vector env, N = 1024 (reference)", "env-steps/s",
                 lambda: _cartpole_runner(1024, 50)))
    rows.append(("bare kernel: rk4_period, 1024 plants, one core", "control periods/s",
                 lambda: _bare_runner(1024, 2, parallel=False)))
    rows.append(("bare kernel: rk4_period, 1024 plants in prange (ceiling)", "control periods/s",
                 lambda: _bare_runner(1024, 4)))

    load0 = os.getloadavg()
    print(f"setting up {len(rows)} rows (compiling)...", file=sys.stderr)
    runners = [(name, unit, factory()) for name, unit, factory in rows]
    calls = [_calibrate(run, args.seconds) for _, _, run in runners]
    rates: list[list[float]] = [[] for _ in runners]
    cpu_ns: list[list[float]] = [[] for _ in runners]  # CPU time (all threads) per unit
    for rep in range(args.repeats):
        for j, (_, _, run) in enumerate(runners):
            count = 0
            c0 = time.process_time()
            t0 = time.perf_counter()
            for _ in range(calls[j]):
                count += run()
            rates[j].append(count / (time.perf_counter() - t0))
            cpu_ns[j].append((time.process_time() - c0) / count * 1e9)
        print(f"repeat {rep + 1}/{args.repeats} done", file=sys.stderr)
    load1 = os.getloadavg()

    med = {name: statistics.median(r) for (name, _, _), r in zip(runners, rates, strict=True)}
    bare_name = runners[-1][0]
    bare = med[bare_name]
    print("## Machine and versions\n")
    for k, v in _machine().items():
        print(f"- {k}: {v}")
    print(f"- load average (1 min) before / after: {load0[0]:.2f} / {load1[0]:.2f}")
    print(f"- {args.repeats} interleaved repeats of ~{args.seconds} s per row; median (min-max)\n")
    cpu = {name: statistics.median(c) for (name, _, _), c in zip(runners, cpu_ns, strict=True)}
    print("| row | unit | median | min - max | vs bare kernel | CPU ns per unit | CPU vs bare |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for (name, unit, _), r in zip(runners, rates, strict=True):
        comparable = unit in ("env-steps/s", "control periods/s") and "CartPole" not in name
        rel = f"{med[name] / bare:.0%}" if comparable else ""
        crel = f"{cpu[bare_name] / cpu[name]:.0%}" if comparable else ""
        print(f"| {name} | {unit} | {med[name]:,.0f} | {min(r):,.0f} - {max(r):,.0f} | {rel} "
              f"| {cpu[name]:,.0f} | {crel} |")
    from pneumatic_env.params import PlantParams

    nsub = PlantParams().substeps
    print(f"\nbare kernel = {bare:,.0f} control periods/s = {nsub * bare:,.0f} RK4 substeps/s "
          f"({nsub} substeps of {100 // nsub} us per 100 us period)")

    v1024 = med.get("vector env, N = 1024")
    checks = [
        ("single env >= 80,000 steps/s", med[runners[0][0]], TARGETS["single"]),
        ("residual env >= 20,000 agent steps/s", med[runners[1][0]], TARGETS["residual"]),
    ]
    if v1024 is not None:
        checks += [
            ("vector env N=1024 >= 1.5 M env-steps/s", v1024, TARGETS["vector_1024"]),
            ("vector env N=1024 >= 70 % of the bare kernel", v1024 / bare, TARGETS["efficiency"]),
        ]
    print("\n| target | measured | met |")
    print("|---|---:|:---:|")
    for label, value, target in checks:
        shown = f"{value:.0%}" if target < 1 else f"{value:,.0f}"
        print(f"| {label} | {shown} | {'yes' if value >= target else 'no'} |")
    if args.json is not None:
        args.json.write_text(json.dumps({
            "machine": _machine(), "load": [load0[0], load1[0]],
            "rows": {name: {"unit": unit, "median": med[name], "runs": r, "cpu_ns_per_unit": c}
                     for (name, unit, _), r, c in zip(runners, rates, cpu_ns, strict=True)},
        }, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
