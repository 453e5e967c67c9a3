"""The residual's gate: exactly zero where the policy has nothing to add, or has never been.

A residual policy's network never outputs an exact 0: on a smooth reference, where its
teacher (or the reward) says there is nothing to add, it keeps a small bias, and the base loop
turns that bias into force error; on a plant or rig outside its training draws its inputs
leave the region it was fitted on and its output is anything.  The gate, part of the policy
file and applied by :meth:`agents.policy.LoadedPolicy.predict` (so the benchmark, the envs,
the vector env and the hardware loop all get it), makes the residual exactly 0 in both cases:

1. **Out of distribution** (``ood``): the normalised feature vector ``z = (x - obs_mean) /
   sqrt(obs_var + eps)`` (before the clip) outside the box ``[low - m (high - low), high + m
   (high - low)]`` in any entry, where ``low``, ``high`` are the smallest and largest ``z``
   seen on the training draws and ``m`` the ``margin``: the action is 0 and ``ood`` is True.
   The hardware loop can fall back to its base controller on that flag.
2. **Dead zone** (``gated``): below ``dead_zone`` a0 the action is exactly 0; above a0 +
   ``ramp`` w it is the network's own action, untouched; in between a narrow linear blend,
   ``a' = sign(a) (a0 + w) (|a| - a0) / w``, from 0 at a0 to identity at a0 + w (w = 0: a hard
   threshold).  a0 is fixed from the training distribution: the ``quantile`` of the policy's
   own |a| over the training samples where the teacher's action is exactly 0
   (:func:`agents.distill.calibrate_gate` for a saved policy; ``agents.distill`` does it from its
   own data when it distills).  A partial push above the band (|a| = 0.5, say) is kept as the
   network gave it: the dead zone removes the bias the teacher never asked for and nothing else.
   Why a blend and not a hard threshold: an output that hovers at a0 (the edges of a push, a
   millisecond early or late) would otherwise switch the residual between 0 and a0 (a0 times
   the residual scale, 7.5 kN/s on the shipped policy's v) from one agent step to the next; the
   blend makes the action a continuous function of the network's output, and at w = 0.05 it
   departs from identity only on 5 % of the output range (:data:`DEFAULT_RAMP`).
   Policy files written before the blend existed have no ``ramp`` and keep their rule, the
   *shrink* ``a' = sign(a) (|a| - a0) / (1 - a0)`` (continuous, a full push whole, but every
   partial push above a0 made smaller: ``ramp: null`` in policy.json).

Why a dead zone and a box rather than a learned gate: both are fixed by the training data with
no new model to train and no new failure mode; the dead zone removes exactly the bias the
teacher never asked for (its threshold is a measured quantile, not a tuning knob), and the box
is the plainest statement of "outside what was seen", cheap enough for the 1 ms hardware loop
(two comparisons per feature).  A learned gate would be one more network whose own errors on
unseen rigs are unknown -- the very problem it is meant to solve.

:class:`Gate` is numpy only (no torch): the hardware PC runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pneumatic_env.exceptions import PolicyLoadError

__all__ = ["Gate", "gate_from_samples", "DEFAULT_QUANTILE", "DEFAULT_MARGIN", "DEFAULT_RAMP"]

#: the share of the teacher-zero training samples whose policy output the dead zone removes
DEFAULT_QUANTILE = 0.999
#: how far beyond the training range (as a fraction of it) a feature may go before ``ood``
DEFAULT_MARGIN = 0.25
#: the width w of the blend from 0 at a0 to identity at a0 + w (module docstring) [-]
DEFAULT_RAMP = 0.05


@dataclass
class Gate:
    """The gate of a policy (module docstring).

    ``dead_zone`` a0 in [0, 1) [-]; ``low``, ``high``: the training box of the normalised
    stacked features (None: no box); ``margin`` [-]: the box's slack as a fraction of its
    width; ``info``: how it was calibrated (free-form, stored in policy.json); ``ramp`` w
    [-] in [0, 1 - a0]: the blend above the dead zone (0: a hard threshold; None: the
    shrink of the policy files written before the blend, module docstring).
    """

    dead_zone: float = 0.0
    low: np.ndarray | None = None
    high: np.ndarray | None = None
    margin: float = DEFAULT_MARGIN
    info: dict[str, Any] = field(default_factory=dict)
    ramp: float | None = DEFAULT_RAMP

    def __post_init__(self) -> None:
        a0 = self.dead_zone
        if not (isinstance(a0, int | float) and math.isfinite(a0) and 0.0 <= a0 < 1.0):
            raise PolicyLoadError(f"gate dead_zone={a0!r}: must be in [0, 1)")
        if not (isinstance(self.margin, int | float) and math.isfinite(self.margin) and self.margin >= 0):
            raise PolicyLoadError(f"gate margin={self.margin!r}: must be a number >= 0")
        w = self.ramp
        if w is not None and not (isinstance(w, int | float) and math.isfinite(w) and 0.0 <= w <= 1.0 - a0):
            raise PolicyLoadError(f"gate ramp={w!r}: must be in [0, 1 - dead_zone] = [0, {1.0 - a0:.4g}] (or null: the shrink)")
        if (self.low is None) != (self.high is None):
            raise PolicyLoadError("gate: low and high bounds come together")
        if self.low is not None:
            self.low = np.asarray(self.low, dtype=np.float64)
            self.high = np.asarray(self.high, dtype=np.float64)
            if self.low.ndim != 1 or self.low.shape != self.high.shape:
                raise PolicyLoadError(f"gate bounds of shapes {self.low.shape} and {self.high.shape}")
            if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high)) and np.all(self.low <= self.high)):
                raise PolicyLoadError("gate bounds must be finite with low <= high")
            width = self.high - self.low
            self._lo = self.low - self.margin * width
            self._hi = self.high + self.margin * width

    def check_width(self, width: int) -> None:
        """Refuse bounds that do not fit a policy's input width."""
        if self.low is not None and self.low.shape != (width,):
            raise PolicyLoadError(f"gate bounds of length {self.low.shape[0]}, the policy's input has {width}")

    def out_of_distribution(self, z: np.ndarray) -> np.ndarray:
        """(B,) bools: the rows of normalised features ``z`` (B, width) outside the box."""
        if self.low is None:
            return np.zeros(z.shape[0], dtype=bool)
        return np.any((z < self._lo) | (z > self._hi), axis=1)

    def apply(self, a: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Gate actions ``a`` (B, 1) for features ``z`` (B, width); return them and the flags.

        Flags (each (B,) bools): ``ood`` (outside the box: action 0), ``gated`` (the dead zone
        made it 0, or ``ood``).
        """
        ood = self.out_of_distribution(z)
        mag = np.abs(a)
        out = self.shape(a)
        out[ood] = 0.0
        gated = ood | (mag[:, 0] <= self.dead_zone) if self.dead_zone > 0 else ood.copy()
        return out, {"ood": ood, "gated": gated}

    def shape(self, a: np.ndarray) -> np.ndarray:
        """The dead zone's map of actions ``a`` (any shape; a new array): 0 for |a| <= a0, then
        the blend (or the legacy shrink), identity above a0 + w.
        """
        a = np.asarray(a, dtype=np.float64)
        a0, w = self.dead_zone, self.ramp
        if a0 <= 0:
            return a.copy()
        mag = np.abs(a)
        if w is None:  # the shrink of the policy files written before the blend
            return np.sign(a) * np.maximum(mag - a0, 0.0) / (1.0 - a0)
        if w == 0:
            return np.where(mag > a0, a, 0.0)
        blend = np.sign(a) * (a0 + w) * (mag - a0) / w
        return np.where(mag <= a0, 0.0, np.where(mag >= a0 + w, a, blend))

    def to_meta(self) -> dict[str, Any]:
        """The JSON part (the bounds go to policy.npz as ``gate_low`` / ``gate_high``)."""
        return {"dead_zone": float(self.dead_zone), "ramp": None if self.ramp is None else float(self.ramp),
                "margin": float(self.margin), "box": self.low is not None,
                **({"calibration": self.info} if self.info else {})}

    @classmethod
    def from_meta(cls, meta: Any, arrays: dict[str, np.ndarray]) -> Gate:
        """Read a gate back from policy.json's ``gate`` block and policy.npz's arrays."""
        if not isinstance(meta, dict):
            raise PolicyLoadError("'gate' must be a mapping {dead_zone, ramp, margin, box}")
        box = bool(meta.get("box", False))
        if box and not ("gate_low" in arrays and "gate_high" in arrays):
            raise PolicyLoadError("gate: box bounds announced but gate_low / gate_high missing from policy.npz")
        try:
            ramp = meta.get("ramp")  # absent (a file from before the blend) or null: the shrink
            return cls(dead_zone=float(meta.get("dead_zone", 0.0)), margin=float(meta.get("margin", DEFAULT_MARGIN)),
                       ramp=None if ramp is None else float(ramp),
                       low=arrays["gate_low"] if box else None, high=arrays["gate_high"] if box else None,
                       info=dict(meta.get("calibration") or {}))
        except (TypeError, ValueError) as exc:
            raise PolicyLoadError(f"gate: {exc}") from exc


def gate_from_samples(z: np.ndarray, a: np.ndarray, teacher: np.ndarray | None, quantile: float = DEFAULT_QUANTILE,
                      margin: float = DEFAULT_MARGIN, info: dict[str, Any] | None = None,
                      ramp: float = DEFAULT_RAMP) -> Gate:
    """The gate of training samples: normalised features ``z`` (N, width), the policy's own
    actions ``a`` (N,) and the teacher's (N,) (None: no dead zone, the box only); ``ramp``: the
    blend above the dead zone (cut to 1 - a0 when a0 is that close to 1).
    """
    z = np.asarray(z, dtype=np.float64)
    a = np.abs(np.asarray(a, dtype=np.float64).reshape(-1))
    a0, n_zero = 0.0, 0
    if teacher is not None:
        quiet = np.asarray(teacher).reshape(-1) == 0.0
        n_zero = int(quiet.sum())
        if n_zero:
            a0 = float(min(np.quantile(a[quiet], quantile), 0.95))
    meta = {"samples": int(len(a)), "teacher_zero_samples": n_zero, "quantile": quantile, **(info or {})}
    return Gate(dead_zone=a0, low=z.min(axis=0), high=z.max(axis=0), margin=margin, info=meta,
                ramp=min(ramp, 1.0 - a0))
