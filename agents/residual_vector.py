"""The old home of :class:`agents.residual.ResidualForceVectorEnv` (kept importable).

The residual vector env now lives beside the single residual env in :mod:`agents.residual`
(one module, one setup function, no import circle); import it from there.
"""

from __future__ import annotations

from agents.residual import ResidualForceVectorEnv

__all__ = ["ResidualForceVectorEnv"]
