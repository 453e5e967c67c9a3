"""Environment configuration: YAML presets loaded into typed, validated dataclasses.

A preset file (``configs/*.yaml``) is keyed by purpose with a ``default:`` block::

    default:
      plant:       {PlantParams field: value, ...}        # fixed plant values (SI units)
      randomize:   {PlantParams field: [low, high], ...}  # uniform at every reset
                   # (load_mode: [free, spring, ...] -> a uniform choice)
      reference:   {kinds: [sine], amplitude: [90, 90], frequency: [1, 1], ...}
      env:         {frame_skip: 1, preview_steps: 0, ...}

Every key is checked: an unknown key, a wrong type or a physically impossible value raises
:class:`~pneumatic_env.exceptions.ConfigError` naming it.  Nothing is ``eval``-ed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import ConfigError
from .params import LOAD_MODES, PlantParams
from .references import N_COMP_MAX, REF_KINDS
from .resources import config_dir
from .stability import check_stability
from .textfile import read_yaml

__all__ = [
    "EnvConfig", "ReferenceSpec", "load_config", "config_from_dict", "CONFIG_DIR", "preset_path",
    "read_block", "resolve_config", "split_overrides",
]

#: the presets folder: the repository's ``configs/`` or its copy inside an installed wheel
CONFIG_DIR = config_dir()

_Range = tuple[float, float]


#: the longest agent period [s] (frame_skip x control period): an agent acting less than once a
#: second cannot steer a force loop whose time constants are milliseconds, and the per-step
#: buffers (the step log, the noise draws) grow with it (10^4 periods of 100 us: about 3 MB)
MAX_AGENT_PERIOD_S = 1.0


def check_agent_period(frame_skip: int, control_period: float, what: str = "env.frame_skip") -> None:
    """Refuse ``frame_skip`` control periods longer than :data:`MAX_AGENT_PERIOD_S` (before any allocation)."""
    if frame_skip * control_period > MAX_AGENT_PERIOD_S * (1 + 1e-9):
        raise ConfigError(f"{what}={frame_skip}: an agent period of {frame_skip * control_period:.6g} s; at most "
                          f"{MAX_AGENT_PERIOD_S:g} s ({int(round(MAX_AGENT_PERIOD_S / control_period))} control periods "
                          f"of {control_period:g} s): an agent acting less often cannot steer a force loop whose "
                          "time constants are milliseconds, and every step allocates buffers per control period")


def _range(name: str, val: Any) -> _Range:
    if isinstance(val, int | float) and not isinstance(val, bool):
        val = [val, val]
    if (
        not isinstance(val, list | tuple)
        or len(val) != 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in val)
    ):
        raise ConfigError(f"{name}={val!r}: must be a number or a [low, high] pair of numbers")
    lo, hi = float(val[0]), float(val[1])
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError(f"{name}={val!r}: must be finite")
    if lo > hi:
        raise ConfigError(f"{name}={val!r}: low {lo} > high {hi}")
    return lo, hi


@dataclass(frozen=True)
class ReferenceSpec:
    """How references are chosen at reset: a kind from ``kinds``, uniform amplitude [N],
    frequency [Hz] and offset [N]; ``random_phase`` draws the phase in [-pi, pi) rad.

    ``chirp_f1`` [Hz] and ``chirp_duration`` [s] shape the chirp; ``step_time`` [s] the step;
    ``random_components`` and ``random_f_max`` [Hz] the smooth random signal.
    ``square_frequency`` [Hz]: the square waves' own frequency range (jumps 1 / (2 f) apart,
    e.g. up to 16.7 Hz for jumps 30 ms apart), so that jump spacing is drawn apart from the
    smooth references' frequencies; None (the default): ``frequency``.
    """

    kinds: tuple[str, ...] = ("sine",)
    amplitude: _Range = (90.0, 90.0)
    frequency: _Range = (1.0, 1.0)
    offset: _Range = (0.0, 0.0)
    random_phase: bool = False
    chirp_f1: float = 3.0
    chirp_duration: float = 2.0
    step_time: float = 0.1
    random_components: int = 6
    random_f_max: float = 3.0
    square_frequency: _Range | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.random_phase, bool):
            raise ConfigError(f"reference.random_phase={self.random_phase!r}: must be true or false")
        if isinstance(self.random_components, bool) or not isinstance(self.random_components, int):
            raise ConfigError(f"reference.random_components={self.random_components!r}: must be an integer")
        for name in ("chirp_f1", "chirp_duration", "step_time", "random_f_max"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"reference.{name}={v!r}: must be a finite number")
        if not self.kinds:
            raise ConfigError("reference.kinds: at least one kind")
        for k in self.kinds:
            if k not in REF_KINDS:
                raise ConfigError(f"reference.kinds: {k!r} unknown, must be in {sorted(REF_KINDS)}")
        if self.square_frequency is not None and self.square_frequency[0] <= 0:
            raise ConfigError("reference.square_frequency [Hz] must be > 0")
        if self.amplitude[0] < 0 or self.frequency[0] < 0:
            raise ConfigError("reference amplitude [N] and frequency [Hz] must be >= 0")
        if not 1 <= self.random_components <= N_COMP_MAX:
            raise ConfigError(f"reference.random_components must be in [1, {N_COMP_MAX}]")
        if self.chirp_duration <= 0 or self.random_f_max <= 0 or self.chirp_f1 < 0:
            raise ConfigError("reference chirp_duration, random_f_max must be > 0, chirp_f1 >= 0")


#: Plant fields a base controller's nominal model may take from each episode's plant
#: (``env.nominal_follows``): the datasheet geometry, supply and valve an engineer knows for the
#: rig at hand.  Not alpha/beta (the model's alpha_n, beta_n) and not the dead volumes (tubing,
#: never measured exactly), which stay the model's.
FOLLOWABLE: tuple[str, ...] = ("area_left", "area_right", "stroke", "supply_pressure", "exhaust_pressure",
                               "port_width", "spool_max")


def follow_indices(names: tuple[str, ...]) -> np.ndarray:
    """Indices in the packed PlantParams vector of the fields ``names`` (``env.nominal_follows``)."""
    order = [f.name for f in dataclasses.fields(PlantParams)]
    return np.array([order.index(n) for n in names], dtype=np.int64)


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an environment instance.

    ``plant``: the fixed (nominal) plant.  ``randomize``: per-field uniform ranges drawn at
    every reset (``load_mode`` takes a tuple of choices).  ``frame_skip``: control periods
    (100 us each) per agent step.  ``preview_steps``/``preview_dt`` [s]: future reference
    samples in the observation.  Reward: ``-(e/reward_force_scale)^2`` averaged over the
    step, minus ``action_rate_penalty * (a - a_prev)^2``.  Observation scales in N, N/s,
    N s, Pa, m/s.  ``nominal_follows``: plant fields (:data:`FOLLOWABLE`) that a base
    controller's nominal model takes from every episode's plant (a training preset whose
    geometry is randomized: the engineer of each drawn rig knows its areas, supply and valve);
    empty (the default), the model is fixed.  ``base_obs``: what a residual env's observation
    shows at index 10: ``"command"`` (the base command u_base / u_max, the default) or
    ``"model_rate"`` (Design 1's model force rate of the applied command,
    (beta_n h u - alpha_n g) / force_rate_scale: against the measured force rate it identifies
    beta / beta_n whatever the rig's size; Design 1 bases only).  ``beta_estimate``: append
    the loop's online least-squares estimate log10(beta / beta_n) [-]
    (:func:`pneumatic_env.laws.beta_ratio_update`; Design 1 bases only) to the observation.
    ``rate_limits``: append the force rates [N/s] that the model, corrected by that estimate,
    predicts at full spool stroke toward more force and toward less, at the measured state,
    theta beta_n h_n(+-1) u_max -+ alpha_n g, / force_rate_scale (Design 1 bases only): how
    fast the force can move, whatever the rig's size and beta.  ``jump_preview`` [s]: append
    the next jump of the reference within that horizon, J / force_scale and its time to go /
    jump_preview (0 and 1 without a jump ahead; :func:`pneumatic_env.references.next_jump`);
    0 (the default) adds nothing.  ``jump_min`` [N]: the smallest jump it shows (2 N, the
    default: any change faster than 20 kN/s).  ``nominal``: the preset's ``nominal:`` block,
    the PlantParams fields in which the controllers' model differs from ``plant`` (beyond
    Table 2's alpha_n, beta_n; :mod:`pneumatic_env.controllers.nominal`), validated here; empty
    (the default) means the model is ``plant`` with Table 2's alpha_n, beta_n.
    """

    plant: PlantParams = field(default_factory=PlantParams)
    randomize: dict[str, Any] = field(default_factory=dict)
    reference: ReferenceSpec = field(default_factory=ReferenceSpec)
    frame_skip: int = 1
    preview_steps: int = 0
    preview_dt: float = 1e-3
    reward_force_scale: float = 10.0
    action_rate_penalty: float = 0.0
    force_scale: float = 250.0
    force_rate_scale: float = 2000.0
    integral_scale: float = 10.0
    pressure_scale: float = 600e3
    velocity_scale: float = 1.0
    obs_clip: float = 10.0
    nominal_follows: tuple[str, ...] = ()
    base_obs: str = "command"
    beta_estimate: bool = False
    rate_limits: bool = False
    jump_preview: float = 0.0
    jump_min: float = 2.0
    nominal: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._check_follows()
        self._check_nominal()
        for name in ("beta_estimate", "rate_limits"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"env.{name}={getattr(self, name)!r}: must be true or false")
        if self.base_obs not in ("command", "model_rate"):
            raise ConfigError(f"env.base_obs={self.base_obs!r}: must be 'command' (u_base / u_max) or 'model_rate' "
                              "(Design 1's model force rate of the applied command / force_rate_scale)")
        for name in ("frame_skip", "preview_steps"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                raise ConfigError(f"env.{name}={v!r}: must be an integer")
        if self.frame_skip < 1:
            raise ConfigError(f"env.frame_skip={self.frame_skip}: must be >= 1")
        check_agent_period(self.frame_skip, self.plant.control_period)
        if not 0 <= self.preview_steps <= 64:
            raise ConfigError(f"env.preview_steps={self.preview_steps}: must be in [0, 64]")
        jp = self.jump_preview
        if isinstance(jp, bool) or not isinstance(jp, int | float) or not 0.0 <= jp <= 0.2:
            raise ConfigError(f"env.jump_preview={jp!r}: must be a horizon in [0, 0.2] s (0: off)")
        jm = self.jump_min
        if isinstance(jm, bool) or not isinstance(jm, int | float) or not 2.0 <= jm <= 1000.0:
            raise ConfigError(f"env.jump_min={jm!r}: must be a jump size in [2, 1000] N (2 N in 100 us: "
                              "faster than any smooth reference)")
        for name in ("preview_dt", "reward_force_scale", "force_scale", "force_rate_scale",
                     "integral_scale", "pressure_scale", "velocity_scale", "obs_clip"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < math.inf:
                raise ConfigError(f"env.{name}={v!r}: must be a finite number > 0")
        v = self.action_rate_penalty
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v < math.inf:
            raise ConfigError(f"env.action_rate_penalty={v!r}: must be a finite number >= 0")
        if not isinstance(self.plant, PlantParams):
            raise ConfigError("plant must be a PlantParams")
        self._check_randomize()

    def _check_follows(self) -> None:
        v = self.nominal_follows
        names = (v,) if isinstance(v, str) else v
        if not isinstance(names, list | tuple) or not all(isinstance(n, str) for n in names):
            raise ConfigError(f"env.nominal_follows={v!r}: must be a list of plant parameter names")
        bad = sorted(set(names) - set(FOLLOWABLE))
        if bad:
            raise ConfigError(f"env.nominal_follows: {bad} cannot follow the draw; allowed {list(FOLLOWABLE)} "
                              "(alpha_n, beta_n and the unmeasured dead volumes stay the model's)")
        if len(set(names)) != len(names):
            raise ConfigError(f"env.nominal_follows={list(names)!r}: a name is repeated")
        object.__setattr__(self, "nominal_follows", tuple(names))

    def _check_nominal(self) -> None:
        block = self.nominal
        if block is None:
            block = {}
        if not isinstance(block, dict):
            raise ConfigError(f"nominal: {block!r} must be a mapping of PlantParams field: value (SI units)")
        bad = sorted(set(block) - {f.name for f in dataclasses.fields(PlantParams)})
        if bad:
            raise ConfigError(f"nominal: unknown plant parameter(s) {bad}")
        try:
            self.plant.replace(**block)
        except ConfigError as exc:
            raise ConfigError(f"nominal: not a valid model of the plant: {exc}") from exc
        object.__setattr__(self, "nominal", dict(block))

    def _check_randomize(self) -> None:
        names = {f.name for f in dataclasses.fields(PlantParams)}
        checked: dict[str, Any] = {}
        for key, val in self.randomize.items():
            if key not in names:
                raise ConfigError(f"randomize.{key}: unknown plant parameter")
            if key == "load_mode":
                choices = tuple(val) if isinstance(val, list | tuple) else (val,)
                for c in choices:
                    if c not in LOAD_MODES:
                        raise ConfigError(f"randomize.load_mode: {c!r} not in {sorted(LOAD_MODES)}")
                checked[key] = choices
            elif key in ("valve_order", "substeps"):
                raise ConfigError(f"randomize.{key}: integer parameters cannot be randomized")
            elif key == "valve_characteristic":
                raise ConfigError("randomize.valve_characteristic: a choice of model, not randomized (randomize "
                                  "its numbers valve_overlap, valve_leakage_area, valve_area_half)")
            else:
                checked[key] = _range(f"randomize.{key}", val)
        # the corners of the box must be physically possible plants
        lo = {k: v[0] for k, v in checked.items() if k != "load_mode"}
        hi = {k: v[1] for k, v in checked.items() if k != "load_mode"}
        # and so must every mixed draw of an ordered pair (the Stribeck curve falls from f_s to f_c):
        # the lowest static friction a draw can give must not fall below the highest Coulomb one
        if "static_friction" in checked or "coulomb_friction" in checked:
            fs_lo = lo.get("static_friction", self.plant.static_friction)
            fc_hi = hi.get("coulomb_friction", self.plant.coulomb_friction)
            if fs_lo < fc_hi:
                raise ConfigError(f"randomize: static_friction can be drawn as low as {fs_lo} N and coulomb_friction "
                                  f"as high as {fc_hi} N, but every plant needs static >= coulomb friction; make "
                                  "the ranges not overlap")
        try:
            self.plant.replace(**lo)
            self.plant.replace(**hi)
        except ConfigError as exc:
            raise ConfigError(f"randomize: a corner of the ranges is not a valid plant: {exc}") from exc
        # the stiffest corner (lightest mass, every stiffness, damping and frequency at its top)
        # must keep the integrator stable: a draw anywhere inside the box then does too
        worst = {**self.plant.to_dict(), **hi}
        if "mass" in checked:
            worst["mass"] = checked["mass"][0]
        for soft in ("dead_volume_left", "dead_volume_right", "coulomb_friction"):
            if soft in checked:
                worst[soft] = checked[soft][0]
        # an overdamped mode's fast root falls as the stiffness rises: try both stiffness ends
        soft_k = {k: checked[k][0] for k in ("lugre_stiffness", "spring_stiffness", "stop_stiffness")
                  if k in checked}
        for mode in checked.get("load_mode", (self.plant.load_mode,)):
            reason = check_stability({**worst, "load_mode": mode}) or \
                check_stability({**worst, **soft_k, "load_mode": mode})
            if reason is not None:
                raise ConfigError(f"randomize: the stiffest corner of the ranges (load_mode {mode}): {reason}")
        object.__setattr__(self, "randomize", checked)


def _reference_spec(d: dict[str, Any]) -> ReferenceSpec:
    allowed = {f.name for f in dataclasses.fields(ReferenceSpec)}
    unknown = set(d) - allowed
    if unknown:
        raise ConfigError(f"reference: unknown key(s) {sorted(unknown)}; allowed {sorted(allowed)}")
    kw = dict(d)
    if "kinds" in kw:
        k = kw["kinds"]
        kw["kinds"] = (k,) if isinstance(k, str) else tuple(k)
    for name in ("amplitude", "frequency", "offset", "square_frequency"):
        if kw.get(name) is not None:
            kw[name] = _range(f"reference.{name}", kw[name])
    try:
        return ReferenceSpec(**kw)
    except TypeError as exc:
        raise ConfigError(f"reference: {exc}") from exc


def config_from_dict(d: dict[str, Any] | None) -> EnvConfig:
    """Build an :class:`EnvConfig` from a ``default:``-style block (plant/randomize/reference/env)."""
    d = dict(d or {})
    unknown = set(d) - {"plant", "randomize", "reference", "env", "nominal"}
    if unknown:
        plant_keys = sorted(unknown & {f.name for f in dataclasses.fields(PlantParams)})
        env_keys = sorted(unknown & ({f.name for f in dataclasses.fields(EnvConfig)} - {"plant", "randomize", "reference"}))
        hint = (f" ({plant_keys} are plant parameters: indent them under 'plant:')" if plant_keys else "") + \
               (f" ({env_keys} are env settings: indent them under 'env:')" if env_keys else "")
        raise ConfigError(f"config: unknown section(s) {sorted(unknown)}; allowed plant, randomize, reference, "
                          f"env, nominal{hint}")
    plant_d = d.get("plant") or {}
    if not isinstance(plant_d, dict):
        raise ConfigError("plant: must be a mapping of parameter: value")
    names = {f.name for f in dataclasses.fields(PlantParams)}
    bad = set(plant_d) - names
    if bad:
        raise ConfigError(f"plant: unknown parameter(s) {sorted(bad)}")
    plant_kw = {}
    for k, v in plant_d.items():
        if k in ("valve_order", "substeps") and isinstance(v, float) and v.is_integer():
            v = int(v)
        plant_kw[k] = v
    plant = PlantParams(**plant_kw)
    env_d = d.get("env") or {}
    if not isinstance(env_d, dict):
        raise ConfigError("env: must be a mapping")
    allowed = {f.name for f in dataclasses.fields(EnvConfig)} - {"plant", "randomize", "reference", "nominal"}
    bad = set(env_d) - allowed
    if bad:
        raise ConfigError(f"env: unknown key(s) {sorted(bad)}; allowed {sorted(allowed)}")
    rand = d.get("randomize") or {}
    if not isinstance(rand, dict):
        raise ConfigError("randomize: must be a mapping of parameter: [low, high]")
    ref = _reference_spec(d.get("reference") or {})
    return EnvConfig(plant=plant, randomize=rand, reference=ref, nominal=d.get("nominal") or {}, **env_d)


def preset_path(name_or_path: str | Path, directory: Path = CONFIG_DIR, what: str = "config") -> Path:
    """Resolve a preset name (``paper_rig``, looked up in ``directory``) or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    cand = directory / f"{name_or_path}.yaml"
    if cand.exists():
        return cand
    if p.is_file():
        return p
    avail = sorted(q.stem for q in directory.glob("*.yaml"))
    raise ConfigError(f"{what} {str(name_or_path)!r}: no such file or preset (presets: {avail})")


def read_block(path: Path, block: str = "default", with_nominal: bool = False) -> Any:
    """The top-level ``block`` of the YAML file ``path`` (safe_load; errors name the file).

    ``with_nominal``: return (block, the file's top-level ``nominal:`` block or None).
    """
    data = read_yaml(path, "preset")  # UTF-8, bounded (depth, alias bombs, huge integers): errors name the file
    if not isinstance(data, dict) or block not in data:
        raise ConfigError(f"{path}: needs a top-level {block!r} block")
    # a section dedented to the top level would be silently ignored: refuse it
    misplaced = sorted(k for k in data if isinstance(k, str) and k in _SECTION_NAMES)
    if misplaced:
        raise ConfigError(f"{path}: {misplaced} at the top level of the file, outside every block: indent "
                          f"under {block!r} (mis-indented YAML); top-level keys are blocks such as 'default:'")
    return (data[block], data.get("nominal")) if with_nominal else data[block]


def resolve_config(config: Any, cls: type, default: str, from_dict: Callable[[dict], Any],
                   load: Callable[[Any], Any]) -> Any:
    """A config in any form a command or an env accepts: an instance of ``cls`` as it is, a
    dict block read by ``from_dict``, a preset name or YAML path read by ``load``, or ``None``
    for the ``default`` preset.
    """
    if isinstance(config, cls):
        return config
    if isinstance(config, dict):
        return from_dict(config)
    return load(default if config is None else config)


def split_overrides(overrides: Mapping[str, Any], groups: Mapping[str, Collection[str]],
                    unknown: str) -> dict[str, dict[str, Any]]:
    """Sort keyword overrides into ``groups`` (group -> the names it takes; a name may be in several).

    A name in none is refused: ``unknown`` is the error's text, ``{names}`` the sorted names.
    """
    out = {g: {k: v for k, v in overrides.items() if k in names} for g, names in groups.items()}
    left = set(overrides).difference(*out.values())
    if left:
        raise ConfigError(unknown.format(names=sorted(left)))
    return out


_SECTION_NAMES = {"plant", "randomize", "reference", "env", "ni", "calibration", "safety", "emulator", "driver",
                  "hardware"} | {f.name for f in dataclasses.fields(PlantParams)}


def load_config(name_or_path: str | Path = "paper_rig", block: str = "default") -> EnvConfig:
    """Load block ``block`` of a YAML preset (by name in ``configs/`` or by path).

    The file's top-level ``nominal:`` block (the controllers' model, beside ``default:``)
    becomes :attr:`EnvConfig.nominal`.
    """
    path = preset_path(name_or_path)
    data, nominal = read_block(path, block, with_nominal=True)
    if nominal is not None:
        if isinstance(data, dict) and "nominal" in data:
            raise ConfigError(f"{path}: a nominal block both at the top level and inside {block!r}: keep one")
        data = {**(data or {}), "nominal": nominal}
    try:
        return config_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
