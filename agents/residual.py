"""The residual setting: an agent acting every ``agent_period`` on top of a classical base
controller that keeps running at every 100 us control period inside the jitted loop.

Applied command (every 100 us): ``u = clip(u_base + residual_scale * u_max * a, -u_max, u_max)``
with ``a`` in [-1, 1] the agent's action, held over the agent period.  The observation is
PneumaticForce-v0's with the base command ``u_base / u_max`` inserted at index 10 (the value of
the last control period of the step); ``info`` carries ``u_base``, ``u_residual`` and
``u_applied`` [m].  A zero residual reproduces the base controller exactly.

Registered as ``PneumaticForceResidual-v0`` (``max_episode_steps=2000``: 2 s at 1 ms).
"""

from __future__ import annotations

from typing import Any

from baselines.design1 import Design1
from baselines.design2 import Design2
from pneumatic_env import closed_loop as CL
from pneumatic_env.env import PneumaticForceEnv, make_config
from pneumatic_env.exceptions import ConfigError

from .residual_vector import ResidualForceVectorEnv  # noqa: F401  (the vector_entry_point)

__all__ = ["ResidualForceEnv", "ResidualForceVectorEnv", "make_base_controller", "residual_config"]


def make_base_controller(base: str | Design1 | Design2, nominal: Any = None) -> Design1 | Design2:
    """``"design1"``/``"design2"`` (paper gains, ``nominal`` plant model) or an instance."""
    if isinstance(base, Design1 | Design2):
        return base
    kw = {} if nominal is None else {"nominal": nominal}
    if base == "design1":
        return Design1(**kw)
    if base == "design2":
        return Design2(**kw)
    raise ConfigError(f"base controller {base!r}: must be 'design1', 'design2' or an instance")


def residual_config(config: Any, agent_period: float, residual_scale: float, **overrides: Any) -> Any:
    """The EnvConfig of a residual env: ``frame_skip`` = agent_period / control period.

    Refuses an ``agent_period`` [s] that is not a positive multiple of the control period and a
    ``residual_scale`` outside [0, 2] (fraction of u_max).
    """
    import dataclasses

    cfg = make_config(config, **overrides)
    n = agent_period / cfg.plant.control_period if agent_period > 0 else 0.0
    if not agent_period > 0 or abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ConfigError(
            f"agent_period={agent_period} s must be a positive multiple of the control period "
            f"{cfg.plant.control_period} s"
        )
    if not 0.0 <= residual_scale <= 2.0:
        raise ConfigError(f"residual_scale={residual_scale}: must be in [0, 2] (fraction of u_max)")
    return dataclasses.replace(cfg, frame_skip=int(round(n)))


class ResidualForceEnv(PneumaticForceEnv):
    """PneumaticForce-v0 with a base controller underneath (see the module docstring).

    Arguments: ``config`` and plant/env overrides as for PneumaticForce-v0; ``base``
    ("design1", "design2" or a Design1/Design2 instance; its ``nominal`` plant is the
    controller's model, by default the config's plant, *not* the randomized draw);
    ``residual_scale`` [-] the residual authority as a fraction of u_max; ``agent_period``
    [s] (a multiple of the 100 us control period).
    """

    def __init__(self, config: Any = None, render_mode: str | None = None,
                 base: str | Design1 | Design2 = "design1", residual_scale: float = 0.2,
                 agent_period: float = 1e-3, constraints: Any = None, **overrides: Any) -> None:
        cfg = residual_config(config, agent_period, residual_scale, **overrides)
        self.base_controller = make_base_controller(base, cfg.plant)
        self._base_kind = int(self.base_controller.kind)
        super().__init__(cfg, render_mode=render_mode, constraints=constraints)
        self.residual_scale = float(residual_scale)
        self.agent_period = float(agent_period)
        self._pn, self._c = self.base_controller.arrays()
        self._cfg[CL.G_SCALE] = self.residual_scale
