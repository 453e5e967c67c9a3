"""The controllers as linear objects around the linearized plant (python-control).

Design 2 is a linear PI; Design 1 is linear about an operating point once its feedback
linearization is linearized there.  This module builds, for an operating point of
:func:`pneumatic_env.linearization.linear_model`:

* the controllers as ``control.TransferFunction`` objects (error -> spool command [m/N]),
* the loop transfer function ``L(s)`` broken at the spool command (negative-feedback
  convention: the closed loop is ``L / (1 + L)`` for Design 2), for
  ``control.stability_margins``, ``control.bode_plot``, root loci,
* the closed loop reference -> force ``T(s)`` [N/N],
* frequency responses of both in plain numpy (:func:`closed_loop_response`), which
  ``pneumatic-force freqresp --linear`` overlays on the measured ones.

**Design 1 linearized.**  Eq. 11, ``u = (v + alpha_n g) / (beta_n h)`` with
``v = dF_d/dt - K_1 int F~ - K_2 F~`` (eq. 15) plus the nonlinear damping of eq. 17.  About a
valve-centred operating point at rest: ``h`` is taken at the operating pressures (the mean of
its two spool directions, which agree at the balance pressure), ``g`` is linear in the
measured velocity, ``g ~ g_v v_f`` with ``g_v = S_l^2 P_l / V_l + S_r^2 P_r / V_r``, and the
nonlinear damping ``kappa (g^2 + dF_d/dt^2 + Theta^2) B^T P^-1 X`` is of second order in the
deviations (Theta = 0) and drops out.  So the linear Design 1 is its **PI core**
``C_1(s) = (K_2 s + K_1) / (s beta_n h_0)`` plus the reference feed-forward
``s / (beta_n h_0)`` and a velocity feedback ``alpha_n g_v / (beta_n h_0)`` through the
velocity filter.  It matches the nonlinear loop only while the damping term is small, i.e.
while the reference slope stays well below ``rate_ref`` (565 N/s by default): for a sine of
amplitude A at f, ``2 pi f A << 565 N/s``.

**Sampling.**  The loop runs at the 100 us control period with a zero-order hold: the
models here are continuous; :func:`zoh_factor` gives the hold's effect on the fundamental of a
sine (``exp(-j w T/2) sinc(w T/2)``), a 0.9 deg lag at 50 Hz, applied in the loop.
The velocity filter (first order at ``velocity_filter_frequency``) is included.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from pneumatic_env import kernel as K
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.linearization import LinearModel, linear_model, require_control

__all__ = [
    "LinearDesign",
    "linear_design",
    "zoh_factor",
    "loop_response",
    "closed_loop_response",
    "controller_tf",
    "loop_tf",
    "closed_loop_tf",
    "loop_margins",
    "margins_report",
]


def zoh_factor(freq_hz: np.ndarray, period: float) -> np.ndarray:
    """Fundamental-harmonic factor of a zero-order hold of ``period`` [s] at ``freq_hz`` [Hz]."""
    w = 2.0 * math.pi * np.asarray(freq_hz, dtype=float)
    return np.exp(-0.5j * w * period) * np.sinc(w * period / (2.0 * math.pi))


@dataclass(frozen=True)
class LinearDesign:
    """A controller linearized at an operating point (SI units).

    ``u = ff(s) F_d - c(s) F~ + kv (v filter)(s) v`` with ``c(s) = (kp s + ki) / s`` [m/N],
    ``ff(s) = kff s`` [m s/N] and ``kv`` [m/(m/s)]: Design 2 has ``kp = K_p``, ``ki = K_i``,
    ``kff = kv = 0``; Design 1 ``kp = K_2 / (beta_n h_0)``, ``ki = K_1 / (beta_n h_0)``,
    ``kff = 1 / (beta_n h_0)``, ``kv = alpha_n g_v / (beta_n h_0)``.
    """

    name: str
    kp: float
    ki: float
    kff: float
    kv: float
    velocity_filter_hz: float
    period: float


def linear_design(design: Any, model: LinearModel) -> LinearDesign:
    """The :class:`LinearDesign` of a ``baselines.Design1`` / ``Design2`` at ``model``'s point."""
    kind = getattr(design, "kind", None)
    plant = model.plant
    dt = plant.control_period
    if kind == 2:
        return LinearDesign("design2", float(design.kp), float(design.ki), 0.0, 0.0,
                            plant.velocity_filter_frequency, dt)
    if kind != 1:
        raise ConfigError(f"linear_design: {design!r} is not a Design1 or Design2")
    pn = design.nominal.to_array()
    op = model.op
    h_pos = K.force_h(op.p_left, op.p_right, op.x, 1.0, pn)
    h_neg = K.force_h(op.p_left, op.p_right, op.x, -1.0, pn)
    h0 = max(0.5 * (h_pos + h_neg), design.h_min)
    vl, vr = K.volumes(op.x, pn)
    g_v = pn[K.P_SL] ** 2 * op.p_left / vl + pn[K.P_SR] ** 2 * op.p_right / vr
    bh = design.beta_n * h0
    k1, k2 = design.K
    return LinearDesign("design1", k2 / bh, k1 / bh, 1.0 / bh, float(design.alpha_n * g_v / bh),
                        plant.velocity_filter_frequency, dt)


