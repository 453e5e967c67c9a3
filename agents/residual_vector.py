"""PneumaticForceResidual-v0 as a native vector env: Design 1 at 100 us under N agents at 1 ms.

:class:`ResidualForceVectorEnv` is :class:`pneumatic_env.vector.PneumaticForceVectorEnv` with
the residual setting of :class:`agents.residual.ResidualForceEnv`: every sub-env runs the
base controller (Design 1 or Design 2, paper gains, on the config's *nominal* plant) at every
100 us control period inside the same jitted kernel, under an agent action held for
``agent_period`` (1 ms: 10 control periods).  Applied command every 100 us:
``u = clip(u_base + residual_scale * u_max * a, -u_max, u_max)`` in the spool space, or
``residual_scale * a`` [N/s] added to Design 1's virtual input v in the v space (see
:mod:`agents.residual`); the observation carries
``u_base / u_max`` at index 10; ``info`` has ``u_base``, ``u_residual``, ``u_applied`` [m].
Sub-env ``i`` of ``reset(seed=s)`` equals ``ResidualForceEnv`` (``gymnasium.make(
"PneumaticForceResidual-v0")``) reset with ``seed=s + i``, bit for bit (see the seeding
section of :mod:`pneumatic_env.vector`).  Truncation at ``max_episode_steps`` agent steps
(2000 as registered: 2 s at 1 ms).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from pneumatic_env.vector import PneumaticForceVectorEnv

__all__ = ["ResidualForceVectorEnv"]


class ResidualForceVectorEnv(PneumaticForceVectorEnv):
    """N residual-setting plants (see the module docstring).

    Arguments: ``num_envs``; ``config`` and plant/env overrides as for PneumaticForce-v0;
    ``base`` ("design1", "design2" or a Design1/Design2 instance); ``residual_scale`` [-]
    (residual authority: fraction of u_max in [0, 2], or N/s in the v space);
    ``residual_space`` ("spool" or "v"); ``nominal`` (optional PlantParams: the base
    controller's model instead of the config's plant); ``agent_period`` [s] (a positive
    multiple of the 100 us control period); ``max_episode_steps`` (agent steps, 2000 as
    registered); ``autoreset_mode``, ``step_info``, ``parallel``, ``render_mode`` as for
    :class:`~pneumatic_env.vector.PneumaticForceVectorEnv`.
    """

    def __init__(self, num_envs: int = 1, config: Any = None, *, base: Any = "design1",
                 residual_scale: float = 0.2, agent_period: float = 1e-3,
                 residual_space: str = "spool", nominal: Any = None,
                 max_episode_steps: int | None = 2000,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 step_info: bool = True, parallel: bool | None = None,
                 render_mode: str | None = None, constraints: Any = None, **overrides: Any) -> None:
        # imported here so that agents.residual may import this module at its top
        from agents.residual import make_base_controller, residual_config
        from pneumatic_env import closed_loop as CL

        cfg = residual_config(config, agent_period, residual_scale, residual_space, **overrides)
        self.base_controller = make_base_controller(base, cfg.plant if nominal is None else nominal)
        self._base_kind = int(self.base_controller.kind)
        space = CL.residual_space_code(residual_space, residual_scale, self._base_kind)
        self.residual_space = residual_space
        self.residual_scale = float(residual_scale)
        self.agent_period = float(agent_period)
        super().__init__(num_envs, cfg, max_episode_steps=max_episode_steps,
                         autoreset_mode=autoreset_mode, step_info=step_info, parallel=parallel,
                         render_mode=render_mode, constraints=constraints)
        self._cfg[:, CL.G_RSPACE] = space

    def _controller_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return self.base_controller.arrays()

    def _residual_scale(self) -> float:
        return self.residual_scale
