"""PneumaticPosition-v0: piston position tracking with the pneumatic cylinder and servovalve.

## Description
The plant of PneumaticForce-v0 (same :class:`~pneumatic_env.params.PlantParams`, kernel,
sensors and randomisation presets; docs/model.md), but the task is to make the piston
position x follow a reference x_d(t): sines, steps, smooth point-to-point moves
(minimum-jerk, velocity and acceleration limited) or a smooth random signal
(:mod:`pneumatic_env.position_refs`).  The agent acts every ``frame_skip`` control periods
of 100 us (default 10: 1 ms).

Two settings (one class, two registered ids):

* ``PneumaticPosition-v0`` (``base=None``): the action is the normalised spool command,
  as in PneumaticForce-v0;
* ``PneumaticPositionResidual-v0`` (``base="cascade_fc"``): the cascade baseline
  (:class:`pneumatic_env.controllers.cascade.Cascade`: outer position law with the LuGre friction
  estimate -> Design 1) runs at every 100 us period and the action is a residual on its
  force objective, ``F_d += residual_force * a`` [N] (default 20 N).  ``base="cascade"``
  (no friction compensation), ``"pid"`` (the spool PID; the residual is then
  ``residual_spool * u_max * a`` on the spool) or a Cascade/PidSpool instance also work.

## Action Space
``Box(-1, 1, (1,), float32)``.  Out of range: clipped (``info["action_clipped"]``); wrong
shape or NaN/inf: :class:`~pneumatic_env.exceptions.ActionError`, state untouched.

## Observation Space
``Box(-10, 10, (11,), float32)`` (14 with a base controller), every entry clipped to +-10:

| idx | name | unit | scaling |
|---|---|---|---|
| 0 | measured position error x_m - x_d | m | / error_scale (10 mm) |
| 1 | its integral | m s | / integral_scale (10 mm s) |
| 2 | measured position x_m | m | 2 x / L - 1 |
| 3 | filtered velocity v_f | m/s | / velocity_scale (1 m/s) |
| 4 | reference x_d | m | 2 x_d / L - 1 |
| 5 | reference velocity v_d | m/s | / velocity_scale |
| 6 | reference acceleration a_d | m/s^2 | / acceleration_scale (10 m/s^2) |
| 7 | measured left pressure P_l (absolute) | Pa | / pressure_scale (600 kPa) |
| 8 | measured right pressure P_r | Pa | / pressure_scale |
| 9 | measured force S_l P_l - S_r P_r | N | / force_scale (250 N) |
| 10 | previous action | - | as applied |
| 11 | base: force objective F_d without the residual (0 for the PID) | N | / force_scale |
| 12 | base: friction estimate f_hat (0 without compensation) | N | / force_scale |
| 13 | base: base spool command u_base | m | / u_max |

## Rewards
``r = -mean_over_step((x - x_d)^2) / reward_position_scale^2 - action_rate_penalty (a - a_prev)^2``
with the *true* position x and reward_position_scale = 5 mm: -1 per step for a steady 5 mm
error.

## Starting State
Piston at rest at ``initial_position`` (drawn if the preset randomises it), valve centred,
chambers at ``initial_pressure_*``; the reference starts there (its ``centre``).  Plant and
reference are drawn with ``self.np_random`` at every reset (``info["plant"]``,
``info["reference"]``); ``reset(options=...)`` pins any PlantParams field, ``"plant"``,
``"reference"`` (a PositionReference or a dict of its fields) or ``"noise_seed"``.

## Episode End
Terminated only if the simulated state becomes non-finite (the integrator diverged, which
the plant validation makes unlikely): the step returns the last finite observation, the
reward of the largest observable error (:func:`position_divergence_reward`) and
``info["diverged"] = True``; further ``step()`` calls raise ``DivergenceError`` until
``reset()``, as in the force envs.  Truncation by ``TimeLimit``:
4000 steps as registered (4 s at frame_skip 10).

## Arguments
``gymnasium.make("PneumaticPosition-v0", config="position" | path | PositionConfig | None,
base=None, residual_force=20.0, residual_spool=0.2, **overrides)``; overrides are
PositionConfig fields (``frame_skip=1``) or PlantParams fields (``mass=1.0``).

## Version History
* v0: initial release.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from . import closed_loop as CL
from . import kernel as K
from . import position_loop as PL
from .config import (
    CONFIG_DIR,
    EnvConfig,
    check_agent_period,
    config_from_dict,
    load_config,
    preset_path,
    read_block,
    resolve_config,
    split_overrides,
)
from .controllers.nominal import nominal_model
from .env import _PLANT_NAMES, TraceLogging, check_action, reset_options, sample_plant
from .exceptions import ConfigError, DivergenceError
from .params import PlantParams
from .position_refs import PositionReference, PositionTaskSpec, sample_position_reference
from .rows import noise_rows
from .stability import row_finite

__all__ = ["PneumaticPositionEnv", "PositionConfig", "load_position_config", "make_position_config",
           "POSITION_INFO_KEYS"]

#: per-step ``info`` keys (SI units)
POSITION_INFO_KEYS: tuple[str, ...] = (
    "time", "x", "x_ref", "v_ref", "a_ref", "x_measured", "v", "v_filtered", "position_error",
    "force_measured", "force_true", "force_ref", "force_ref_rate", "force_residual", "friction",
    "friction_est", "p_left", "p_right", "spool", "u_base", "u_residual", "u_applied", "action_clipped",
)
_SLOTS = {
    "time": K.S_T, "x": K.S_X, "x_ref": PL.Y_XD, "v_ref": PL.Y_VD, "a_ref": PL.Y_AD,
    "x_measured": K.S_XM, "v": K.S_V, "v_filtered": K.S_VF, "force_measured": PL.Y_FM,
    "force_ref": PL.Y_FD, "force_ref_rate": PL.Y_DFD, "force_residual": PL.Y_FRES,
    "friction": K.S_FFR, "friction_est": PL.Y_FHAT, "p_left": K.S_PL, "p_right": K.S_PR,
    "u_base": PL.Y_UBASE, "u_residual": PL.Y_URES, "u_applied": PL.Y_UAPP,
}
_SLOT_KEYS = tuple(_SLOTS)
_SLOT_IDX = np.array(list(_SLOTS.values()), dtype=np.intp)


@dataclass(frozen=True)
class PositionConfig:
    """Everything that defines a PneumaticPosition-v0 instance.

    ``base``: the plant preset (:class:`~pneumatic_env.config.EnvConfig`: ``plant`` and
    ``randomize``; its force reference and force-env options are not used).  ``reference``:
    how position references are drawn.  ``frame_skip``: control periods (100 us) per agent
    step.  Reward scale [m]; observation scales in m, m s, m/s, m/s^2, Pa, N.
    """

    base: EnvConfig = field(default_factory=lambda: load_config("paper_rig"))
    reference: PositionTaskSpec = field(default_factory=PositionTaskSpec)
    frame_skip: int = 10
    reward_position_scale: float = 0.005
    action_rate_penalty: float = 0.0
    error_scale: float = 0.01
    integral_scale: float = 0.01
    velocity_scale: float = 1.0
    acceleration_scale: float = 10.0
    pressure_scale: float = 600e3
    force_scale: float = 250.0
    obs_clip: float = 10.0

    def __post_init__(self) -> None:
        if not isinstance(self.base, EnvConfig):
            raise ConfigError("PositionConfig.base must be an EnvConfig (a plant preset)")
        if not isinstance(self.reference, PositionTaskSpec):
            raise ConfigError("PositionConfig.reference must be a PositionTaskSpec")
        v = self.frame_skip
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ConfigError(f"env.frame_skip={v!r}: must be an integer >= 1")
        check_agent_period(v, self.base.plant.control_period)
        for name in ("reward_position_scale", "error_scale", "integral_scale", "velocity_scale",
                     "acceleration_scale", "pressure_scale", "force_scale", "obs_clip"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
                raise ConfigError(f"env.{name}={v!r}: must be a number > 0")
        v = self.action_rate_penalty
        if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 0):
            raise ConfigError(f"env.action_rate_penalty={v!r}: must be a number >= 0")

    @property
    def plant(self) -> PlantParams:
        """The fixed (nominal) plant of the preset."""
        return self.base.plant


_ENV_FIELDS = {f.name for f in dataclasses.fields(PositionConfig)} - {"base", "reference"}


def position_config_from_dict(d: dict[str, Any] | None) -> PositionConfig:
    """From a ``default:`` block: ``preset``, ``plant``, ``randomize``, ``reference``, ``env``."""
    d = dict(d or {})
    bad = set(d) - {"preset", "plant", "randomize", "reference", "env"}
    if bad:
        raise ConfigError(f"position config: unknown section(s) {sorted(bad)}; allowed preset, plant, "
                          "randomize, reference, env")
    base = load_config(d.get("preset", "paper_rig"))
    plant_over = d.get("plant") or {}
    rand_over = d.get("randomize") or {}
    if not isinstance(plant_over, dict) or not isinstance(rand_over, dict):
        raise ConfigError("position config: plant and randomize must be mappings")
    if plant_over or rand_over:
        plant = base.plant.to_dict()
        plant.update(plant_over)
        rand = {k: list(v) for k, v in base.randomize.items()}
        rand.update(rand_over)
        base = config_from_dict({"plant": plant, "randomize": rand})
    env_d = d.get("env") or {}
    if not isinstance(env_d, dict):
        raise ConfigError("position config: env must be a mapping")
    unknown = set(env_d) - _ENV_FIELDS
    if unknown:
        raise ConfigError(f"env: unknown key(s) {sorted(unknown)}; allowed {sorted(_ENV_FIELDS)}")
    return PositionConfig(base=base, reference=PositionTaskSpec.from_dict(d.get("reference")), **env_d)


#: folder of the position presets (``position``, ``position_wide``)
POSITION_CONFIG_DIR = CONFIG_DIR / "position"


def load_position_config(name_or_path: str | Path = "position") -> PositionConfig:
    """Load a position preset (``configs/position/<name>.yaml`` by name, or a path)."""
    path = preset_path(name_or_path, POSITION_CONFIG_DIR, what="position preset")
    try:
        return position_config_from_dict(read_block(path))
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc


def make_position_config(config: str | PositionConfig | dict | None = None, **overrides: Any) -> PositionConfig:
    """Resolve ``config`` (preset name, path, dict block or PositionConfig) and apply overrides."""
    cfg = resolve_config(config, PositionConfig, "position", position_config_from_dict, load_position_config)
    if not overrides:
        return cfg
    kw = split_overrides(overrides, {"plant": _PLANT_NAMES, "env": _ENV_FIELDS},
                         "unknown argument(s) {names}: not a position-env or plant parameter")
    plant_kw, env_kw = kw["plant"], kw["env"]
    base = dataclasses.replace(cfg.base, plant=cfg.base.plant.replace(**plant_kw)) if plant_kw else cfg.base
    return dataclasses.replace(cfg, base=base, **env_kw)


def _make_base(base: Any, nominal: Any) -> Any:
    if base is None:
        return None
    from pneumatic_env.controllers.cascade import Cascade, PidSpool, make_position_controller

    if isinstance(base, Cascade | PidSpool):
        return base
    if isinstance(base, str):
        return make_position_controller(base, nominal)
    raise ConfigError(f"base={base!r}: None, 'cascade', 'cascade_fc', 'pid' or a Cascade/PidSpool")


def position_divergence_reward(cfg: PositionConfig) -> float:
    """Reward of a step whose state diverged: that of the largest error the observation shows.

    ``-(obs_clip * error_scale / reward_position_scale)^2`` (-400 with the defaults), so an
    agent never gains by driving the integrator unstable (the force envs' rule).
    """
    return -((cfg.obs_clip * cfg.error_scale / cfg.reward_position_scale) ** 2)


class PneumaticPositionEnv(TraceLogging, gym.Env):
    """Position tracking with the pneumatic servo actuator (see the module docstring)."""

    _n_log = PL.N_LOG  # its loop's log columns (position_loop.LOG_COLUMNS), for TraceLogging

    metadata = {"render_modes": [], "render_fps": 30}

    def __init__(self, config: str | PositionConfig | dict | None = None, render_mode: str | None = None,
                 base: Any = None, residual_force: float = 20.0, residual_spool: float = 0.2,
                 **overrides: Any) -> None:
        if render_mode is not None:
            raise ConfigError(f"render_mode={render_mode!r}: PneumaticPosition-v0 has no renderer (None)")
        self.config = make_position_config(config, **overrides)
        cfg = self.config
        for name, v in (("residual_force", residual_force), ("residual_spool", residual_spool)):
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"{name}={v!r}: must be a number >= 0")
        if residual_spool > 2.0:
            raise ConfigError(f"residual_spool={residual_spool}: must be in [0, 2] (fraction of u_max)")
        self.render_mode = None
        self.base_controller = _make_base(base, nominal_model(cfg.base))  # the preset's model
        self.residual_force = float(residual_force)
        self.residual_spool = float(residual_spool)
        kind = 0 if self.base_controller is None else int(self.base_controller.kind)
        n_obs = PL.N_OBS_BASE + (3 if kind else 0)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = spaces.Box(-cfg.obs_clip, cfg.obs_clip, (n_obs,), np.float32)
        self.plant = cfg.plant
        self._p = self.plant.to_array()
        self.reference = PositionReference(centre=self.plant.initial_position, amplitude=0.0,
                                           stroke=self.plant.stroke)
        self._r = self.reference.to_array()
        self._s = np.zeros(PL.N_PROW)
        self._noise_rows = noise_rows(cfg.frame_skip)
        self._noise = np.zeros((self._noise_rows, 3))
        self._cfg = PL.loop_config(cfg, kind, self.residual_force, self.residual_spool)
        if self.base_controller is not None:
            self._pn, self._c0, self._pc = self.base_controller.arrays()
        else:
            self._pn, self._c0, self._pc = self._p.copy(), np.zeros(CL.N_CTRL), np.zeros(PL.N_PC)
        self._c = self._c0.copy()
        self._cs = np.zeros(CL.N_CSTATE)
        self._pcs = np.zeros(PL.N_PCS)
        self._obs = np.zeros(n_obs, dtype=np.float32)
        self._steplog = np.empty((0, PL.N_LOG))
        self._tracelog: list[np.ndarray] | None = None
        self._prev_action = 0.0
        self._inv_n = 1.0 / cfg.frame_skip
        self._rw = 1.0 / cfg.reward_position_scale**2
        self._noise_rng: np.random.Generator = np.random.default_rng(0)
        self._diverged = False
        self._last_obs = self._obs.copy()  # the last observation returned (what a diverged step returns)

    # ------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Draw a plant and a reference (``options`` pins them); return the first observation.

        Every option is checked before anything changes: a refused reset raises
        :class:`ConfigError` and leaves the env as it was (plant, reference, arrays, random
        streams not advanced).
        """
        snap = self._snapshot()
        try:
            return self._reset(seed, options)
        except BaseException:
            self._restore(snap)
            raise

    _ARRAYS = ("_p", "_r", "_s", "_noise", "_c", "_cs", "_pcs", "_cfg", "_obs")

    def _snapshot(self) -> dict[str, Any]:
        """What a reset changes: arrays (copies), plant, reference, random streams (their states)."""
        rng = getattr(self, "_np_random", None)
        return {"arrays": {k: getattr(self, k).copy() for k in self._ARRAYS},
                "attrs": {k: getattr(self, k) for k in ("plant", "reference", "_prev_action", "_diverged",
                                                         "_last_obs", "_np_random_seed", "_tracelog")
                          if hasattr(self, k)},
                "rng": (rng, None if rng is None else rng.bit_generator.state),
                "noise_rng": (self._noise_rng, self._noise_rng.bit_generator.state)}

    def _restore(self, snap: dict[str, Any]) -> None:
        for k, v in snap["arrays"].items():
            getattr(self, k)[...] = v  # in place: a vector env's rows are views of its batch
        for k, v in snap["attrs"].items():
            setattr(self, k, v)
        for key, attr in (("rng", "_np_random"), ("noise_rng", "_noise_rng")):
            gen, state = snap[key]
            setattr(self, attr, gen)
            if gen is not None:
                gen.bit_generator.state = state

    def _reset(self, seed: int | None, options: dict[str, Any] | None) -> tuple[np.ndarray, dict[str, Any]]:
        opts = reset_options(options)  # the force envs' reading of the options
        super().reset(seed=seed)
        plant, ref, noise_seed, pinned = opts.plant, opts.reference, opts.noise_seed, opts.pinned
        rng = self.np_random
        if plant is not None:
            plant = plant.replace(**pinned) if pinned else plant
            sample_plant(self.config.base, rng)  # keep the random stream aligned with a draw
        else:
            plant = sample_plant(self.config.base, rng, pinned)
        drawn = sample_position_reference(self.config.reference, rng, plant.stroke,
                                          start=plant.initial_position)
        if ref is None:
            reference = drawn
        elif isinstance(ref, PositionReference):
            reference = ref
        elif isinstance(ref, dict):
            try:
                reference = PositionReference(**{"stroke": plant.stroke, **ref})
            except TypeError as exc:
                raise ConfigError(f"reset options['reference']: {exc}") from exc
        else:
            raise ConfigError("reset options['reference'] must be a PositionReference or a dict")
        lo, hi = reference.bounds()
        if lo < 0.0 or hi > plant.stroke:
            raise ConfigError(f"reset options['reference'] spans [{lo}, {hi}] m: outside the stroke")
        self.plant, self.reference = plant, reference
        self._diverged = False
        self.plant.fill_array(self._p)
        self._r[:] = self.reference.to_array()
        if noise_seed is not None:
            self._noise_rng = np.random.default_rng(int(noise_seed))
        else:
            self._noise_rng = self.np_random
        self._noise[:] = self._noise_rng.standard_normal((self._noise_rows, 3))
        self._c[:] = self._c0
        PL.reset_row(self._s, self._p, self._r, self._noise[0], self._cs, self._pcs)
        self._cfg[PL.Q_K0] = 1
        self._prev_action = 0.0
        if self._tracelog is not None:
            self._tracelog = []
        PL.fill_obs(self._s, self._p, self._cfg, 0.0, self._obs)
        self._has_reset = True
        self._last_obs = self._obs.copy()
        info = self._info(False)
        info["plant"] = self.plant.to_dict()
        info["reference"] = dataclasses.asdict(self.reference)
        return self._obs.copy(), info

    def _refill_noise(self) -> None:
        k0 = int(self._cfg[PL.Q_K0])
        left = self._noise_rows - k0
        self._noise[:left] = self._noise[k0:]
        self._noise[left:] = self._noise_rng.standard_normal((self._noise_rows - left, 3))
        self._cfg[PL.Q_K0] = 0

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold ``action`` for ``frame_skip`` control periods of 100 us."""
        if not getattr(self, "_has_reset", False):
            raise ResetNeeded(f"{type(self).__name__}: call reset() before step() (no plant or reference drawn yet)")
        a, clipped = check_action(action)
        if self._diverged:
            raise DivergenceError(f"the simulation diverged at t = {self._s[K.S_T]:.6g} s; call reset()")
        if self._cfg[PL.Q_K0] + self._cfg[PL.Q_N] > self._noise_rows:
            self._refill_noise()
        sse = PL.step_row(self._s, self._p, self._r, self._noise, a, self._pn, self._c, self._cs, self._pc,
                          self._pcs, self._cfg, self._obs, self._steplog)
        if not (math.isfinite(sse) and row_finite(self._s)):
            return self._diverge(clipped)
        self._last_obs = self._obs.copy()
        da = a - self._prev_action
        reward = -sse * self._inv_n * self._rw - self.config.action_rate_penalty * da * da
        self._prev_action = a
        if self._tracelog is not None:
            self._tracelog.append(self._steplog.copy())
        return self._obs.copy(), float(reward), False, False, self._info(clipped)

    def _diverge(self, clipped: bool) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """End the episode on a non-finite state: the last finite observation, the worst reward."""
        self._diverged = True
        self._obs[:] = self._last_obs
        info = self._info(clipped)
        info["diverged"] = True
        info["plant"] = self.plant.to_dict()
        return self._last_obs.copy(), position_divergence_reward(self.config), True, False, info

    def _info(self, clipped: bool) -> dict[str, Any]:
        s = self._s
        info = dict(zip(_SLOT_KEYS, s.take(_SLOT_IDX).tolist(), strict=True))
        p = self._p
        info["position_error"] = s[K.S_X] - s[PL.Y_XD]
        info["force_true"] = p[K.P_SL] * s[K.S_PL] - p[K.P_SR] * s[K.S_PR]
        info["spool"] = s[K.S_SP] if p[K.P_VORD] > 0 else s[K.S_UCMD]
        info["action_clipped"] = clipped
        return {k: info[k] for k in POSITION_INFO_KEYS}

    def close(self) -> None:
        """Nothing to release for the simulation."""
