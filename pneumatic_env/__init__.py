"""pneumatic-force: a pneumatic servo actuator force-control toolkit.

``import pneumatic_env`` registers the Gymnasium ids (:mod:`pneumatic_env.registration`; as soon
as gymnasium is imported, so that the kernel and the laws alone load no framework):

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

import importlib.abc as _abc
import importlib.util as _util
import sys as _sys

# numba's cache: keyed per jitted module on its sources and what it imports (before any
# jitted module below is defined); see pneumatic_env.numba_cache
from .numba_cache import install as _install_numba_cache

_install_numba_cache()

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


class _RegisterWhenGymnasiumLoads(_abc.MetaPathFinder):
    """Runs :func:`pneumatic_env.registration.register_envs` right after gymnasium is imported.

    A one-shot import hook: it lets the normal finders locate gymnasium, wraps the loader so
    that the registration follows gymnasium's own initialisation, and removes itself.  So
    ``import pneumatic_env.kernel`` (or ``laws``) loads no framework, and the documented
    ``import pneumatic_env; gymnasium.make("PneumaticForce-v0")`` still finds its id.
    """

    def find_spec(self, name: str, path: object = None, target: object = None) -> object:
        """The real spec of ``gymnasium``, its loader wrapped; None for every other module."""
        if name != "gymnasium":
            return None
        if self in _sys.meta_path:
            _sys.meta_path.remove(self)
        spec = _util.find_spec(name)
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run = loader.exec_module

        def exec_module(module: object) -> None:
            run(module)
            from .registration import register_envs

            register_envs()

        loader.exec_module = exec_module
        return spec


if "gymnasium" in _sys.modules:
    from .registration import register_envs as _register_envs

    _register_envs()
elif not any(isinstance(f, _RegisterWhenGymnasiumLoads) for f in _sys.meta_path):
    _sys.meta_path.insert(0, _RegisterWhenGymnasiumLoads())

# valve to neutral on SIGTERM/SIGHUP/SIGQUIT... for every open rig: installed here, from the
# main thread, so that a rig built later in a worker thread is covered (pneumatic_env.shutdown)
from . import shutdown as _shutdown  # noqa: E402

_shutdown.install_signal_handlers()
