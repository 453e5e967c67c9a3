"""Position control baselines: the cascade (outer position loop over Design 1) and a spool PID.

:class:`Cascade` is the structure the paper builds toward (Conclusion and Appendix): an outer
position law produces the force objective F_d and its derivative for the paper's force loop
(Design 1, :class:`pneumatic_env.controllers.design1.Design1`, unchanged), optionally with the Appendix's
LuGre friction estimate (z-hat observer, Stribeck phi(v), sat() in place of sgn() in the
derivative).  :class:`PidSpool` is the plain PID on the spool command it is compared with.

Outer-loop design (derivation in docs/position.md): with the friction compensated and the
inner loop delivering F = F_d + F~, the position error e = x - x_d obeys

    m e''' + K_d e'' + K_p e' + K_i e = d/dt (F~ + friction and load mismatch)

and the gains place the three closed-loop poles at -omega_o (a triple pole):
K_d = 3 m omega_o, K_p = 3 m omega_o^2, K_i = m omega_o^3, with omega_o a fraction
``bandwidth_ratio`` of the force loop's bandwidth omega_f, the fast root of
s^2 + K_2 s + K_1 (Design 1's error dynamics, 72.4 rad/s for the paper's gains).
:func:`position_error_bound` turns a bound on the inner loop's force error into a bound on
the position error (the L1 norm of the disturbance-to-error impulse response).

The laws are jitted (:mod:`pneumatic_env.position_loop`); these classes hold typed
parameters and pack them (:meth:`Cascade.arrays`).  :func:`simulate_position` runs one
closed loop, :func:`simulate_position_batch` many in parallel.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from pneumatic_env import closed_loop as CL
from pneumatic_env import position_loop as PL
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.nominal import NominalModel
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.position_refs import PositionReference
from pneumatic_env.stability import check_log

__all__ = [
    "Cascade", "PidSpool", "outer_gains", "force_loop_bandwidth", "position_error_bound",
    "PositionRun", "simulate_position", "simulate_position_batch", "position_metrics",
    "make_position_controller", "POSITION_CONTROLLER_IDS", "PositionControllerState",
]

#: ids of the position baselines (benchmark rows)
POSITION_CONTROLLER_IDS = ("pid", "cascade", "cascade_fc")


def force_loop_bandwidth(design1: Design1) -> float:
    """omega_f [rad/s]: the fast root of s^2 + K_2 s + K_1 (Design 1's force error dynamics)."""
    k1, k2 = design1.K
    disc = k2 * k2 - 4.0 * k1
    if disc >= 0:
        return 0.5 * (k2 + math.sqrt(disc))
    return math.sqrt(k1)  # complex pair: their modulus


def outer_gains(mass: float, omega: float) -> tuple[float, float, float]:
    """(K_p [N/m], K_d [N s/m], K_i [N/(m s)]) placing a triple pole at -omega [rad/s].

    m s^3 + K_d s^2 + K_p s + K_i = m (s + omega)^3.
    """
    if not (mass > 0 and omega > 0 and math.isfinite(mass) and math.isfinite(omega)):
        raise ConfigError(f"outer_gains: mass={mass} kg and omega={omega} rad/s must be > 0")
    return 3.0 * mass * omega**2, 3.0 * mass * omega, mass * omega**3


def position_error_bound(mass: float, kp: float, kd: float, ki: float, force_bound: float,
                         t_end: float | None = None, n: int = 20_001) -> float:
    """Bound [m] on |x - x_d| for a force disturbance bounded by ``force_bound`` [N].

    The error obeys m e'' + K_d e' + K_p e + K_i int e = d, d the force error of the inner
    loop plus any friction/load mismatch.  Its response to d is the convolution with the
    impulse response g of s / (m s^3 + K_d s^2 + K_p s + K_i), so |e| <= ||g||_1 sup |d|
    (tight for the worst-case d = sup|d| sgn(g(t0 - t))).  ||g||_1 is computed by
    integrating the closed loop's state space; for a triple pole at -omega it is
    4 e^-2 / (m omega^2) = 0.541 / (m omega^2) (docs/position.md).
    """
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-ki / mass, -kp / mass, -kd / mass]])
    if np.any(np.linalg.eigvals(a).real >= 0):
        raise ConfigError("position_error_bound: the outer loop is not stable for these gains")
    slow = float(np.min(-np.linalg.eigvals(a).real))
    t_end = t_end if t_end is not None else 40.0 / slow
    ts = np.linspace(0.0, t_end, n)

    # g(t) = C e^{A t} B with B = (0, 0, 1/m) on the state (int e, e, e'), C = (0, 1, 0)
    step = expm(a * (ts[1] - ts[0]))
    x = np.array([0.0, 0.0, 1.0 / mass])
    g = np.empty(n)
    for k in range(n):
        g[k] = x[1]
        x = step @ x
    return float(np.trapezoid(np.abs(g), ts) * force_bound)


