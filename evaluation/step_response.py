"""Force step responses: rise time, overshoot, settling time, per controller.

:func:`step_metrics` reduces any sampled step response; :func:`step_response` runs one
controller (``"design1"``, ``"design2"``, a Design1/Design2 instance or a loaded residual
policy) on a force step of the simulated plant and reduces it; ``pneumatic-force step``
does that for several controllers, prints a table and writes ``step.png``, ``step.csv`` and
``step.json``.

Definitions (relative to the *commanded* step ``y0 -> y1``, size ``D = y1 - y0``):

* rise time [s]: from the first crossing of ``y0 + 0.1 D`` to the first crossing of
  ``y0 + 0.9 D`` (linear interpolation between samples);
* overshoot [%]: ``100 max(0, max_t sign(D) (y - y1)) / |D|`` after the step;
* settling time [s]: from the step until the response enters, for good, the band
  ``|y - y1| <= band |D|`` (2 % by default); NaN if it is still outside at the end;
* final error [N]: mean of ``y - y1`` over the last 10 % of the record (the slow integral
  modes may still be converging: this is not a limit value).

The simulated response is the *true* force ``S_l P_l - S_r P_r`` (log column ``force_true``),
by default with the sensor noise off (a 2 % band of a 50 N step is 1 N, below the force
noise of the calibrated sensors); ``noise=True`` runs the controller on noisy measurements.
The step reference has dF_d/dt = 0 (no impulse at the jump), as in the benchmark.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from agents.evaluate import policy_logs
from baselines.linear_control import closed_loop_tf, linear_design
from evaluation.benchmark.run import load_policy_arg
from pneumatic_env import closed_loop as CL
from pneumatic_env.config import load_config
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.linearization import linear_model, require_control
from pneumatic_env.outdir import (
    add_output_arguments,
    prepare_output_dir,
    save_figure,
    write_csv,
    write_json,
)
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.residual import agent_period_of
from pneumatic_env.rollout import simulate

__all__ = ["StepMetrics", "StepResult", "step_metrics", "step_response", "add_arguments", "main"]


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures (SI units; see the module docstring for the definitions)."""

    rise_time: float
    overshoot_pct: float
    settling_time: float
    peak: float
    final_error: float
    band: float


@dataclass(frozen=True)
class StepResult:
    """A simulated step: the metrics and the trace (``t`` [s], ``force`` [N], ``reference`` [N])."""

    controller: str
    metrics: StepMetrics
    t: np.ndarray
    force: np.ndarray
    reference: np.ndarray


#: what ``step`` writes into its folder (``--overwrite`` removes these, nothing else)
STEP_OUTPUTS = ("step.png", "step.csv", "step.json")

def _first_crossing(t: np.ndarray, e: np.ndarray, level: float) -> float:
    """First time the signed progress ``e`` (0 at the start, 1 at the target) reaches ``level``."""
    idx = np.nonzero(e >= level)[0]
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - e[i - 1]) / (e[i] - e[i - 1]) * (t[i] - t[i - 1]))


