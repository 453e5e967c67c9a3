"""pneumatic-force: a pneumatic servo actuator force-control toolkit.

``import pneumatic_env`` registers the Gymnasium ids:

* ``PneumaticForce-v0``: the simulated plant (:class:`pneumatic_env.env.PneumaticForceEnv`).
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
        max_episode_steps=20000,
    )
