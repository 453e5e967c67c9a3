"""Run a residual policy on the rig with a fallback to its base controller.

On a rig a residual policy's step can go wrong in three ways that must not reach the valve:

* **non-finite**: its output is NaN or inf (a broken network, an overflow);
* **late**: its inference took longer than its agent period, so the action answers an
  observation that is already a period old (the loop has moved on; a loaded PC, a page fault,
  a garbage collection);
* **flagged**: its runtime refuses the observation (an out-of-distribution gate, a
  zero-residual gate): it returns ``None``, or ``(action, flag)`` with a true or non-empty
  ``flag``.

In each case :class:`RigPolicy` runs that agent step on the base controller alone (zero
residual, :meth:`PneumaticForceHardwareEnv.fall_back
<pneumatic_env.hardware.env.PneumaticForceHardwareEnv.fall_back>`): the loop stays closed on
the controller the residual was trained on top of, instead of sending the valve to neutral in
the middle of a force. ``info["fallback"]`` says why, ``info["fallbacks"]`` counts the episode's,
and the first of each kind in an episode is a ``RuntimeWarning``::

    runner = RigPolicy(load_policy("policies/residual_anticipate"), env)
    obs, info = env.reset(seed=0)
    runner.reset()
    for _ in range(3000):
        obs, reward, terminated, truncated, info = runner.step(obs)

An exception raised by the policy itself is not caught (the env's exception path writes
neutral and latches, as for any error).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..exceptions import ConfigError

__all__ = ["RigPolicy", "Fallback", "FALLBACK_KINDS"]

#: the reasons a step falls back (the text before ":" of ``info["fallback"]``)
FALLBACK_KINDS = ("non-finite", "late", "flagged")


class Fallback(str):
    """An "action" that says: run this step on the base controller; the string is the reason.

    ``env.step(Fallback("late: ..."))`` passes through any gymnasium wrapper (time limits
    count it as a step) to :meth:`PneumaticForceHardwareEnv.fall_back`.
    """


class RigPolicy:
    """A policy's ``predict`` stepped on a hardware env, with the fallback of the module docstring.

    ``policy``: an object with ``predict(obs[None, :]) -> (1, 1)`` actions (a
    :class:`agents.policy.LoadedPolicy`) or a callable ``obs -> action``; either may return
    ``None`` or ``(action, flag)`` (flagged). ``env``: the hardware env (made with a base
    controller, e.g. ``**pol.hardware_env_kwargs(cfg)``). ``deadline`` [s]: the longest inference
    accepted (default: the agent period, ``frame_skip * control_period``). ``clock``: the
    timer (``time.perf_counter``; a test may inject one).
    """

    def __init__(self, policy: Any, env: Any, deadline: float | None = None,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self.env = env
        hw = env.unwrapped
        if hw.loop.controller is None:
            raise ConfigError("RigPolicy: the env has no base controller to fall back to (make it with base=..., "
                              "e.g. **policy.hardware_env_kwargs(config))")
        period = hw.hw.control_period * hw.config.frame_skip
        self.deadline = period if deadline is None else float(deadline)
        if not (math.isfinite(self.deadline) and self.deadline > 0):
            raise ConfigError(f"RigPolicy deadline={deadline!r} s: must be a finite number > 0")
        self.policy = policy
        self.clock = clock
        self.last_inference = math.nan  # [s], the last step's

    def reset(self) -> None:
        """Start of an episode: reset the policy's observation history (if it has one)."""
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def _predict(self, obs: np.ndarray) -> Any:
        if hasattr(self.policy, "predict"):
            out = self.policy.predict(np.asarray(obs)[None, :])
        else:
            out = self.policy(obs)
        return out

    def step(self, obs: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Infer the action for ``obs`` and step the env with it, or fall back (see the module)."""
        t0 = self.clock()
        out = self._predict(obs)
        self.last_inference = dt = self.clock() - t0
        flag: Any = None
        if isinstance(out, tuple) and len(out) == 2:
            out, flag = out
        if out is None or (flag is not None and flag is not False and flag != ""):
            why = flag if isinstance(flag, str) and flag else "the policy's runtime refused the observation"
            return self.env.step(Fallback(f"flagged: {why}"))
        a = np.asarray(out, dtype=np.float64).reshape(-1)
        if a.size != 1 or not np.all(np.isfinite(a)):
            return self.env.step(Fallback(f"non-finite: the policy returned {a.tolist()}"))
        if dt > self.deadline:
            return self.env.step(Fallback(f"late: inference took {dt * 1e3:.3g} ms, over its "
                                          f"{self.deadline * 1e3:.3g} ms period"))
        return self.env.step(a.astype(np.float32))
