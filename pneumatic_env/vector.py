"""PneumaticForce-v0 as a native batched vector env: one numba kernel steps all N plants.

``gymnasium.make_vec("PneumaticForce-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds :class:`PneumaticForceVectorEnv`.  Each sub-env ``i`` is, step for step and bit for
bit, the single env ``gymnasium.make("PneumaticForce-v0")`` (with its ``TimeLimit``) that a
:class:`gymnasium.vector.SyncVectorEnv` would hold: its own plant and reference drawn at
every reset from the config's ranges, its own sensor-noise stream, the same observation,
reward, truncation and ``info``.  The work per step is one call of a jitted kernel that runs
:func:`pneumatic_env.closed_loop.step_row` for every plant (``prange``: parallel over cores),
computes the rewards, counts the steps for truncation and fills the ``info`` arrays; Python
only draws random numbers (the plant/reference draws at a reset, a block of sensor noise
every ~4096 control periods).

## Seeding (how sub-env ``i`` maps to a single env)
``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (``reset(seed=[s_0, ..., s_N-1])`` gives
each its own), exactly like ``SyncVectorEnv``; each sub-env then keeps its own
``numpy.random.Generator`` (``gymnasium.utils.seeding.np_random(s + i)``, the one
``Env.reset(seed=s + i)`` makes) across autoresets.  From that generator, in the single env's
order, a reset draws the plant (:func:`~pneumatic_env.env.sample_plant`), the reference
(:func:`~pneumatic_env.env.sample_reference`) and a block of sensor noise; later noise blocks
are drawn from the same stream when the block runs out.  So sub-env ``i`` of
``reset(seed=s)`` equals ``gymnasium.make("PneumaticForce-v0").reset(seed=s + i)`` followed
by the same actions, through any number of episodes.  ``reset(seed=None)`` keeps the
generators (fresh random ones the first time).

## Reset options
As for the single env, applied to every sub-env being reset: any ``PlantParams`` field (pins
it), ``"plant"`` (a ``PlantParams``), ``"reference"`` (a ``Reference`` or a dict of its
fields), ``"noise_seed"`` (int: sensor noise from ``numpy.random.default_rng(noise_seed)``,
the same in every sub-env, as SyncVectorEnv would pass it).  Each of these may also be a
list/tuple/array of ``num_envs`` values, one per sub-env (``noise_seed=[k_0, ..., k_N-1]``).
``"reset_mask"``: a bool array of shape (num_envs,) resets only those sub-envs (Gymnasium's
partial reset).  Options apply to that reset only; autoresets use none.

## Termination
A diverged (non-finite) sub-env terminates (``info["diverged"]``, ``docs/reliability.md``);
``constraints=`` (:mod:`pneumatic_env.constraints`, as on the single env)
terminates or penalises sub-envs whose measured signals leave the limits, and adds
``constraint_violated``, ``constraint_violations``, ``constraint_penalty`` to ``info``.  A
terminated sub-env is autoreset like a truncated one.

## Autoreset
``autoreset_mode`` (``metadata["autoreset_mode"]``) is Gymnasium's default
``AutoresetMode.NEXT_STEP``: the step that truncates a sub-env returns its last observation
with ``truncated[i] = True``; the next ``step`` ignores ``actions[i]``, resets it and returns
its first observation with reward 0 and ``terminated = truncated = False``.
``"same_step"`` resets in the step that truncates, with ``info["final_obs"]`` and
``info["final_info"]`` (what the stable-baselines3 adapter :mod:`agents.sb3_vec` uses);
``"disabled"`` leaves resets to ``reset(options={"reset_mask": mask})``.

## Info
Gymnasium's vector convention: a dict of arrays of length N with a boolean mask ``"_key"`` per
key.  Every step fills the single env's :data:`~pneumatic_env.env.INFO_KEYS` for all
sub-envs (float64 arrays in SI units, ``action_clipped`` bool), written by the kernel; one
read-only all-True mask array is shared by the keys of a step.  A sub-env that was (auto)reset
in the step also reports ``"plant"`` and ``"reference"`` (dicts of arrays, masked to the reset
sub-envs), as the single env's reset does.  ``step_info=False`` returns ``{}`` instead
(``final_obs`` is still given in same-step mode) and saves the info arrays.

## Memory
Each sub-env holds a (4096, 3) float64 noise block (96 KiB, the single env's), so 1024 envs
take about 100 MB.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import closed_loop as CL
from . import kernel as K
from .config import EnvConfig, follow_indices
from .constraints import apply_batch, make_constraints
from .env import (
    INFO_KEYS,
    divergence_reward,
    make_config,
    reset_options,
    resolve_reference,
    sample_plant,
    sample_reference,
)
from .exceptions import ActionError, ConfigError
from .params import N_PARAMS, PlantParams
from .references import N_REF, Reference
from .rows import noise_rows
from .signals import NamedSignals
from .vector_kernels import batched_dict, prepare_actions, reset_rows

__all__ = ["PneumaticForceVectorEnv", "INFO_FLOAT_KEYS", "PARALLEL_MIN_ENVS"]

# Numba's default threading layer here is OpenMP, whose idle threads spin between parallel
# regions.  A vector env launches one short region per step, so on a 2-core machine shared
# with other processes the spinning thread burns the second core (measured: 115 us of CPU
# per env-step at N = 64 instead of ~3 us, 20x slower than serial).  Sleeping idle threads
# avoid that.  Only a default: an OMP_WAIT_POLICY you set wins, and it acts only if no
# OpenMP runtime has started in this process yet.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

#: The float info keys the kernel writes, in row order of the info array (re-exported from
#: :mod:`pneumatic_env.closed_loop`, where :func:`~pneumatic_env.closed_loop.fill_info` writes them).
INFO_FLOAT_KEYS: tuple[str, ...] = CL.INFO_FLOAT_KEYS
N_INFO = CL.N_INFO
#: Below this many sub-envs the serial kernel is used (a parallel region costs ~10 us).
PARALLEL_MIN_ENVS = 8


def _autoreset_mode(value: AutoresetMode | str) -> AutoresetMode:
    """``AutoresetMode`` from an enum member or a name ("next_step", "NextStep", ...)."""
    if isinstance(value, AutoresetMode):
        return value
    if isinstance(value, str):
        key = value.replace("_", "").replace("-", "").lower()
        for m in AutoresetMode:
            if m.value.lower() == key:
                return m
    raise ConfigError(
        f"autoreset_mode={value!r}: must be 'next_step', 'same_step', 'disabled' or an AutoresetMode"
    )


class PneumaticForceVectorEnv(NamedSignals, VectorEnv):
    """N independent PneumaticForce-v0 plants stepped by one jitted kernel.

    Arguments: ``num_envs``; ``config`` and ``**overrides`` as for PneumaticForce-v0
    (:func:`pneumatic_env.env.make_config`); ``max_episode_steps`` (the single env's
    ``TimeLimit``: 20000 as registered; ``None`` never truncates); ``autoreset_mode``
    (``"next_step"``, ``"same_step"``, ``"disabled"`` or an ``AutoresetMode``); ``step_info``
    (fill ``info`` every step); ``parallel`` (``None``: the parallel kernel from
    :data:`PARALLEL_MIN_ENVS` sub-envs on); ``render_mode`` (only ``None``: render a single
    env instead).  See the module docstring for seeding, options, autoreset and info.

    Attributes: ``observation_names``, ``observation_units``, ``dt`` (agent period [s]) as on
    the single env (one sub-env's layout); ``plants`` and ``references`` (lists, the current draw of each sub-env),
    ``config`` (the :class:`EnvConfig`), ``elapsed_steps`` (int64 array, steps since each
    sub-env's reset).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    #: base controller code of the fast loop (0: none); the residual vector env sets 1 or 2.
    _base_kind: int = 0

    def __init__(self, num_envs: int = 1, config: str | EnvConfig | dict | None = None, *,
                 max_episode_steps: int | None = 20000,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 step_info: bool = True, parallel: bool | None = None,
                 render_mode: str | None = None, constraints: Any = None, **overrides: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ConfigError(f"num_envs={num_envs!r}: must be an integer >= 1")
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, int | np.integer)
            or max_episode_steps < 1
        ):
            raise ConfigError(f"max_episode_steps={max_episode_steps!r}: must be an integer >= 1 or None")
        mode = _autoreset_mode(autoreset_mode)
        if render_mode is not None:
            raise ConfigError(
                f"render_mode={render_mode!r}: the vector env does not render; "
                "use gymnasium.make('PneumaticForce-v0', render_mode='rgb_array') for pictures"
            )
        self.config = make_config(config, **overrides)
        self.constraints = make_constraints(constraints)  # pneumatic_env.constraints; None: off
        cfg = self.config
        n = int(num_envs)
        self.num_envs = n
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = None
        self.step_info = bool(step_info)
        self._parallel = (n >= PARALLEL_MIN_ENVS) if parallel is None else bool(parallel)
        self._kernel = CL.step_rows if self._parallel else CL.step_rows_serial

        n_obs = CL.obs_size(cfg, bool(self._base_kind))
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.single_observation_space = spaces.Box(-cfg.obs_clip, cfg.obs_clip, (n_obs,), np.float32)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)

        self.plants: list[PlantParams] = [cfg.plant] * n
        self.references: list[Reference] = [Reference()] * n
        self._s = np.zeros((n, CL.N_ROW))
        self._p = np.tile(cfg.plant.to_array(), (n, 1))
        self._r = np.tile(Reference().to_array(), (n, 1))
        assert self._p.shape[1] == N_PARAMS and self._r.shape[1] == N_REF
        # same block size as the single env, so the random streams stay aligned across resets
        self._noise_rows = noise_rows(cfg.frame_skip)
        self._noise = np.zeros((n, self._noise_rows, 3))
        self._cfg = np.tile(CL.loop_config(cfg, self._base_kind, **self._residual_settings()), (n, 1))
        pn, c = self._controller_arrays()
        self._pn = np.tile(pn, (n, 1))
        self._follow = follow_indices(cfg.nominal_follows)
        self._c = np.tile(c, (n, 1))
        self._cs = np.zeros((n, CL.N_CSTATE))
        self._obs = np.zeros((n, n_obs), dtype=np.float32)
        self._prev = np.zeros(n)
        self.elapsed_steps = np.zeros(n, dtype=np.int64)
        self._done = np.zeros(n, dtype=np.bool_)
        self._all = np.ones(n, dtype=np.bool_)
        self._none = np.zeros(n, dtype=np.bool_)
        self._refill_pending = False
        self._mask_keys = ["_" + k for k in INFO_KEYS]
        self._noinfo = np.zeros((0, n))
        self._inv_n, self._rw, self._pen = CL.reward_weights(cfg)
        self._obsprev = np.zeros_like(self._obs)
        self._div_rew = divergence_reward(cfg)
        self._nolog = CL.no_log(n)
        self._w = np.zeros(CL.N_W)  # the env's bookkeeping in the one batch loop (closed_loop.step_rows)
        self._w[[CL.W_MAXSTEPS, CL.W_INVN, CL.W_RW, CL.W_PEN, CL.W_DIVREW]] = (
            self.max_episode_steps or 0, self._inv_n, self._rw, self._pen, self._div_rew)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._seeds: list[int | None] = [None] * n
        self._noise_rngs: list[np.random.Generator] = [np.random.default_rng(0)] * n
        self._has_reset = False

    # ---- hooks of the residual vector env (pneumatic_env.residual) ------------------------------
    def _residual_settings(self) -> dict[str, Any]:
        """Keyword arguments of :func:`closed_loop.loop_config` for the residual (none here)."""
        return {}

    def _controller_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(nominal plant vector, controller vector) of the base controller (none here)."""
        return self.config.plant.to_array(), np.zeros(CL.N_CTRL)

    # ------------------------------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env (or those of ``options["reset_mask"]``); see the module docstring.

        Returns the (N, obs_dim) float32 observations and the info dict (masked to the reset
        sub-envs).
        """
        n = self.num_envs
        opts = dict(options or {})
        mask = opts.pop("reset_mask", None)
        if mask is None:
            idx = np.arange(n)
            rmask = self._all.copy()
        else:
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
                raise ConfigError(
                    f"reset options['reset_mask'] must be a bool numpy array of shape ({n},)"
                )
            if not mask.any():
                raise ConfigError("reset options['reset_mask'] has no True entry: nothing to reset")
            idx = np.flatnonzero(mask)
            rmask = mask.copy()
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ConfigError(f"reset seed list: one seed per sub-env (num_envs={n}), got {len(seeds)}")
        info_arr = np.zeros((N_INFO, n)) if self.step_info else self._noinfo
        records = self._reset_envs(idx, seeds, opts, info_arr)
        self._done[idx] = False
        self._has_reset = True
        self._refill_pending = True  # recomputed at the next step
        rmask.flags.writeable = False
        info = self._info(info_arr, np.zeros(n, dtype=np.bool_), rmask)
        self._add_reset_info(info, idx, records, rmask)
        return self._obs.copy(), info

    def _reset_envs(self, idx: np.ndarray, seeds: list[int | None], opts: dict[str, Any],
                    info_arr: np.ndarray) -> list[tuple[PlantParams, Reference]]:
        """Draw plants, references and noise for sub-envs ``idx`` and reset their rows."""
        parsed = reset_options(opts, num_envs=self.num_envs, idx=idx)
        plants, nseeds, pins = parsed.plant, parsed.noise_seed, parsed.pinned
        refs = [resolve_reference(r) for r in parsed.reference]

        records: list[tuple[PlantParams, Reference]] = []
        cfg = self.config
        # phase 1: every sub-env's draw, on saved generator states, nothing of the env changed;
        # a refused option (e.g. a pin that makes sub-env 2's drawn plant invalid) restores the
        # generators and raises, so no sub-env is left half reset
        saved = [(self._rngs[i], self._seeds[i], self._rngs[i].bit_generator.state if self._rngs[i] is not None
                  else None) for i in idx]
        new_rngs: list[tuple[np.random.Generator, int | None]] = []
        try:
            for j, i in enumerate(idx):
                if seeds[i] is not None or self._rngs[i] is None:
                    rng, sd = seeding.np_random(seeds[i])
                else:
                    rng, sd = self._rngs[i], self._seeds[i]
                assert rng is not None
                new_rngs.append((rng, sd))
                pin = {k: v[j] for k, v in pins.items()}
                # the single env's draw order: plant, reference, noise
                if plants[j] is not None:
                    plant = plants[j].replace(**pin) if pin else plants[j]
                    sample_plant(cfg, rng)  # keep the random stream aligned with a draw
                else:
                    plant = sample_plant(cfg, rng, pin)
                drawn = sample_reference(cfg.reference, rng)
                records.append((plant, drawn if refs[j] is None else refs[j]))
        except Exception:
            for (g, _, state) in saved:
                if g is not None and state is not None:
                    g.bit_generator.state = state
            raise
        # phase 2: apply
        for j, i in enumerate(idx):
            rng, sd = new_rngs[j]
            self._rngs[i], self._seeds[i] = rng, sd
            plant, ref = records[j]
            plant.fill_array(self._p[i])
            self._pn[i, self._follow] = self._p[i, self._follow]  # env.nominal_follows
            self._r[i] = ref.to_array()
            nrng = rng if nseeds[j] is None else np.random.default_rng(int(nseeds[j]))
            nrng.standard_normal(out=self._noise[i])
            self._noise_rngs[i] = nrng
            self.plants[i] = plant
            self.references[i] = ref
        reset_rows(self._s, self._p, self._r, self._noise, self._cs, self._cfg, self._obs,
                    self._prev, self.elapsed_steps, np.ascontiguousarray(idx, dtype=np.int64), info_arr)
        return records

    def _refill_noise(self, idx: np.ndarray) -> None:
        # as PneumaticForceEnv._refill_noise: one continuous stream per sub-env
        rows = self._noise_rows
        k0s = self._cfg[idx, CL.G_K0].astype(np.int64)
        for i, k0 in zip(idx, k0s, strict=True):
            left = rows - k0
            block = self._noise[i]
            block[:left] = block[k0:]
            self._noise_rngs[i].standard_normal(out=block[left:])
            self._cfg[i, CL.G_K0] = 0.0

    # ------------------------------------------------------------------------------------
    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Hold ``actions[i]`` (shape (N, 1) or (N,), in [-1, 1]) on sub-env ``i`` for one step.

        Returns observations (N, obs_dim) float32, rewards (N,) float64, terminated and
        truncated (N,) bool, and the info dict.
        """
        if not self._has_reset:
            raise ResetNeeded("PneumaticForceVectorEnv: call reset() before step()")
        n = self.num_envs
        if self.autoreset_mode == AutoresetMode.DISABLED and self._done.any():
            raise ResetNeeded(
                f"sub-env(s) {np.flatnonzero(self._done).tolist()} finished; with autoreset "
                "disabled, reset them with reset(options={'reset_mask': mask})"
            )
        next_step = self.autoreset_mode == AutoresetMode.NEXT_STEP
        a, clipped = self._check_actions(actions, self._done if next_step else self._none)
        rew = np.zeros(n)
        trunc = np.zeros(n, dtype=np.bool_)
        term = np.zeros(n, dtype=np.bool_)
        info_arr = np.empty((N_INFO, n)) if self.step_info else self._noinfo
        records: list[tuple[PlantParams, Reference]] = []
        reset_idx = np.flatnonzero(self._done) if next_step and self._done.any() else None
        if reset_idx is not None:
            records = self._reset_envs(reset_idx, [None] * n, {}, info_arr)
            clipped[reset_idx] = False
            active = ~self._done
        else:
            active = self._all
        if self._refill_pending:
            need = self._cfg[:, CL.G_K0] + self._cfg[:, CL.G_N] > self._noise_rows
            self._refill_noise(np.flatnonzero(need & active))
        self._refill_pending = self._kernel(
            self._s, self._p, self._r, self._noise, CL.NO_I, a.reshape(n, 1), self._pn, self._c, self._cs,
            self._cfg, self._obs, CL.NO_F, self._nolog, CL.NO_I, 0, CL.NO_ACC, 0, active, self._w,
            self._prev, self.elapsed_steps, rew, trunc, term, info_arr, self._obsprev) > 0
        # terminated by a diverged (non-finite) state (info["diverged"]) or by constraints
        diverged = term.copy() if term.any() else None
        info = self._info(info_arr, clipped, None)
        if diverged is not None:
            info["diverged"], info["_diverged"] = diverged, self._readonly_mask(np.flatnonzero(diverged))
        if self.constraints is not None:
            ok = active if diverged is None else active & ~diverged
            apply_batch(self.constraints, self._s, self._p[:, K.P_L], ok, rew, term,
                        info if self.step_info else None)
        done = trunc | term
        if records:
            self._add_reset_info(info, reset_idx, records, self._readonly_mask(reset_idx))
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            didx = np.flatnonzero(done)
            dmask = self._readonly_mask(didx)
            final_obs = np.full(n, None, dtype=object)
            for i in didx:
                final_obs[i] = self._obs[i].copy()
            final_info: dict[str, Any] = {}
            if self.step_info:
                final_info = {k: (v.copy() if not k.startswith("_") else dmask) for k, v in info.items()
                              if k in INFO_KEYS or k[1:] in INFO_KEYS}
            recs = self._reset_envs(didx, [None] * n, {}, info_arr)
            if self.step_info:
                info["action_clipped"] = clipped.copy()
                info["action_clipped"][didx] = False
            info["final_obs"], info["_final_obs"] = final_obs, dmask
            info["final_info"], info["_final_info"] = final_info, dmask
            self._add_reset_info(info, didx, recs, dmask)
        else:
            self._done = done.copy()
        return self._obs.copy(), rew, term, trunc, info

    def _readonly_mask(self, idx: np.ndarray) -> np.ndarray:
        m = np.zeros(self.num_envs, dtype=np.bool_)
        m[idx] = True
        m.flags.writeable = False
        return m

    def _check_actions(self, actions: Any, skip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = self.num_envs
        if type(actions) is np.ndarray and actions.dtype.kind == "f":
            arr = actions
        else:
            try:
                raw = np.asarray(actions)
            except (TypeError, ValueError) as exc:
                raise ActionError(f"actions {actions!r}: not a numeric array ({exc})") from exc
            if raw.dtype.kind not in "fiu":  # bool, str, complex, object: refused, not converted
                raise ActionError(f"actions of type {raw.dtype}: must be real numbers (a float or int array)")
            arr = raw.astype(np.float64)
        if arr.shape == (n, 1):
            arr = arr[:, 0]
        elif arr.shape != (n,):
            raise ActionError(f"actions shape {arr.shape}: expected ({n}, 1) (one normalised spool command per sub-env)")
        a = np.empty(n)
        clipped = np.empty(n, dtype=np.bool_)
        bad = prepare_actions(arr, skip, a, clipped)
        if bad >= 0:
            raise ActionError(
                f"actions of sub-env(s) {[bad]} (and maybe others) are not finite; the state was not advanced"
                if n > 1 else f"action {arr[bad]!r} is not finite; the state was not advanced"
            )
        return a, clipped

    def _info(self, info_arr: np.ndarray, clipped: np.ndarray, mask: np.ndarray | None) -> dict[str, Any]:
        if not self.step_info:
            return {}
        if mask is None:
            mask = self._all.copy()
            mask.flags.writeable = False
        info: dict[str, Any] = dict(zip(INFO_FLOAT_KEYS, info_arr, strict=True))
        info["action_clipped"] = clipped
        info.update(dict.fromkeys(self._mask_keys, mask))
        return info

    def _add_reset_info(self, info: dict[str, Any], idx: np.ndarray,
                        records: list[tuple[PlantParams, Reference]], mask: np.ndarray) -> None:
        if not self.step_info or not records:
            return
        n = self.num_envs
        plants = [p.to_dict() for p, _ in records]
        refs = [dataclasses.asdict(r) for _, r in records]
        for key, recs in (("plant", plants), ("reference", refs)):
            sub = batched_dict(recs, idx, n, mask)
            if key in info:  # same-step mode: a next-step reset cannot coincide, but be safe
                for k, v in sub.items():
                    if not k.startswith("_"):
                        info[key][k][idx] = v[idx]
                        info[key]["_" + k] = info[key]["_" + k] | mask
                info["_" + key] = info["_" + key] | mask
            else:
                info[key] = sub
                info["_" + key] = mask

    # ------------------------------------------------------------------------------------
    @property
    def np_random_seeds(self) -> list[int | None]:
        """The seed each sub-env's generator was made from (``None`` before the first reset)."""
        return list(self._seeds)

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release for the simulation."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(num_envs={self.num_envs}, frame_skip={self.config.frame_skip})"
