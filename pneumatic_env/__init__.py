"""pneumatic-force: a pneumatic servo actuator force-control toolkit.

``import pneumatic_env`` registers the Gymnasium ids:

* ``PneumaticForce-v0``: the simulated plant (:class:`pneumatic_env.env.PneumaticForceEnv`);
* ``PneumaticForceResidual-v0``: Design 1 at 100 us underneath an agent at 1 ms
  (:class:`agents.residual.ResidualForceEnv`);
* ``PneumaticForceHardware-v0``: the same interface on a real rig
  (:class:`pneumatic_env.hardware.env.PneumaticForceHardwareEnv`);
* ``PneumaticPosition-v0``: piston position tracking on the same plant, the agent on the spool
  (:class:`pneumatic_env.position.PneumaticPositionEnv`);
* ``PneumaticPositionResidual-v0``: the cascade (position law + LuGre compensation -> Design 1)
  under an agent that adds a residual to its force objective.
"""

from __future__ import annotations

import hashlib as _hashlib
import os as _os
import sys as _sys
from pathlib import Path as _Path


def _set_numba_cache_dir() -> None:
    """Key numba's on-disk cache by a hash of this project's sources.

    Numba invalidates a cached function only when *its own* file changes, so an edit of
    ``kernel.py`` would leave callers in ``closed_loop.py`` running stale machine code.  A
    cache folder per source hash makes every edit recompile everything.  An explicit
    ``NUMBA_CACHE_DIR`` is respected.
    """
    if "NUMBA_CACHE_DIR" in _os.environ:
        return
    root = _Path(__file__).resolve().parent.parent
    h = _hashlib.sha1()
    for pkg in ("pneumatic_env", "baselines", "agents"):
        for f in sorted((root / pkg).rglob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    base = _Path(_os.environ.get("XDG_CACHE_HOME") or _Path.home() / ".cache")
    cache = str(base / "pneumatic-force" / f"numba-{h.hexdigest()[:16]}")
    _os.environ["NUMBA_CACHE_DIR"] = cache
    if "numba" in _sys.modules:  # already imported: its config was read, update it
        _sys.modules["numba"].config.CACHE_DIR = cache


_set_numba_cache_dir()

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

# valve to neutral on SIGTERM/SIGHUP/SIGQUIT... for every open rig: installed here, from the
# main thread, so that a rig built later in a worker thread is covered (pneumatic_env.shutdown)
from . import shutdown as _shutdown  # noqa: E402

_shutdown.install_signal_handlers()
