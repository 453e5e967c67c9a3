"""PneumaticPosition-v0 as a native batched vector env: one jitted kernel steps all N plants.

``gymnasium.make_vec("PneumaticPosition-v0", num_envs=N, vectorization_mode="vector_entry_point")``
(or ``"PneumaticPositionResidual-v0"``) builds :class:`PneumaticPositionVectorEnv`.  Sub-env
``i`` *is* a :class:`~pneumatic_env.position.PneumaticPositionEnv` whose state arrays are rows
of the batch: its own ``reset`` draws the plant, the reference and the sensor noise (so the
random streams are the single env's by construction), and one call of the position stack's
one batch loop (:func:`pneumatic_env.position_loop.step_rows`, ``prange`` from
:data:`~pneumatic_env.vector.PARALLEL_MIN_ENVS` sub-envs on) advances every plant.  Sub-env
``i`` of ``reset(seed=s)`` equals ``gymnasium.make("PneumaticPosition-v0").reset(seed=s + i)``
followed by the same actions, bit for bit, through autoresets (tested).

Autoreset: Gymnasium's default ``NEXT_STEP`` (the step after a truncation ignores that
sub-env's action, resets it and returns its first observation with reward 0).  A sub-env
whose state turns non-finite terminates (``terminated[i]``, ``info["diverged"]``, its last
finite observation and the single env's divergence reward); the others carry on.  Reset
options are those of the single env, applied to every sub-env; a refused reset leaves every
sub-env as it was.  Info: the single env's
:data:`~pneumatic_env.position.POSITION_INFO_KEYS` as arrays of length N with ``"_key"``
masks (``step_info=False``: ``{}``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import closed_loop as CL
from . import kernel as K
from . import position_loop as PL
from .exceptions import ActionError, ConfigError
from .position import POSITION_INFO_KEYS, PneumaticPositionEnv, position_divergence_reward
from .stability import rows_finite
from .vector import PARALLEL_MIN_ENVS

__all__ = ["PneumaticPositionVectorEnv"]


class PneumaticPositionVectorEnv(VectorEnv):
    """N PneumaticPosition-v0 plants stepped by one jitted kernel (see the module docstring).

    Arguments: ``num_envs``; ``max_episode_steps`` (the single env's TimeLimit, 4000 as
    registered; ``None`` never truncates); ``step_info``; ``parallel`` (``None``: parallel from
    PARALLEL_MIN_ENVS sub-envs); everything else as for PneumaticPositionEnv (``config``,
    ``base``, ``residual_force``, ``residual_spool``, overrides).  ``envs``: the sub-envs.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, config: Any = None, *, max_episode_steps: int | None = 4000,
                 step_info: bool = True, parallel: bool | None = None, render_mode: str | None = None,
                 autoreset_mode: Any = AutoresetMode.NEXT_STEP, **kwargs: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ConfigError(f"num_envs={num_envs!r}: must be an integer >= 1")
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool)
                                              or not isinstance(max_episode_steps, int | np.integer)
                                              or max_episode_steps < 1):
            raise ConfigError(f"max_episode_steps={max_episode_steps!r}: must be an integer >= 1 or None")
        if render_mode is not None:
            raise ConfigError(f"render_mode={render_mode!r}: the position vector env does not render")
        if autoreset_mode not in (AutoresetMode.NEXT_STEP, "next_step"):
            raise ConfigError(f"autoreset_mode={autoreset_mode!r}: only 'next_step' is implemented here")
        n = int(num_envs)
        self.envs = [PneumaticPositionEnv(config, **kwargs) for _ in range(n)]
        e0 = self.envs[0]
        self.config = e0.config
        self.num_envs = n
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.autoreset_mode = AutoresetMode.NEXT_STEP
        self.render_mode = None
        self.step_info = bool(step_info)
        self._kernel = PL.step_rows if ((n >= PARALLEL_MIN_ENVS) if parallel is None else parallel) else PL.step_rows_serial
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.single_observation_space = e0.observation_space
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        # the batch arrays; each sub-env's arrays become views of its rows
        names = ("_s", "_p", "_r", "_noise", "_pn", "_c", "_cs", "_pc", "_pcs", "_cfg", "_obs")
        self._b = {k: np.ascontiguousarray(np.stack([getattr(e, k) for e in self.envs])) for k in names}
        for i, e in enumerate(self.envs):
            for k in names:
                setattr(e, k, self._b[k][i])
        self._prev = np.zeros(n)
        self._last_obs = self._b["_obs"].copy()
        self._div_rew = position_divergence_reward(self.config)
        self._steps = np.zeros(n, dtype=np.int64)
        self._done = np.zeros(n, dtype=np.bool_)
        self._has_reset = False
        self._inv_n = e0._inv_n
        self._rw = e0._rw
        self._pen = float(self.config.action_rate_penalty)
        self._nolog = np.zeros((n, 0, PL.N_LOG))
        self._w = np.zeros(CL.N_W)  # the reward weights of the one batch loop (position_loop.step_rows)
        self._w[[CL.W_INVN, CL.W_RW, CL.W_PEN]] = self._inv_n, self._rw, self._pen

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env: seed s gives sub-env i seed s + i (a list: one each)."""
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ConfigError(f"reset seed list: one seed per sub-env (num_envs={n}), got {len(seeds)}")
        snaps = [e._snapshot() for e in self.envs]
        try:  # all or nothing: a refused reset of one sub-env leaves every sub-env as it was
            for i, e in enumerate(self.envs):
                e.reset(seed=seeds[i], options=options)
        except BaseException:
            for e, snap in zip(self.envs, snaps, strict=True):
                e._restore(snap)
            raise
        self._last_obs[:] = self._b["_obs"]
        self._prev[:] = 0.0
        self._steps[:] = 0
        self._done[:] = False
        self._has_reset = True
        return self._b["_obs"].copy(), self._info(np.zeros(n, dtype=np.bool_))

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Hold ``actions[i]`` (shape (N, 1) or (N,), in [-1, 1]) on sub-env ``i`` for one agent step."""
        if not self._has_reset:
            raise ResetNeeded("PneumaticPositionVectorEnv: call reset() before step()")
        n = self.num_envs
        try:
            arr = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ActionError(f"actions {actions!r}: not a numeric array ({exc})") from exc
        if arr.shape == (n, 1):
            arr = arr[:, 0]
        elif arr.shape != (n,):
            raise ActionError(f"actions shape {arr.shape}: expected ({n}, 1)")
        active = ~self._done
        bad = np.flatnonzero(active & ~np.isfinite(arr))
        if bad.size:
            raise ActionError(f"actions of sub-env(s) {bad.tolist()} are not finite; the state was not advanced")
        clipped = active & (np.abs(arr) > 1.0)
        a = np.clip(np.where(active, arr, 0.0), -1.0, 1.0)
        rew = np.zeros(n)
        for i in np.flatnonzero(self._done):  # next-step autoreset
            self.envs[i].reset()
            self._prev[i] = 0.0
            self._steps[i] = 0
        b = self._b
        rows = self.envs[0]._noise_rows
        for i in np.flatnonzero(active & (b["_cfg"][:, PL.Q_K0] + b["_cfg"][:, PL.Q_N] > rows)):
            self.envs[i]._refill_noise()
        self._kernel(b["_s"], b["_p"], b["_r"], b["_noise"], a, b["_pn"], b["_c"], b["_cs"], b["_pc"], b["_pcs"],
                     b["_cfg"], b["_obs"], CL.NO_F, self._nolog, active, self._w, self._prev, rew)
        self._steps[active] += 1
        finite = np.ones(n, dtype=np.bool_)
        rows_finite(b["_s"], finite)
        diverged = active & ~(finite & np.isfinite(rew))
        for i in np.flatnonzero(diverged):  # the last finite observation, the worst reward
            b["_obs"][i] = self._last_obs[i]
            rew[i] = self._div_rew
        self._last_obs[active] = b["_obs"][active]
        trunc = active & ~diverged & (self.max_episode_steps is not None) & (
            self._steps >= (self.max_episode_steps or 0))
        self._done = trunc | diverged
        info = self._info(clipped)
        if diverged.any():
            info["diverged"] = diverged
            info["_diverged"] = diverged.copy()
        return b["_obs"].copy(), rew, diverged, trunc, info

    def _info(self, clipped: np.ndarray) -> dict[str, Any]:
        if not self.step_info:
            return {}
        s, p = self._b["_s"], self._b["_p"]
        mask = np.ones(self.num_envs, dtype=np.bool_)
        mask.flags.writeable = False
        slots = {"time": K.S_T, "x": K.S_X, "x_ref": PL.Y_XD, "v_ref": PL.Y_VD, "a_ref": PL.Y_AD,
                 "x_measured": K.S_XM, "v": K.S_V, "v_filtered": K.S_VF, "force_measured": PL.Y_FM,
                 "force_ref": PL.Y_FD, "force_ref_rate": PL.Y_DFD, "force_residual": PL.Y_FRES,
                 "friction": K.S_FFR, "friction_est": PL.Y_FHAT, "p_left": K.S_PL, "p_right": K.S_PR,
                 "u_base": PL.Y_UBASE, "u_residual": PL.Y_URES, "u_applied": PL.Y_UAPP}
        info: dict[str, Any] = {k: s[:, j].copy() for k, j in slots.items()}
        info["position_error"] = s[:, K.S_X] - s[:, PL.Y_XD]
        info["force_true"] = p[:, K.P_SL] * s[:, K.S_PL] - p[:, K.P_SR] * s[:, K.S_PR]
        info["spool"] = np.where(p[:, K.P_VORD] > 0, s[:, K.S_SP], s[:, K.S_UCMD])
        info["action_clipped"] = clipped.copy()
        out = {k: info[k] for k in POSITION_INFO_KEYS}
        out.update({"_" + k: mask for k in POSITION_INFO_KEYS})
        return out

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release for the simulation."""
