"""Linearization of the plant about an operating point, from the kernel's own derivatives.

:func:`linear_model` returns the matrices (numpy only); :func:`linearize` wraps them into a
named ``control.StateSpace`` (python-control, the optional extra ``pip install -e ".[control]"``).
Both work in *deviation* coordinates about the operating point: ``dx/dt = A dx + B du``,
``dy = C dx + D du``.

* **Input**: ``spool_command`` [m], the valve command (the env action times u_max).
* **States** (the kernel's continuous states that are dynamic for this plant): ``x`` piston
  position [m], ``v`` piston velocity [m/s], ``p_left``, ``p_right`` absolute chamber
  pressures [Pa], ``z`` LuGre bristle deflection [m], ``spool`` [m] and ``spool_rate`` [m/s]
  (``valve_order`` 2; order 1 has no ``spool_rate``, order 0 no spool state at all).  A
  blocked piston (``load_mode: motion`` with ``motion_amplitude`` 0) has no ``x, v, z``.
* **Outputs**: ``force`` F = S_l P_l - S_r P_r [N], ``p_left``, ``p_right`` [Pa], ``x`` [m],
  ``v`` [m/s].

**How the Jacobians are computed.**  Central differences of
:func:`pneumatic_env.kernel.derivatives` (the function the RK4 integrator calls), one state
at a time, with a step of 1e-6 of each state's scale (stroke, 1 m/s, supply pressure, u_max,
...), repeated with half the step; the larger of the two differences between the two
estimates is reported as ``fd_error`` (relative to the largest entry of its column) so the
scheme verifies itself.  The linear model therefore cannot drift from the nonlinear one:
there is no second copy of the equations.

**Discontinuities** (see ``docs/control.md``):

* *Flow direction switch at u = 0.*  The valve term is ``beta sqrt(R T_a) W |u| f_i / V_i``
  with ``f_i`` against the supply for one sign of u and against the exhaust for the other, so
  dP_i/dt has a kink at u = 0: the slope for u > 0 is ``k f_i(P_s) / V_i``, for u < 0
  ``-k f_i(P_e) / V_i``.  ``valve_side="mean"`` (default) takes their average (what central
  differences give; it is also the first-harmonic describing-function gain of a small
  zero-mean sine), ``"positive"`` / ``"negative"`` the one-sided slope.  At the valve's
  *balance pressure* (``balance_pressure``: supply inflow equals exhaust outflow) both sides
  agree and the model is differentiable; :func:`operating_point` puts both chambers there for
  zero force.
* *Choked/subsonic switch* at p_cr: the flow function is C^1 there (the subsonic branch has
  its maximum at p_cr), and at u = 0 the flows are multiplied by |u| = 0, so it does not enter.
* *End stops* at x = 0 and x = L: operating points closer than ``stop_margin`` to a stop are
  refused (the stop force switches on at contact).
* *Coulomb/Stribeck friction at v = 0*: ``dz/dt = v - sigma_0 |v| z / phi(v)`` has a kink in v
  at v = 0 unless z = 0; the mean of the one-sided slopes is 1 (pre-sliding: the bristles act
  as a spring sigma_0 and damper sigma_1 + sigma_2), which central differences give.  An
  operating point at rest whose bristle force exceeds the static friction cannot hold and is
  refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import kernel as K
from .exceptions import ConfigError
from .params import LOAD_MODES, PlantParams

__all__ = [
    "OperatingPoint",
    "LinearModel",
    "operating_point",
    "balance_pressure",
    "linear_model",
    "linearize",
    "require_control",
    "STATE_UNITS",
    "OUTPUT_UNITS",
    "INPUT_UNITS",
]

#: every possible state of the linear model (kernel order) and its unit
STATE_UNITS: dict[str, str] = {
    "x": "m", "v": "m/s", "p_left": "Pa", "p_right": "Pa", "z": "m", "spool": "m", "spool_rate": "m/s",
}
#: outputs of the linear model and their units
OUTPUT_UNITS: dict[str, str] = {"force": "N", "p_left": "Pa", "p_right": "Pa", "x": "m", "v": "m/s"}
#: the input and its unit
INPUT_UNITS: dict[str, str] = {"spool_command": "m"}
_STATE_NAMES = tuple(STATE_UNITS)
_VALVE_SIDES = ("mean", "positive", "negative")


def require_control() -> Any:
    """Import python-control or raise an ImportError that names the extra to install."""
    try:
        import control
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "this function needs python-control: install the optional extra with "
            "pip install -e \".[control]\" (or pip install control)"
        ) from exc
    return control


@dataclass(frozen=True)
class OperatingPoint:
    """A point of the 7 continuous states (SI units) and the spool command [m] held there."""

    x: float
    v: float
    p_left: float
    p_right: float
    z: float
    spool: float = 0.0
    spool_rate: float = 0.0
    u: float = 0.0

    def state(self) -> np.ndarray:
        """The kernel's continuous-state vector (layout ``kernel.S_X .. S_SPR``)."""
        return np.array([self.x, self.v, self.p_left, self.p_right, self.z, self.spool, self.spool_rate])

    def force(self, plant: PlantParams) -> float:
        """Pneumatic force S_l P_l - S_r P_r [N]."""
        return plant.area_left * self.p_left - plant.area_right * self.p_right


