"""The fixed-step stability limit of the plant integrator, and the non-finite-state check.

The kernel integrates with classic RK4 at a fixed substep ``h = control_period / substeps``.
RK4 applied to ``y' = lambda y`` multiplies ``y`` by ``R(h lambda)`` per step with
``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``; it is stable while ``|R(h lambda)| <= 1``. That
region reaches 2.785 on the negative real axis and 2.828 on the imaginary axis; its smallest
radius in the left half plane, :func:`rk4_radius` (computed here, 2.6156 at 122.5 deg), is
the bound used: **every mode must satisfy ``h |lambda| <= rk4_radius()``**.

The stiff modes of the plant (:func:`stiff_modes`, linearized, worst case over the state):

* **mechanics in end-stop contact**: ``m s^2 + c s + k = 0`` with ``k = stop_stiffness +
  lugre_stiffness (bristles, sticking) + spring_stiffness (modes spring/contact) + k_air`` and
  ``c = stop_damping + lugre_damping + viscous_friction + spring_damping``; ``k_air = zeta P_s
  (S_l^2 / V_dl + S_r^2 / V_dr)`` bounds the air springs of both chambers at their smallest
  (dead) volumes. ``|lambda|`` is ``sqrt(k/m)`` when underdamped, else ``(c + sqrt(c^2 -
  4 m k)) / (2 m)`` (the fast real root, about ``c/m``: a light piston on a damped stop);
* **mechanics away from the stops**: the same without the stop terms;
* **the spool** (order 1: ``2 pi f_v``; order 2: the roots of ``s^2 + 2 zeta_v w s + w^2``);
* with imposed motion (``load_mode: motion``) the mechanics are not integrated; the bristle
  state then has the rate ``sigma_0 |v| / f_c`` at the motion's peak speed.

:meth:`PlantParams.validate <pneumatic_env.params.PlantParams.validate>` refuses a plant
beyond the limit with a message naming the mode, the values and the substeps that would be
needed. A linearization cannot bound every nonlinear corner (the flow function's square root
at equal pressures, the sliding bristle rate ``sigma_0 |v| / phi(v)`` at high speed), so the
simulation also checks its state: :func:`rows_finite` (jitted, a few ns per row) after every
step; the envs end the episode with ``info["diverged"] = True`` and the batch tools raise
:class:`~pneumatic_env.exceptions.DivergenceError` naming the plant and the time.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit

from .exceptions import DivergenceError

__all__ = ["rk4_radius", "stiff_modes", "check_stability", "rows_finite", "row_finite", "check_log", "plant_summary",
           "N_CHECK"]

#: state columns checked for finiteness: the 7 continuous states (x, v, P_l, P_r, z, spool,
#: spool rate), then the measured pressures and position
N_CHECK = 7


@functools.lru_cache(maxsize=1)
def rk4_radius() -> float:
    """Smallest radius of RK4's stability region over the closed left half plane [-]."""
    th = np.linspace(math.pi / 2, math.pi, 361)[:, None]
    r = np.linspace(1e-3, 3.2, 3200)[None, :]
    z = r * np.exp(1j * th)
    amp = np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    first = np.argmax(amp > 1 + 1e-12, axis=1)  # first radius outside, per direction
    first[~(amp > 1 + 1e-12).any(axis=1)] = r.shape[1] - 1
    return float(r[0, first].min())


def _rate(m: float, c: float, k: float) -> float:
    disc = c * c - 4.0 * m * k
    if disc < 0:
        return math.sqrt(k / m)
    return (c + math.sqrt(disc)) / (2.0 * m)