def _plant_resp(model: LinearModel, freq_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    gf = model.frequency_response(freq_hz, "force")
    gv = model.frequency_response(freq_hz, "v")
    return gf, gv


def loop_response(ld: LinearDesign, model: LinearModel, freq_hz: np.ndarray) -> np.ndarray:
    """``L(j w)`` broken at the spool command, including the hold (negative feedback)."""
    f = np.asarray(freq_hz, dtype=float)
    s = 2j * math.pi * f
    gf, gv = _plant_resp(model, f)
    hv = 1.0 / (1.0 + s / (2.0 * math.pi * ld.velocity_filter_hz))
    z = zoh_factor(f, ld.period)
    return z * ((ld.kp * s + ld.ki) / s * gf - ld.kv * hv * gv)


def closed_loop_response(ld: LinearDesign, model: LinearModel, freq_hz: np.ndarray,
                         feedforward: bool = True) -> np.ndarray:
    """``T(j w)``: reference -> force [N/N] of the linear loop (numpy, no python-control)."""
    if not feedforward:
        ld = dataclasses.replace(ld, kff=0.0)
    f = np.asarray(freq_hz, dtype=float)
    s = 2j * math.pi * f
    gf, _ = _plant_resp(model, f)
    z = zoh_factor(f, ld.period)
    ref_gain = ld.kff * s + (ld.kp * s + ld.ki) / s
    return z * gf * ref_gain / (1.0 + loop_response(ld, model, f))


def controller_tf(ld: LinearDesign) -> Any:
    """The PI (core) from the force error F~ [N] to minus the spool command [m]: (kp s + ki)/s."""
    control = require_control()
    return control.tf([ld.kp, ld.ki], [1.0, 0.0], inputs="force_error", outputs="spool_command",
                      name=f"{ld.name}_pi")


def _pade_zoh(period: float) -> Any:
    control = require_control()
    num, den = control.pade(period / 2.0, 2)
    return control.tf(num, den)


def _balanced(sys: Any) -> Any:
    """``sys`` after a diagonal similarity (powers of 2, ``scipy.linalg.matrix_balance``).

    SI units put entries from 1e-3 to 1e11 in one A matrix; python-control's margin and
    pole-zero routines go through polynomials that lose everything on such a matrix.  The
    balanced realization has the same transfer function; each state is the named one times a
    power of 2 (the factors are in ``sys.state_scale``).
    """
    control = require_control()
    a = np.asarray(sys.A, dtype=float)
    _, (scale, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    out = control.ss(np.diag(1 / scale) @ a @ np.diag(scale),
                     np.diag(1 / scale) @ np.asarray(sys.B), np.asarray(sys.C) @ np.diag(scale),
                     np.asarray(sys.D), inputs=sys.input_labels, outputs=sys.output_labels,
                     states=sys.state_labels, name=sys.name)
    out.state_scale = scale  # type: ignore[attr-defined]
    return out


def _feedback_ss(ld: LinearDesign) -> Any:
    """The controller's feedback part, inputs (force, v) -> spool command [m], as a StateSpace:
    ``(kp s + ki)/s F - kv w_f/(s + w_f) v`` (the sign of L's convention: u = -this).
    """
    control = require_control()
    wf = 2.0 * math.pi * ld.velocity_filter_hz
    return control.ss([[0.0, 0.0], [0.0, -wf]], [[1.0, 0.0], [0.0, wf]], [[ld.ki, -ld.kv]],
                      [[ld.kp, 0.0]], inputs=["force", "v"], outputs=["spool_command"],
                      states=["force_error_integral", "v_filtered"], name=f"{ld.name}_feedback")


def loop_tf(ld: LinearDesign, model: LinearModel, hold: bool = True) -> Any:
    """``L(s)`` broken at the spool command, as a ``control.StateSpace``: controller feedback
    part times the plant (force and velocity outputs), the hold as a 2nd-order Pade delay of
    T/2 if ``hold``.  ``control.stability_margins(L)`` gives the margins.
    """
    control = require_control()
    plant = model.restricted(("force", "v")).to_statespace()
    loop = _feedback_ss(ld) * plant
    if hold:
        loop = loop * control.ss(_pade_zoh(ld.period))
    return _balanced(loop)


def closed_loop_tf(ld: LinearDesign, model: LinearModel, hold: bool = True,
                   feedforward: bool = True) -> Any:
    """``T(s)``: reference -> force [N/N] as a ``control.StateSpace`` (one copy of the plant).

    ``feedforward=False`` drops Design 1's ``dF_d/dt`` term: the simulated step reference
    has dF_d/dt = 0 (no impulse at the jump), so a step is compared with that loop.

    The loop ``u = kff dF_d/dt - kp F~ - ki int F~ + kv v_f`` with ``F~ = F - F_d``.  The
    feed-forward of the reference's derivative is realised without differentiating, by the
    change of state ``x~ = x - B kff F_d`` of the plant (hold included): ``x~' = A x~ +
    A B kff F_d + B u_rest``, exact because the plant is strictly proper.
    """
    control = require_control()
    if not feedforward:
        ld = dataclasses.replace(ld, kff=0.0)
    plant = model.restricted(("force", "v")).to_statespace()
    if hold:
        plant = plant * control.ss(_pade_zoh(ld.period))
    A, B, C = (np.asarray(m, dtype=float) for m in (plant.A, plant.B, plant.C))
    n = A.shape[0]
    cf, cv = C[0:1], C[1:2]
    df = float((cf @ B)[0, 0]) * ld.kff
    dv = float((cv @ B)[0, 0]) * ld.kff
    wf = 2.0 * math.pi * ld.velocity_filter_hz
    # states: x~ (n), xi = int F~ dt, v_f; u_rest = -kp F~ - ki xi + kv v_f
    acl = np.zeros((n + 2, n + 2))
    bcl = np.zeros((n + 2, 1))
    acl[:n, :n] = A - ld.kp * B @ cf
    acl[:n, n:n + 1] = -ld.ki * B
    acl[:n, n + 1:] = ld.kv * B
    bcl[:n] = A @ B * ld.kff - ld.kp * B * (df - 1.0)
    acl[n, :n] = cf[0]
    bcl[n, 0] = df - 1.0
    acl[n + 1, :n] = wf * cv[0]
    acl[n + 1, n + 1] = -wf
    bcl[n + 1, 0] = wf * dv
    ccl = np.zeros((1, n + 2))
    ccl[0, :n] = cf[0]
    states = [*plant.state_labels, "force_error_integral", "v_filtered"]
    return _balanced(control.ss(acl, bcl, ccl, [[df]], inputs=["force_ref"], outputs=["force"],
                                states=states, name=f"{ld.name}_closed_loop"))


def loop_margins(ld: LinearDesign, model: LinearModel, freq_hz: np.ndarray | None = None) -> dict[str, float]:
    """Gain margin [dB], phase margin [deg] and their crossover frequencies [Hz] of ``L``.

    Evaluated on a dense logarithmic grid of the exact ``L(j w)`` (hold included), 0.01 Hz to
    the Nyquist frequency; a margin that does not exist (no crossing) is ``inf``.
    Cross-checked against ``control.stability_margins`` in ``tests/test_linear_control.py``.
    """
    f = np.logspace(-2, math.log10(0.5 / ld.period), 20000) if freq_hz is None else np.asarray(freq_hz)
    loop = loop_response(ld, model, f)
    mag = np.abs(loop)
    ph = np.unwrap(np.angle(loop))
    out = {"gain_margin_db": math.inf, "phase_crossover_hz": math.nan,
           "phase_margin_deg": math.inf, "gain_crossover_hz": math.nan}
    idx = np.nonzero(np.diff(np.sign(mag - 1.0)))[0]
    if idx.size:
        i = int(idx[0])
        t = (1.0 - mag[i]) / (mag[i + 1] - mag[i])
        fc = f[i] + t * (f[i + 1] - f[i])
        phc = ph[i] + t * (ph[i + 1] - ph[i])
        out["gain_crossover_hz"] = float(fc)
        out["phase_margin_deg"] = float((math.degrees(phc) + 180.0 + 180.0) % 360.0 - 180.0)
    # phase crossings of -180 deg (mod 360)
    wrapped = (np.degrees(ph) + 360.0) % 360.0 - 180.0  # phase + 180 deg in [-180, 180)
    jdx = np.nonzero((np.abs(np.diff(wrapped)) < 180.0) & (np.diff(np.sign(wrapped)) != 0))[0]
    if jdx.size:
        j = int(jdx[0])
        t = -wrapped[j] / (wrapped[j + 1] - wrapped[j])
        fp = f[j] + t * (f[j + 1] - f[j])
        mp = mag[j] + t * (mag[j + 1] - mag[j])
        out["phase_crossover_hz"] = float(fp)
        out["gain_margin_db"] = float(-20.0 * math.log10(mp))
    return out


def margins_report(plant: Any, synthesis: dict[str, Any] | None = None, force: float = 0.0) -> dict[str, Any]:
    """Gain/phase margins of Design 1 and Design 2 on ``plant`` linearized at ``force`` [N].

    The paper's gains, and (from a :func:`baselines.lmi.run_synthesize` report) the
    synthesised ones.  Returns ``{label: loop_margins(...)}``; used by ``pneumatic-force
    synthesize``.  numpy only (no python-control needed).
    """
    lm = linear_model(plant, force=force)
    designs: dict[str, Any] = {"design1 paper K": Design1(nominal=plant), "design2 paper": Design2(nominal=plant)}
    syn = synthesis or {}
    k1 = syn.get("design1", {}).get("synthesised", {}).get("K")
    if k1 is not None:
        designs["design1 synthesised K"] = Design1(K=(float(k1[0]), float(k1[1])), nominal=plant)
    k2 = syn.get("design2", {}).get("synthesised", {}).get("K")
    if k2 is not None:
        designs["design2 synthesised"] = Design2(kp=float(k2[1]), ki=float(k2[0]), nominal=plant)
    return {name: loop_margins(linear_design(d, lm), lm) for name, d in designs.items()}
