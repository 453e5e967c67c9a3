"""PneumaticForceHardware-v0: the force-tracking task on a real or emulated rig.

## Description
The task of ``PneumaticForce-v0`` (and, with ``base=...``, of ``PneumaticForceResidual-v0``)
on a rig: a FESTO MPYE-5 servovalve driven 0..10 V (5 V = spool centred), two FESTO SDE-10
pressure sensors and a potentiometric position sensor on an NI-DAQmx card, or the emulated rig
(the simulation model in a separate real-time process behind the same driver protocol).
Observation, action, reward and ``info`` keys are those of the simulation, so Design 1,
Design 2 and trained policies run unchanged.  Read ``docs/hardware.md`` first: the software
safety layer is **no substitute for a hardware emergency stop and a relief valve**.

## Action Space
``Box(-1, 1, (1,), float32)`` as in the simulation: the spool command / u_max (0 V .. 5 V ..
10 V), or with ``base`` the residual (``u = clip(u_base + residual_scale u_max a)``).
Out-of-range actions are clipped (``info["action_clipped"]``); a wrong shape or a NaN/inf
raises :class:`~pneumatic_env.exceptions.ActionError` after driving the valve to neutral.

## Observation Space
Identical to ``PneumaticForce-v0`` (index 10 = ``u_base / u_max`` when ``base`` is set, as in
``PneumaticForceResidual-v0``): written by the same ``closed_loop.fill_obs`` from a state row
filled with the calibrated sensor readings.  Forces come from the measured pressures.

## Rewards
As in the simulation: ``-mean_over_step((F - F_d)^2) / reward_force_scale^2 -
action_rate_penalty (a - a_prev)^2``.

## Starting State
``reset()`` drives the valve to neutral; on the emulated rig with ``emulator.reset_plant``
the plant returns to its initial state (a real rig stays where it is: the piston must be
inside the stroke margin or ``reset`` raises :class:`SafetyFault`); waits ``settle_time``;
restarts the reference clock at t = 0 and takes the first sample.  The reference is drawn from
the config with ``self.np_random`` as in the simulation (``options={"reference": ...}`` pins
it, ``options={"noise_seed": k}`` reseeds the emulator's sensor noise; plant parameters
cannot be set on a rig).

## Episode End
``terminated=True`` when the loop overran more than ``safety.max_overruns`` periods in the
episode (valve at neutral; ``info["fault"]`` says why).  A safety limit, the watchdog, a DAQ
error or a dead emulator raise instead and latch the fault: ``step()``/``reset()`` raise
:class:`SafetyFault` until ``env.unwrapped.rearm()``.  Truncation by ``TimeLimit``
(registered ``max_episode_steps=20000``).

## Info
:data:`pneumatic_env.env.INFO_KEYS` with the same meaning; the *true* plant values
(``force_true``, ``p_left``, ``p_right``, ``x``, ``v``, ``spool``, ``alpha``, ``beta``) are the
emulator's ground truth on the emulated rig and NaN on a real rig (a controller must only use
the measured keys).  Extras: ``period_achieved`` [s] (mean control period over the step),
``jitter`` [s] (max |achieved - nominal| period in the step), ``overruns`` (in the episode),
``watchdog_trips``, ``fault`` ('' or the reason), ``valve_volts`` [V] (last set point).

## Arguments
``gymnasium.make("PneumaticForceHardware-v0", config="emulated" | "paper_rig_ni" | path |
HardwareConfig | dict, render_mode=None | "rgb_array", driver=None | RigDriver, base=None |
"design1" | "design2" | Design1 | Design2, residual_scale=0.2, residual_space="spool" | "v",
nidaqmx_module=None,
**overrides)``.  ``driver`` replaces the one the config names (tests pass fakes);
overrides: see :func:`~pneumatic_env.hardware.config.make_hardware_config`.

## Version History
* v0: initial release.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import closed_loop as CL
from .. import kernel as K
from ..env import INFO_KEYS, check_action, reset_options, resolve_reference, sample_reference
from ..exceptions import ActionError, ConfigError
from ..references import Reference
from ..signals import NamedSignals
from . import make_driver
from .config import HardwareConfig, make_hardware_config
from .driver import RigDriver
from .fallback import Fallback
from .loop import HARDWARE_INFO_EXTRAS, HardwareLoop

__all__ = ["PneumaticForceHardwareEnv", "HARDWARE_INFO_KEYS"]

#: Every per-step ``info`` key of the hardware env.
HARDWARE_INFO_KEYS: tuple[str, ...] = INFO_KEYS + HARDWARE_INFO_EXTRAS


class PneumaticForceHardwareEnv(NamedSignals, gym.Env):
    """Force tracking on a rig (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, config: str | HardwareConfig | dict | None = None, render_mode: str | None = None,
                 driver: RigDriver | None = None, base: Any = None, residual_scale: float = 0.2,
                 nidaqmx_module: Any = None, residual_space: str = "spool", **overrides: Any) -> None:
        self.hw = make_hardware_config(config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode={render_mode!r}: must be None or 'rgb_array'")
        self.render_mode = render_mode
        cfg = self.hw.env
        self.config = cfg
        self._base_obs = base is not None  # residual layout (observation_names)
        n_obs = self.observation_layout.size
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = spaces.Box(-cfg.obs_clip, cfg.obs_clip, (n_obs,), np.float32)
        self.plant = self.hw.plant
        self.reference = Reference()
        self.driver = driver if driver is not None else make_driver(self.hw, nidaqmx_module)
        self.loop = HardwareLoop(self.driver, self.hw, base=base, residual_scale=residual_scale,
                                 residual_space=residual_space)
        if (cfg.base_obs == "model_rate" or cfg.beta_estimate or cfg.rate_limits) and self.loop._kind != 1:
            raise ConfigError("env.base_obs='model_rate', env.beta_estimate and env.rate_limits need the Design 1 "
                              "base controller "
                              "(the model force rate and the beta estimate are Design 1's model's)")
        self.loop.rate_limits = bool(cfg.rate_limits)
        # the base controller runs in Python (the hardware loop), not in the jitted loop: kind 0
        self._cfg = CL.loop_config(cfg, 0, base_obs=base is not None)
        self._obs = np.zeros(n_obs, dtype=np.float32)
        self._prev_action = 0.0
        self._inv_n, self._rw, self._pen = CL.reward_weights(cfg)
        self._trace: deque[tuple[float, ...]] = deque(maxlen=2000)
        self._needs_reset = True
        self._fallback_kinds = set()
        try:
            self.loop.open()
        except BaseException:
            self.loop.close()
            raise

    # ------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Valve neutral, (emulator) plant to its initial state, first sample; see the docstring."""
        opts = reset_options(options, rig=True)  # checked first: a refused reset changes nothing
        super().reset(seed=seed)
        ref, noise_seed = resolve_reference(opts.reference), opts.noise_seed
        self.reference = resolve_reference(ref, sample_reference(self.config.reference, self.np_random))
        if noise_seed is None:
            noise_seed = int(self.np_random.integers(2**31))
        self.loop.reset(self.reference.to_array(), int(noise_seed))
        self._prev_action = 0.0
        self._fallback_kinds: set[str] = set()
        self._needs_reset = False
        CL.fill_obs(self.loop.s, self.loop.p, self.loop.r, self._cfg, 0.0, self._obs)
        self._trace.clear()
        info = self.loop.info(False)
        info["plant"] = self.plant.to_dict()
        info["reference"] = dataclasses.asdict(self.reference)
        return self._obs.copy(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold ``action`` for ``frame_skip`` control periods of the rig.

        ``None`` or a :class:`~pneumatic_env.hardware.fallback.Fallback` (its reason): this step
        runs on the base controller alone (:meth:`fall_back`).
        """
        if self._needs_reset:
            self.loop.latch.raise_if_tripped("step()")
            raise gym.error.ResetNeeded("call reset() before step() (and after rearm() or termination)")
        if isinstance(action, Fallback):  # pneumatic_env.hardware.fallback: a step on the base controller
            return self.fall_back(str(action))
        if action is None:  # the policy runtime has no action it trusts (e.g. an out-of-distribution gate)
            return self.fall_back("flagged: the policy gave no action")
        try:
            a, clipped = check_action(action)
        except ActionError:
            self.loop.neutral()
            raise
        self.loop.fallback = ""
        return self._run(a, clipped)

    def fall_back(self, reason: str) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Run this agent step on the base controller alone (zero residual), counted and said.

        The hook for a residual policy that cannot be trusted this step: its output was
        non-finite, it arrived after its period, or its runtime flagged the observation (out of
        distribution); ``step(None)`` does the same.  The base controller keeps the loop closed
        (the valve is *not* sent to neutral). ``info["fallback"]`` is ``reason``,
        ``info["fallbacks"]`` counts the episode's fallbacks; the first of each kind in an
        episode is also a ``RuntimeWarning``. Without a base controller there is nothing to
        fall back to: :class:`ActionError` after writing neutral.
        """
        if self.loop.controller is None:
            self.loop.neutral()
            raise ActionError(f"residual fallback ({reason}): this env has no base controller to fall back "
                              "to (base=None); valve driven to neutral")
        if self._needs_reset:
            self.loop.latch.raise_if_tripped("step()")
            raise gym.error.ResetNeeded("call reset() before step() (and after rearm() or termination)")
        kind = reason.split(":", 1)[0]
        if kind not in self._fallback_kinds:
            self._fallback_kinds.add(kind)
            import warnings

            warnings.warn(f"PneumaticForceHardware-v0: the residual fell back to the base controller ({reason}); "
                          "info['fallbacks'] counts them", RuntimeWarning, stacklevel=2)
        self.loop.fallbacks += 1
        self.loop.fallback = str(reason)
        return self._run(0.0, False)

    def _run(self, a: float, clipped: bool) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        sse, terminated = self.loop.run(a, self.config.frame_skip)
        da = a - self._prev_action
        reward = CL.step_reward(sse, self._inv_n, self._rw, self._pen, da)
        self._prev_action = a
        s = self.loop.s
        CL.fill_obs(s, self.loop.p, self.loop.r, self._cfg, a, self._obs)
        if self.render_mode is not None:
            self._trace.append((s[K.S_T], s[CL.X_FM], s[CL.X_FD], s[CL.X_UAPP], s[K.S_PLM], s[K.S_PRM]))
        if terminated:
            self._needs_reset = True
        return self._obs.copy(), float(reward), terminated, False, self.loop.info(clipped)

    def rearm(self, wait: float = 1.0) -> None:
        """Clear a latched safety fault once the sensors are inside the envelope; then reset().

        Waits up to ``wait`` [s] (valve at neutral) for the cause to clear; otherwise raises
        :class:`SafetyFault` saying what to do.  On the emulated rig with
        ``emulator.reset_plant: true`` the emulated piston is first put back at its initial
        state, as its ``reset()`` would.
        """
        if self.hw.driver == "emulated" and self.hw.emulator.reset_plant:
            self.loop.neutral()
            self.driver.reset_plant()
        self.loop.rearm(wait)
        self._needs_reset = True

    # ------------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """Return an RGB picture of the recent trace (measured pressures), as the simulation's."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        from ..plotting import trace_figure_rgb

        return trace_figure_rgb(np.array(self._trace).reshape(-1, 6), self.plant.spool_max)

    def close(self) -> None:
        """Valve to neutral, stop the watchdog, release the DAQ / stop the emulator.  Idempotent."""
        self.loop.close()