def step_metrics(t: np.ndarray, y: np.ndarray, y0: float, y1: float, t_step: float = 0.0,
                 band: float = 0.02) -> StepMetrics:
    """Metrics of a sampled response ``y(t)`` to a step ``y0 -> y1`` at ``t_step`` [s]."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 3:
        raise ConfigError(f"t and y must be 1-d, of one length >= 3; got {t.shape}, {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ConfigError("t and y must be finite")
    if np.any(np.diff(t) <= 0):
        raise ConfigError("t must be strictly increasing")
    d = float(y1) - float(y0)
    if d == 0.0 or not math.isfinite(d):
        raise ConfigError(f"step size y1 - y0 = {d}: must be finite and non-zero")
    if not 0.0 < band < 1.0:
        raise ConfigError(f"band={band}: a fraction in (0, 1)")
    sel = t >= t_step
    ts, ys = t[sel], y[sel]
    if ts.size < 3:
        raise ConfigError(f"fewer than 3 samples after t_step={t_step} s")
    prog = (ys - y0) / d
    rise = _first_crossing(ts, prog, 0.9) - _first_crossing(ts, prog, 0.1)
    over = max(0.0, float(np.max(np.sign(d) * (ys - y1)))) / abs(d) * 100.0
    outside = np.nonzero(np.abs(ys - y1) > band * abs(d))[0]
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == ys.size - 1:
        settle = math.nan
    else:
        i = int(outside[-1])
        # interpolate the band crossing between the last sample outside and the next one
        a, b = abs(ys[i] - y1), abs(ys[i + 1] - y1)
        lim = band * abs(d)
        frac = (a - lim) / (a - b) if a != b else 1.0
        settle = float(ts[i] + frac * (ts[i + 1] - ts[i]) - t_step)
    tail = ys[int(0.9 * ys.size):]
    peak = float(ys[np.argmax(np.sign(d) * ys)])
    return StepMetrics(float(rise), over, settle, peak, float(np.mean(tail) - y1), band)


def _controller(spec: Any, nominal: PlantParams) -> tuple[str, Any]:
    if hasattr(spec, "predict") and hasattr(spec, "env_kwargs"):
        return "policy", spec
    if (isinstance(spec, str) and spec in ("design1", "design2")) or isinstance(spec, Design1 | Design2):
        ctrl = make_controller(spec, nominal)  # the one factory (an instance keeps its own model)
        return f"design{ctrl.kind}", ctrl
    raise ConfigError(f"controller {spec!r}: 'design1', 'design2', a Design1/Design2 or a loaded policy")


def step_response(controller: Any = "design1", plant: PlantParams | None = None, amplitude: float = 20.0,
                  offset: float = 0.0, t_step: float = 0.1, duration: float = 0.6, *,
                  noise: bool = False, seed: int = 0, band: float = 0.02,
                  nominal: PlantParams | None = None) -> StepResult:
    """Simulate a force step ``offset -> offset + amplitude`` [N] at ``t_step`` [s].

    ``plant`` defaults to the paper-rig preset's; the controllers' nominal model is
    ``nominal`` (default: ``plant``).  The run lasts ``duration`` [s] (a multiple of 1 ms).
    """
    plant = load_config("paper_rig").plant if plant is None else plant
    for name, v in (("amplitude", amplitude), ("offset", offset), ("t_step", t_step), ("duration", duration)):
        if not math.isfinite(v):
            raise ConfigError(f"{name}={v}: must be finite")
    if amplitude == 0:
        raise ConfigError("amplitude=0: a step needs a non-zero size [N]")
    if not 0 <= t_step < duration:
        raise ConfigError(f"t_step={t_step} s must lie in [0, duration={duration} s)")
    name, ctrl = _controller(controller, plant if nominal is None else nominal)
    ref = Reference("step", float(amplitude), 1.0, offset=float(offset), t_step=float(t_step))
    run_plant = plant if noise else plant.replace(pressure_noise=0.0, position_noise=0.0)
    if name == "policy":
        period = agent_period_of(ctrl.env_kwargs)
        dur = math.ceil(duration / period - 1e-9) * period
        log = policy_logs(ctrl, [run_plant], [ref], [seed], dur)[0]
    else:
        log = simulate(run_plant, ref, ctrl, duration, seed, noise).log
    t = log[:, CL.LOG_COLUMNS.index("t")]
    f = log[:, CL.LOG_COLUMNS.index("force_true")]
    r = log[:, CL.LOG_COLUMNS.index("force_ref")]
    m = step_metrics(t, f, offset, offset + amplitude, t_step, band)
    return StepResult(name, m, t, f, r)


# ---- CLI ---------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``step`` options to ``parser``."""
    parser.add_argument("--controller", default="design1,design2", metavar="C[,C...]",
                        help="design1, design2, a comma list (default: design1,design2); --policy adds one")
    parser.add_argument("--policy", default=None, metavar="PATH", help="a saved residual policy")
    parser.add_argument("--preset", default="paper_rig", metavar="P", help="env preset (default: paper_rig)")
    parser.add_argument("--amplitude", type=float, default=20.0, metavar="N", help="step size [N] (default: 20)")
    parser.add_argument("--offset", type=float, default=0.0, metavar="N", help="force before the step [N] (default: 0)")
    parser.add_argument("--t-step", type=float, default=0.1, metavar="S", help="step time [s] (default: 0.1)")
    parser.add_argument("--duration", type=float, default=0.6, metavar="S", help="run length [s] (default: 0.6)")
    parser.add_argument("--band", type=float, default=0.02, metavar="FRAC",
                        help="settling band, fraction of the step (default: 0.02)")
    parser.add_argument("--noise", action="store_true", help="run with the preset's sensor noise")
    parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed (default: 0)")
    parser.add_argument("--linear", action="store_true",
                        help="overlay the linearized closed loop's step (design1/design2; needs python-control)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_output_arguments(parser, "folder for step.png, step.csv, step.json (default: ./step, or a fresh ./step_2 "
                         "... when it holds results)", default="step", dest="output", metavar="DIR")


def _linear_step(name: str, ctrl: Any, plant: PlantParams, offset: float, amplitude: float,
                 t: np.ndarray, t_step: float) -> np.ndarray:
    """The linearized closed loop's response on the grid ``t`` (force [N])."""
    control = require_control()
    lm = linear_model(plant, force=offset, p_mean=0.5 * (plant.initial_pressure_left + plant.initial_pressure_right))
    sys = closed_loop_tf(linear_design(ctrl, lm), lm, feedforward=False)
    tt = t[t >= t_step] - t_step
    resp = control.step_response(sys, T=tt)
    y = np.full(t.shape, offset)
    y[t >= t_step] = offset + amplitude * np.asarray(resp.outputs).ravel()
    return y


def main(args: argparse.Namespace) -> int:
    """Run the steps, print the metrics, write the figure, CSV and JSON."""
    if args.seed < 0:
        raise ConfigError(f"--seed={args.seed}: must be an integer >= 0 (numpy's generators take no negative seed)")
    specs: list[Any] = [s.strip() for s in str(args.controller).split(",") if s.strip()]
    bad = [s for s in specs if s not in ("design1", "design2")]
    if bad:
        raise ConfigError(f"--controller {args.controller!r}: each must be design1 or design2")
    if args.policy is not None:
        specs.append(load_policy_arg(args.policy))
    if not specs:
        raise ConfigError("no controller: give --controller or --policy")
    plant = load_config(args.preset).plant
    # the shared output rule (pneumatic_env.outdir): checked, created and locked before any compute
    out = prepare_output_dir(args.output, getattr(args, "overwrite", False), STEP_OUTPUTS,
                             auto_fresh=str(args.output) == "step")

    results = [step_response(s, plant, args.amplitude, args.offset, args.t_step, args.duration,
                             noise=args.noise, seed=args.seed, band=args.band)
               for s in tqdm(specs, desc="step", unit="controller", disable=args.no_progress, leave=False)]
    linear: dict[str, np.ndarray] = {}
    if args.linear:
        for spec, res in zip(specs, results, strict=True):
            if isinstance(spec, str):
                _, ctrl = _controller(spec, plant)
                linear[res.controller] = _linear_step(res.controller, ctrl, plant, args.offset,
                                                      args.amplitude, res.t, args.t_step)
    print(f"force step {args.offset:g} -> {args.offset + args.amplitude:g} N at t = {args.t_step:g} s, "
          f"preset {args.preset!r}, sensor noise {'on' if args.noise else 'off'}, band {100 * args.band:g} %")
    print(f"{'controller':<12}{'rise [ms]':>11}{'overshoot [%]':>15}{'settling [ms]':>15}{'final err [N]':>14}")
    rows = []
    for res in results:
        m = res.metrics
        print(f"{res.controller:<12}{1e3 * m.rise_time:>11.1f}{m.overshoot_pct:>15.1f}"
              f"{1e3 * m.settling_time:>15.1f}{m.final_error:>14.2f}")
        rows.append({"controller": res.controller, **asdict(m)})
        if res.controller in linear:
            lm_ = step_metrics(res.t, linear[res.controller], args.offset, args.offset + args.amplitude,
                               args.t_step, args.band)
            print(f"{'  linear':<12}{1e3 * lm_.rise_time:>11.1f}{lm_.overshoot_pct:>15.1f}"
                  f"{1e3 * lm_.settling_time:>15.1f}{lm_.final_error:>14.2f}")
            rows.append({"controller": f"{res.controller} (linearized)", **asdict(lm_)})
    write_csv(out / "step.csv", ([r[k] for k in rows[0]] for r in rows), list(rows[0]))
    write_json(out / "step.json", {"preset": str(args.preset), "amplitude_n": args.amplitude,
                                   "offset_n": args.offset, "t_step_s": args.t_step,
                                   "noise": args.noise, "rows": rows}, default=None)
    import matplotlib  # heavy: only when a figure is drawn (kept off pneumatic-force --help)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ax.plot(results[0].t, results[0].reference, "k--", lw=1, label="reference")
    for i, res in enumerate(results):
        ax.plot(res.t, res.force, color=f"C{i}", lw=1.3, label=f"{res.controller} (simulated)")
        if res.controller in linear:
            ax.plot(res.t, linear[res.controller], color=f"C{i}", lw=1, ls=":", label=f"{res.controller} (linearized)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"force step {args.amplitude:g} N, {args.preset}", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out / "step.png", dpi=110)
    plt.close(fig)
    for name in ("step.png", "step.csv", "step.json"):
        print(f"wrote {out / name}")
    return 0
