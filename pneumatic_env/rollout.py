"""Closed-loop simulation of a controller on the plant, entirely inside the jitted loop.

:func:`simulate` runs one plant; :func:`simulate_batch` runs many in parallel over cores.
The controller runs at every 100 us control period on the measured signals, exactly as in
the residual env with a zero residual.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pneumatic_env import closed_loop as CL
from pneumatic_env.config import EnvConfig
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.stability import check_log

__all__ = ["ClosedLoopRun", "simulate", "simulate_batch", "force_metrics"]
#: The observation settings of a rollout's loop configuration (the observation is unused).
_OBS_CONFIG = EnvConfig()


@dataclass(frozen=True)
class ClosedLoopRun:
    """A logged closed-loop run; ``log`` columns are ``CL.LOG_COLUMNS`` (SI units)."""

    log: np.ndarray
    plant: PlantParams
    reference: Reference

    def column(self, name: str) -> np.ndarray:
        """One log column by name."""
        return self.log[:, CL.LOG_COLUMNS.index(name)]

    def metrics(self, t_start: float = 1.0) -> tuple[float, float]:
        """(peak, rms) of the measured force error [N] for t >= ``t_start`` [s]."""
        return force_metrics(self.log, t_start)


def force_metrics(log: np.ndarray, t_start: float = 1.0) -> tuple[float, float]:
    """(peak |F - F_d|, rms(F - F_d)) [N] over samples with t >= t_start, F measured."""
    sel = log[:, 0] >= t_start - 1e-9
    e = log[sel, 1] - log[sel, 2]
    return float(np.max(np.abs(e))), float(np.sqrt(np.mean(e * e)))


def _setup(plant: PlantParams, reference: Reference, controller: object, n: int,
           seed: int, noise: bool) -> tuple[np.ndarray, ...]:
    p = plant.to_array()
    r = reference.to_array()
    pn, c = controller.arrays()  # type: ignore[attr-defined]
    rng = np.random.default_rng(seed)
    nz = rng.standard_normal((n + 1, 3)) if noise else np.zeros((n + 1, 3))
    # the observation is not read here: the default EnvConfig's scales, no base-command entry
    cfg = CL.loop_config(_OBS_CONFIG, int(controller.kind), base_obs=False, n=n)  # type: ignore[attr-defined]
    return p, r, pn, c, nz, cfg


def simulate(plant: PlantParams, reference: Reference, controller: object, duration: float = 3.0,
             seed: int = 0, noise: bool = True) -> ClosedLoopRun:
    """Run ``controller`` (Design1, Design2, ZeroController) for ``duration`` [s]."""
    n = int(round(duration / plant.control_period))
    p, r, pn, c, nz, cfg = _setup(plant, reference, controller, n, seed, noise)
    s = np.zeros(CL.N_ROW)
    cs = np.zeros(CL.N_CSTATE)
    CL.reset_row(s, p, r, nz[0], cs)
    cfg[CL.G_K0] = 1
    log = np.zeros((n, CL.N_LOG))
    obs = np.zeros(16, dtype=np.float32)
    CL.step_row(s, p, r, nz, 0.0, pn, c, cs, cfg, obs, log)
    check_log(log, plant, "simulate")  # a diverged plant raises DivergenceError (plant, time)
    return ClosedLoopRun(log, plant, reference)


def simulate_batch(plants: list[PlantParams], references: list[Reference], controllers: list[object],
                   duration: float = 3.0, seeds: list[int] | None = None, noise: bool = True
                   ) -> np.ndarray:
    """Run row i = (plants[i], references[i], controllers[i], seeds[i]) in parallel.

    Returns the logs, shape (N, n, len(LOG_COLUMNS)).  All plants need the same control period.
    """
    m = len(plants)
    if not (len(references) == len(controllers) == m):
        raise ValueError("plants, references and controllers must have the same length")
    seeds = list(range(m)) if seeds is None else seeds
    dt = plants[0].control_period
    n = int(round(duration / dt))
    rows = [_setup(pl, rf, ct, n, sd, noise) for pl, rf, ct, sd in zip(plants, references, controllers, seeds, strict=True)]
    P, R, PN, C, NZ, CFG = (np.stack([row[i] for row in rows]) for i in range(6))
    LOG = np.zeros((m, n, CL.N_LOG))
    S, CS = np.zeros((m, CL.N_ROW)), np.zeros((m, CL.N_CSTATE))
    for i in range(m):
        CL.reset_row(S[i], P[i], R[i], NZ[i, 0], CS[i])
    CFG[:, CL.G_K0] = 1
    # the whole run is one "agent step" of n control periods, zero action: the one batch loop
    CL.step_batch(S, P, R, NZ, np.zeros(m), PN, C, CS, CFG, np.zeros((m, 16), dtype=np.float32), np.zeros(m), LOG, 0)
    for i in range(m):
        check_log(LOG[i], plants[i], f"simulate_batch row {i}")
    return LOG
