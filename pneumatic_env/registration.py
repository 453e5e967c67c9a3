"""The Gymnasium ids of this project and their registration.

:func:`register_envs` registers every id of :data:`ENVS` (an id already registered is left
alone).  ``import pneumatic_env`` arranges for it to run as soon as gymnasium is imported
(at once if it already is), so that ``import pneumatic_env.kernel`` alone never loads
gymnasium while ``import pneumatic_env; gymnasium.make("PneumaticForce-v0")`` works.
"""

from __future__ import annotations

from typing import Any

#: id -> keyword arguments of ``gymnasium.register`` (entry points named by string: nothing
#: is imported before ``gymnasium.make``)
ENVS: dict[str, dict[str, Any]] = {
    # the simulated plant, the agent on the spool
    "PneumaticForce-v0": {
        "entry_point": "pneumatic_env.env:PneumaticForceEnv",
        "vector_entry_point": "pneumatic_env.vector:PneumaticForceVectorEnv",
        "max_episode_steps": 20000},
    # Design 1 at 100 us underneath an agent at 1 ms
    "PneumaticForceResidual-v0": {
        "entry_point": "pneumatic_env.residual:ResidualForceEnv",
        "vector_entry_point": "pneumatic_env.residual:ResidualForceVectorEnv",
        "max_episode_steps": 2000},
    # the same interface on a real rig
    "PneumaticForceHardware-v0": {
        "entry_point": "pneumatic_env.hardware.env:PneumaticForceHardwareEnv",
        "nondeterministic": True,
        "max_episode_steps": 20000},
    # piston position tracking on the same plant, the agent on the spool
    "PneumaticPosition-v0": {
        "entry_point": "pneumatic_env.position:PneumaticPositionEnv",
        "vector_entry_point": "pneumatic_env.position_vector:PneumaticPositionVectorEnv",
        "max_episode_steps": 4000},
    # the cascade (position law + LuGre compensation -> Design 1) under a residual agent
    "PneumaticPositionResidual-v0": {
        "entry_point": "pneumatic_env.position:PneumaticPositionEnv",
        "vector_entry_point": "pneumatic_env.position_vector:PneumaticPositionVectorEnv",
        "kwargs": {"base": "cascade_fc"},
        "max_episode_steps": 4000},
}


def register_envs() -> None:
    """Register every id of :data:`ENVS` with gymnasium (ids already there are kept)."""
    from gymnasium.envs.registration import register, registry

    for env_id, kwargs in ENVS.items():
        if env_id not in registry:
            register(id=env_id, **kwargs)
