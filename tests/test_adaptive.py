"""The online beta / beta_n estimate (laws.beta_ratio_update), the adaptive Design 1 built on
it (``design1_adaptive``) and the distillation's exact teacher: checked against what can be
derived by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.distill import DistillSettings, teacher_action
from pneumatic_env import closed_loop as CL
from pneumatic_env import laws as L
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceEnv, ResidualForceVectorEnv
from pneumatic_env.rollout import simulate_batch

BETA_N = 0.7023


def _feed(ratio: float, seconds: float, q_amp: float, s: np.ndarray, c: np.ndarray, cs: np.ndarray,
          t0: float = 0.0, dt: float = 1e-4, pn: np.ndarray | None = None) -> float:
    """Drive the estimator with a plant whose force rate is ``ratio`` x the model's flow term."""
    fm = s[CL.X_FM]
    for k in range(int(round(seconds / dt))):
        t = t0 + k * dt
        q = q_amp * math.sin(2 * math.pi * 1.0 * t)  # the model's beta_n h u [N/s]
        cs[CL.CS_H] = 1e6
        cs[CL.CS_G] = 0.0
        u = q / (c[CL.C_BETA_N] * cs[CL.CS_H])
        fm += ratio * q * dt
        s[CL.X_FM] = fm
        L.beta_ratio_update(s, c, cs, u, dt, PlantParams(valve_order=0).to_array() if pn is None else pn)
    return float(s[CL.X_BRATIO])


def test_estimate_converges_and_holds_through_a_rest() -> None:
    s, c, cs = np.zeros(CL.N_ROW), Design1().arrays()[1], np.zeros(CL.N_CSTATE)
    est = _feed(2.0, 3.0, 500.0, s, c, cs)
    assert est == pytest.approx(math.log10(2.0), abs=0.02)
    # a force hold: no command, no force change for 1.5 s; the estimate keeps its value
    held = _feed(2.0, 1.5, 0.0, s, c, cs, t0=3.0)
    assert held == pytest.approx(est, abs=0.03)
    # a new plant (ratio 0.5): the estimate follows within a few forgetting times
    est2 = _feed(0.5, 4.0, 500.0, s, c, cs, t0=4.5)
    assert est2 == pytest.approx(math.log10(0.5), abs=0.05)


def test_estimate_without_excitation_is_the_prior() -> None:
    s, c, cs = np.zeros(CL.N_ROW), Design1().arrays()[1], np.zeros(CL.N_CSTATE)
    assert _feed(3.0, 1.0, 0.0, s, c, cs) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("beta", [0.3, 0.7023, 1.15])
def test_estimate_in_the_loop_finds_beta_over_beta_n(beta: float) -> None:
    env = ResidualForceEnv(config="paper_rig", residual_space="gain", residual_scale=10.0, base_obs="model_rate",
                           beta_estimate=True, beta=beta)
    env.reset(seed=0, options={"reference": Reference("sine", 60.0, 2.0)})
    for _ in range(2000):
        obs, *_ = env.step(np.array([0.0], dtype=np.float32))
    assert env.observation_names[-1] == "beta_ratio_estimate"
    assert float(obs[-1]) == pytest.approx(math.log10(beta / BETA_N), abs=0.06)


def _rows(ctrl: Design1, beta: float) -> float:
    plant = PlantParams(beta=beta, pressure_noise=1000.0)
    logs = simulate_batch([plant], [Reference("sine", 90.0, 1.0)], [ctrl], 3.0, [3])
    e = logs[0, 10000:, 1] - logs[0, 10000:, 2]
    return float(np.sqrt(np.mean(e ** 2)))


def test_adaptive_design1_corrects_a_wrong_beta_and_changes_nothing_when_off() -> None:
    plain, adaptive = Design1(), Design1(adaptive=True)
    # beta_n right: the adaptive design is the plain one within the estimate's error
    assert _rows(adaptive, BETA_N) == pytest.approx(_rows(plain, BETA_N), rel=0.1)
    # beta far from beta_n (loop gain 0.28 and 1.7): the adaptive design restores the nominal loop
    nominal = _rows(plain, BETA_N)
    for beta in (0.2, 1.2):
        assert _rows(adaptive, beta) < 1.1 * nominal < _rows(plain, beta)
    # beta = 0.1: the valve saturates on the 90 N, 1 Hz sine; still 4x better than the plain design
    assert _rows(adaptive, 0.1) < 0.25 * _rows(plain, 0.1)
    # the flag is the only difference in the arrays
    pa, ca = adaptive.arrays()
    pp, cp = plain.arrays()
    assert np.array_equal(pa, pp) and ca[CL.C_ADAPT] == 1.0 and cp[CL.C_ADAPT] == 0.0
    assert np.array_equal(np.delete(ca, CL.C_ADAPT), np.delete(cp, CL.C_ADAPT))


