"""Constraint and termination options of the force-tracking envs (off by default).

:class:`Constraints` holds limits on the measured signals, checked at the last control
period of every agent step (the values the agent sees):

* ``pressure_max`` / ``pressure_min`` [Pa, absolute]: on both measured chamber pressures;
* ``stop_margin`` [m]: the measured position must keep this distance to both end stops
  (``stop_margin <= x <= L - stop_margin``);
* ``force_error_max`` [N]: on ``|F - F_d|`` of the measured force.

``mode="terminate"`` ends the episode (``terminated=True``) at the first violation;
``mode="penalize"`` only flags it.  In both modes ``penalty`` is subtracted from the reward of
every step with a violation (in terminate mode, the last one).  Either way ``info`` reports ``constraint_violated`` (bool),
``constraint_violations`` (tuple of the violated limits' names) and ``constraint_penalty``.
Without constraints (the default) nothing is checked and ``info`` has none of these keys, so
the envs and every benchmark number are unchanged.

Pass ``constraints=Constraints(...)`` or a dict of its fields to
``gymnasium.make("PneumaticForce-v0", ...)``, the residual env and both vector envs
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point", constraints=...)``: a
terminated sub-env is autoreset like a truncated one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from . import closed_loop as CL
from . import kernel as K
from .exceptions import ConfigError

__all__ = ["Constraints", "make_constraints", "apply_batch", "CONSTRAINT_NAMES"]

#: the limits, in the order they are reported
CONSTRAINT_NAMES: tuple[str, ...] = ("pressure_max", "pressure_min", "stop_margin", "force_error_max")
_MODES = ("terminate", "penalize")


@dataclass(frozen=True)
class Constraints:
    """Limits on measured signals (``None``: not checked); see the module docstring."""

    pressure_max: float | None = None
    pressure_min: float | None = None
    stop_margin: float | None = None
    force_error_max: float | None = None
    mode: str = "terminate"
    penalty: float = 1.0

    def __post_init__(self) -> None:
        for name in CONSTRAINT_NAMES:
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"constraints.{name}={v!r}: a finite number >= 0 (SI units) or None")
            object.__setattr__(self, name, float(v))
        if self.mode not in _MODES:
            raise ConfigError(f"constraints.mode={self.mode!r}: must be one of {_MODES}")
        p = self.penalty
        if isinstance(p, bool) or not isinstance(p, int | float) or not math.isfinite(p) or p < 0:
            raise ConfigError(f"constraints.penalty={p!r}: a finite number >= 0 (reward units per step)")
        object.__setattr__(self, "penalty", float(p))
        if (self.pressure_max is not None and self.pressure_min is not None
                and self.pressure_min >= self.pressure_max):
            raise ConfigError(f"constraints: pressure_min={self.pressure_min} Pa must be below "
                              f"pressure_max={self.pressure_max} Pa")

    @property
    def active(self) -> bool:
        """True if any limit is set."""
        return any(getattr(self, n) is not None for n in CONSTRAINT_NAMES)

    def check(self, p_left: float, p_right: float, x: float, force_error: float,
              stroke: float) -> tuple[str, ...]:
        """Names of the limits the measured values violate (empty if none)."""
        out = []
        if self.pressure_max is not None and max(p_left, p_right) > self.pressure_max:
            out.append("pressure_max")
        if self.pressure_min is not None and min(p_left, p_right) < self.pressure_min:
            out.append("pressure_min")
        if self.stop_margin is not None and not self.stop_margin <= x <= stroke - self.stop_margin:
            out.append("stop_margin")
        if self.force_error_max is not None and abs(force_error) > self.force_error_max:
            out.append("force_error_max")
        return tuple(out)

    def apply(self, info: dict[str, Any], stroke: float) -> tuple[bool, float]:
        """Check the step's ``info`` (measured keys), add the report keys; return
        (terminate, penalty).
        """
        viol = self.check(info["p_left_measured"], info["p_right_measured"], info["x_measured"],
                          info["force_error"], stroke)
        pen = self.penalty if viol else 0.0
        info["constraint_violated"] = bool(viol)
        info["constraint_violations"] = viol
        info["constraint_penalty"] = pen
        return bool(viol) and self.mode == "terminate", pen


def apply_batch(c: Constraints, S: np.ndarray, stroke: np.ndarray, active: np.ndarray,
                rew: np.ndarray, term: np.ndarray, info: dict[str, Any] | None) -> None:
    """:meth:`Constraints.apply` for the vector env: state rows ``S`` (closed_loop layout),
    per-env ``stroke`` [m]; only ``active`` rows are checked.  Subtracts the penalty from
    ``rew``, sets ``term`` (terminate mode) and, if ``info`` is a dict, adds the report keys
    as arrays (``constraint_violations``: an object array of name tuples) with their masks.
    """
    plm, prm, xm, err = S[:, K.S_PLM], S[:, K.S_PRM], S[:, K.S_XM], S[:, CL.X_ERR]
    hits = {
        "pressure_max": None if c.pressure_max is None else np.maximum(plm, prm) > c.pressure_max,
        "pressure_min": None if c.pressure_min is None else np.minimum(plm, prm) < c.pressure_min,
        "stop_margin": None if c.stop_margin is None else ~((xm >= c.stop_margin) & (xm <= stroke - c.stop_margin)),
        "force_error_max": None if c.force_error_max is None else np.abs(err) > c.force_error_max,
    }
    viol = np.zeros(S.shape[0], dtype=np.bool_)
    for h in hits.values():
        if h is not None:
            viol |= h
    viol &= active
    pen = np.where(viol, c.penalty, 0.0)
    rew -= pen
    if c.mode == "terminate":
        term |= viol
    if info is not None:
        names = np.empty(S.shape[0], dtype=object)
        for i in range(S.shape[0]):
            names[i] = tuple(n for n in CONSTRAINT_NAMES if hits[n] is not None and viol[i] and hits[n][i])
        mask = np.ones(S.shape[0], dtype=np.bool_)
        mask.flags.writeable = False
        info.update(constraint_violated=viol, constraint_violations=names, constraint_penalty=pen,
                    _constraint_violated=mask, _constraint_violations=mask, _constraint_penalty=mask)


def make_constraints(value: Constraints | dict[str, Any] | None) -> Constraints | None:
    """A :class:`Constraints` from an instance, a dict of its fields, or None (off)."""
    if value is None:
        return None
    if isinstance(value, Constraints):
        c = value
    elif isinstance(value, dict):
        known = {f.name for f in fields(Constraints)}
        bad = set(value) - known
        if bad:
            raise ConfigError(f"constraints: unknown key(s) {sorted(bad)}; known: {sorted(known)}")
        c = Constraints(**value)
    else:
        raise ConfigError(f"constraints={value!r}: a Constraints, a dict of its fields or None")
    return c if c.active else None
