"""pneumatic-force: a pneumatic servo actuator force-control toolkit.

``import pneumatic_env`` registers the Gymnasium ids:

* ``PneumaticForce-v0``: the simulated plant (:class:`pneumatic_env.env.PneumaticForceEnv`);
* ``PneumaticForceResidual-v0``: Design 1 at 100 us underneath an agent at 1 ms
  (:class:`agents.residual.ResidualForceEnv`);
* ``PneumaticForceHardware-v0``: the same interface on a real rig
  (:class:`pneumatic_env.hardware.env.PneumaticForceHardwareEnv`).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from .config import EnvConfig, load_config
from .exceptions import ActionError, ConfigError, PneumaticForceError
from .params import PlantParams
from .references import Reference

__all__ = [
    "ActionError",
    "ConfigError",
    "EnvConfig",
    "PlantParams",
    "PneumaticForceError",
    "Reference",
    "load_config",
]
__version__ = "0.1.0"

if "PneumaticForce-v0" not in registry:
    register(
        id="PneumaticForce-v0",
        entry_point="pneumatic_env.env:PneumaticForceEnv",
        vector_entry_point="pneumatic_env.vector:PneumaticForceVectorEnv",
        max_episode_steps=20000,
    )
if "PneumaticForceResidual-v0" not in registry:
    register(
        id="PneumaticForceResidual-v0",
        entry_point="agents.residual:ResidualForceEnv",
        vector_entry_point="agents.residual:ResidualForceVectorEnv",
        max_episode_steps=2000,
    )
if "PneumaticForceHardware-v0" not in registry:
    register(
        id="PneumaticForceHardware-v0",
        entry_point="pneumatic_env.hardware.env:PneumaticForceHardwareEnv",
        nondeterministic=True,
        max_episode_steps=20000,
    )
