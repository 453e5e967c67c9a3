"""The residual setting: an agent acting every ``agent_period`` on top of a classical base
controller that keeps running at every 100 us control period inside the jitted loop.

The agent's action ``a`` in [-1, 1] is held over the agent period and enters, every 100 us, in
one of three residual spaces (``residual_space``):

* ``"spool"`` (the default, and what policy files without the key were trained in):
  ``u = clip(u_base + residual_scale * u_max * a, -u_max, u_max)``, ``residual_scale`` a
  fraction of u_max.  Its effect on dF/dt is ``beta h residual_scale u_max a``: it grows with
  h, about 3x at 20 mm from an end stop and 5-7x in contact (``docs/residual.md``).
* ``"v"`` (Design 1 only): ``residual_scale * a`` [N/s] is added to Design 1's virtual input
  v *before* the feedback linearization ``u = (v + alpha_n g) / (beta_n h)``, so on the
  nominal plant it changes dF/dt by ``residual_scale * a`` at every position, supply
  pressure and piston area (``pneumatic_env.closed_loop.control_command``).
* ``"gain"`` (Design 1 only): Design 1's linearizing command is multiplied by
  ``kg = residual_scale ** a`` (``residual_scale`` > 1 the largest factor), which is Design 1
  with its model's beta_n replaced by beta_n / kg: a learned correction of the model, exact
  on a plant whose beta is beta_n / kg (``agents.distill`` trains it from that teacher).

The observation is
PneumaticForce-v0's with the base slot (:data:`pneumatic_env.signals.OBS_BASE`) after the ten
signals: the base command ``u_base / u_max`` (the value of the last control period of the
step; with ``env.base_obs = "model_rate"`` Design 1's model force rate of the applied command
instead); the optional entries follow the preview (:func:`pneumatic_env.signals.observation_layout`).
``info`` carries ``u_base``, ``u_residual`` and ``u_applied`` [m].  A zero residual reproduces the base controller exactly.

Registered as ``PneumaticForceResidual-v0`` (``max_episode_steps=2000``: 2 s at 1 ms).

:class:`ResidualForceEnv` is the single env, :class:`ResidualForceVectorEnv` its native
batched twin (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``: every
sub-env runs the base controller at every 100 us control period inside the same jitted
kernel).  Sub-env ``i`` of ``reset(seed=s)`` equals ``ResidualForceEnv`` reset with
``seed=s + i``, bit for bit (the seeding section of :mod:`pneumatic_env.vector`).  Both are
set up by one function, :func:`residual_setup` (the EnvConfig with ``frame_skip`` = the agent
period, the base controller from :func:`pneumatic_env.controllers.factory.make_controller`, the residual
space code), and hand the residual to the loop through the same two hooks of their base
classes (``_residual_settings``, ``_controller_arrays``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from pneumatic_env import closed_loop as CL
from pneumatic_env.config import MAX_AGENT_PERIOD_S
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.controllers.nominal import nominal_model, split_spec
from pneumatic_env.env import PneumaticForceEnv, make_config
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.rows import RowBatch
from pneumatic_env.signals import observation_layout
from pneumatic_env.vector import PneumaticForceVectorEnv

__all__ = ["AGENT_PERIOD", "ResidualForceEnv", "ResidualForceVectorEnv", "agent_period_of", "make_base_controller",
           "residual_config", "residual_setup", "residual_rows"]

#: The residual env's default agent period [s] (10 control periods of 100 us).
AGENT_PERIOD = 1e-3


def agent_period_of(env_kwargs: Any) -> float:
    """The agent period [s] of a residual env's keyword arguments (a policy's ``env_kwargs``)."""
    return float(env_kwargs.get("agent_period", AGENT_PERIOD))


def make_base_controller(base: Any, nominal: Any = None) -> Design1 | Design2:
    """The residual env's base controller: ``"design1"``/``"design2"`` (paper gains), an
    instance, or a mapping of gains, on ``nominal`` (a NominalModel or a PlantParams: the
    controller's model).

    :func:`pneumatic_env.controllers.factory.make_controller` (its rules for the model); a
    mapping holds gains only, and a base that is no Design 1 or Design 2 (``"none"``) is refused.
    """
    if isinstance(base, dict):
        split_spec(base, strict=True)  # gains only: the model is not the mapping's to give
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
    CL.residual_space_code(residual_space, residual_scale)
    cfg = make_config(config, **overrides)
    if isinstance(agent_period, bool) or not isinstance(agent_period, int | float) or not math.isfinite(agent_period):
        raise ConfigError(f"agent_period={agent_period!r}: must be a finite number of seconds")
    n = agent_period / cfg.plant.control_period if agent_period > 0 else 0.0
    if agent_period > MAX_AGENT_PERIOD_S * (1 + 1e-9):
        raise ConfigError(f"agent_period={agent_period:g} s: at most {MAX_AGENT_PERIOD_S:g} s (an agent acting less "
                          "often cannot steer a force loop whose time constants are milliseconds, and every step "
                          "allocates buffers per control period)")
    if not agent_period > 0 or abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ConfigError(
            f"agent_period={agent_period} s must be a positive multiple of the control period "
            f"{cfg.plant.control_period} s"
        )
    return dataclasses.replace(cfg, frame_skip=int(round(n)))


def residual_setup(env: Any, config: Any, base: Any, residual_scale: float, agent_period: float,
                   residual_space: str, nominal: Any, overrides: dict[str, Any]) -> Any:
    """Set the residual attributes of ``env`` (single or vector); return its EnvConfig.

    ``env.base_controller`` (on ``nominal``, by default the config's nominal model: its plant,
    *not* a randomized draw, with Table 2's alpha_n, beta_n and its ``nominal:`` block;
    a Design1/Design2 instance keeps its own model), ``_base_kind``, ``residual_scale``,
    ``residual_space``, ``agent_period`` and the space code; called before the base class's
    ``__init__``, which reads them through the hooks.
    """
    cfg = residual_config(config, agent_period, residual_scale, residual_space, **overrides)
    if nominal is None and not isinstance(base, Design1 | Design2):
        nominal = nominal_model(cfg)
    env.base_controller = make_base_controller(base, nominal)
    env._base_kind = int(env.base_controller.kind)
    if (cfg.base_obs == "model_rate" or cfg.beta_estimate or cfg.rate_limits) and env._base_kind != 1:
        raise ConfigError("env.base_obs='model_rate', env.beta_estimate and env.rate_limits need the Design 1 "
                          "base controller "
                          "(Design 2 has no model force rate)")
    env._space = CL.residual_space_code(residual_space, residual_scale, env._base_kind)
    env.residual_scale = float(residual_scale)
    env.residual_space = residual_space
    env.agent_period = float(agent_period)
    return cfg


def residual_rows(plants: Sequence[PlantParams], references: Sequence[Reference], noise_seeds: Sequence[int], *,
                  config: Any = None, base: Any = "design1", residual_scale: float = 0.2,
                  agent_period: float = AGENT_PERIOD, residual_space: str = "spool", nominal: Any = None,
                  follow: Sequence[str] = (), **overrides: Any) -> RowBatch:
    """The residual env's rows for (plants[i], references[i], noise_seeds[i]), without an env.

    The arguments are :class:`ResidualForceEnv`'s (a policy's ``env_kwargs``); the rows equal
    that env reset with ``options={"plant": ..., "reference": ..., "noise_seed": ...}``
    bit for bit (one setup, :func:`residual_setup`; one reset, :func:`pneumatic_env.rows.reset_arrays`).
    ``follow``: more plant fields the base controller's model takes from each row's plant.
    """
    holder = SimpleNamespace()
    cfg = residual_setup(holder, config, base, residual_scale, agent_period, residual_space, nominal, overrides)
    cfg_row = CL.loop_config(cfg, holder._base_kind, residual_scale=holder.residual_scale,
                             residual_space=holder._space)
    return RowBatch.build(cfg, cfg_row, holder.base_controller.arrays(), observation_layout(cfg, True).size, plants,
                          references, noise_seeds, follow)


class _ResidualHooks:
    """The two hooks by which a residual env hands its controller and residual to the loop."""

    base_controller: Design1 | Design2
    residual_scale: float
    _space: int

    def _residual_settings(self) -> dict[str, Any]:
        return {"residual_scale": self.residual_scale, "residual_space": self._space}

    def _controller_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return self.base_controller.arrays()


class ResidualForceEnv(_ResidualHooks, PneumaticForceEnv):
    """PneumaticForce-v0 with a base controller underneath (see the module docstring).

    Arguments: ``config`` and plant/env overrides as for PneumaticForce-v0; ``base``
    ("design1", "design2", a Design1/Design2 instance or a mapping of gains; its ``nominal``
    plant is the controller's model, by default the config's nominal model: its plant, *not*
    the randomized draw, with its ``nominal:`` block); ``residual_scale`` the residual authority (spool space: fraction of u_max [-]; v
    space: [N/s]); ``residual_space`` ``"spool"`` or ``"v"`` (module docstring);
    ``agent_period`` [s] (a multiple of the 100 us control period); ``nominal`` (a
    NominalModel or a PlantParams, optional): the base controller's model instead of the
    config's (a policy run on another rig's preset uses that rig's nominal model).
    """

    def __init__(self, config: Any = None, render_mode: str | None = None,
                 base: str | Design1 | Design2 = "design1", residual_scale: float = 0.2,
                 agent_period: float = AGENT_PERIOD, residual_space: str = "spool", nominal: Any = None,
                 constraints: Any = None, **overrides: Any) -> None:
        cfg = residual_setup(self, config, base, residual_scale, agent_period, residual_space, nominal, overrides)
        super().__init__(cfg, render_mode=render_mode, constraints=constraints)


class ResidualForceVectorEnv(_ResidualHooks, PneumaticForceVectorEnv):
    """N residual-setting plants in one jitted kernel (see the module docstring).

    Arguments: ``num_envs``; ``config``, ``base``, ``residual_scale``, ``residual_space``,
    ``nominal``, ``agent_period`` and plant/env overrides as for :class:`ResidualForceEnv`;
    ``max_episode_steps`` (agent steps, 2000 as registered); ``autoreset_mode``,
    ``step_info``, ``parallel``, ``render_mode``, ``constraints`` as for
    :class:`~pneumatic_env.vector.PneumaticForceVectorEnv`.
    """

    def __init__(self, num_envs: int = 1, config: Any = None, *, base: Any = "design1",
                 residual_scale: float = 0.2, agent_period: float = AGENT_PERIOD,
                 residual_space: str = "spool", nominal: Any = None,
                 max_episode_steps: int | None = 2000,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 step_info: bool = True, parallel: bool | None = None,
                 render_mode: str | None = None, constraints: Any = None, **overrides: Any) -> None:
        cfg = residual_setup(self, config, base, residual_scale, agent_period, residual_space, nominal, overrides)
        super().__init__(num_envs, cfg, max_episode_steps=max_episode_steps,
                         autoreset_mode=autoreset_mode, step_info=step_info, parallel=parallel,
                         render_mode=render_mode, constraints=constraints)
