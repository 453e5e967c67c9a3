"""Typed errors for the whole project (one module, so callers can catch by kind)."""

from __future__ import annotations

__all__ = [
    "PneumaticForceError",
    "ConfigError",
    "ActionError",
    "SynthesisError",
    "InfeasibleRegionError",
    "SolverError",
    "HardwareError",
    "SafetyFault",
    "PolicyLoadError",
    "DivergenceError",
    "OutputError",
]


class PneumaticForceError(Exception):
    """Base class of every error raised by pneumatic-force."""


class ConfigError(PneumaticForceError, ValueError):
    """A configuration value is unknown, of the wrong type, or physically impossible."""


class ActionError(PneumaticForceError, ValueError):
    """An action has the wrong shape or is not finite."""


class SynthesisError(PneumaticForceError):
    """LMI gain synthesis failed."""


class InfeasibleRegionError(SynthesisError, ValueError):
    """The requested D-region cannot hold the closed-loop poles (or is ill-formed)."""


class SolverError(SynthesisError, RuntimeError):
    """The convex solver did not return an optimal/feasible answer."""


class HardwareError(PneumaticForceError, RuntimeError):
    """The rig driver failed (DAQ timeout, read error, dead emulator process)."""


class SafetyFault(HardwareError):
    """A software safety limit tripped; the valve is at neutral until re-armed."""


class PolicyLoadError(PneumaticForceError, ValueError):
    """A saved policy file cannot be read or does not fit the environment."""


class DivergenceError(PneumaticForceError, FloatingPointError):
    """The simulated state became non-finite (the integrator diverged); names plant and time."""


class OutputError(PneumaticForceError, OSError):
    """An output file could not be written (a full disk, a quota); the previous file is intact."""