def test_design1_adaptive_id_needs_its_preset() -> None:
    with pytest.raises(ConfigError, match="design1_adaptive"):
        make_controller("design1_adaptive")
    c = make_controller("design1_adaptive", PlantParams(), preset="wide_full")
    from pneumatic_env.controllers.tuned import load_tuned, tuned_path

    assert tuned_path("wide_full", adaptive=True).name == "design1_adaptive_wide_full.yaml"
    assert c.adaptive and list(c.K) == load_tuned("wide_full", adaptive=True)["gains"]["K"]
    assert not make_controller("design1_tuned", PlantParams(), preset="wide_full").adaptive


def test_zero_residual_on_the_adaptive_base_is_the_adaptive_controller() -> None:
    """Bit for bit: a policy acting 0 on a design1_adaptive base = design1_adaptive alone."""
    import dataclasses

    from agents.evaluate import design1_logs, policy_logs
    from pneumatic_env.config import load_config
    from pneumatic_env.env import draw_plants
    from tests.test_residual_gain import _policy

    base = {"kind": "design1", "adaptive": True}
    pol = _policy()
    pol = dataclasses.replace(pol, env_kwargs={**pol.env_kwargs, "base": base})
    plants = [p.replace(beta=0.3) for p in draw_plants("wide", 2, seed=21)]
    refs = [Reference("sine", 90.0, 3.0), Reference("tooth", 90.0, 1.0)]
    a = policy_logs(pol, plants, refs, [7, 8], duration=0.4)
    b = design1_logs(plants, refs, [7, 8], duration=0.4, base=base, nominal=load_config("wide").plant)
    c = design1_logs(plants, refs, [7, 8], duration=0.4, nominal=load_config("wide").plant)
    assert np.array_equal(a, b)
    assert not np.allclose(b, c)


def test_exact_teacher_is_zero_on_a_plant_equal_to_its_model() -> None:
    """The exact teacher's a* = log(beta_n h_n / (beta h)) / log(scale): 0 when the plant is the
    model (beta = beta_n, the same dead volumes, no sensor noise), whatever the state.
    """
    kw = dict(config="paper_rig", residual_space="gain", residual_scale=10.0, beta=BETA_N,
              pressure_noise=0.0, position_noise=0.0)
    venv = ResidualForceVectorEnv(num_envs=2, max_episode_steps=None, **kw)
    venv.reset(seed=1, options={"reference": Reference("sine", 60.0, 2.0)})
    for _ in range(300):
        a = teacher_action(venv, "exact")
        assert np.all(np.abs(a) < 0.02)
        venv.step(a.astype(np.float32)[:, None])
    # on a plant with beta = beta_n / 3 both teachers ask for log10(3)
    venv2 = ResidualForceVectorEnv(num_envs=2, max_episode_steps=None, **{**kw, "beta": BETA_N / 3})
    venv2.reset(seed=1, options={"reference": Reference("sine", 60.0, 2.0)})
    for _ in range(50):
        venv2.step(np.zeros((2, 1), dtype=np.float32))
    assert np.allclose(teacher_action(venv2, "beta"), math.log10(3.0), atol=1e-9)
    assert np.allclose(teacher_action(venv2, "exact"), math.log10(3.0), atol=0.02)
    with pytest.raises(ConfigError, match="teacher"):
        DistillSettings(teacher="oracle")


def test_controller_state_runs_the_adaptive_rule() -> None:
    """ControllerState (Python loops, any env) of design1_adaptive = the jitted loop's command."""
    from pneumatic_env.env import PneumaticForceEnv

    plant = PlantParams(beta=0.3)
    ref = Reference("sine", 60.0, 2.0)
    want = simulate_batch([plant], [ref], [Design1(adaptive=True)], 0.2, [2])[0]
    env = PneumaticForceEnv("paper_rig")
    obs, info = env.reset(options={"plant": plant, "reference": ref, "noise_seed": 2})
    ctrl = Design1(adaptive=True).controller()
    u = []
    for _ in range(2000):
        a = ctrl.action(info)
        u.append(float(a[0]) * plant.spool_max)
        obs, _, _, _, info = env.step(a)
    assert ctrl.adaptive
    assert np.allclose(np.array(u), want[:, 3], atol=1e-9)


