"""The jitted loop's arrays of a row (plant, reference, controller, noise), without an env.

A *row* is what :func:`pneumatic_env.closed_loop.step_row` advances: the state ``s``, the
plant ``p``, the reference ``r``, the sensor-noise block ``noise`` (standard normals, read from
``cfg[G_K0]`` on), the base controller's model ``pn`` and gains ``c``, its state ``cs``, the
loop configuration ``cfg`` and the observation ``obs``.  The envs, the policy rollouts of
:func:`agents.evaluate.policy_logs` and the tools build and reset rows through the two
functions here, so a row set up without an env equals the env's own bit for bit:

* :func:`reset_arrays` (a reset: plant and reference in, noise drawn, state and observation
  filled), what ``PneumaticForceEnv.reset`` does after its draws;
* :func:`refill_noise` (keep one continuous noise stream: the unread rows move to the front);
* :class:`RowBatch`, N rows stacked, advanced one agent step at a time by the one batch loop
  :func:`pneumatic_env.closed_loop.step_batch`, optionally logged.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pneumatic_env import closed_loop as CL
from pneumatic_env.config import EnvConfig, follow_indices
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference

__all__ = ["NOISE_ROWS", "noise_rows", "reset_arrays", "refill_noise", "RowBatch"]

#: The smallest noise block of a row [control periods].
NOISE_ROWS = 4096


def noise_rows(frame_skip: int) -> int:
    """Rows of a row's noise block for ``frame_skip`` control periods per agent step (>= 4 steps)."""
    return max(NOISE_ROWS, 4 * int(frame_skip))


def reset_arrays(plant: PlantParams, reference: Reference, noise_rng: np.random.Generator,
                 s: np.ndarray, p: np.ndarray, r: np.ndarray, pn: np.ndarray, follow: np.ndarray,
                 noise: np.ndarray, cs: np.ndarray, cfg: np.ndarray, obs: np.ndarray) -> None:
    """Reset one row in place on ``plant`` and ``reference``; noise drawn from ``noise_rng``.

    ``follow``: the indices of the plant fields the controller's model takes from the plant
    (``env.nominal_follows``).  Then the state is the plant at rest on the reference's start,
    the noise block is fresh, the loop reads the noise from row 1 and ``obs`` is the first
    observation.
    """
    plant.fill_array(p)
    pn[follow] = p[follow]
    r[:] = reference.to_array()
    noise[:] = noise_rng.standard_normal(noise.shape)
    CL.reset_row(s, p, r, noise[0], cs)
    cfg[CL.G_K0] = 1
    CL.fill_obs(s, p, r, cfg, 0.0, obs)


def refill_noise(noise: np.ndarray, cfg: np.ndarray, noise_rng: np.random.Generator) -> None:
    """Move the unread noise rows (from ``cfg[G_K0]`` on) to the front, draw the rest."""
    k0 = int(cfg[CL.G_K0])
    left = noise.shape[0] - k0
    noise[:left] = noise[k0:]
    noise[left:] = noise_rng.standard_normal((noise.shape[0] - left, 3))
    cfg[CL.G_K0] = 0


@dataclass
class RowBatch:
    """N rows of one loop configuration, stacked (arrays named as in the module docstring)."""

    S: np.ndarray
    P: np.ndarray
    R: np.ndarray
    PN: np.ndarray
    C: np.ndarray
    CS: np.ndarray
    CFG: np.ndarray
    NOISE: np.ndarray
    OBS: np.ndarray
    rngs: list[np.random.Generator]

    @classmethod
    def build(cls, cfg: EnvConfig, cfg_row: np.ndarray, controller: tuple[np.ndarray, np.ndarray],
              n_obs: int, plants: Sequence[PlantParams], references: Sequence[Reference],
              noise_seeds: Sequence[int], follow: Sequence[str] = ()) -> RowBatch:
        """Rows i = (plants[i], references[i], noise seed noise_seeds[i]), reset.

        ``cfg``: the env config (noise block size, ``nominal_follows``); ``follow``: more plant
        fields the controller's model takes from each row's plant (a preset's); ``cfg_row``: its loop configuration (:func:`closed_loop.loop_config`);
        ``controller``: the base controller's (pn, c) arrays; ``n_obs``: the observation size.
        """
        m = len(plants)
        if not (len(references) == len(noise_seeds) == m) or m == 0:
            raise ConfigError("rows: plants, references and noise seeds must be non-empty and of one length")
        pn0, c0 = controller
        fi = follow_indices(tuple(dict.fromkeys((*cfg.nominal_follows, *follow))))
        b = cls(S=np.zeros((m, CL.N_ROW)), P=np.zeros((m, len(pn0))), R=np.zeros((m, len(Reference().to_array()))),
                PN=np.tile(np.asarray(pn0, dtype=np.float64), (m, 1)), C=np.tile(np.asarray(c0, dtype=np.float64), (m, 1)),
                CS=np.zeros((m, CL.N_CSTATE)), CFG=np.tile(np.asarray(cfg_row, dtype=np.float64), (m, 1)),
                NOISE=np.zeros((m, noise_rows(cfg.frame_skip), 3)), OBS=np.zeros((m, n_obs), dtype=np.float32),
                rngs=[np.random.default_rng(int(sd)) for sd in noise_seeds])
        for i in range(m):
            reset_arrays(plants[i], references[i], b.rngs[i], b.S[i], b.P[i], b.R[i], b.PN[i], fi,
                         b.NOISE[i], b.CS[i], b.CFG[i], b.OBS[i])
        return b

    @property
    def frame_skip(self) -> int:
        """Control periods per agent step (the same for every row)."""
        return int(self.CFG[0, CL.G_N])

    def step(self, actions: np.ndarray, log: np.ndarray | None = None, j0: int = 0) -> np.ndarray:
        """One agent step of every row with ``actions`` (N,) in [-1, 1]; returns the SSE (N,).

        ``log`` (N, n, len(LOG_COLUMNS)): the step's control periods go to ``log[i, j0:j0 + frame_skip]``.
        """
        n = self.frame_skip
        for i in np.flatnonzero(self.CFG[:, CL.G_K0] + n > self.NOISE.shape[1]):
            refill_noise(self.NOISE[i], self.CFG[i], self.rngs[i])
        sse = np.zeros(self.S.shape[0])
        lg = np.zeros((self.S.shape[0], 0, CL.N_LOG)) if log is None else log
        CL.step_batch(self.S, self.P, self.R, self.NOISE, np.asarray(actions, dtype=np.float64), self.PN, self.C,
                      self.CS, self.CFG, self.OBS, sse, lg, j0)
        return sse
