"""A stable-baselines3 ``VecEnv`` over a Gymnasium vector env (the native one, say).

stable-baselines3 (2.x) does not take a :class:`gymnasium.vector.VectorEnv`: its
:class:`~stable_baselines3.common.vec_env.VecEnv` API resets a finished sub-env inside the
step that finished it and hands the last observation over in
``infos[i]["terminal_observation"]``, with ``infos[i]["TimeLimit.truncated"]``.  That is
Gymnasium's *same-step* autoreset, so :class:`SB3VecEnvAdapter` needs a vector env built with
``autoreset_mode="same_step"`` (``info["final_obs"]``); :func:`make_sb3_vec_env` builds one
from a registered id::

    venv = make_sb3_vec_env("PneumaticForce-v0", num_envs=64, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=256)

``infos`` are empty dicts except for the finished sub-envs (building N dicts of every info
key each step would cost more than the plants); ``info_keys`` copies chosen per-step info
entries (e.g. ``("force_error",)``) into every sub-env's dict when you need them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from pneumatic_env.exceptions import ConfigError

__all__ = ["SB3VecEnvAdapter", "make_sb3_vec_env"]


class SB3VecEnvAdapter(VecEnv):
    """stable-baselines3 face of a same-step-autoreset Gymnasium vector env.

    ``venv``: a :class:`gymnasium.vector.VectorEnv` whose ``metadata["autoreset_mode"]`` is
    ``AutoresetMode.SAME_STEP`` (for :class:`pneumatic_env.vector.PneumaticForceVectorEnv`:
    ``autoreset_mode="same_step"``).  ``info_keys``: per-step info entries copied into each
    sub-env's info dict.  ``get_attr``/``set_attr``/``env_method`` act on the one vector env
    and return its answer once per requested index.  Rewards are float32, as in DummyVecEnv.
    """

    def __init__(self, venv: gym.vector.VectorEnv, info_keys: Sequence[str] = ()) -> None:
        if not isinstance(venv, gym.vector.VectorEnv):
            raise ConfigError(f"SB3VecEnvAdapter needs a gymnasium.vector.VectorEnv, got {type(venv).__name__}")
        mode = venv.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ConfigError(
                f"SB3VecEnvAdapter: the vector env's autoreset_mode is {mode!r}; stable-baselines3 "
                "needs same-step autoreset: build it with autoreset_mode='same_step'"
            )
        self.venv = venv
        self.info_keys = tuple(info_keys)
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    # ---- VecEnv API ------------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        """Reset every sub-env with the seeds/options set by ``seed()``/``set_options()``."""
        seeds = self._seeds
        seed: list[int | None] | None = None if all(s is None for s in seeds) else list(seeds)
        opts = self._options
        options: dict[str, Any] | None = None
        if any(opts):
            if any(o != opts[0] for o in opts):
                raise ConfigError(
                    "SB3VecEnvAdapter.reset: per-env options differ; pass one dict (the native "
                    "vector env takes per-env values as sequences inside it)"
                )
            options = dict(opts[0])
        obs, info = self.venv.reset(seed=seed, options=options)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions for :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step the vector env; finished sub-envs are already reset (terminal obs in infos)."""
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        self._actions = None
        dones = np.logical_or(term, trunc)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for key in self.info_keys:
            vals = info[key]
            for i in range(self.num_envs):
                infos[i][key] = vals[i]
        if dones.any():
            final_obs = info["final_obs"]
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = final_obs[i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
        return obs, np.asarray(rew, dtype=np.float32), dones, infos

    def close(self) -> None:
        """Close the vector env."""
        self.venv.close()

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Return the vector env's attribute, once per index."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the vector env (it is shared by all sub-envs)."""
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        """Call a method of the vector env once; its result is returned once per index."""
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """Return False per index: sub-envs of a native vector env are not gymnasium wrappers."""
        return [False for _ in self._indices(indices)]


def make_sb3_vec_env(env_id: str | Callable[..., gym.vector.VectorEnv] = "PneumaticForce-v0",
                     num_envs: int = 8, seed: int | None = None, monitor: bool = True,
                     info_keys: Sequence[str] = (), **kwargs: Any) -> VecEnv:
    """Build a stable-baselines3 VecEnv of ``num_envs`` plants stepped by the native kernel.

    ``env_id``: a registered id with a ``vector_entry_point`` (built with
    ``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``) or a vector env
    class/factory taking ``num_envs`` and keyword arguments; ``kwargs`` go to it (config,
    plant overrides, ``max_episode_steps``...).  ``seed`` seeds sub-env ``i`` with
    ``seed + i`` at the first reset.  ``monitor`` wraps the result in ``VecMonitor`` (episode
    return/length in the infos, for SB3's logger).
    """
    kwargs = {**kwargs, "autoreset_mode": AutoresetMode.SAME_STEP}
    if isinstance(env_id, str):
        venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    else:
        venv = env_id(num_envs=num_envs, **kwargs)
    out: VecEnv = SB3VecEnvAdapter(venv, info_keys=info_keys)
    if seed is not None:
        out.seed(seed)
    if monitor:
        out = VecMonitor(out)
    return out
