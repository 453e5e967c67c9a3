"""The jitted helpers of :class:`pneumatic_env.vector.PneumaticForceVectorEnv` around its step.

The step itself is the one batch loop, :func:`pneumatic_env.closed_loop.step_rows` (over
cores, or :func:`~pneumatic_env.closed_loop.step_rows_serial` on one) with the env's
bookkeeping switched on: each sub-env's step is :func:`~pneumatic_env.closed_loop.step_row`
with the reward of :func:`~pneumatic_env.closed_loop.step_reward` and the ``info`` values of
:func:`~pneumatic_env.closed_loop.fill_info`, the single env's, so the two agree bit for bit.
Here: the action check and clip of a batch (:func:`prepare_actions`), the reset of chosen
rows (:func:`reset_rows`), and the vector-info layout of per-env records
(:func:`batched_dict`).  Framework free.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .closed_loop import reset_rows  # noqa: F401  (the one batch reset, next to the one batch loop)

__all__ = ["prepare_actions", "reset_rows", "batched_dict"]


@njit(cache=True, error_model="numpy")
def prepare_actions(raw: np.ndarray, skip: np.ndarray, a: np.ndarray, clipped: np.ndarray) -> int:
    """Clip ``raw`` into ``a`` (float64) and flag ``clipped``; return the bad index or -1.

    The bad index is the first non-finite action of a sub-env that is not skipped (skipped:
    autoreset this step, its action is ignored); ``a`` is only meaningful if -1 is returned.
    """
    bad = -1
    for i in range(raw.shape[0]):
        x = np.float64(raw[i])
        if not math.isfinite(x):
            if skip[i]:
                x = 0.0
            elif bad < 0:
                bad = i
        if x > 1.0:
            a[i] = 1.0
            clipped[i] = True
        elif x < -1.0:
            a[i] = -1.0
            clipped[i] = True
        else:
            a[i] = x
            clipped[i] = False
    return bad


# ------------------------------------------------------------------------------------------
def batched_dict(records: list[dict[str, Any]], idx: np.ndarray, n: int, mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector-info layout for per-env dicts ``records`` of sub-envs ``idx``."""
    out: dict[str, Any] = {}
    if not records:
        return out
    for key in records[0]:
        vals = [r[key] for r in records]
        v0 = vals[0]
        if type(v0) in (int, float, bool) or isinstance(v0, np.number):
            arr = np.zeros(n, dtype=type(v0))
        else:
            arr = np.full(n, None, dtype=object)
        for i, v in zip(idx, vals, strict=True):
            arr[i] = v
        out[key] = arr
        out["_" + key] = mask
    return out