def stiff_modes(p: Mapping[str, Any]) -> list[tuple[str, float, str]]:
    """The plant's stiff modes: (name, |lambda| [1/s], the values that set it)."""
    modes: list[tuple[str, float, str]] = []
    m = float(p["mass"])
    mode = p["load_mode"]
    if mode != "motion":
        k_air = p["zeta"] * p["supply_pressure"] * (p["area_left"] ** 2 / p["dead_volume_left"]
                                                    + p["area_right"] ** 2 / p["dead_volume_right"])
        k_sp = p["spring_stiffness"] if mode in ("spring", "contact") else 0.0
        c_sp = p["spring_damping"] if mode in ("spring", "contact") else 0.0
        k0 = p["lugre_stiffness"] + k_sp + k_air
        c0 = p["lugre_damping"] + p["viscous_friction"] + c_sp
        ks, cs = k0 + p["stop_stiffness"], c0 + p["stop_damping"]
        modes.append(("mechanics in end-stop contact", _rate(m, cs, ks),
                      f"mass={m:g} kg, stiffness {ks:.4g} N/m (stop_stiffness={p['stop_stiffness']:g} + "
                      f"lugre_stiffness={p['lugre_stiffness']:g} + spring {k_sp:g} + air {k_air:.4g}), damping "
                      f"{cs:.4g} N s/m (stop_damping={p['stop_damping']:g} + lugre_damping={p['lugre_damping']:g} "
                      f"+ viscous_friction={p['viscous_friction']:g} + spring {c_sp:g})"))
        modes.append(("mechanics away from the stops", _rate(m, c0, k0),
                      f"mass={m:g} kg, stiffness {k0:.4g} N/m, damping {c0:.4g} N s/m"))
    else:
        vmax = 2 * math.pi * p["motion_frequency"] * p["motion_amplitude"]
        modes.append(("bristles under imposed motion", p["lugre_stiffness"] * vmax / p["coulomb_friction"],
                      f"lugre_stiffness={p['lugre_stiffness']:g} N/m x peak speed {vmax:.3g} m/s / "
                      f"coulomb_friction={p['coulomb_friction']:g} N"))
    w = 2 * math.pi * p["valve_frequency"]
    if p["valve_order"] == 1:
        modes.append(("spool (first order)", w, f"valve_frequency={p['valve_frequency']:g} Hz"))
    elif p["valve_order"] == 2:
        modes.append(("spool (second order)", _rate(1.0, 2 * p["valve_damping"] * w, w * w),
                      f"valve_frequency={p['valve_frequency']:g} Hz, valve_damping={p['valve_damping']:g}"))
    return modes


def check_stability(p: Mapping[str, Any]) -> str | None:
    """``None`` if RK4 at the plant's substep is stable on every stiff mode, else the reason."""
    h = p["control_period"] / p["substeps"]
    bound = rk4_radius()
    name, rate, detail = max(stiff_modes(p), key=lambda t: t[1])
    if h * rate <= bound:
        return None
    need = math.ceil(p["control_period"] * rate / bound)
    return (f"the fixed-step RK4 integrator would diverge on this plant: its stiffest mode ({name}: "
            f"{detail}) has |lambda| = {rate:.4g} 1/s, and RK4 with the substep h = control_period/substeps "
            f"= {p['control_period']:g}/{p['substeps']} s needs h |lambda| <= {bound:.4f} (here "
            f"{h * rate:.3g}); use substeps >= {need}, or a heavier mass / softer, less damped contact")


@njit(cache=True, error_model="numpy")
def row_finite(s: np.ndarray) -> bool:
    """True if the continuous states of one state row are all finite."""
    for j in range(N_CHECK):
        if not math.isfinite(s[j]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def rows_finite(S: np.ndarray, out: np.ndarray) -> int:
    """``out[i]`` = row ``i``'s continuous states are finite; return how many are not."""
    bad = 0
    for i in range(S.shape[0]):
        ok = True
        for j in range(N_CHECK):
            if not math.isfinite(S[i, j]):
                ok = False
                break
        out[i] = ok
        if not ok:
            bad += 1
    return bad


def plant_summary(plant: Any) -> str:
    """The values that set a plant's stiffness, for error messages (name=value, ...)."""
    d = plant.to_dict() if hasattr(plant, "to_dict") else dict(plant)
    keys = ("mass", "stop_stiffness", "stop_damping", "lugre_stiffness", "load_mode", "substeps")
    return ", ".join(f"{k}={d[k]!r}" for k in keys if k in d)


def check_log(log: np.ndarray, plant: Any, what: str = "simulation", t_col: int = 0,
              cols: Any = None) -> None:
    """Raise :class:`DivergenceError` if ``log`` (rows of samples, time in ``t_col``) has a
    non-finite value in ``cols`` (default: all); the message names the plant and the time.
    """
    sel = log if cols is None else log[:, cols]
    ok = np.isfinite(sel).all(axis=1)
    if ok.all():
        return
    k = int(np.argmin(ok))
    t = log[k, t_col]
    t_txt = f"{t:.6g} s" if np.isfinite(t) else f"sample {k}"
    raise DivergenceError(f"{what}: the plant's state became non-finite at t = {t_txt} (the integrator "
                          f"diverged) on the plant with {plant_summary(plant)}; see docs/reliability.md")
