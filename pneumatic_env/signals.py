"""Named signals: the observation layout and the ``info`` keys, with units, in one place.

* :func:`observation_spec` lists the entries of the flat observation that
  :func:`pneumatic_env.closed_loop.fill_obs` writes, in order, with the physical quantity's
  name, SI unit and the affine map back to it (``value = obs * scale + offset``).
* :class:`NamedSignals` gives every env (single, residual, vector, hardware) the same
  ``observation_names``, ``observation_units``, ``observation_spec`` and ``dt`` (the agent
  period [s]) from that one definition; an env describes its layout by
  :meth:`NamedSignals._observation_layout` (base command shown or not, preview samples).
* :data:`INFO_DOC` documents every ``info`` key (unit, meaning); :func:`info_table` renders the
  table that ``docs/model.md`` carries (a test keeps the two equal).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["ObsEntry", "observation_spec", "NamedSignals", "INFO_DOC", "info_table", "to_physical"]


@dataclass(frozen=True)
class ObsEntry:
    """One observation entry: ``value [unit] = obs * scale + offset`` (before the +-clip)."""

    name: str
    unit: str
    scale: float
    offset: float
    meaning: str


def observation_spec(cfg: Any, base_obs: bool) -> tuple[ObsEntry, ...]:
    """The observation layout of an env with ``cfg`` (an :class:`~pneumatic_env.config.EnvConfig`).

    ``base_obs``: the residual layout (the base controller's command ``u_base / u_max`` at
    index 10, or with ``cfg.base_obs == "model_rate"`` Design 1's model force rate).  Preview samples ``F_d(t + k preview_dt)``, k = 1..preview_steps, follow.
    """
    fs = float(cfg.force_scale)
    half = 0.5 * float(cfg.plant.stroke)
    spec = [
        ObsEntry("force_measured", "N", fs, 0.0, "measured force F (from the measured pressures)"),
        ObsEntry("force_ref", "N", fs, 0.0, "reference F_d"),
        ObsEntry("force_ref_rate", "N/s", float(cfg.force_rate_scale), 0.0, "reference derivative dF_d/dt"),
        ObsEntry("force_error", "N", fs, 0.0, "force error F - F_d"),
        ObsEntry("force_error_integral", "N s", float(cfg.integral_scale), 0.0, "integral of the force error"),
        ObsEntry("p_left_measured", "Pa", float(cfg.pressure_scale), 0.0, "measured left pressure (absolute)"),
        ObsEntry("p_right_measured", "Pa", float(cfg.pressure_scale), 0.0, "measured right pressure (absolute)"),
        ObsEntry("x_measured", "m", half, half, "measured position (obs = 2 x / L - 1)"),
        ObsEntry("v_filtered", "m/s", float(cfg.velocity_scale), 0.0, "filtered velocity"),
        ObsEntry("previous_action", "-", 1.0, 0.0, "previous action, as applied (after clipping)"),
    ]
    if base_obs and getattr(cfg, "base_obs", "command") == "model_rate":
        spec.append(ObsEntry("model_force_rate", "N/s", float(cfg.force_rate_scale), 0.0,
                             "Design 1's model force rate of the applied command, beta_n h u - alpha_n g"))
    elif base_obs:
        spec.append(ObsEntry("u_base", "m", float(cfg.plant.spool_max), 0.0,
                             "base controller's spool command (obs = u_base / u_max)"))
    for k in range(1, int(cfg.preview_steps) + 1):
        spec.append(ObsEntry(f"force_ref_preview_{k}", "N", fs, 0.0,
                             f"reference F_d(t + {k} preview_dt), preview_dt = {cfg.preview_dt} s"))
    if getattr(cfg, "beta_estimate", False):
        spec.append(ObsEntry("beta_ratio_estimate", "-", 1.0, 0.0,
                             "online least-squares estimate log10(beta / beta_n) (laws.beta_ratio_update)"))
    if getattr(cfg, "rate_limits", False):
        spec.append(ObsEntry("force_rate_up_max", "N/s", float(cfg.force_rate_scale), 0.0,
                             "corrected model's force rate at full stroke +u_max (laws.rate_limits)"))
        spec.append(ObsEntry("force_rate_down_max", "N/s", float(cfg.force_rate_scale), 0.0,
                             "corrected model's force-rate magnitude at full stroke -u_max (laws.rate_limits)"))
    jp = float(getattr(cfg, "jump_preview", 0.0))
    if jp > 0:
        spec.append(ObsEntry("next_jump", "N", fs, 0.0,
                             f"the reference's next jump within {jp} s (0 if none; references.next_jump)"))
        spec.append(ObsEntry("next_jump_time", "s", jp, 0.0, "its time to go (1 = the horizon if none)"))
    return tuple(spec)


def to_physical(obs: np.ndarray, spec: tuple[ObsEntry, ...]) -> np.ndarray:
    """Observation(s) ``obs`` (last axis = entries) back in SI units (clipped entries stay clipped)."""
    o = np.asarray(obs, dtype=np.float64)
    if o.shape[-1] != len(spec):
        raise ValueError(f"observation has {o.shape[-1]} entries, the layout {len(spec)}")
    scale = np.array([e.scale for e in spec])
    offset = np.array([e.offset for e in spec])
    return o * scale + offset


class NamedSignals:
    """Mixin: ``observation_names``, ``observation_units``, ``observation_spec``, ``dt``.

    Needs ``self.config`` (an EnvConfig).  The residual layout is chosen by
    :meth:`_observation_layout`'s ``base_obs``: ``self._base_kind != 0`` (sim, vector) or
    ``self._base_obs`` (hardware env).  A subclass that changes the observation overrides
    :meth:`_observation_layout`; a test checks every registered env's names against its
    observation space.
    """

    def _observation_layout(self) -> tuple[ObsEntry, ...]:
        base = getattr(self, "_base_obs", None)
        if base is None:
            base = bool(getattr(self, "_base_kind", 0))
        return observation_spec(self.config, bool(base))  # type: ignore[attr-defined]

    @property
    def observation_spec(self) -> tuple[ObsEntry, ...]:
        """Every observation entry with its unit and scaling (:class:`ObsEntry`)."""
        return self._observation_layout()

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Names of the observation entries, in order."""
        return tuple(e.name for e in self._observation_layout())

    @property
    def observation_units(self) -> tuple[str, ...]:
        """SI units of the physical quantities behind the entries (the observation is scaled)."""
        return tuple(e.unit for e in self._observation_layout())

    @property
    def dt(self) -> float:
        """The agent period [s]: frame_skip control periods."""
        cfg = self.config  # type: ignore[attr-defined]
        return float(cfg.frame_skip * cfg.plant.control_period)


#: every ``info`` key: (unit, meaning, which envs)
INFO_DOC: dict[str, tuple[str, str, str]] = {
    "time": ("s", "time of the last sample", "all"),
    "force_true": ("N", "true pneumatic force S_l P_l - S_r P_r (NaN on a real rig)", "all"),
    "force_measured": ("N", "force from the measured pressures", "all"),
    "force_ref": ("N", "reference F_d at the last sample", "all"),
    "force_ref_rate": ("N/s", "reference derivative dF_d/dt", "all"),
    "force_error": ("N", "measured force error F - F_d", "all"),
    "p_left": ("Pa", "true left chamber pressure, absolute (NaN on a real rig)", "all"),
    "p_right": ("Pa", "true right chamber pressure, absolute (NaN on a real rig)", "all"),
    "p_left_measured": ("Pa", "measured left pressure (noise, quantization)", "all"),
    "p_right_measured": ("Pa", "measured right pressure", "all"),
    "x": ("m", "true piston position, 0 at the left end (NaN on a real rig)", "all"),
    "v": ("m/s", "true piston velocity (NaN on a real rig)", "all"),
    "x_measured": ("m", "measured position", "all"),
    "v_filtered": ("m/s", "differentiated, filtered measured position", "all"),
    "spool": ("m", "spool position (the command for valve_order 0; NaN on a real rig)", "all"),
    "spool_command": ("m", "spool command applied over the last control period", "all"),
    "u_base": ("m", "base controller's command (residual envs; 0 otherwise)", "all"),
    "u_residual": ("m", "residual command residual_scale u_max a (residual envs)", "all"),
    "u_applied": ("m", "applied command, clipped to +-u_max", "all"),
    "alpha": ("-", "polytropic coefficient alpha(t) of the plant", "all"),
    "beta": ("-", "flow coefficient beta(t) of the plant", "all"),
    "action_clipped": ("bool", "the action was outside [-1, 1] and clipped", "all"),
    "plant": ("dict", "the plant drawn at reset (PlantParams fields, SI)", "reset only"),
    "reference": ("dict", "the reference drawn at reset (Reference fields)", "reset only"),
    "period_achieved": ("s", "mean achieved control period over the step", "hardware"),
    "jitter": ("s", "max |achieved - nominal| control period in the step", "hardware"),
    "overruns": ("-", "control periods overrun in the episode", "hardware"),
    "watchdog_trips": ("-", "stale-command watchdog trips", "hardware"),
    "fault": ("str", "'' or the reason of a latched fault / termination", "hardware"),
    "valve_volts": ("V", "last valve set point (5 V centred)", "hardware"),
    "fallbacks": ("-", "agent steps in the episode run on the base controller alone (the residual fell back)",
                  "hardware"),
    "fallback": ("str", "'' or why this step's residual fell back to the base controller", "hardware"),
    "constraint_violated": ("bool", "a configured constraint was violated at the last sample", "with constraints"),
    "constraint_violations": ("tuple", "names of the violated constraints (pressure_max, pressure_min, "
                              "stop_margin, force_error_max)", "with constraints"),
    "constraint_penalty": ("-", "reward penalty subtracted this step", "with constraints"),
}


def info_table() -> str:
    """The markdown table of :data:`INFO_DOC` that ``docs/model.md`` carries."""
    lines = ["| key | unit | meaning | present |", "|---|---|---|---|"]
    for k, (unit, meaning, where) in INFO_DOC.items():
        lines.append(f"| `{k}` | {unit} | {meaning} | {where} |")
    return "\n".join(lines)