@dataclass(frozen=True)
class Cascade:
    """The cascade: outer position law -> (F_d, dF_d/dt) -> Design 1.

    ``inner``: the force loop (Design 1 with the paper's gains by default; its ``nominal``
    plant is also the outer loop's model: mass and friction parameters).  Gains [N/m, N s/m,
    N/(m s)] ``kp``, ``kd``, ``ki``: ``None`` designs them with :func:`outer_gains` at
    ``omega_o = bandwidth_ratio * force_loop_bandwidth(inner)``.  ``friction_compensation``
    switches the Appendix's LuGre estimate on; ``sat_width`` [m/s] is the velocity over which
    sat() replaces sgn(); ``observer_gain`` k_z [1/s] the observer feedback v_z = -k_z e;
    ``integral_limit`` [N] clamps the integral action.
    """

    inner: Design1 = field(default_factory=Design1)
    bandwidth_ratio: float = 1.0
    kp: float | None = None
    kd: float | None = None
    ki: float | None = None
    friction_compensation: bool = True
    sat_width: float = 1e-3
    observer_gain: float = 50.0
    integral_limit: float = 60.0
    anti_windup: bool = True

    kind = 1

    def __post_init__(self) -> None:
        if not isinstance(self.inner, Design1):
            raise ConfigError("Cascade.inner must be a Design1")
        if not (math.isfinite(self.bandwidth_ratio) and self.bandwidth_ratio > 0):
            raise ConfigError(f"Cascade.bandwidth_ratio={self.bandwidth_ratio}: must be > 0")
        given = [g is not None for g in (self.kp, self.kd, self.ki)]
        if any(given) and not all(given):
            raise ConfigError("Cascade: give all of kp, kd, ki or none (then they are designed)")
        if all(given):
            for name in ("kp", "kd", "ki"):
                v = getattr(self, name)
                if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                    raise ConfigError(f"Cascade.{name}={v!r}: a finite gain >= 0")
        for name in ("sat_width", "integral_limit"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"Cascade.{name}={v!r}: must be > 0")
        if not (math.isfinite(self.observer_gain) and self.observer_gain >= 0):
            raise ConfigError(f"Cascade.observer_gain={self.observer_gain}: must be >= 0 1/s")

    @property
    def nominal(self) -> PlantParams:
        """The controllers' plant model (the inner loop's)."""
        return self.inner.nominal

    @property
    def omega_o(self) -> float:
        """Outer-loop pole [rad/s] of the designed gains."""
        return self.bandwidth_ratio * force_loop_bandwidth(self.inner)

    @property
    def gains(self) -> tuple[float, float, float]:
        """(K_p [N/m], K_d [N s/m], K_i [N/(m s)]) in use."""
        if self.kp is not None:
            return float(self.kp), float(self.kd), float(self.ki)  # type: ignore[arg-type]
        return outer_gains(self.nominal.mass, self.omega_o)

    def replace(self, **kw: object) -> Cascade:
        """A modified copy."""
        return dataclasses.replace(self, **kw)  # type: ignore[arg-type]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(nominal plant vector, Design 1 vector, position controller vector)."""
        pn, c = self.inner.arrays()
        nom = self.nominal
        pc = np.zeros(PL.N_PC)
        pc[PL.PC_M] = nom.mass
        pc[PL.PC_KP], pc[PL.PC_KD], pc[PL.PC_KI] = self.gains
        pc[PL.PC_FC] = 1.0 if self.friction_compensation else 0.0
        pc[PL.PC_FS] = nom.static_friction
        pc[PL.PC_FCOUL] = nom.coulomb_friction
        pc[PL.PC_S0] = nom.lugre_stiffness
        pc[PL.PC_S1] = nom.lugre_damping
        pc[PL.PC_S2] = nom.viscous_friction
        pc[PL.PC_VS] = nom.stribeck_velocity
        pc[PL.PC_EPS] = self.sat_width
        pc[PL.PC_KZ] = self.observer_gain
        pc[PL.PC_IMAX] = self.integral_limit
        pc[PL.PC_UMAX] = nom.spool_max
        pc[PL.PC_AW] = 1.0 if self.anti_windup else 0.0
        return pn, c, pc


