"""The residual setting: an agent acting every ``agent_period`` on top of a classical base
controller that keeps running at every 100 us control period inside the jitted loop.

The agent's action ``a`` in [-1, 1] is held over the agent period and enters, every 100 us, in
one of two residual spaces (``residual_space``):

* ``"spool"`` (the default, and what policy files without the key were trained in):
  ``u = clip(u_base + residual_scale * u_max * a, -u_max, u_max)``, ``residual_scale`` a
  fraction of u_max.  Its effect on dF/dt is ``beta h residual_scale u_max a``: it grows with
  h, about 3x at 20 mm from an end stop and 5-7x in contact (``docs/residual.md``).
* ``"v"`` (Design 1 only): ``residual_scale * a`` [N/s] is added to Design 1's virtual input
  v *before* the feedback linearization ``u = (v + alpha_n g) / (beta_n h)``, so on the
  nominal plant it changes dF/dt by ``residual_scale * a`` at every position, supply
  pressure and piston area (``pneumatic_env.closed_loop.control_command``).  The observation is
PneumaticForce-v0's with the base command ``u_base / u_max`` inserted at index 10 (the value of
the last control period of the step); ``info`` carries ``u_base``, ``u_residual`` and
``u_applied`` [m].  A zero residual reproduces the base controller exactly.

Registered as ``PneumaticForceResidual-v0`` (``max_episode_steps=2000``: 2 s at 1 ms).
"""

from __future__ import annotations

from typing import Any

from baselines.controllers import make_controller
from baselines.design1 import Design1
from baselines.design2 import Design2
from pneumatic_env import closed_loop as CL
from pneumatic_env.env import PneumaticForceEnv, make_config
from pneumatic_env.exceptions import ConfigError

from .residual_vector import ResidualForceVectorEnv  # noqa: F401  (the vector_entry_point)

__all__ = ["ResidualForceEnv", "ResidualForceVectorEnv", "make_base_controller", "residual_config"]


def make_base_controller(base: Any, nominal: Any = None) -> Design1 | Design2:
    """The residual env's base controller: ``"design1"``/``"design2"`` (paper gains), an
    instance, or a mapping of gains, on ``nominal`` (a PlantParams: the controller's model).

    The alias of :func:`baselines.controllers.make_controller` (its rules for the model); a
    base that is no Design 1 or Design 2 (``"none"``) is refused.
    """
    ctrl = make_controller(base, nominal)
    if not isinstance(ctrl, Design1 | Design2):
        raise ConfigError(f"base controller {base!r}: must be 'design1', 'design2', a mapping of gains or an instance")
    return ctrl


def residual_config(config: Any, agent_period: float, residual_scale: float,
                    residual_space: str = "spool", **overrides: Any) -> Any:
    """The EnvConfig of a residual env: ``frame_skip`` = agent_period / control period.

    Refuses an ``agent_period`` [s] that is not a positive multiple of the control period, an
    unknown ``residual_space`` and a ``residual_scale`` outside its range ([0, 2] fraction of
    u_max in the spool space, [0, 1e6] N/s in the v space).
    """
    import dataclasses

    CL.residual_space_code(residual_space, residual_scale)

    cfg = make_config(config, **overrides)
    n = agent_period / cfg.plant.control_period if agent_period > 0 else 0.0
    if not agent_period > 0 or abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ConfigError(
            f"agent_period={agent_period} s must be a positive multiple of the control period "
            f"{cfg.plant.control_period} s"
        )
    return dataclasses.replace(cfg, frame_skip=int(round(n)))


class ResidualForceEnv(PneumaticForceEnv):
    """PneumaticForce-v0 with a base controller underneath (see the module docstring).

    Arguments: ``config`` and plant/env overrides as for PneumaticForce-v0; ``base``
    ("design1", "design2" or a Design1/Design2 instance; its ``nominal`` plant is the
    controller's model, by default the config's plant, *not* the randomized draw);
    ``residual_scale`` the residual authority (spool space: fraction of u_max [-]; v space:
    [N/s]); ``residual_space`` ``"spool"`` or ``"v"`` (module docstring); ``agent_period``
    [s] (a multiple of the 100 us control period); ``nominal`` (a PlantParams, optional):
    the base controller's model instead of the config's plant (a policy run on another
    rig's preset uses that rig's nominal model).
    """

    def __init__(self, config: Any = None, render_mode: str | None = None,
                 base: str | Design1 | Design2 = "design1", residual_scale: float = 0.2,
                 agent_period: float = 1e-3, residual_space: str = "spool", nominal: Any = None,
                 constraints: Any = None, **overrides: Any) -> None:
        cfg = residual_config(config, agent_period, residual_scale, residual_space, **overrides)
        self.base_controller = make_base_controller(base, cfg.plant if nominal is None else nominal)
        self._base_kind = int(self.base_controller.kind)
        space = CL.residual_space_code(residual_space, residual_scale, self._base_kind)
        super().__init__(cfg, render_mode=render_mode, constraints=constraints)
        self.residual_scale = float(residual_scale)
        self.residual_space = residual_space
        self.agent_period = float(agent_period)
        self._pn, self._c = self.base_controller.arrays()
        self._cfg[CL.G_SCALE] = self.residual_scale
        self._cfg[CL.G_RSPACE] = space