def _net_flow(pressure: float, p: np.ndarray) -> float:
    """Supply inflow minus exhaust outflow of a chamber at ``pressure`` [Pa] (flow functions)."""
    return K.flow(pressure, p[K.P_PS], p) + K.flow(pressure, p[K.P_PE], p)


def balance_pressure(plant: PlantParams) -> float:
    """The chamber pressure [Pa] at which the valve's inflow from supply equals its outflow
    to exhaust for the same |u| (both one-sided slopes of dP/dt in u agree), by bisection.
    """
    p = plant.to_array()
    lo, hi = plant.exhaust_pressure, plant.supply_pressure
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _net_flow(mid, p) > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _check_finite(**vals: Any) -> None:
    for name, v in vals.items():
        if v is not None and (isinstance(v, bool) or not math.isfinite(float(v))):
            raise ConfigError(f"{name}={v!r}: must be a finite number")


def operating_point(plant: PlantParams, x0: float | None = None, v0: float = 0.0,
                    p_left: float | None = None, p_right: float | None = None,
                    force: float | None = None, p_mean: float | None = None,
                    stop_margin: float = 1e-3) -> OperatingPoint:
    """An operating point with the valve centred (u = 0) and the piston at ``x0`` [m].

    Pressures [Pa]: ``p_left`` and ``p_right`` as given; or, for a ``force`` [N] (default 0),
    the pair with S_l P_l - S_r P_r = force whose mean is ``p_mean`` (default: the valve's
    :func:`balance_pressure`, where a zero-mean spool sine does not pump the chambers).  The
    bristle deflection z is the one that holds the piston at rest (LuGre at v = 0: sigma_0 z
    = F - F_load + F_stop).  ``v0`` [m/s] other than 0 is not an equilibrium: the model is
    then the Jacobian along a trajectory (:attr:`LinearModel.drift` is not zero).
    """
    _check_finite(x0=x0, v0=v0, p_left=p_left, p_right=p_right, force=force, p_mean=p_mean)
    x = plant.initial_position if x0 is None else float(x0)
    mode = int(LOAD_MODES[plant.load_mode])
    if mode == LOAD_MODES["motion"]:
        if plant.motion_amplitude != 0.0:
            raise ConfigError("load_mode 'motion' linearizes only a blocked piston: set motion_amplitude=0")
        x = plant.motion_center
        v0 = 0.0
    if not stop_margin <= x <= plant.stroke - stop_margin:
        raise ConfigError(
            f"x0={x} m: must be inside the stroke [0, {plant.stroke}] m by at least stop_margin="
            f"{stop_margin} m (the end stops are a discontinuity)"
        )
    if (p_left is None) != (p_right is None):
        raise ConfigError("give both p_left and p_right, or neither (then force/p_mean set them)")
    if p_left is not None:
        if force is not None or p_mean is not None:
            raise ConfigError("give either p_left/p_right or force/p_mean, not both")
        pl, pr = float(p_left), float(p_right)  # type: ignore[arg-type]
    else:
        f = 0.0 if force is None else float(force)
        pm = balance_pressure(plant) if p_mean is None else float(p_mean)
        sl, sr = plant.area_left, plant.area_right
        pl = (f + 2.0 * sr * pm) / (sl + sr)
        pr = 2.0 * pm - pl
    for name, val in (("p_left", pl), ("p_right", pr)):
        if not 0.0 < val <= 2.0 * plant.supply_pressure:
            raise ConfigError(f"{name}={val} Pa: outside (0, 2 P_s]; the force or p_mean is not reachable")
    p = plant.to_array()
    z = 0.0
    if mode != LOAD_MODES["motion"]:
        _, _, fload, fstop = K._forces_s(x, v0, 0.0, 0.0, p)
        f_net = plant.area_left * pl - plant.area_right * pr - fload + fstop
        z = f_net / plant.lugre_stiffness
        if v0 == 0.0 and abs(f_net) >= plant.static_friction:
            raise ConfigError(
                f"net force {f_net:.1f} N on the piston at rest exceeds the static friction "
                f"{plant.static_friction} N: no equilibrium (use a blocked piston, load_mode "
                "'motion' with motion_amplitude 0, or a spring load)"
            )
    return OperatingPoint(x=x, v=float(v0), p_left=pl, p_right=pr, z=z)


