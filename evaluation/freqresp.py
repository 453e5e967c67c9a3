"""``pneumatic-force freqresp``: frequency response of the *nonlinear* simulated plant.

Stepped sines: one simulated plant per frequency, all frequencies in one parallel batch of
the jitted 100 us loop (:mod:`pneumatic_env.closed_loop`).  Each run starts at the operating
point, settles for ``settle_periods`` periods of the lowest frequency (at least 0.5 s), then
the rest of the run is cut into ``segments`` equal segments; in each, input and output are
fitted by least squares with ``a + b t + c cos(w t) + d sin(w t)`` (the linear term absorbs a
slow drift), giving complex amplitudes U_k, Y_k.  Then

* response ``H = sum_k conj(U_k) Y_k / sum_k |U_k|^2`` (the H1 estimator), gain in dB and
  phase in degrees,
* coherence ``|sum_k conj(U_k) Y_k|^2 / (sum_k |U_k|^2 sum_k |Y_k|^2)`` in [0, 1]: 1 for a
  noise-free linear time-invariant response, lower with sensor noise and with a response
  that changes from segment to segment (drift, a nonlinearity that is not a fixed gain).

**Loops.**

* ``open``: spool command [m] -> measured force [N].  The force integrates the spool command,
  so the run must not drift: the operating point is the valve-centred equilibrium of
  :func:`pneumatic_env.linearization.operating_point` (by default zero force, both chambers at
  the valve's balance pressure, where a zero-mean spool sine does not pump the chambers;
  the piston held by static friction, or blocked with ``--load blocked``), and the input is
  a cosine (its integral has zero mean).  ``--amplitude`` is the force amplitude [N] the
  *linearized* model predicts at each frequency; the spool amplitude follows from it
  (capped at u_max).  The input is timed at the start of each zero-order-hold period; the
  linear overlay includes the hold (:func:`baselines.linear_control.zoh_factor`).
* ``design1``, ``design2``, ``policy``: reference [N] -> measured force [N] of the closed
  loop, a sine of ``--amplitude`` N about the operating force; the controllers use the
  preset's plant as their nominal model (as the benchmark does).

Units: SI; gain in dB of N/m (open) or N/N (closed), phase in degrees.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from tqdm.auto import tqdm

from agents.evaluate import policy_logs
from baselines.linear_control import closed_loop_response as lin_resp
from baselines.linear_control import linear_design, zoh_factor
from evaluation.benchmark.run import load_policy_arg
from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as K
from pneumatic_env.config import load_config
from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.linearization import linear_model, operating_point
from pneumatic_env.outdir import prepare_output_dir, save_figure, write_json
from pneumatic_env.outdir import write_csv as write_table
from pneumatic_env.params import PlantParams
from pneumatic_env.references import N_REF, Reference
from pneumatic_env.residual import agent_period_of
from pneumatic_env.rollout import simulate_batch

__all__ = [
    "FreqResponse",
    "sine_coefficients",
    "estimate_response",
    "open_loop_response",
    "closed_loop_response",
    "plant_at",
    "add_arguments",
    "main",
    "LOOPS",
]

#: loops the command measures
LOOPS: tuple[str, ...] = ("open", "design1", "design2", "policy")
_MIN_SETTLE = 0.5  # s


@dataclass(frozen=True)
class FreqResponse:
    """A measured frequency response (and optionally the linear model's at the same points).

    ``freq_hz`` [Hz]; ``response`` complex (N/m open loop, N/N closed loop); ``coherence``
    [-]; ``input_amplitude`` (m of spool or N of reference); ``linear`` complex or None.
    """

    loop: str
    freq_hz: np.ndarray
    response: np.ndarray
    coherence: np.ndarray
    input_amplitude: np.ndarray
    output_amplitude: np.ndarray
    linear: np.ndarray | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def gain_db(self) -> np.ndarray:
        """Gain [dB]."""
        return 20.0 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase [deg], unwrapped over frequency."""
        return np.degrees(np.unwrap(np.angle(self.response)))

    def linear_gain_db(self) -> np.ndarray | None:
        """The linear model's gain [dB] (None without one)."""
        return None if self.linear is None else 20.0 * np.log10(np.abs(self.linear))

    def linear_phase_deg(self) -> np.ndarray | None:
        """The linear model's phase [deg], unwrapped (None without one)."""
        return None if self.linear is None else np.degrees(np.unwrap(np.angle(self.linear)))

    def difference(self, f_max: float = 50.0) -> dict[str, float]:
        """Max |gain difference| [dB] and |phase difference| [deg] to the linear model, f <= f_max."""
        if self.linear is None:
            raise ConfigError("no linear model to compare with (use --linear)")
        sel = self.freq_hz <= f_max * (1 + 1e-12)
        dg = np.abs(20.0 * np.log10(np.abs(self.response[sel]) / np.abs(self.linear[sel])))
        dp = np.abs(np.degrees(np.angle(self.response[sel] / self.linear[sel])))
        return {"f_max_hz": f_max, "max_gain_diff_db": float(np.max(dg)),
                "max_phase_diff_deg": float(np.max(dp)), "min_coherence": float(np.min(self.coherence[sel]))}


# ---- estimation -------------------------------------------------------------------------
def sine_coefficients(t: np.ndarray, y: np.ndarray, freq: float, segments: int) -> np.ndarray:
    """Complex amplitude Y_k of ``freq`` [Hz] in each of ``segments`` equal parts of (t, y).

    Least squares on ``a + b t + Re(Y e^{j w t})``; returns shape (segments,).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ConfigError(f"t and y must be 1-d of one length, got {t.shape} and {y.shape}")
    n = t.size // segments
    if n < 4:
        raise ConfigError(f"{t.size} samples cannot make {segments} segments")
    w = 2.0 * math.pi * freq
    out = np.empty(segments, dtype=complex)
    for k in range(segments):
        ts = t[k * n:(k + 1) * n]
        ys = y[k * n:(k + 1) * n]
        tc = ts - ts.mean()
        basis = np.column_stack([np.ones_like(ts), tc, np.cos(w * ts), np.sin(w * ts)])
        coef, *_ = np.linalg.lstsq(basis, ys, rcond=None)
        out[k] = coef[2] - 1j * coef[3]
    return out


def estimate_response(tu: np.ndarray, u: np.ndarray, ty: np.ndarray, y: np.ndarray, freq: float,
                      segments: int) -> tuple[complex, float, float, float]:
    """(H, coherence, |U|, |Y|) at ``freq`` [Hz] from input (tu, u) and output (ty, y)."""
    U = sine_coefficients(tu, u, freq, segments)
    Y = sine_coefficients(ty, y, freq, segments)
    suu = float(np.sum(np.abs(U) ** 2))
    syy = float(np.sum(np.abs(Y) ** 2))
    suy = complex(np.sum(np.conj(U) * Y))
    if suu == 0.0:
        raise ConfigError(f"no input at {freq} Hz")
    coh = abs(suy) ** 2 / (suu * syy) if syy > 0 else 0.0
    return suy / suu, coh, float(np.mean(np.abs(U))), float(np.mean(np.abs(Y)))


# ---- simulation --------------------------------------------------------------------------
def _durations(freqs: np.ndarray, settle_periods: float, segments: int, dt: float) -> tuple[int, int]:
    fmin = float(np.min(freqs))
    settle = max(settle_periods / fmin, _MIN_SETTLE)
    window = segments / fmin
    return int(round(settle / dt)), int(round((settle + window) / dt))


def plant_at(plant: PlantParams, op: Any, blocked: bool = False) -> PlantParams:
    """``plant`` starting at the operating point ``op`` (position, pressures); ``blocked``
    holds the piston there (``load_mode: motion``, amplitude 0).
    """
    kw: dict[str, Any] = {"initial_position": op.x, "initial_pressure_left": op.p_left,
                          "initial_pressure_right": op.p_right}
    if blocked:
        kw.update(load_mode="motion", motion_center=op.x, motion_amplitude=0.0)
    return plant.replace(**kw)


@njit(cache=True, error_model="numpy")
def _sine_commands(w: np.ndarray, amp: np.ndarray, dt: float, umax: float, U: np.ndarray, A: np.ndarray) -> None:
    """Spool command ``U[i, k] = amp[i] cos(w[i] k dt)`` [m] and its normalised action ``A = U / umax``."""
    for i in range(w.shape[0]):
        for k in range(U.shape[1]):
            t = k * dt
            u = amp[i] * math.cos(w[i] * t)
            U[i, k] = u
            A[i, k] = u / umax


def _open_loop_batch(p: np.ndarray, z0: float, w: np.ndarray, amp: np.ndarray, noise: np.ndarray,
                     n: int, U: np.ndarray, Y: np.ndarray) -> None:
    """Spool command ``amp[i] cos(w[i] t)`` [m] held per control period; measured force -> Y.

    Row i is one frequency: ``n`` agent steps of one control period each with the action of
    :func:`_sine_commands`, through the one batch loop (:func:`pneumatic_env.closed_loop.step_rows`).
    """
    m = w.shape[0]
    cfg = np.zeros(CL.N_CFG)
    cfg[CL.G_N] = 1
    cfg[CL.G_FS] = 1.0
    cfg[CL.G_DS] = 1.0
    cfg[CL.G_IS] = 1.0
    cfg[CL.G_PS] = 1.0
    cfg[CL.G_VS] = 1.0
    cfg[CL.G_OBSCLIP] = 1e300
    S = np.zeros((m, CL.N_ROW))
    CS = np.zeros((m, CL.N_CSTATE))
    P = np.tile(p, (m, 1))
    R = np.zeros((m, N_REF))
    for i in range(m):
        CL.reset_row(S[i], P[i], R[i], noise[i, 0], CS[i])
    S[:, K.S_Z] = z0
    CFG = np.tile(cfg, (m, 1))
    CFG[:, CL.G_K0] = 1
    A = np.zeros((m, n))
    _sine_commands(w, amp, p[K.P_DT], p[K.P_UMAX], U, A)
    LOG = np.zeros((m, n, CL.N_LOG))
    # the agent alone (kind 0): the plant's vector fills the unused controller rows
    CL.step_rows(S, P, R, noise, CL.NO_I, A, P, P.copy(), CS, CFG, np.zeros((m, 16), dtype=np.float32), CL.NO_F,
                 LOG, CL.NO_I, 0, CL.NO_ACC, 0, CL.NO_B, CL.NO_F, CL.NO_F, CL.NO_I, CL.NO_F, CL.NO_B, CL.NO_B,
                 CL.NO_INFO, CL.NO_OBS)
    Y[:] = LOG[:, :, CL.LOG_COLUMNS.index("force_measured")]


def _noise(m: int, n: int, seed: int, on: bool) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal((m, n + 1, 3)) if on else np.zeros((m, n + 1, 3))


def open_loop_response(plant: PlantParams, freqs: np.ndarray, amplitude: float = 5.0, *,
                       force: float = 0.0, x0: float | None = None, blocked: bool = False,
                       noise: bool = True, seed: int = 0, segments: int = 4,
                       settle_periods: float = 2.0, linear: bool = False) -> FreqResponse:
    """Spool -> measured force of the nonlinear plant at ``freqs`` [Hz] (module docstring).

    ``amplitude`` [N] is the force amplitude the linearized model predicts (it sets each
    frequency's spool amplitude); ``force`` [N] and ``x0`` [m] the operating point.
    """
    freqs = _check_freqs(freqs, plant, segments, closed=False)
    _check_amplitude(amplitude)
    op = operating_point(plant, x0=x0, force=force)
    pl = plant_at(plant, op, blocked)
    lm = linear_model(pl, op if not blocked else operating_point(pl, x0=op.x, force=force))

    g_lin = lm.frequency_response(freqs) * zoh_factor(freqs, pl.control_period)
    amp = np.minimum(amplitude / np.abs(g_lin), pl.spool_max)
    dt = pl.control_period
    k0, n = _durations(freqs, settle_periods, segments, dt)
    U = np.zeros((len(freqs), n))
    Y = np.zeros((len(freqs), n))
    _open_loop_batch(pl.to_array(), op.z if not blocked else 0.0, 2 * math.pi * freqs, amp,
                     _noise(len(freqs), n, seed, noise), n, U, Y)
    t = np.arange(n) * dt
    res = [estimate_response(t[k0:], U[i, k0:], t[k0:] + dt, Y[i, k0:], f, segments)
           for i, f in enumerate(freqs)]
    meta = {"operating_point": op.__dict__, "blocked": blocked, "noise": noise, "seed": seed,
            "duration_s": n * dt, "settle_s": k0 * dt, "segments": segments,
            "input": "spool command [m]", "output": "measured force [N]",
            "spool_capped": bool(np.any(amp >= pl.spool_max))}
    return FreqResponse("open", freqs, np.array([r[0] for r in res]), np.array([r[1] for r in res]),
                        amp, np.array([r[3] for r in res]), g_lin if linear else None, meta)


def closed_loop_response(plant: PlantParams, loop: str, freqs: np.ndarray, amplitude: float = 5.0, *,
                         force: float = 0.0, x0: float | None = None, blocked: bool = False,
                         noise: bool = True, seed: int = 0, segments: int = 4,
                         settle_periods: float = 2.0, linear: bool = False, policy: Any = None,
                         nominal: PlantParams | None = None) -> FreqResponse:
    """Reference -> measured force of ``loop`` (``design1``, ``design2``, ``policy``) at
    ``freqs`` [Hz], a sine of ``amplitude`` [N] about ``force`` [N] (module docstring).
    """
    freqs = _check_freqs(freqs, plant, segments)
    _check_amplitude(amplitude)
    nominal = plant if nominal is None else nominal
    op = operating_point(plant, x0=x0, force=force)
    pl = plant_at(plant, op, blocked)
    dt = pl.control_period
    k0, n = _durations(freqs, settle_periods, segments, dt)
    refs = [Reference("sine", float(amplitude), float(f), offset=float(force)) for f in freqs]
    seeds = [seed + i for i in range(len(freqs))]
    ctrl = None
    if loop == "policy":
        if policy is None:
            raise ConfigError("loop 'policy' needs a policy (--policy PATH)")

        period = agent_period_of(policy.env_kwargs)
        n_agent = int(math.ceil(n * dt / period - 1e-9))
        n = int(round(n_agent * period / dt))
        plants = [pl if noise else pl.replace(pressure_noise=0.0, position_noise=0.0)] * len(freqs)
        logs = policy_logs(policy, plants, refs, seeds, n_agent * period)
    elif loop in ("design1", "design2"):
        ctrl = make_controller(loop, nominal)
        logs = simulate_batch([pl] * len(freqs), refs, [ctrl] * len(freqs), n * dt, seeds, noise)
    else:
        raise ConfigError(f"loop {loop!r}: must be one of {LOOPS}")
    ti = CL.LOG_COLUMNS.index
    res = [estimate_response(lg[k0:, ti("t")], lg[k0:, ti("force_ref")], lg[k0:, ti("t")],
                             lg[k0:, ti("force_measured")], f, segments)
           for lg, f in zip(logs, freqs, strict=True)]
    lin = None
    if linear:
        if ctrl is None:
            raise ConfigError("--linear: a learned policy has no linear model; use design1/design2")

        lm = linear_model(pl, operating_point(pl, x0=op.x, force=force))
        lin = lin_resp(linear_design(ctrl, lm), lm, freqs)
    meta = {"operating_point": op.__dict__, "blocked": blocked, "noise": noise, "seed": seed,
            "duration_s": n * dt, "settle_s": k0 * dt, "segments": segments,
            "input": "force reference [N]", "output": "measured force [N]"}
    return FreqResponse(loop, freqs, np.array([r[0] for r in res]), np.array([r[1] for r in res]),
                        np.full(len(freqs), float(amplitude)), np.array([r[3] for r in res]), lin, meta)


#: bounds of one measurement, checked before any allocation: the lowest frequency [Hz] (below it the
#: force loops answer with their static gain: their slowest closed-loop pole is above 1 Hz), the
#: frequencies, segments, the log [bytes] and the simulated time of all loops [s] (default run: 90 s a loop)
F_MIN_HZ, MAX_FREQS, MAX_SEGMENTS, MAX_LOG_BYTES, MAX_SIMULATED_S = 0.05, 1000, 64, 2 * 1024**3, 2000.0


def _check_freqs(freqs: Any, plant: PlantParams, segments: int = 4, closed: bool = True,
                 n_loops: int = 1) -> np.ndarray:
    """The frequencies as an array, checked against the bounds above before anything is allocated."""
    f = np.asarray(freqs, dtype=float)
    nyq = 0.5 / plant.control_period
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0) or np.any(f >= nyq):
        raise ConfigError(f"frequencies must be a non-empty list of finite values in (0, {nyq:g}) Hz")
    if f.size > MAX_FREQS:
        raise ConfigError(f"{f.size} frequencies: at most {MAX_FREQS} in one measurement")
    if np.min(f) < F_MIN_HZ:
        raise ConfigError(f"frequency {np.min(f):g} Hz: the lowest measured is {F_MIN_HZ:g} Hz (below it the force "
                          f"loops answer with their static gain, and the run would simulate {(2 + segments) / np.min(f):.3g} "
                          "s per frequency)")
    if not (isinstance(segments, int) and 2 <= segments <= MAX_SEGMENTS):
        raise ConfigError(f"segments={segments!r}: an integer in [2, {MAX_SEGMENTS}]")
    n = _durations(f, 2.0, segments, plant.control_period)[1]
    sim_s, need = n * plant.control_period * f.size * n_loops, float(n) * f.size * (CL.N_LOG if closed else 3) * 8
    if sim_s > MAX_SIMULATED_S or need > MAX_LOG_BYTES:
        raise ConfigError(f"{f.size} frequencies from {np.min(f):g} Hz, {segments} segments, {n_loops} loop(s): "
                          f"{sim_s:.0f} simulated seconds and a {need / 2**30:.1f} GiB log (limits {MAX_SIMULATED_S:g} s, "
                          f"a few minutes of compute, and {MAX_LOG_BYTES / 2**30:g} GiB): raise the lowest frequency, "
                          "or use fewer frequencies, segments or loops")
    return f


def _check_amplitude(a: float) -> None:
    if not (math.isfinite(a) and a > 0):
        raise ConfigError(f"--amplitude={a}: a positive force amplitude in N")


# ---- output ------------------------------------------------------------------------------
#: what ``freqresp`` writes into its folder (``--overwrite`` removes these globs, nothing else)
FREQRESP_OUTPUTS = ("freqresp_*.csv", "bode_open.png", "bode_closed.png", "freqresp.json")
_CSV_COLUMNS = ("frequency_hz", "gain_db", "phase_deg", "coherence", "input_amplitude",
                "output_amplitude_n", "linear_gain_db", "linear_phase_deg")


def write_csv(fr: FreqResponse, path: Path) -> None:
    """One row per frequency (columns ``_CSV_COLUMNS``; linear columns empty without --linear)."""
    lg, lp = fr.linear_gain_db(), fr.linear_phase_deg()
    write_table(path, ([f"{f:.6g}", f"{fr.gain_db[i]:.4f}", f"{fr.phase_deg[i]:.3f}", f"{fr.coherence[i]:.5f}",
                      f"{fr.input_amplitude[i]:.6g}", f"{fr.output_amplitude[i]:.6g}",
                      "" if lg is None else f"{lg[i]:.4f}", "" if lp is None else f"{lp[i]:.3f}"]
                     for i, f in enumerate(fr.freq_hz)), _CSV_COLUMNS)


def plot_bode(results: list[FreqResponse], path: Path, title: str) -> None:
    """Bode plot of all ``results`` (measured: markers; linear model: lines)."""
    import matplotlib  # heavy: only when a figure is drawn (kept off pneumatic-force --help)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True)
    for i, fr in enumerate(results):
        col = f"C{i}"
        unit = "N/m" if fr.loop == "open" else "N/N"
        ax1.semilogx(fr.freq_hz, fr.gain_db, "o", color=col, ms=4, label=f"{fr.loop}: simulated ({unit})")
        ax2.semilogx(fr.freq_hz, fr.phase_deg, "o", color=col, ms=4)
        if fr.linear is not None:
            ax1.semilogx(fr.freq_hz, fr.linear_gain_db(), "-", color=col, lw=1.2, label=f"{fr.loop}: linearized")
            ax2.semilogx(fr.freq_hz, fr.linear_phase_deg(), "-", color=col, lw=1.2)
    ax1.set_ylabel("gain [dB]")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax1.grid(True, which="both", alpha=0.3)
    ax2.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    ax1.set_title(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


# ---- CLI ---------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``freqresp`` options to ``parser``."""
    parser.add_argument("--loop", default="open", metavar="L[,L...]",
                        help="open (spool -> force), design1, design2 (reference -> force); a comma "
                             "list; --policy adds 'policy' (default: open)")
    parser.add_argument("--policy", default=None, metavar="PATH", help="a saved residual policy (closed loop)")
    parser.add_argument("--preset", default="paper_rig", metavar="P",
                        help="env preset name or YAML path; its default plant is simulated (default: paper_rig)")
    parser.add_argument("--amplitude", type=float, default=5.0, metavar="N",
                        help="force amplitude [N]: the reference sine (closed loop) or the linearized "
                             "model's force for the chosen spool amplitude (open loop) (default: 5)")
    parser.add_argument("--force", type=float, default=0.0, metavar="N",
                        help="operating force [N] (reference offset; open loop: the equilibrium) (default: 0)")
    parser.add_argument("--position", type=float, default=None, metavar="M",
                        help="operating piston position [m] (default: the preset's initial_position)")
    parser.add_argument("--load", choices=("preset", "blocked"), default="preset",
                        help="preset: the preset's load (paper_rig: free piston held by friction); "
                             "blocked: the piston held at --position (default: preset)")
    parser.add_argument("--fmin", type=float, default=1.0, metavar="HZ", help="lowest frequency (default: 1)")
    parser.add_argument("--fmax", type=float, default=100.0, metavar="HZ", help="highest frequency (default: 100)")
    parser.add_argument("--points", type=int, default=15, metavar="N",
                        help="log-spaced frequencies (default: 15)")
    parser.add_argument("--freqs", default=None, metavar="F1,F2,...",
                        help="explicit frequencies [Hz], a comma list (replaces --fmin/--fmax/--points)")
    parser.add_argument("--segments", type=int, default=4, metavar="N",
                        help="segments for the averages and the coherence, >= 2 (default: 4)")
    parser.add_argument("--linear", action="store_true", help="overlay the linearized model's response")
    parser.add_argument("--compare-up-to", type=float, default=50.0, metavar="HZ",
                        help="with --linear, report the max gain/phase difference up to this frequency (default: 50)")
    parser.add_argument("--no-noise", action="store_true", help="switch the sensor noise off")
    parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed of the first frequency (default: 0)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (simulated seconds)")
    parser.add_argument("--output", "-o", "--out", dest="output", default="freqresp", metavar="DIR",
                        help="folder for bode_open.png, bode_closed.png, freqresp_<loop>.csv, freqresp.json "
                             "(default: ./freqresp, or a fresh ./freqresp_2 ... when it holds results)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace this command's files in a non-empty --output (other files are kept)")


def main(args: argparse.Namespace) -> int:
    """Measure, print a summary, write the CSVs, the Bode plot and a JSON summary."""
    loops = [s.strip() for s in str(args.loop).split(",") if s.strip()]
    if args.policy is not None and "policy" not in loops:
        loops.append("policy")
    bad = [lp for lp in loops if lp not in LOOPS]
    if bad or not loops:
        raise ConfigError(f"--loop {args.loop!r}: each must be one of {LOOPS}")
    if not (isinstance(args.points, int) and 1 <= args.points <= MAX_FREQS):
        raise ConfigError(f"--points={args.points}: an integer in [1, {MAX_FREQS}]")
    if args.seed < 0:
        raise ConfigError(f"--seed={args.seed}: must be an integer >= 0 (numpy's generators take no negative seed)")
    if args.segments < 2:
        raise ConfigError(f"--segments={args.segments}: at least 2 (coherence needs them)")
    if not (math.isfinite(args.fmax) and 0 < args.fmin <= args.fmax):
        raise ConfigError(f"--fmin={args.fmin}, --fmax={args.fmax}: need 0 < fmin <= fmax")
    plant = load_config(args.preset).plant
    if args.freqs is not None:
        try:
            freqs = np.array(sorted(float(v) for v in str(args.freqs).split(",") if v.strip()))
        except ValueError as exc:
            raise ConfigError(f"--freqs {args.freqs!r}: a comma list of numbers in Hz") from exc
    else:
        freqs = np.logspace(math.log10(args.fmin), math.log10(args.fmax), args.points)
    policy = None
    if "policy" in loops:
        if args.policy is None:
            raise ConfigError("--loop policy needs --policy PATH")
        policy = load_policy_arg(args.policy)
    _check_freqs(freqs, plant, args.segments, closed=loops != ["open"], n_loops=len(loops))
    # the shared output rule (pneumatic_env.outdir): checked, created and locked before any compute
    out = prepare_output_dir(args.output, getattr(args, "overwrite", False), FREQRESP_OUTPUTS,
                             auto_fresh=str(args.output) == "freqresp")
    common = dict(force=args.force, x0=args.position, blocked=args.load == "blocked", noise=not args.no_noise,
                  seed=args.seed, segments=args.segments)
    results = []

    k0, n = _durations(freqs, 2.0, args.segments, plant.control_period)
    sim_s = n * plant.control_period * len(freqs)
    with tqdm(total=sim_s * len(loops), desc="freqresp", unit="sim s", disable=args.no_progress,
              leave=False, dynamic_ncols=True) as bar:
        for lp in loops:
            bar.set_postfix_str(lp)
            lin = args.linear and lp != "policy"
            if lp == "open":
                fr = open_loop_response(plant, freqs, args.amplitude, linear=lin, **common)
            else:
                fr = closed_loop_response(plant, lp, freqs, args.amplitude, linear=lin, policy=policy, **common)
            results.append(fr)
            bar.update(sim_s)
    summary: dict[str, Any] = {"preset": str(args.preset), "amplitude_n": args.amplitude,
                               "force_n": args.force, "load": args.load, "loops": {}}
    for fr in results:
        path = out / f"freqresp_{fr.loop}.csv"
        write_csv(fr, path)
        entry: dict[str, Any] = {"csv": str(path), **fr.meta}
        print(f"{fr.loop}: {fr.meta['input']} -> {fr.meta['output']}, {len(fr.freq_hz)} frequencies "
              f"{fr.freq_hz[0]:.3g}-{fr.freq_hz[-1]:.3g} Hz, min coherence {np.min(fr.coherence):.3f}")
        if fr.linear is not None:
            d = fr.difference(args.compare_up_to)
            entry["vs_linear"] = d
            print(f"  vs linearized model up to {d['f_max_hz']:g} Hz: max |gain diff| "
                  f"{d['max_gain_diff_db']:.2f} dB, max |phase diff| {d['max_phase_diff_deg']:.2f} deg")
        summary["loops"][fr.loop] = entry
        print(f"wrote {path}")
    title = (f"{args.preset}: amplitude {args.amplitude:g} N about {args.force:g} N"
             f"{', blocked piston' if args.load == 'blocked' else ''}")
    for kind, group in (("open", [r for r in results if r.loop == "open"]),
                        ("closed", [r for r in results if r.loop != "open"])):
        if group:
            png = out / f"bode_{kind}.png"
            plot_bode(group, png, f"{'spool -> force' if kind == 'open' else 'reference -> force'}, {title}")
            print(f"wrote {png}")
    js = out / "freqresp.json"
    write_json(js, summary)
    print(f"wrote {js}")
    return 0