#: PID-on-spool gains from scripts/tune_position_pid.py (grid on the paper rig, see docs)
PID_GAINS = (0.2, 2.0, 0.004)


@dataclass(frozen=True)
class PidSpool:
    """Plain PID on the spool: u = -(kp e + ki int e + kd (v_f - v_d)) [m], saturated at u_max.

    ``kp`` [m/m], ``ki`` [m/(m s)], ``kd`` [m s/m]; ``nominal`` gives u_max.  Conditional
    integration anti-windup when ``anti_windup``.
    """

    kp: float = PID_GAINS[0]
    ki: float = PID_GAINS[1]
    kd: float = PID_GAINS[2]
    anti_windup: bool = True
    nominal: PlantParams = field(default_factory=PlantParams)

    kind = 2

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"PidSpool.{name}={v!r}: a finite gain >= 0")

    def replace(self, **kw: object) -> PidSpool:
        """A modified copy."""
        return dataclasses.replace(self, **kw)  # type: ignore[arg-type]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(nominal plant vector, unused Design 1 vector, position controller vector)."""
        pc = np.zeros(PL.N_PC)
        pc[PL.PC_UKP], pc[PL.PC_UKI], pc[PL.PC_UKD] = self.kp, self.ki, self.kd
        pc[PL.PC_UMAX] = self.nominal.spool_max
        pc[PL.PC_AW] = 1.0 if self.anti_windup else 0.0
        return self.nominal.to_array(), np.zeros(CL.N_CTRL), pc


class PositionControllerState:
    """Stateful face of a Cascade/PidSpool, one call per control period (rigs, Python loops).

    Calls the same jitted laws as the simulation, from measured signals only.
    """

    def __init__(self, design: Cascade | PidSpool) -> None:
        self.design = design
        self.pn, self.c0, self.pc = design.arrays()
        self.c = self.c0.copy()
        self.kind = int(design.kind)
        self.cs = np.zeros(CL.N_CSTATE)
        self.pcs = np.zeros(PL.N_PCS)
        self.dt = float(design.nominal.control_period)
        self.last_force_objective = (0.0, 0.0)

    def reset(self) -> None:
        """Clear the integrators and the friction observer."""
        self.cs[:] = 0.0
        self.pcs[:] = 0.0
        self.c[:] = self.c0

    def command(self, p_left: float, p_right: float, x: float, v: float, x_ref: float, v_ref: float,
                a_ref: float = 0.0, j_ref: float = 0.0) -> float:
        """Spool command [m] from measured pressures [Pa], position [m], filtered velocity [m/s]
        and the reference x_d [m], v_d [m/s], a_d [m/s^2], j_d [m/s^3]; advances the states by dt.
        """
        vals = (p_left, p_right, x, v, x_ref, v_ref, a_ref, j_ref)
        if not all(math.isfinite(float(q)) for q in vals):
            raise ValueError(f"non-finite measurement or reference {vals}")
        if self.kind == 2:
            return float(PL.pid_spool_law(x, v, x_ref, v_ref, self.pc, self.pcs, self.dt))
        hold = bool(self.pc[PL.PC_AW] > 0 and self.cs[CL.CS_SAT] > 0 and self.cs[CL.CS_URAW] * (x - x_ref) < 0)
        fd, dfd, theta, _ = PL.cascade_objective(x, v, x_ref, v_ref, a_ref, j_ref, self.pc, self.pcs, self.dt, hold)
        self.c[CL.C_THETA] = theta
        self.last_force_objective = (fd, dfd)
        return float(CL.design1_law(p_left, p_right, x, v, fd, dfd, self.pn, self.c, self.cs, self.dt))


