"""Design 1: feedback linearization + PI + nonlinear damping (paper Sec. 4, docs/model.md sec. 11).

    u   = (v + alpha_n g) / (beta_n h)                       (eq. 11)
    v   = F'_d - K X - kappa (g^2 + F'_d^2 + Theta^2) B^T P^-1 X   (eqs. 15-17)
    X   = (int F~ dt, F~),  F~ = F - F_d

The law itself is the jitted :func:`pneumatic_env.laws.design1_law`, so it runs inside the
simulation's 100 us loop; this class holds the typed parameters (:meth:`Design1.arrays` packs
them for the loop) and :meth:`Design1.controller` gives a stateful Python face,
:class:`ControllerState` (:meth:`ControllerState.command`), that works from measured signals
only, so the same object drives the simulated and the hardware environments.  Build one by id
or spec with :func:`pneumatic_env.controllers.factory.make_controller`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as K
from pneumatic_env import laws as L
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.preview import zpetc_taps
from pneumatic_env.references import JUMP_MIN

__all__ = ["Design1", "PAPER_K", "lyapunov_p"]

#: The paper's gains K = [K_1, K_2] on (int F~, F~): [1/s^2, 1/s].
PAPER_K = (177.8, 74.9)


def lyapunov_p(K: tuple[float, float] | np.ndarray, beta_tilde: float = 1.0) -> np.ndarray:
    """P of eq. 18 for Q = I at ``beta_tilde``, normalised to trace(P) = 1 (the LMI's scale)."""
    k = np.asarray(K, dtype=float).reshape(1, 2)
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    acl = a - beta_tilde * b @ k
    if np.any(np.linalg.eigvals(acl).real >= 0):
        raise ConfigError(f"K={k.ravel().tolist()}: A - beta~ B K is not Hurwitz, no Lyapunov P")
    p = solve_continuous_lyapunov(acl, -np.eye(2))
    return p / np.trace(p)


@dataclass(frozen=True)
class Design1:
    """Design 1 parameters.

    ``K`` [1/s^2, 1/s]: state feedback on (int F~, F~).  ``P``: the Lyapunov matrix of the
    synthesis (trace 1); ``None`` takes the solution of eq. 18 for ``K`` at beta~ = 1 with
    Q = I.  ``kappa_rel`` [-] sets the nonlinear damping gain of eq. 17 relative to the
    linear one: kappa = kappa_rel * K_2 / ((P^-1)_22 * rate_ref^2), i.e. at an exogenous
    rate sqrt(g^2 + F'_d^2) = ``rate_ref`` [N/s] (default: the 90 N, 1 Hz sine's peak slope)
    the damping term adds ``kappa_rel`` times the proportional action (the paper states only
    kappa > 0; this default is a project ASSUMPTION).  ``alpha_n``, ``beta_n``: the nominal
    values of Table 2.  ``nominal``: the plant model the compensator uses (geometry, supply,
    flow constants).  ``h_min`` [N/(s m)] floors h near a chamber reaching its port pressure
    (the command then saturates instead of dividing by zero).  Saturation at +-u_max of the
    nominal plant, with conditional-integration anti-windup when ``anti_windup``.
    ``adaptive``: divide the linearizing command by the loop's online estimate of
    beta / beta_n (:func:`pneumatic_env.laws.beta_ratio_update`): a certainty-equivalence
    adaptive Design 1 (the benchmark's ``design1_adaptive``, docs/controllers.md).

    Preview terms (:func:`pneumatic_env.laws.preview_dv`, docs/controllers.md "Preview
    controllers"): ``jump_rule`` pushes v by +-``push`` [N/s] toward a jump of the reference
    seen within ``jump_horizon`` [s] and larger than ``jump_min`` [N]
    (:func:`pneumatic_env.preview.push_toward_jump` on the corrected model's full-stroke rate;
    the benchmark's ``design1_preview``); ``feedforward`` replaces v's dF_d/dt by the ZPETC
    feedforward on the reference's rate for the nominal valve at the control period
    (:func:`pneumatic_env.preview.zpetc_taps`; ``design1_preview_ff``).  The defaults match
    the shipped anticipation policy's information and authority (its env's ``jump_preview``
    40 ms, ``jump_min`` 40 N, ``residual_scale`` 30 kN/s).
    """

    K: tuple[float, float] = PAPER_K
    P: tuple[tuple[float, float], tuple[float, float]] | None = None
    kappa_rel: float = 0.5
    rate_ref: float = 2 * math.pi * 90.0
    theta: float = 0.0
    alpha_n: float = 1.1999
    beta_n: float = 0.7023
    h_min: float = 1e3
    anti_windup: bool = True
    adaptive: bool = False
    nominal: PlantParams = field(default_factory=PlantParams)
    jump_rule: bool = False
    feedforward: bool = False
    push: float = 3.0e4
    jump_horizon: float = 0.04
    jump_min: float = 40.0

    kind = 1

    def __post_init__(self) -> None:
        k = tuple(float(v) for v in self.K)
        if len(k) != 2 or not all(math.isfinite(v) and v > 0 for v in k):
            raise ConfigError(f"Design1.K={self.K!r}: two finite positive gains")
        object.__setattr__(self, "K", k)
        if self.P is None:
            object.__setattr__(self, "P", tuple(map(tuple, lyapunov_p(k).tolist())))
        pm = np.asarray(self.P, dtype=float)
        if pm.shape != (2, 2) or not np.allclose(pm, pm.T) or np.any(np.linalg.eigvalsh(pm) <= 0):
            raise ConfigError("Design1.P must be a symmetric positive definite 2x2 matrix")
        for name in ("kappa_rel", "rate_ref"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"Design1.{name} must be >= 0")
        if not self.h_min > 0:
            raise ConfigError(f"Design1.h_min={self.h_min}: must be > 0 N/(s m) (it floors h in eq. 11)")
        if not 1.0 <= self.alpha_n <= self.nominal.zeta:
            raise ConfigError(f"Design1.alpha_n={self.alpha_n}: must lie in [1, zeta]")
        if not self.beta_n > 0:
            raise ConfigError(f"Design1.beta_n={self.beta_n}: must be > 0")
        for name, lo in (("push", 0.0), ("jump_horizon", 0.0), ("jump_min", JUMP_MIN)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < lo:
                raise ConfigError(f"Design1.{name}={v!r}: must be a finite number >= {lo}")

    @classmethod
    def from_synthesis(cls, result: object, **kw: object) -> Design1:
        """Design 1 with K and P of an :class:`baselines.lmi.LmiResult` (trace-1 P of the LMIs)."""
        k = np.asarray(result.K, dtype=float).ravel()  # type: ignore[attr-defined]
        p = np.asarray(result.P, dtype=float)  # type: ignore[attr-defined]
        p = 0.5 * (p + p.T)
        return cls(K=(float(k[0]), float(k[1])), P=tuple(map(tuple, p.tolist())), **kw)  # type: ignore[arg-type]

    @property
    def p_inv(self) -> np.ndarray:
        """P^-1 [-]."""
        return np.linalg.inv(np.asarray(self.P))

    @property
    def kappa(self) -> float:
        """kappa of eq. 17 [s^2/N^2 per unit of P^-1 X]."""
        if self.kappa_rel == 0 or self.rate_ref == 0:
            return 0.0
        return self.kappa_rel * self.K[1] / (self.p_inv[1, 1] * self.rate_ref**2)

    def replace(self, **kw: object) -> Design1:
        """A modified copy."""
        return dataclasses.replace(self, **kw)  # type: ignore[arg-type]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(nominal plant vector, controller vector) for the jitted loop."""
        c = np.zeros(CL.N_CTRL)
        pinv = self.p_inv
        c[CL.C_ALPHA_N] = self.alpha_n
        c[CL.C_BETA_N] = self.beta_n
        c[CL.C_K1], c[CL.C_K2] = self.K
        c[CL.C_KAPPA] = self.kappa
        c[CL.C_PI10] = pinv[1, 0]
        c[CL.C_PI11] = pinv[1, 1]
        c[CL.C_THETA] = self.theta
        c[CL.C_HMIN] = self.h_min
        c[CL.C_AW] = 1.0 if self.anti_windup else 0.0
        c[CL.C_UMAX] = self.nominal.spool_max
        c[CL.C_ADAPT] = 1.0 if self.adaptive else 0.0
        if self.jump_rule:
            c[L.C_JUMP] = 1.0
            c[L.C_PUSH] = self.push
            c[L.C_JHOR] = self.jump_horizon
            c[L.C_JMIN] = self.jump_min
        if self.feedforward:
            n = self.nominal
            j0, w = zpetc_taps(n.valve_order, n.valve_frequency, n.valve_damping, n.control_period)
            c[L.C_FFN] = len(w)
            c[L.C_FFJ0] = j0
            c[L.C_FF0:L.C_FF0 + len(w)] = w
        return self.nominal.to_array(), c

    @property
    def preview(self) -> bool:
        """True if a preview term is on (the law reads the reference ahead)."""
        return self.jump_rule or self.feedforward

    def controller(self) -> ControllerState:
        """A stateful controller for step-by-step use (hardware, Python loops)."""
        return ControllerState(self)


class ControllerState:
    """Stateful face of a Design 1/Design 2 parameter object, one call per control period."""

    def __init__(self, design: object) -> None:
        if getattr(design, "preview", False):
            raise ConfigError("a preview controller (design1_preview, design1_preview_ff) reads the reference "
                              "ahead inside the jitted loop; it has no step-by-step face (command() sees only "
                              "F_d and dF_d/dt now): run it with pneumatic_env.rollout or the benchmark")
        self.design = design
        self.pn, self.c = design.arrays()  # type: ignore[attr-defined]
        self.kind = int(design.kind)  # type: ignore[attr-defined]
        self.cs = np.zeros(CL.N_CSTATE)
        self.dt = float(self.pn[list(PlantParams.__dataclass_fields__).index("control_period")])
        # an adaptive Design 1 runs the loop's own rule (its online estimate lives in a state row)
        self.adaptive = self.kind == 1 and bool(self.c[CL.C_ADAPT] > 0)
        self._s = np.zeros(CL.N_ROW)
        self._r = np.zeros(1)

    def reset(self) -> None:
        """Clear the integrator (and an adaptive design's estimate)."""
        self.cs[:] = 0.0
        self._s[:] = 0.0

    def command(self, p_left: float, p_right: float, x: float, v: float, f_ref: float,
                f_ref_rate: float) -> float:
        """Spool command [m] from measured pressures [Pa], position [m], filtered velocity
        [m/s], reference [N] and its derivative [N/s]; advances the integrator by dt.
        """
        vals = (p_left, p_right, x, v, f_ref, f_ref_rate)
        if not all(math.isfinite(float(q)) for q in vals):
            raise ValueError(f"non-finite measurement {vals}")
        if self.adaptive:
            s, pn = self._s, self.pn
            s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF] = p_left, p_right, x, v
            s[CL.X_FD], s[CL.X_DFD] = f_ref, f_ref_rate
            s[CL.X_FM] = pn[K.P_SL] * p_left - pn[K.P_SR] * p_right  # the model's areas: all it knows
            return float(CL.control_command(s, self._r, 0.0, 1, 0, 0.0, pn, self.c, self.cs, self.dt,
                                            self.c[CL.C_UMAX]))
        if self.kind == 1:
            return float(CL.design1_law(p_left, p_right, x, v, f_ref, f_ref_rate, self.pn, self.c,
                                        self.cs, self.dt))
        return float(CL.design2_law(p_left, p_right, f_ref, self.pn, self.c, self.cs, self.dt))

    def action(self, info: dict) -> np.ndarray:
        """Normalised env action from an env ``info`` dict (measured values only)."""
        u = self.command(info["p_left_measured"], info["p_right_measured"], info["x_measured"],
                         info["v_filtered"], info["force_ref"], info["force_ref_rate"])
        return np.array([u / self.c[CL.C_UMAX]], dtype=np.float32)