def test_hardware_kwargs_carry_the_observation_options_of_a_policy() -> None:
    """A policy trained with the model-rate slot and the estimate runs on the rig with both."""
    import dataclasses

    from tests.test_residual_gain import _policy

    pol = _policy()
    block = pol.env_kwargs["config"]
    kw = {**pol.env_kwargs, "config": {**block, "env": {**block["env"], "base_obs": "model_rate",
                                                         "beta_estimate": True}}}
    hw = dataclasses.replace(pol, env_kwargs=kw).hardware_env_kwargs("emulated")
    assert hw["base_obs"] == "model_rate" and hw["beta_estimate"] is True
    assert "base_obs" not in pol.hardware_env_kwargs("emulated") or pol.hardware_env_kwargs("emulated")["base_obs"] == "command"


@pytest.mark.parametrize("valve_hz, ref", [(30.0, Reference("sine", 40.0, 1.0, offset=-60.0)),
                                           (60.0, Reference("sine", 90.0, 2.0))])
def test_a_slow_valve_does_not_run_the_estimate_away(valve_hz: float, ref: Reference) -> None:
    """Found by the independent review: a fit on the raw command read beta low whenever the
    command moved faster than the valve (start-up saturation, chatter at a stop), the higher
    gain made the command chatter more, and theta ran to its 0.1 clip (a +-u_max limit cycle).
    The fit now sees the command through the nominal valve and pauses after saturation.
    """
    plant = PlantParams(valve_frequency=valve_hz, beta=0.6 if valve_hz < 50 else 1.285, initial_position=0.02)
    plain = Design1(nominal=plant)
    adaptive = Design1(nominal=plant, adaptive=True)
    logs = simulate_batch([plant, plant], [ref, ref], [plain, adaptive], 3.0, [5, 5])
    rms = [float(np.sqrt(np.mean((lg[10000:, 1] - lg[10000:, 2]) ** 2))) for lg in logs]
    assert rms[1] < 1.5 * rms[0]  # the runaway was 60x (64 N against 1 N)
    sat = np.mean(np.abs(logs[1][10000:, 3]) >= plant.spool_max * 0.999)
    assert sat < 0.01  # no saturated limit cycle


def test_rate_limits_are_the_full_stroke_force_rates() -> None:
    """env.rate_limits: the two entries are theta beta_n h_n(+-1) u_max -+ alpha_n g by hand from
    the measured state; on a plant equal to its model (no noise, a 1 kHz valve) the force then
    moves at that rate when the spool is driven to full stroke.
    """
    from pneumatic_env import kernel as K

    kw = dict(config="paper_rig", residual_space="spool", residual_scale=2.0, beta=BETA_N, alpha=1.1999,
              pressure_noise=0.0, position_noise=0.0, valve_frequency=1000.0, beta_estimate=True, rate_limits=True)
    env = ResidualForceEnv(**kw)
    obs, _ = env.reset(seed=0, options={"reference": Reference("sine", 20.0, 0.5)})
    for _ in range(300):
        obs, *_ = env.step(np.zeros(1, np.float32))
    u = env.unwrapped
    s, c, cs, pn = u._s, u._c, u._cs, u._pn
    th = 10 ** s[CL.X_BRATIO]
    hup = max(K.force_h(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], 1.0, pn), c[CL.C_HMIN])
    want_up = th * BETA_N * hup * c[CL.C_UMAX] - c[CL.C_ALPHA_N] * cs[CL.CS_G]
    ds = u.config.force_rate_scale
    assert obs[-2] * ds == pytest.approx(want_up, rel=1e-5)
    assert abs(th - 1.0) < 0.1                      # the model is the plant
    for direction, idx in ((1.0, -2), (-1.0, -1)):
        env2 = ResidualForceEnv(**kw)
        obs, info = env2.reset(seed=0, options={"reference": Reference("sine", 20.0, 0.5)})
        for _ in range(300):
            obs, _, _, _, info = env2.step(np.zeros(1, np.float32))
        rate = obs[idx] * ds
        obs, _, _, _, info = env2.step(np.array([direction], np.float32))   # full stroke: u_base +- 2 u_max, clipped
        f0 = info["force_true"]
        for _ in range(2):                           # the next 2 ms, the spool settled at the stop
            obs, _, _, _, info = env2.step(np.array([direction], np.float32))
        measured = direction * (info["force_true"] - f0) / 0.002
        assert measured == pytest.approx(rate, rel=0.05)
        env2.close()
    env.close()