@dataclass(frozen=True)
class LinearModel:
    """Deviation model ``dx' = A x + B u``, ``y = C x + D u`` about ``op`` (SI units).

    ``states``, ``outputs``, ``inputs`` name the rows/columns (units in ``units``);
    ``drift`` is the kernel's derivative at the operating point (zero at an equilibrium);
    ``fd_error`` the self-check of the finite differences (relative, see the module docstring).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    op: OperatingPoint
    plant: PlantParams
    valve_side: str
    drift: np.ndarray
    fd_error: float
    units: dict[str, str] = field(default_factory=dict)

    def frequency_response(self, freq_hz: np.ndarray, output: str = "force") -> np.ndarray:
        """Complex response of ``output`` to the spool command at ``freq_hz`` [Hz] (numpy only)."""
        j = self.outputs.index(output)
        n = self.A.shape[0]
        s = 2j * math.pi * np.asarray(freq_hz, dtype=float).reshape(-1)
        m = s[:, None, None] * np.eye(n)[None] - self.A[None]
        rhs = np.broadcast_to(self.B[:, 0].astype(complex), (s.size, n))[..., None]
        x = np.linalg.solve(m, rhs)[..., 0]
        return x @ self.C[j] + self.D[j, 0]

    def restricted(self, outputs: tuple[str, ...]) -> LinearModel:
        """The model with only ``outputs``, without the states none of them can see.

        The chamber pressures are first replaced by the force F = S_l P_l - S_r P_r [N] and
        the pressure sum ``p_sum`` = P_l + P_r [Pa] (when no kept output reads a single
        pressure); then, structurally, a state is dropped while its column is zero in the kept
        outputs' rows of C and in the other kept states' rows of A.  At a valve-centred point
        this removes ``x`` and ``p_sum``, which neither the force nor the velocity feels, and
        leaves a minimal-size model with the same response.
        """
        A, B, C = self.A.copy(), self.B.copy(), self.C.copy()
        states = list(self.states)
        units = dict(self.units)
        rows = [self.outputs.index(o) for o in outputs]
        mag = np.abs(A)  # size of the terms that make up each entry (for a cancellation test)
        if "p_left" in states and not ({"p_left", "p_right"} & set(outputs)):
            il, ir = states.index("p_left"), states.index("p_right")
            sl, sr = self.plant.area_left, self.plant.area_right
            T = np.eye(len(states))  # new = T @ old
            T[il, il], T[il, ir] = sl, -sr
            T[ir, il], T[ir, ir] = 1.0, 1.0
            Ti = np.linalg.inv(T)
            mag = np.abs(T) @ mag @ np.abs(Ti)
            A, B, C = T @ A @ Ti, T @ B, C @ Ti
            states[il], states[ir] = "force", "p_sum"
            units.update(force="N", p_sum="Pa")
        keep = list(range(len(states)))
        changed = True
        while changed:
            changed = False
            for j in list(keep):
                others = [i for i in keep if i != j]
                if not np.any(C[rows, j]) and np.all(np.abs(A[others, j]) <= 1e-9 * mag[others, j]):
                    keep.remove(j)
                    changed = True
        ix = np.ix_(keep, keep)
        drift = self.drift
        return LinearModel(A[ix], B[keep], C[np.ix_(rows, keep)], self.D[rows],
                           tuple(states[i] for i in keep), tuple(outputs), self.inputs,
                           self.op, self.plant, self.valve_side, drift, self.fd_error, units)

    def to_statespace(self, name: str = "plant") -> Any:
        """The model as a named ``control.StateSpace`` (needs python-control)."""
        control = require_control()
        sys = control.ss(self.A, self.B, self.C, self.D, states=list(self.states),
                         outputs=list(self.outputs), inputs=list(self.inputs), name=name)
        sys.units = dict(self.units)  # type: ignore[attr-defined]
        return sys


def _scales(plant: PlantParams) -> np.ndarray:
    wn = 2.0 * math.pi * plant.valve_frequency
    return np.array([plant.stroke, 1.0, plant.supply_pressure, plant.supply_pressure,
                     plant.static_friction / plant.lugre_stiffness, plant.spool_max,
                     plant.spool_max * wn])


def _f(y: np.ndarray, u: float, p: np.ndarray) -> np.ndarray:
    dy = np.zeros(K.N_CONT)
    K.derivatives(y, 0.0, u, p, dy)
    return dy


def _column(y: np.ndarray, u: float, p: np.ndarray, i: int | None, h: float, side: str) -> np.ndarray:
    """d f / d (state i, or the input if i is None) by central or one-sided differences."""
    def at(delta: float) -> np.ndarray:
        yy = y.copy()
        uu = u
        if i is None:
            uu += delta
        else:
            yy[i] += delta
        return _f(yy, uu, p)

    if side == "positive":
        return (at(h) - at(0.0)) / h
    if side == "negative":
        return (at(0.0) - at(-h)) / h
    return (at(h) - at(-h)) / (2.0 * h)


def linear_model(plant: PlantParams, op: OperatingPoint | None = None, *, valve_side: str = "mean",
                 rel_step: float = 1e-6, **op_kw: Any) -> LinearModel:
    """The linearization of ``plant`` about ``op`` (or ``operating_point(plant, **op_kw)``).

    ``valve_side`` (``"mean"``, ``"positive"``, ``"negative"``): which slope of the valve's
    kink at u = 0 to take for the spool (state or, for ``valve_order`` 0, the input); the
    other states always use central differences.  See the module docstring.
    """
    if not isinstance(plant, PlantParams):
        raise ConfigError(f"plant must be a PlantParams, got {type(plant).__name__}")
    if valve_side not in _VALVE_SIDES:
        raise ConfigError(f"valve_side={valve_side!r}: must be one of {_VALVE_SIDES}")
    if not (isinstance(rel_step, float) and 0.0 < rel_step < 1e-2):
        raise ConfigError(f"rel_step={rel_step!r}: a float in (0, 1e-2)")
    if op is None:
        op = operating_point(plant, **op_kw)
    elif op_kw:
        raise ConfigError(f"give op or operating-point arguments {sorted(op_kw)}, not both")
    p = plant.to_array()
    y0 = op.state()
    u0 = op.u
    if plant.valve_order == 0:
        y0[K.S_SP] = y0[K.S_SPR] = 0.0
    scales = _scales(plant)
    n = K.N_CONT
    spool_idx = K.S_SP if plant.valve_order > 0 else None
    jac = [np.zeros((n, n)), np.zeros((n, n))]
    bcol = [np.zeros(n), np.zeros(n)]
    for k, factor in enumerate((1.0, 0.5)):
        for i in range(n):
            side = valve_side if i == spool_idx else "mean"
            jac[k][:, i] = _column(y0, u0, p, i, factor * rel_step * scales[i], side)
        uside = valve_side if spool_idx is None else "mean"
        bcol[k] = _column(y0, u0, p, None, factor * rel_step * plant.spool_max, uside)
    full_a, full_b = jac[1], bcol[1]
    err = 0.0
    for c0, c1 in [(jac[0][:, i], jac[1][:, i]) for i in range(n)] + [(bcol[0], bcol[1])]:
        big = np.max(np.abs(c1))
        if big > 0:
            err = max(err, float(np.max(np.abs(c0 - c1)) / big))
    keep = list(range(n))
    if plant.valve_order < 2:
        keep.remove(K.S_SPR)
    if plant.valve_order == 0:
        keep.remove(K.S_SP)
    if plant.load_mode == "motion":
        for i in (K.S_X, K.S_V, K.S_Z):
            keep.remove(i)
    A = full_a[np.ix_(keep, keep)]
    B = full_b[keep].reshape(-1, 1)
    states = tuple(_STATE_NAMES[i] for i in keep)
    outputs = tuple(OUTPUT_UNITS)
    C = np.zeros((len(outputs), len(keep)))
    for j, name in enumerate(outputs):
        if name == "force":
            if "p_left" in states:
                C[j, states.index("p_left")] = plant.area_left
                C[j, states.index("p_right")] = -plant.area_right
        elif name in states:
            C[j, states.index(name)] = 1.0
    D = np.zeros((len(outputs), 1))
    units = {**{s: STATE_UNITS[s] for s in states}, **OUTPUT_UNITS, **INPUT_UNITS}
    drift = _f(y0, u0, p)[keep]
    return LinearModel(A, B, C, D, states, outputs, tuple(INPUT_UNITS), op, plant, valve_side,
                       drift, err, units)


def linearize(params: PlantParams, x0: float | None = None, v0: float = 0.0,
              p_left: float | None = None, p_right: float | None = None, *,
              force: float | None = None, p_mean: float | None = None,
              valve_side: str = "mean", name: str = "plant") -> Any:
    """The plant linearized about an operating point, as a named ``control.StateSpace``.

    Operating point: piston at ``x0`` [m] (default ``initial_position``) moving at ``v0``
    [m/s], chamber pressures ``p_left``, ``p_right`` [Pa] or the equilibrium for ``force``
    [N] at mean pressure ``p_mean`` (:func:`operating_point`), valve centred.  Input
    ``spool_command`` [m]; outputs ``force`` [N], ``p_left``, ``p_right`` [Pa], ``x`` [m],
    ``v`` [m/s]; the returned object carries ``units`` (name -> unit) and ``linear_model``
    (the :class:`LinearModel`).  Needs the optional extra ``[control]``.
    """
    require_control()
    lm = linear_model(params, x0=x0, v0=v0, p_left=p_left, p_right=p_right, force=force,
                      p_mean=p_mean, valve_side=valve_side)
    sys = lm.to_statespace(name)
    sys.linear_model = lm  # type: ignore[attr-defined]
    return sys