def make_position_controller(cid: str, nominal: PlantParams | NominalModel) -> Cascade | PidSpool:
    """A baseline by id (:data:`POSITION_CONTROLLER_IDS`) on the plant model ``nominal``.

    A :class:`~pneumatic_env.controllers.nominal.NominalModel` (a preset's, with its
    ``nominal:`` block) gives the inner Design 1 its alpha_n, beta_n; a PlantParams is taken
    with Design 1's defaults (Table 2's).
    """
    plant = nominal.plant if isinstance(nominal, NominalModel) else nominal
    if cid == "pid":
        return PidSpool(nominal=plant)
    inner = nominal.design1() if isinstance(nominal, NominalModel) else Design1(nominal=plant)
    if cid == "cascade":
        return Cascade(inner=inner, friction_compensation=False)
    if cid == "cascade_fc":
        return Cascade(inner=inner, friction_compensation=True)
    raise ConfigError(f"position controller {cid!r}: must be one of {list(POSITION_CONTROLLER_IDS)}")


# ---- closed-loop rollouts ----------------------------------------------------------------
@dataclass(frozen=True)
class PositionRun:
    """A logged position run; ``log`` columns are ``position_loop.LOG_COLUMNS`` (SI units)."""

    log: np.ndarray
    plant: PlantParams
    reference: PositionReference

    def column(self, name: str) -> np.ndarray:
        """One log column by name."""
        return self.log[:, PL.LOG_COLUMNS.index(name)]


def position_metrics(log: np.ndarray, t_start: float = 0.0, t_end: float | None = None
                     ) -> tuple[float, float]:
    """(peak |x - x_d|, rms(x - x_d)) [m] of the true position over t_start <= t <= t_end."""
    t = log[:, 0]
    sel = t >= t_start - 1e-9
    if t_end is not None:
        sel &= t <= t_end + 1e-9
    e = log[sel, 1] - log[sel, 2]
    if e.size == 0:
        raise ConfigError("position_metrics: the window holds no samples")
    return float(np.max(np.abs(e))), float(np.sqrt(np.mean(e * e)))


def _cfg(kind: int, n: int) -> np.ndarray:
    cfg = np.zeros(PL.N_QCFG)
    cfg[PL.Q_N] = n
    cfg[PL.Q_KIND] = kind
    for k, v in ((PL.Q_ES, 0.01), (PL.Q_IS, 0.01), (PL.Q_VS, 1.0), (PL.Q_AS, 10.0), (PL.Q_PS, 6e5),
                 (PL.Q_FS, 250.0), (PL.Q_OBSCLIP, 10.0)):
        cfg[k] = v
    return cfg


def _check_start(plant: PlantParams, reference: PositionReference) -> None:
    lo, hi = reference.bounds()
    if lo < 0.0 or hi > plant.stroke:
        raise ConfigError(f"position reference spans [{lo:.4g}, {hi:.4g}] m: outside the plant's stroke "
                          f"[0, {plant.stroke}] m")


