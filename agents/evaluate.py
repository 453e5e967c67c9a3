"""Rollouts of a residual policy and of its base controller on identical rows and noise.

* :func:`policy_logs` runs a policy on many (plant, reference, noise seed) rows and returns
  the per-control-period logs (100 us, columns ``pneumatic_env.closed_loop.LOG_COLUMNS``),
  exactly comparable with :func:`pneumatic_env.rollout.simulate_batch` for the same seeds (the
  residual env's ``noise_seed`` reset option draws the same sensor noise stream).
* :func:`design1_logs` runs the base controller alone on the same rows, and
  :func:`metrics_from_logs` turns logs into (peak, rms) force errors [N].

The trainer's validation uses these; the suite table of a policy beside its base
(:func:`evaluation.policy_table.suite_table`) and the benchmark build on them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from pneumatic_env import closed_loop as CL
from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.residual import agent_period_of, residual_rows
from pneumatic_env.rollout import force_metrics, simulate_batch

__all__ = [
    "policy_logs",
    "design1_logs",
    "metrics_from_logs",
]

class _Policy(Protocol):
    env_kwargs: dict[str, Any]

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray: ...


def policy_logs(policy: _Policy, plants: Sequence[PlantParams], references: Sequence[Reference],
                seeds: Sequence[int], duration: float = 3.0, deterministic: bool = True,
                nominal: PlantParams | None = None, follow: Sequence[str] = (),
                rule: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None
                ) -> np.ndarray:
    """Run ``policy`` on many rows; return the logs (N, n, len(LOG_COLUMNS)) at 100 us.

    ``policy`` is a :class:`~agents.policy.LoadedPolicy`; row i is (plants[i], references[i],
    seeds[i]), run for ``duration`` [s].
    The residual env's rows without an env (:func:`pneumatic_env.residual.residual_rows`),
    stepped in lockstep by the one batch loop so that the policy runs once per agent period on
    the whole batch (the logs equal env.step + trace_log bit for bit).  ``seeds[i]`` is the sensor-noise seed (identical noise to
    ``pneumatic_env.rollout.simulate_batch(..., seeds=seeds)``).  ``nominal``: the base
    controller's model (default: the policy's training preset's plant); give the preset's own
    nominal plant when the rows come from another rig.  A policy with an observation history
    is reset before the run.  ``follow``: plant fields the base controller's model takes from
    each row's plant (a preset's ``env.nominal_follows``).  ``rule``: instead of the policy's
    ``predict``, a function of the rows' state, plant, reference and base-model arrays (S, P,
    R, PN) that returns the actions, e.g. a privileged teacher or a hand-written rule
    (``scripts/anticipation.py``); the policy then only gives the env.
    """
    m = len(plants)
    if not (len(references) == len(seeds) == m) or m == 0:
        raise ConfigError("policy_logs: plants, references and seeds must be non-empty and of one length")
    kw = dict(policy.env_kwargs)
    if kw.pop("task", "force") != "force":
        raise ConfigError("policy_logs: a force-task policy is needed (env_kwargs task 'force')")
    for key in ("constraints", "render_mode"):  # env-level only: the rows run the loop itself
        kw.pop(key, None)
    # the residual env's rows, built and reset as the env does, without an env
    rows = residual_rows(plants, references, seeds, nominal=nominal, follow=tuple(follow), **kw)
    if hasattr(policy, "reset"):
        policy.reset()
    period = agent_period_of(kw)
    n_steps = int(round(duration / period))
    if n_steps < 1 or abs(n_steps * period - duration) > 1e-9:
        raise ConfigError(f"duration={duration} s must be a positive multiple of the agent period {period} s")
    n = rows.frame_skip
    LOG = np.zeros((m, n_steps * n, CL.N_LOG))
    A = np.zeros(m)
    for k in range(n_steps):
        act = np.asarray(policy.predict(rows.OBS, deterministic=deterministic) if rule is None else
                         rule(rows.S, rows.P, rows.R, rows.PN), dtype=np.float32).reshape(m)
        A[:] = np.clip(act.astype(np.float64), -1.0, 1.0)
        if not np.all(np.isfinite(A)):
            raise ConfigError("policy_logs: the policy returned a non-finite action")
        rows.step(A, LOG, k * n)
    return LOG


def design1_logs(plants: Sequence[PlantParams], references: Sequence[Reference], seeds: Sequence[int],
                 duration: float = 3.0, base: Any = "design1", nominal: PlantParams | None = None) -> np.ndarray:
    """Run the base controller alone on the same rows (``pneumatic_env.rollout.simulate_batch``)."""
    ctrl = make_controller(base, nominal)
    return simulate_batch(list(plants), list(references), [ctrl] * len(plants), duration, list(seeds))


def metrics_from_logs(logs: np.ndarray, t_start: float = 1.0) -> np.ndarray:
    """(N, 2) array of (peak, rms) measured force error [N] over ``t >= t_start`` [s]."""
    return np.array([force_metrics(log, t_start) for log in logs])
