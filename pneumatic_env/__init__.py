"""pneumatic-force: a pneumatic servo actuator force-control toolkit.

``import pneumatic_env`` registers the Gymnasium ids:

* ``PneumaticForce-v0``: the simulated plant (:class:`pneumatic_env.env.PneumaticForceEnv`);
* ``PneumaticForceResidual-v0``: Design 1 at 100 us underneath an agent at 1 ms
  (:class:`pneumatic_env.residual.ResidualForceEnv`);
* ``PneumaticForceHardware-v0``: the same interface on a real rig
  (:class:`pneumatic_env.hardware.env.PneumaticForceHardwareEnv`);
* ``PneumaticPosition-v0``: piston position tracking on the same plant, the agent on the spool
  (:class:`pneumatic_env.position.PneumaticPositionEnv`);
* ``PneumaticPositionResidual-v0``: the cascade (position law + LuGre compensation -> Design 1)
  under an agent that adds a residual to its force objective.
"""

from __future__ import annotations

# numba's cache: keyed per jitted module on its sources and what it imports (before any
# jitted module below is defined); see pneumatic_env.numba_cache
from .numba_cache import install as _install_numba_cache

_install_numba_cache()

from gymnasium.envs.registration import register, registry  # noqa: E402

from .config import EnvConfig, load_config  # noqa: E402
from .exceptions import ActionError, ConfigError, PneumaticForceError  # noqa: E402
from .linearization import linearize  # noqa: E402  (python-control needed only when called)
from .params import PlantParams  # noqa: E402
from .references import Reference  # noqa: E402
from .threads import set_threads  # noqa: E402

__all__ = [
    "ActionError",
    "ConfigError",
    "EnvConfig",
    "PlantParams",
    "PneumaticForceError",
    "Reference",
    "load_config",
    "linearize",
    "set_threads",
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
        entry_point="pneumatic_env.residual:ResidualForceEnv",
        vector_entry_point="pneumatic_env.residual:ResidualForceVectorEnv",
        max_episode_steps=2000,
    )
if "PneumaticForceHardware-v0" not in registry:
    register(
        id="PneumaticForceHardware-v0",
        entry_point="pneumatic_env.hardware.env:PneumaticForceHardwareEnv",
        nondeterministic=True,
        max_episode_steps=20000,
    )
if "PneumaticPosition-v0" not in registry:
    register(
        id="PneumaticPosition-v0",
        entry_point="pneumatic_env.position:PneumaticPositionEnv",
        vector_entry_point="pneumatic_env.position_vector:PneumaticPositionVectorEnv",
        max_episode_steps=4000,
    )
if "PneumaticPositionResidual-v0" not in registry:
    register(
        id="PneumaticPositionResidual-v0",
        entry_point="pneumatic_env.position:PneumaticPositionEnv",
        vector_entry_point="pneumatic_env.position_vector:PneumaticPositionVectorEnv",
        kwargs={"base": "cascade_fc"},
        max_episode_steps=4000,
    )