def simulate_position(plant: PlantParams, reference: PositionReference, controller: Cascade | PidSpool,
                      duration: float = 4.0, seed: int = 0, noise: bool = True) -> PositionRun:
    """Run ``controller`` on ``plant`` tracking ``reference`` for ``duration`` [s].

    The piston starts at rest at ``plant.initial_position`` (set it to the reference's start
    to avoid an initial jump).  Sensor noise from ``numpy.random.default_rng(seed)``.
    """
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration={duration}: must be > 0 s")
    _check_start(plant, reference)
    n = int(round(duration / plant.control_period))
    p = plant.to_array()
    r = reference.to_array()
    pn, c, pc = controller.arrays()
    rng = np.random.default_rng(seed)
    nz = rng.standard_normal((n + 1, 3)) if noise else np.zeros((n + 1, 3))
    cfg = _cfg(int(controller.kind), n)
    s = np.zeros(PL.N_PROW)
    cs = np.zeros(CL.N_CSTATE)
    pcs = np.zeros(PL.N_PCS)
    PL.reset_row(s, p, r, nz[0], cs, pcs)
    cfg[PL.Q_K0] = 1
    log = np.zeros((n, PL.N_LOG))
    obs = np.zeros(32, dtype=np.float32)
    PL.step_row(s, p, r, nz, 0.0, pn, c, cs, pc, pcs, cfg, obs, log)
    check_log(log, plant, "simulate_position")  # DivergenceError naming the plant and the time
    return PositionRun(log, plant, reference)


def simulate_position_batch(plants: list[PlantParams], references: list[PositionReference],
                            controllers: list[Cascade | PidSpool], duration: float = 4.0,
                            seeds: list[int] | None = None, noise: bool = True) -> np.ndarray:
    """Run row i = (plants[i], references[i], controllers[i], seeds[i]) in parallel.

    Returns the logs, shape (N, n, len(LOG_COLUMNS)); row i equals
    ``simulate_position(plants[i], references[i], controllers[i], duration, seeds[i]).log``.
    Raises :class:`~pneumatic_env.exceptions.DivergenceError` naming the row's plant and the
    time if a row's state turned non-finite.
    """
    m = len(plants)
    if not (len(references) == len(controllers) == m):
        raise ConfigError("plants, references and controllers must have the same length")
    seeds = list(range(m)) if seeds is None else list(seeds)
    if len(seeds) != m:
        raise ConfigError("one seed per row")
    dts = {pl.control_period for pl in plants}
    if len(dts) != 1:
        raise ConfigError(f"the plants must share one control period, got {sorted(dts)} s")
    dt = plants[0].control_period
    n = int(round(duration / dt))
    P = np.stack([pl.to_array() for pl in plants])
    R = np.stack([rf.to_array() for rf in references])
    arrs = [ct.arrays() for ct in controllers]
    PN = np.stack([a[0] for a in arrs])
    C = np.stack([a[1] for a in arrs])
    PC = np.stack([a[2] for a in arrs])
    CFG = np.stack([_cfg(int(ct.kind), n) for ct in controllers])
    NZ = np.stack([np.random.default_rng(sd).standard_normal((n + 1, 3)) if noise else np.zeros((n + 1, 3))
                   for sd in seeds])
    LOG = np.zeros((m, n, PL.N_LOG))
    S = np.zeros((m, PL.N_PROW))
    CS = np.zeros((m, CL.N_CSTATE))
    PCS = np.zeros((m, PL.N_PCS))
    for i in range(m):
        PL.reset_row(S[i], P[i], R[i], NZ[i, 0], CS[i], PCS[i])
    CFG[:, PL.Q_K0] = 1
    # the whole run is one step of n control periods, zero action: the position stack's one batch loop
    PL.step_rows(S, P, R, NZ, np.zeros(m), PN, C, CS, PC, PCS, CFG, np.zeros((m, 32), dtype=np.float32),
                 CL.NO_F, LOG, CL.NO_B, CL.NO_F, CL.NO_F, CL.NO_F)
    for i in range(m):  # a diverged row is an error, never NaN metrics
        check_log(LOG[i], plants[i], f"simulate_position_batch row {i}")
    return LOG
