"""PneumaticForce-v0: force tracking with a pneumatic cylinder and a proportional servovalve.

## Description
A rodless double-acting cylinder (FESTO DGP-25-500, 0.5 m stroke) driven by a 5/3
proportional servovalve (FESTO MPYE-5) must make its acting force F = S_l P_l - S_r P_r
follow a force reference F_d(t).  The plant is the model of docs/model.md (two chambers with
volume variation, choked/subsonic flow with reversal, polytropic alpha(t), lumped beta(t),
LuGre friction, end stops, load motion, 100 Hz spool dynamics, noisy quantized sensors),
integrated with RK4 at 50 us (2 substeps) inside the paper's 100 us control period.

## Action Space
``Box(-1, 1, (1,), float32)``: the spool command normalised by u_max = 2 mm (-1 <-> 0 V,
0 <-> 5 V valve centred, +1 <-> 10 V).  Positive opens the left chamber to supply.
Out-of-range actions are clipped (``info["action_clipped"]``); a wrong shape, a NaN/inf, a
bool, str or complex action raises :class:`~pneumatic_env.exceptions.ActionError` (a
``ValueError``) and leaves the state untouched.

## Observation Space
``Box(-10, 10, (n,), float32)``, every entry clipped to +-10 (``env.obs_clip``): the ten signals,
then (residual envs) the base slot, the reference preview and the optional entries, in this order.
The layout is defined once, :data:`pneumatic_env.signals.OBSERVATION_SLOTS`;
``env.unwrapped.observation_layout`` gives a config's names, size and indices, and this
table is rendered from it (so is ``docs/model.md``'s):

{observation_table}

All forces are from the *measured* pressures, as on the rig.

## Rewards
``r = -mean_over_step((F - F_d)^2) / reward_force_scale^2 - action_rate_penalty (a - a_prev)^2``
with reward_force_scale = 10 N: -1 per step for a steady 10 N error.

## Starting State
Piston at rest at ``initial_position`` (0.25 m), valve centred, both chambers at
``initial_pressure_*`` (354.5 kPa), LuGre state zero; the plant parameters and the reference
are drawn from the config's ranges with ``self.np_random`` at every reset
(``info["plant"]``, ``info["reference"]`` report them; ``reset(options=...)`` pins them).

## Episode End
Terminated if the simulated state becomes non-finite (the integrator diverged, which the
plant validation's stability limit is there to prevent): that step returns the last finite
observation, the reward of the largest observable error and ``info["diverged"] = True``;
``docs/reliability.md``.  Also terminated (or only penalised) when ``constraints=`` sets limits
on the measured pressures, the position margin to the stops or the force error
(:mod:`pneumatic_env.constraints`; reported in ``info``).  Truncation by ``TimeLimit``: the registered
``max_episode_steps`` is 20000 (2 s at frame_skip = 1); pass ``max_episode_steps`` to
``gymnasium.make`` when you change ``frame_skip``.

## Arguments
``gymnasium.make("PneumaticForce-v0", config="paper_rig" | path | EnvConfig | None,
render_mode=None | "rgb_array", **overrides)``; overrides are ``EnvConfig`` fields
(``frame_skip=10``) or ``PlantParams`` fields (``mass=1.0``).

## Version History
* v0: initial release.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from . import closed_loop as CL
from . import kernel as K
from .config import (
    EnvConfig,
    ReferenceSpec,
    _reference_spec,
    config_from_dict,
    follow_indices,
    load_config,
    resolve_config,
    split_overrides,
)
from .constraints import Constraints, make_constraints
from .exceptions import ActionError, ConfigError, DivergenceError
from .params import PlantParams
from .references import Reference, random_reference
from .rows import noise_rows, refill_noise, reset_arrays
from .signals import NamedSignals, observation_table

if __doc__ is not None:  # the observation table, rendered from its one definition (not under python -OO)
    __doc__ = __doc__.replace("{observation_table}", observation_table(EnvConfig()))

INFO_KEYS = CL.INFO_KEYS  # re-exported: the info layout is defined with its builder, closed_loop.fill_info

__all__ = [
    "PneumaticForceEnv", "make_config", "sample_plant", "draw_plants", "sample_reference", "check_action",
    "resolve_reference", "reset_options", "ResetOptions", "INFO_KEYS",
]

_PLANT_NAMES = {f.name for f in dataclasses.fields(PlantParams)}
_ENV_NAMES = {f.name for f in dataclasses.fields(EnvConfig)} - {"plant", "randomize", "reference"}


def make_config(config: str | EnvConfig | dict | None = None, **overrides: Any) -> EnvConfig:
    """Resolve ``config`` (preset name, path, dict block or EnvConfig) and apply overrides."""
    cfg = resolve_config(config, EnvConfig, "paper_rig", config_from_dict, load_config)
    if not overrides:
        return cfg
    kw = split_overrides(overrides, {"plant": _PLANT_NAMES, "env": _ENV_NAMES | {"randomize", "reference"}},
                         "unknown argument(s) {names}: not an env or plant parameter")
    plant_kw, env_kw = kw["plant"], kw["env"]
    if "reference" in env_kw and isinstance(env_kw["reference"], dict):
        env_kw["reference"] = _reference_spec(env_kw["reference"])
    plant = cfg.plant.replace(**plant_kw) if plant_kw else cfg.plant
    return dataclasses.replace(cfg, plant=plant, **env_kw)


def sample_plant(cfg: EnvConfig, rng: np.random.Generator, pinned: dict[str, Any] | None = None) -> PlantParams:
    """Draw a plant from ``cfg.randomize`` (uniform ranges / choices); ``pinned`` overrides."""
    kw: dict[str, Any] = {}
    for name, rg in cfg.randomize.items():
        if name == "load_mode":
            kw[name] = rg[int(rng.integers(len(rg)))]
        else:
            kw[name] = float(rng.uniform(rg[0], rg[1])) if rg[1] > rg[0] else rg[0]
    if pinned:
        kw.update(pinned)
    plant = cfg.plant.replace(**kw) if kw else cfg.plant
    if plant.initial_position > plant.stroke:
        plant = plant.replace(initial_position=plant.stroke / 2)
    return plant


def draw_plants(config: str | EnvConfig | dict, n: int, seed: int) -> list[PlantParams]:
    """``n`` plants drawn in order from the ``randomize`` block of ``config`` (the one plant set).

    ``config``: a preset name, a YAML path, a config block or an :class:`EnvConfig`.  The
    generator is ``numpy.random.default_rng(seed)`` and plant i is its i-th
    :func:`sample_plant` draw, so the first k plants do not depend on ``n`` (the seeds'
    roles: :mod:`pneumatic_env.seeds`).  Without a ``randomize`` block every plant is the
    config's plant.  The plants must share one control period (a batch steps them together).
    """
    cfg = make_config(config)
    rng = np.random.default_rng(seed)
    plants = [sample_plant(cfg, rng) for _ in range(n)]
    dts = {p.control_period for p in plants}
    if len(dts) > 1:
        raise ConfigError(f"the plants must share one control period, got {sorted(dts)} s")
    return plants


def sample_reference(spec: ReferenceSpec, rng: np.random.Generator) -> Reference:
    """Draw a reference from ``spec``."""
    kind = spec.kinds[int(rng.integers(len(spec.kinds)))] if len(spec.kinds) > 1 else spec.kinds[0]

    def u(r: tuple[float, float]) -> float:
        return float(rng.uniform(r[0], r[1])) if r[1] > r[0] else r[0]

    frange = spec.square_frequency if kind == "square" and spec.square_frequency is not None else spec.frequency
    amp, freq, off = u(spec.amplitude), u(frange), u(spec.offset)
    phase = float(rng.uniform(-math.pi, math.pi)) if spec.random_phase else 0.0
    if kind == "random":
        return random_reference(rng, amp, spec.random_f_max, spec.random_components, off)
    return Reference(kind=kind, amplitude=amp, frequency=freq, offset=off, phase=phase,
                     f1=spec.chirp_f1, duration=spec.chirp_duration, t_step=spec.step_time)


def divergence_reward(cfg: EnvConfig) -> float:
    """Reward of a step whose state diverged: that of the largest error the observation shows.

    ``-(obs_clip * force_scale / reward_force_scale)^2`` (-62500 with the defaults), so an
    agent never gains by driving the integrator unstable.
    """
    return -((cfg.obs_clip * cfg.force_scale / cfg.reward_force_scale) ** 2)


def check_action(action: Any) -> tuple[float, bool]:
    """The action rule shared by the sim and hardware envs: shape (1,) or scalar, finite,
    clipped to [-1, 1].  Returns (action, clipped); raises ActionError otherwise.
    """
    if type(action) is np.ndarray and action.shape == (1,) and action.dtype.kind == "f":
        a = float(action[0])
    else:
        raw = np.asarray(action)
        if raw.dtype.kind not in "fiu":  # bool (True would open the valve fully), str, complex, object
            raise ActionError(f"action {action!r} of type {raw.dtype}: must be a real number (float or int "
                              "array); the state was not advanced")
        arr = raw.astype(np.float64)
        if arr.shape not in ((1,), ()):
            raise ActionError(f"action shape {arr.shape}: expected (1,) (the normalised spool command)")
        a = float(arr.reshape(-1)[0])
    if not math.isfinite(a):
        raise ActionError(f"action {a!r} is not finite; the state was not advanced")
    if a > 1.0:
        return 1.0, True
    if a < -1.0:
        return -1.0, True
    return a, False


def resolve_reference(ref: Reference | dict | None, drawn: Reference | None = None) -> Reference | None:
    """``reset(options={"reference": ...})``: a Reference, a dict of its fields, or None
    (take ``drawn``, the config's random draw, which is made either way to keep the stream).
    """
    if ref is None:
        return drawn
    if isinstance(ref, Reference):
        return ref
    if isinstance(ref, dict):
        try:
            return Reference(**ref)
        except TypeError as exc:
            raise ConfigError(f"reset options['reference']: {exc}") from exc
    raise ConfigError("reset options['reference'] must be a Reference or a dict")


@dataclasses.dataclass
class ResetOptions:
    """The parsed ``reset(options=...)`` of an env (:func:`reset_options`).

    Single env: ``plant`` (PlantParams or None), ``reference`` (as given: resolve it with
    :func:`resolve_reference` or the env's own resolver), ``noise_seed`` (int or None),
    ``pinned`` (PlantParams field -> value).  Vector env: each of these holds one value per
    sub-env being reset (lists; ``pinned`` a dict of lists).
    """

    plant: Any = None
    reference: Any = None
    noise_seed: Any = None
    pinned: dict[str, Any] = dataclasses.field(default_factory=dict)


def _per_env(name: str, value: Any, n: int, idx: Any) -> list[Any]:
    """``value`` for every reset sub-env: a sequence of length ``n`` gives one per sub-env."""
    if isinstance(value, list | tuple | np.ndarray):
        if len(value) != n:
            raise ConfigError(
                f"reset options[{name!r}]: a sequence must have one value per sub-env "
                f"(num_envs={n}), got {len(value)}"
            )
        return [value[i] for i in idx]
    return [value] * len(idx)


def reset_options(options: dict[str, Any] | None, *, num_envs: int | None = None, idx: Any = None,
                  rig: bool = False) -> ResetOptions:
    """Parse and check ``reset(options=...)``; the one reading of reset options of every env.

    Keys: any PlantParams field (pins it), ``"plant"`` (a PlantParams), ``"reference"``,
    ``"noise_seed"`` (an int).  ``num_envs``/``idx``: a vector env resetting sub-envs ``idx``
    (each value may then be a sequence of ``num_envs`` values, one per sub-env); ``rig``: the
    hardware env, where plant keys are refused (a rig's plant cannot be set).  Raises
    :class:`~pneumatic_env.exceptions.ConfigError` on an unknown key or a wrong type before
    anything is drawn, so a refused reset leaves the env as it was.
    """
    opts = dict(options or {})
    plant = opts.pop("plant", None) if not rig else None
    ref = opts.pop("reference", None)
    noise_seed = opts.pop("noise_seed", None)
    pinned = {} if rig else {k: opts.pop(k) for k in list(opts) if k in _PLANT_NAMES}
    if opts:
        if rig:
            raise ConfigError(f"reset options: unknown or rig-impossible key(s) {sorted(opts)} "
                              "(a rig's plant parameters cannot be set)")
        raise ConfigError(f"reset options: unknown key(s) {sorted(opts)}")
    each = "" if num_envs is None else " (or one per sub-env)"
    if num_envs is None:
        out = ResetOptions(plant, ref, noise_seed, pinned)
        plants, seeds = [plant], [noise_seed]
    else:
        def spread(name: str, value: Any) -> list[Any]:
            return _per_env(name, value, num_envs, idx) if value is not None else [None] * len(idx)

        out = ResetOptions(spread("plant", plant), spread("reference", ref), spread("noise_seed", noise_seed),
                           {k: _per_env(k, v, num_envs, idx) for k, v in pinned.items()})
        plants, seeds = out.plant, out.noise_seed
    for pl in plants:
        if pl is not None and not isinstance(pl, PlantParams):
            raise ConfigError(f"reset options['plant'] must be a PlantParams{each}")
    for ns in seeds:
        if ns is not None and (isinstance(ns, bool) or not isinstance(ns, int | np.integer)):
            raise ConfigError(f"reset options['noise_seed']={ns!r}: must be an int{each}")
        if ns is not None and not 0 <= int(ns) < 2**63:
            raise ConfigError(f"reset options['noise_seed']={ns!r}: must be an int in [0, 2**63){each} "
                              "(numpy's generators take no negative seed)")
    return out


class TraceLogging:
    """``set_trace_logging`` / ``trace_log``: a record of every 100 us control period.

    For an env whose step has its loop log each control period into ``self._steplog``
    (``_n_log`` columns: the loop's ``LOG_COLUMNS``, SI units) and appends a copy to
    ``self._tracelog`` while recording; the force envs and the position env share it.
    """

    #: columns of the loop's log (closed_loop.LOG_COLUMNS; position_loop's for the position env)
    _n_log: int = CL.N_LOG
    _steplog: np.ndarray
    _tracelog: list[np.ndarray] | None
    config: Any

    def set_trace_logging(self, enabled: bool = True) -> None:
        """Record every 100 us control period (columns ``LOG_COLUMNS`` of the env's loop, SI units).

        Costs a copy per step; :meth:`trace_log` returns the record since the last reset.
        """
        if enabled:
            self._steplog = np.zeros((self.config.frame_skip, self._n_log))
            self._tracelog = []
        else:
            self._steplog = np.empty((0, self._n_log))
            self._tracelog = None

    def trace_log(self) -> np.ndarray:
        """The recorded control periods since the last reset, shape (n, len(LOG_COLUMNS))."""
        if self._tracelog is None:
            raise RuntimeError("trace logging is off: call set_trace_logging(True) before reset()")
        if not self._tracelog:
            return np.zeros((0, self._n_log))
        return np.concatenate(self._tracelog)


class PneumaticForceEnv(TraceLogging, NamedSignals, gym.Env):
    """Force tracking with a pneumatic servo actuator (see the module docstring).

    ``observation_names``, ``observation_units``, ``observation_spec`` and ``dt`` (the agent
    period [s]) come from :class:`~pneumatic_env.signals.NamedSignals`.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    #: base controller code of the fast loop (0: none); the residual env sets 1 or 2.
    _base_kind: int = 0

    def __init__(self, config: str | EnvConfig | dict | None = None,
                 render_mode: str | None = None, constraints: Constraints | dict | None = None,
                 **overrides: Any) -> None:
        self.config = make_config(config, **overrides)
        self.set_constraints(constraints)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode={render_mode!r}: must be None or 'rgb_array'")
        self.render_mode = render_mode
        cfg = self.config
        n_obs = self.observation_layout.size
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = spaces.Box(-cfg.obs_clip, cfg.obs_clip, (n_obs,), np.float32)
        self._s = np.zeros(CL.N_ROW)
        self.plant = cfg.plant
        self._p = self.plant.to_array()
        self.reference = Reference()
        self._r = self.reference.to_array()
        self._noise_rows = noise_rows(cfg.frame_skip)
        self._noise = np.zeros((self._noise_rows, 3))
        self._cfg = CL.loop_config(cfg, self._base_kind, **self._residual_settings())
        self._pn, self._c = self._controller_arrays()
        self._pn = np.array(self._pn, dtype=np.float64)  # own copy: nominal_follows writes into it
        self._follow = follow_indices(cfg.nominal_follows)
        self._cs = np.zeros(CL.N_CSTATE)
        self._obs = np.zeros(n_obs, dtype=np.float32)
        self._steplog = np.empty((0, CL.N_LOG))
        self._tracelog: list[np.ndarray] | None = None
        self._prev_action = 0.0
        self._inv_n, self._rw, self._pen = CL.reward_weights(cfg)
        self._infobuf = np.empty(CL.N_INFO)
        self._trace: deque[tuple[float, ...]] = deque(maxlen=2000)
        self._noise_rng: np.random.Generator = np.random.default_rng(0)
        self._diverged = self._has_reset = False  # step() before the first reset() is refused
        self._last_obs = self._obs.copy()  # the last observation returned (what a diverged step returns)

    # ------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Draw a plant and a reference (``options`` pins them), return the first observation.

        ``options`` keys: any PlantParams field (pins it), ``"plant"`` (a PlantParams,
        replaces the draw), ``"reference"`` (a Reference or a dict of Reference fields),
        ``"noise_seed"`` (an int: sensor noise from ``numpy.random.default_rng(noise_seed)``,
        the same stream as :func:`pneumatic_env.rollout.simulate` with that seed, so a policy
        and the classical controllers can be compared on identical noise).
        """
        opts = reset_options(options)
        plant, pinned, noise_seed = opts.plant, opts.pinned, opts.noise_seed
        ref = resolve_reference(opts.reference)  # checked before anything is drawn
        saved_rng = (self._np_random, self._np_random_seed,
                     self._np_random.bit_generator.state if self._np_random is not None else None)
        super().reset(seed=seed)
        rng = self.np_random
        try:
            if plant is not None:
                new_plant = plant.replace(**pinned) if pinned else plant
                sample_plant(self.config, rng)  # keep the random stream aligned with a draw
            else:
                new_plant = sample_plant(self.config, rng, pinned)
            new_ref = resolve_reference(ref, sample_reference(self.config.reference, rng))
        except Exception:
            self._np_random, self._np_random_seed, state = saved_rng  # the draws did not happen
            if self._np_random is not None and state is not None:
                self._np_random.bit_generator.state = state
            raise
        self.plant, self.reference = new_plant, new_ref
        self._diverged = False
        if noise_seed is not None:
            self._noise_rng = np.random.default_rng(int(noise_seed))
        else:
            self._noise_rng = self.np_random
        # the row's arrays, reset as any row is (pneumatic_env.rows; env.nominal_follows: the
        # model takes those fields from the plant)
        reset_arrays(self.plant, self.reference, self._noise_rng, self._s, self._p, self._r, self._pn,
                     self._follow, self._noise, self._cs, self._cfg, self._obs)
        self._prev_action = 0.0
        self._trace.clear()
        if self._tracelog is not None:
            self._tracelog = []
        self._has_reset = True
        info = self._info(False)
        info["plant"] = self.plant.to_dict()
        info["reference"] = dataclasses.asdict(self.reference)
        self._last_obs = self._obs.copy()
        return self._last_obs.copy(), info

    # ---- hooks of the residual env (pneumatic_env.residual) -----------------------------------
    def _residual_settings(self) -> dict[str, Any]:
        """Keyword arguments of :func:`closed_loop.loop_config` for the residual (none here)."""
        return {}

    def _controller_arrays(self) -> tuple[Any, Any]:
        """(nominal plant vector, controller vector) of the base controller (none here)."""
        return self._p.copy(), np.zeros(CL.N_CTRL)

    def _refill_noise(self) -> None:
        refill_noise(self._noise, self._cfg, self._noise_rng)  # one continuous stream

    # ------------------------------------------------------------------------------------
    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold ``action`` for ``frame_skip`` control periods of 100 us."""
        if not self._has_reset:
            raise ResetNeeded(f"{type(self).__name__}: call reset() before step() (no plant or reference drawn yet)")
        a, clipped = check_action(action)
        if self._cfg[CL.G_K0] + self._cfg[CL.G_N] > self._noise_rows:
            self._refill_noise()
        if self._diverged:
            raise DivergenceError(f"the simulation diverged at t = {self._s[K.S_T]:.6g} s; call reset()")
        sse = CL.step_row_checked(self._s, self._p, self._r, self._noise, a, self._pn, self._c,
                                  self._cs, self._cfg, self._obs, self._steplog)
        if not math.isfinite(sse):  # NaN if the state went non-finite
            return self._diverge(clipped)
        if self._tracelog is not None:
            self._tracelog.append(self._steplog.copy())
        da = a - self._prev_action
        reward = CL.step_reward(sse, self._inv_n, self._rw, self._pen, da)
        self._prev_action = a
        if self.render_mode is not None:
            s = self._s
            self._trace.append((s[K.S_T], s[CL.X_FM], s[CL.X_FD], s[CL.X_UAPP], s[K.S_PL], s[K.S_PR]))
        self._last_obs = self._obs.copy()
        info = self._info(clipped)
        terminated = False
        if self.constraints is not None:
            terminated, pen = self.constraints.apply(info, self.plant.stroke)
            reward -= pen
        return self._last_obs, reward, terminated, False, info

    def set_constraints(self, constraints: Constraints | dict | None) -> None:
        """Set (or, with None, remove) the constraint/termination options from the next step."""
        self.constraints = make_constraints(constraints)

    def _diverge(self, clipped: bool) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """End the episode on a non-finite state: the last finite observation, the worst reward."""
        self._diverged = True
        prev_obs = self._last_obs.copy()
        self._obs[:] = prev_obs
        info = self._info(clipped)
        info["diverged"] = True
        info["plant"] = self.plant.to_dict()
        return prev_obs, divergence_reward(self.config), True, False, info

    def _info(self, clipped: bool) -> dict[str, Any]:
        return CL.info_dict(self._s, self._p, clipped, self._infobuf)

    # ------------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """An RGB picture of the recent trace: force vs reference, spool command, pressures."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        renderer = getattr(self, "_renderer", None)
        if renderer is None:  # one figure per env, redrawn each frame (plotting.TraceRenderer)
            from .plotting import TraceRenderer

            renderer = self._renderer = TraceRenderer()
        return renderer.render(np.array(self._trace).reshape(-1, 6), self.plant.spool_max)

    def close(self) -> None:
        """Nothing to release for the simulation."""
