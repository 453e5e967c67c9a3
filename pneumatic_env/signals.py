"""Named signals: the observation layout and the ``info`` keys, with units, in one place.

* :data:`OBSERVATION_SLOTS` is **the one definition of the force observation's layout**: its
  entries in the order :func:`pneumatic_env.closed_loop.fill_obs` writes them, each with the
  physical quantity's name, SI unit, scaling and the option that brings it in.
  :func:`observation_layout` turns it into the layout of one config (:class:`ObservationLayout`:
  names, units, size, the index of every entry and the slice of every group, the affine map
  back to SI ``value = obs * scale + offset``); every env's observation space, the policy's
  feature map, the hardware env and the evaluation read that.  The fixed indices
  (:data:`OBS_FORCE_REF`, :data:`OBS_FORCE_ERROR`, :data:`OBS_PREV_ACTION`, the residual base slot
  :data:`OBS_BASE`) and the config fields that shape the observation
  (:data:`OBSERVATION_FIELDS`) come from the same table; :func:`observation_table` renders
  it for ``docs/model.md`` and the env's docstring (a test keeps the docs current).
* :class:`NamedSignals` gives every env (single, residual, vector, hardware) the same
  ``observation_layout``, ``observation_names``, ``observation_units``, ``observation_spec``
  and ``dt`` (the agent period [s]) from that one definition; an env says which layout it
  has by :meth:`NamedSignals._observation_layout` (base slot shown or not).
* :data:`INFO_DOC` documents every ``info`` key (unit, meaning); :func:`info_table` renders the
  table that ``docs/model.md`` carries (a test keeps the two equal).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["ObsEntry", "ObsSlot", "ObservationLayout", "OBSERVATION_SLOTS", "OBSERVATION_FIELDS", "SIGNAL_NAMES",
           "N_SIGNALS", "OBS_FORCE_REF", "OBS_FORCE_ERROR", "OBS_PREV_ACTION", "OBS_BASE", "observation_layout",
           "observation_spec", "observation_table", "sees_ahead", "NamedSignals", "INFO_DOC", "info_table",
           "to_physical"]


@dataclass(frozen=True)
class ObsEntry:
    """One observation entry: ``value [unit] = obs * scale + offset`` (before the +-clip).

    ``group``: the :data:`OBSERVATION_SLOTS` group it belongs to (``signal``, ``base``,
    ``preview``, ``estimate``, ``rate_limits``, ``jump``).
    """

    name: str
    unit: str
    scale: float
    offset: float
    meaning: str
    group: str = "signal"


@dataclass(frozen=True)
class ObsSlot:
    """One row of :data:`OBSERVATION_SLOTS`: an entry (``preview``: one per preview sample).

    ``scale``: the EnvConfig field the quantity is divided by, or ``"half_stroke"`` (the
    position, ``obs = 2 x / L - 1``), ``"spool_max"`` (the plant's u_max) or ``"1"``;
    ``meaning`` may name ``{k}``, ``{preview_dt}`` and ``{jump_preview}`` (filled per config).
    """

    name: str
    unit: str
    scale: str
    group: str
    meaning: str


#: The force observation, in :func:`pneumatic_env.closed_loop.fill_obs`'s order (the jitted
#: fill writes exactly these; ``tests/test_signals.py`` checks every entry against ``info``).
OBSERVATION_SLOTS: tuple[ObsSlot, ...] = (
    ObsSlot("force_measured", "N", "force_scale", "signal", "measured force F (from the measured pressures)"),
    ObsSlot("force_ref", "N", "force_scale", "signal", "reference F_d"),
    ObsSlot("force_ref_rate", "N/s", "force_rate_scale", "signal", "reference derivative dF_d/dt"),
    ObsSlot("force_error", "N", "force_scale", "signal", "force error F - F_d"),
    ObsSlot("force_error_integral", "N s", "integral_scale", "signal", "integral of the force error"),
    ObsSlot("p_left_measured", "Pa", "pressure_scale", "signal", "measured left pressure (absolute)"),
    ObsSlot("p_right_measured", "Pa", "pressure_scale", "signal", "measured right pressure (absolute)"),
    ObsSlot("x_measured", "m", "half_stroke", "signal", "measured position (obs = 2 x / L - 1)"),
    ObsSlot("v_filtered", "m/s", "velocity_scale", "signal", "filtered velocity"),
    ObsSlot("previous_action", "-", "1", "signal", "previous action, as applied (after clipping)"),
    ObsSlot("u_base", "m", "spool_max", "base", "base controller's spool command (obs = u_base / u_max)"),
    ObsSlot("model_force_rate", "N/s", "force_rate_scale", "base",
            "Design 1's model force rate of the applied command, beta_n h u - alpha_n g"),
    ObsSlot("force_ref_preview_{k}", "N", "force_scale", "preview",
            "reference F_d(t + {k} preview_dt), preview_dt = {preview_dt}"),
    ObsSlot("beta_ratio_estimate", "-", "1", "estimate",
            "online least-squares estimate log10(beta / beta_n) (laws.beta_ratio_update)"),
    ObsSlot("force_rate_up_max", "N/s", "force_rate_scale", "rate_limits",
            "corrected model's force rate at full stroke +u_max (laws.rate_limits)"),
    ObsSlot("force_rate_down_max", "N/s", "force_rate_scale", "rate_limits",
            "corrected model's force-rate magnitude at full stroke -u_max (laws.rate_limits)"),
    ObsSlot("next_jump", "N", "force_scale", "jump",
            "the reference's next jump within {jump_preview} (0 if none; references.next_jump)"),
    ObsSlot("next_jump_time", "s", "jump_preview", "jump", "its time to go (1 = the horizon if none)"),
)

#: when a group's (or a slot's) entries are in the observation, for :func:`observation_table`
_RULE = {
    "signal": "always",
    "u_base": "residual envs, env.base_obs = command (the default)",
    "model_force_rate": "residual envs, env.base_obs = model_rate",
    "preview": "k = 1 .. env.preview_steps",
    "estimate": "env.beta_estimate",
    "rate_limits": "env.rate_limits",
    "jump": "env.jump_preview > 0",
}

#: the signals every force observation starts with
SIGNAL_NAMES: tuple[str, ...] = tuple(s.name for s in OBSERVATION_SLOTS if s.group == "signal")
N_SIGNALS = len(SIGNAL_NAMES)
#: fixed indices of the force observation (the same in every layout)
OBS_FORCE_REF = SIGNAL_NAMES.index("force_ref")
OBS_FORCE_ERROR = SIGNAL_NAMES.index("force_error")
OBS_PREV_ACTION = SIGNAL_NAMES.index("previous_action")
#: the base slot of a residual env's observation (right after the signals)
OBS_BASE = N_SIGNALS
#: EnvConfig fields that shape the observation (its entries, scales, the clip and the jump
#: threshold): what a policy's env must keep to see the observation it was trained on
OBSERVATION_FIELDS: tuple[str, ...] = ("base_obs", "beta_estimate", "rate_limits", "jump_preview", "jump_min",
                                       "preview_steps", "preview_dt", "force_scale", "force_rate_scale",
                                       "integral_scale", "pressure_scale", "velocity_scale", "obs_clip")


def _count(group: str, name: str, cfg: Any, base_obs: bool) -> int:
    """How many entries of slot ``name`` (group ``group``) a config's observation has."""
    if group == "signal":
        return 1
    if group == "base":
        model_rate = getattr(cfg, "base_obs", "command") == "model_rate"
        return int(base_obs and (name == "model_force_rate") == model_rate)
    if group == "preview":
        return int(cfg.preview_steps)
    if group == "estimate":
        return int(bool(getattr(cfg, "beta_estimate", False)))
    if group == "rate_limits":
        return int(bool(getattr(cfg, "rate_limits", False)))
    if group == "jump":
        return int(float(getattr(cfg, "jump_preview", 0.0)) > 0)
    raise ValueError(f"unknown observation group {group!r}")  # pragma: no cover - guards the table


def _scale(slot: ObsSlot, cfg: Any) -> tuple[float, float]:
    if slot.scale == "half_stroke":
        half = 0.5 * float(cfg.plant.stroke)
        return half, half
    if slot.scale == "spool_max":
        return float(cfg.plant.spool_max), 0.0
    if slot.scale == "1":
        return 1.0, 0.0
    return float(getattr(cfg, slot.scale)), 0.0


@dataclass(frozen=True)
class ObservationLayout:
    """The force observation of one config: its entries in order, with sizes and offsets.

    Built by :func:`observation_layout`; ``entries`` are :class:`ObsEntry`.  ``index(name)``
    is an entry's position, ``group(name)`` the slice of a group (empty where the config
    leaves it out, placed where it would stand).
    """

    entries: tuple[ObsEntry, ...]

    @property
    def size(self) -> int:
        """Number of entries (the observation space's length)."""
        return len(self.entries)

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the entries, in order."""
        return tuple(e.name for e in self.entries)

    @property
    def units(self) -> tuple[str, ...]:
        """SI units of the quantities behind the entries."""
        return tuple(e.unit for e in self.entries)

    def index(self, name: str) -> int:
        """Position of the entry ``name``; KeyError naming the entries if there is none."""
        for i, e in enumerate(self.entries):
            if e.name == name:
                return i
        raise KeyError(f"no observation entry {name!r} (entries: {', '.join(self.names)})")

    def group(self, group: str) -> slice:
        """The slice of the entries of ``group`` (a group of :data:`OBSERVATION_SLOTS`)."""
        order = list(dict.fromkeys(s.group for s in OBSERVATION_SLOTS))
        if group not in order:
            raise KeyError(f"no observation group {group!r} (groups: {', '.join(order)})")
        rank = order.index(group)
        start = sum(1 for e in self.entries if order.index(e.group) < rank)
        n = sum(1 for e in self.entries if e.group == group)
        return slice(start, start + n)

    @property
    def n_preview(self) -> int:
        """Preview samples of the reference (``env.preview_steps``)."""
        g = self.group("preview")
        return g.stop - g.start

    @property
    def n_extra(self) -> int:
        """Entries after the preview (the beta estimate, the rate limits, the next jump)."""
        return self.size - self.group("preview").stop

    @property
    def sees_ahead(self) -> bool:
        """True if the observation shows the reference ahead of now (preview or next jump)."""
        return sees_ahead(self.names)


def observation_layout(cfg: Any, base_obs: bool) -> ObservationLayout:
    """The observation layout of an env with ``cfg`` (an :class:`~pneumatic_env.config.EnvConfig`).

    ``base_obs``: the residual layout (the base slot at :data:`OBS_BASE`: the base
    controller's command ``u_base / u_max``, or with ``cfg.base_obs == "model_rate"`` Design 1's
    model force rate).  Then the preview samples ``F_d(t + k preview_dt)``, k = 1..preview_steps,
    and the optional entries (:data:`OBSERVATION_SLOTS`).
    """
    words = {"preview_dt": f"{cfg.preview_dt} s", "jump_preview": f"{float(getattr(cfg, 'jump_preview', 0.0))} s"}
    out: list[ObsEntry] = []
    for slot in OBSERVATION_SLOTS:
        scale, offset = _scale(slot, cfg) if _count(slot.group, slot.name, cfg, base_obs) else (0.0, 0.0)
        for k in range(1, _count(slot.group, slot.name, cfg, base_obs) + 1):
            out.append(ObsEntry(slot.name.format(k=k), slot.unit, scale, offset,
                                slot.meaning.format(k=k, **words), slot.group))
    return ObservationLayout(tuple(out))


def observation_spec(cfg: Any, base_obs: bool) -> tuple[ObsEntry, ...]:
    """The entries of :func:`observation_layout` (name, unit, scale, offset, meaning)."""
    return observation_layout(cfg, base_obs).entries


def sees_ahead(names: Iterable[str]) -> bool:
    """True if an observation with these entry names shows the reference ahead of now."""
    ahead = {s.name.split("{")[0] for s in OBSERVATION_SLOTS if s.group in ("preview", "jump")}
    return any(any(n.startswith(a) for a in ahead) for n in names)


def observation_table(defaults: Any = None) -> str:
    """The markdown table of :data:`OBSERVATION_SLOTS` that ``docs/model.md`` carries.

    ``defaults`` (an EnvConfig, e.g. ``EnvConfig()``): show each scale's default value too
    (where it is not 0, i.e. off).
    """
    def scaling(slot: ObsSlot) -> str:
        if slot.scale == "half_stroke":
            return "2 x / L - 1"
        if slot.scale == "1":
            return "as is"
        name = "u_max" if slot.scale == "spool_max" else f"env.{slot.scale}"
        value = _scale(slot, defaults)[0] if defaults is not None else 0.0
        return f"/ {name} ({value:g} {slot.unit})" if value else f"/ {name}"

    lines = ["| entry | unit | scaling | present | meaning |", "|---|---|---|---|---|"]
    for s in OBSERVATION_SLOTS:
        meaning = s.meaning.format(k="k", preview_dt="env.preview_dt [s]", jump_preview="env.jump_preview [s]")
        lines.append(f"| `{s.name.format(k='k')}` | {s.unit} | {scaling(s)} | {_RULE.get(s.name, _RULE.get(s.group))} "
                     f"| {meaning} |")
    return "\n".join(lines)


def to_physical(obs: np.ndarray, spec: tuple[ObsEntry, ...] | ObservationLayout) -> np.ndarray:
    """Observation(s) ``obs`` (last axis = entries) back in SI units (clipped entries stay clipped)."""
    entries = spec.entries if isinstance(spec, ObservationLayout) else spec
    o = np.asarray(obs, dtype=np.float64)
    if o.shape[-1] != len(entries):
        raise ValueError(f"observation has {o.shape[-1]} entries, the layout {len(entries)}")
    scale = np.array([e.scale for e in entries])
    offset = np.array([e.offset for e in entries])
    return o * scale + offset


class NamedSignals:
    """Mixin: ``observation_layout``, ``observation_names``, ``observation_units``,
    ``observation_spec``, ``dt``.

    Needs ``self.config`` (an EnvConfig).  The residual layout is chosen by
    :meth:`_observation_layout`'s ``base_obs``: ``self._base_kind != 0`` (sim, vector) or
    ``self._base_obs`` (hardware env).  A subclass that changes the observation overrides
    :meth:`_observation_layout`; a test checks every registered env's names against its
    observation space.
    """

    def _observation_layout(self) -> ObservationLayout:
        base = getattr(self, "_base_obs", None)
        if base is None:
            base = bool(getattr(self, "_base_kind", 0))
        return observation_layout(self.config, bool(base))  # type: ignore[attr-defined]

    @property
    def observation_layout(self) -> ObservationLayout:
        """The observation's layout: entries, size, indices and groups (:class:`ObservationLayout`)."""
        return self._observation_layout()

    @property
    def observation_spec(self) -> tuple[ObsEntry, ...]:
        """Every observation entry with its unit and scaling (:class:`ObsEntry`)."""
        return self._observation_layout().entries

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Names of the observation entries, in order."""
        return self._observation_layout().names

    @property
    def observation_units(self) -> tuple[str, ...]:
        """SI units of the physical quantities behind the entries (the observation is scaled)."""
        return self._observation_layout().units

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
