"""The residual as a learned model correction (residual_space "gain").

Guards: a zero gain-action is Design 1 bit for bit (single env; the vector env's equality with
the single env is tests/test_residual_v.py's, parametrized over the spaces; hardware loop on the
emulator); the action ``a`` multiplies Design 1's linearizing command by ``scale ** a``, which
is Design 1 with beta_n replaced by beta_n / kg; on a plant whose true beta is beta_n / kg that
action gives the nominal plant's closed loop back; bad scales and Design 2 are refused.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from agents.evaluate import design1_logs, policy_logs
from agents.policy import LoadedPolicy, config_block, feature_map
from pneumatic_env import closed_loop as CL
from pneumatic_env import kernel as K
from pneumatic_env.config import load_config
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceEnv


def _policy(bias: float = 0.0, scale: float = 10.0, preview_steps: int = 2, hidden: int = 8) -> LoadedPolicy:
    """A policy whose action is the constant ``bias`` (zero output weights)."""
    cfg = load_config("wide")
    n = 11 + preview_steps
    kw = {"config": config_block(cfg), "base": "design1", "residual_scale": scale, "agent_period": 1e-3,
          "preview_steps": preview_steps, "preview_dt": 5e-3, "residual_space": "gain"}
    rng = np.random.default_rng(0)
    layers = [(rng.standard_normal((hidden, n)), rng.standard_normal(hidden)), (np.zeros((1, hidden)), np.array([bias]))]
    return LoadedPolicy(env_kwargs=kw, feature_matrix=feature_map(n, preview_steps), obs_mean=np.zeros(n),
                        obs_var=np.ones(n), clip_obs=10.0, epsilon=1e-8, layers=layers, log_std=np.array([-1.0]))


def test_zero_gain_residual_reproduces_design1_bit_for_bit() -> None:
    plants = draw_plants("wide", 2, seed=21)
    refs = [Reference("sine", 90.0, 3.0), Reference("tooth", 90.0, 1.0)]
    a = policy_logs(_policy(), plants, refs, [7, 8], duration=0.4)
    b = design1_logs(plants, refs, [7, 8], duration=0.4, nominal=load_config("wide").plant)
    assert np.array_equal(a, b)


def _state() -> tuple[np.ndarray, np.ndarray]:
    s = np.zeros(CL.N_ROW)
    s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF] = 3.6e5, 3.4e5, 0.2, 0.01
    s[CL.X_FD], s[CL.X_DFD] = 20.0, 300.0
    return s, Reference().to_array()


@pytest.mark.parametrize("a", [0.3, -0.45, 1.0])
def test_gain_action_is_design1_with_beta_n_over_kg(a: float) -> None:
    """u = kg (v + alpha_n g) / (beta_n h) with kg = scale**a; u_base is the kg = 1 command."""
    d1 = Design1()
    pn, c = d1.arrays()
    kg = 10.0 ** a
    _, c_model = dataclasses.replace(d1, beta_n=d1.beta_n / kg).arrays()
    s, r = _state()
    cs0, cs1, cs2 = (np.zeros(CL.N_CSTATE) for _ in range(3))
    u_d1 = CL.control_command(s.copy(), r, 0.0, 1, 0, 0.0, pn, c, cs0, 1e-4, 2e-3)
    u_model = CL.control_command(s.copy(), r, 0.0, 1, 0, 0.0, pn, c_model, cs1, 1e-4, 2e-3)
    u = CL.control_command(s, r, a, 1, CL.RESIDUAL_SPACES["gain"], 10.0, pn, c, cs2, 1e-4, 2e-3)
    assert u == pytest.approx(u_model, rel=1e-12)
    assert s[CL.X_UBASE] == pytest.approx(u_d1, rel=1e-12)
    assert s[CL.X_UBASE] + s[CL.X_URES] == pytest.approx(u, rel=1e-12)
    assert cs2[CL.CS_I] == cs1[CL.CS_I]  # the integrator sees the same error and saturation


def test_the_exact_correction_restores_the_nominal_closed_loop() -> None:
    """Plant with beta = beta_n / kg run with a = log10(kg) tracks like Design 1 on beta = beta_n.

    The feedback linearization uses beta only through beta_n h, so the two closed loops are the
    same up to rounding (and the small alpha mismatch is zero here: alpha = alpha_n).  Without
    the correction the low-beta plant tracks clearly worse, so the comparison can fail.
    """
    kg = 4.0
    base = load_config("wide").plant
    nominal = dataclasses.replace(base, alpha=1.1999, beta=0.7023, initial_position=0.25)
    low = dataclasses.replace(nominal, beta=0.7023 / kg)
    ref = [Reference("sine", 90.0, 2.0)]
    d1_nom = design1_logs([nominal], ref, [3], duration=0.5, nominal=base)
    corrected = policy_logs(_policy(bias=math.log10(kg)), [low], ref, [3], duration=0.5)
    d1_low = design1_logs([low], ref, [3], duration=0.5, nominal=base)
    err = {k: np.sqrt(np.mean((lg[0, 1000:, 8] - lg[0, 1000:, 2]) ** 2))
           for k, lg in (("nom", d1_nom), ("corr", corrected), ("low", d1_low))}
    assert err["corr"] == pytest.approx(err["nom"], rel=0.05)
    assert err["low"] > 1.5 * err["nom"]


def test_gain_scale_and_base_are_checked() -> None:
    with pytest.raises(ConfigError, match=r"\[1, 100\]"):
        ResidualForceEnv(residual_space="gain", residual_scale=0.5)
    with pytest.raises(ConfigError, match=r"\[1, 100\]"):
        ResidualForceEnv(residual_space="gain", residual_scale=500.0)
    with pytest.raises(ConfigError, match="Design 1"):
        ResidualForceEnv(base="design2", residual_space="gain", residual_scale=10.0)


def test_hardware_loop_uses_the_same_gain_rule() -> None:
    import gymnasium as gym

    import pneumatic_env  # noqa: F401  (registers the ids)

    env = gym.make("PneumaticForceHardware-v0", config="emulated", base="design1", residual_space="gain",
                   residual_scale=10.0).unwrapped
    try:
        env.reset(seed=0, options={"reference": {"kind": "sine", "amplitude": 50.0, "frequency": 1.0}})
        info = env.step(np.array([0.0], dtype=np.float32))[4]
        assert info["u_residual"] == 0.0
        info = env.step(np.array([0.3], dtype=np.float32))[4]
        assert abs(info["u_applied"]) < 2e-3  # not saturated: the command is kg times the base one
        ratio = info["u_applied"] / info["u_base"]
        assert ratio == pytest.approx(10.0 ** float(np.float32(0.3)), rel=1e-9)
    finally:
        env.close()


def test_model_rate_observation_is_design1s_model_of_the_applied_command() -> None:
    """env.base_obs='model_rate': obs[10] = (beta_n h u - alpha_n g) / force_rate_scale, with
    h and g of Design 1's model at the last control period and u the applied command.
    """
    env = ResidualForceEnv(config="paper_rig", residual_space="gain", residual_scale=10.0, base_obs="model_rate")
    env.reset(seed=1, options={"reference": Reference("sine", 60.0, 2.0)})
    for a in (0.0, 0.4, -0.3):
        obs, *_ = env.step(np.array([a], dtype=np.float32))
        c, cs, s = env._c, env._cs, env._s
        want = (c[CL.C_BETA_N] * cs[CL.CS_H] * s[CL.X_UAPP] - c[CL.C_ALPHA_N] * cs[CL.CS_G])
        assert obs[10] == pytest.approx(want / env.config.force_rate_scale, rel=1e-6, abs=1e-6)
    assert env.observation_names[10] == "model_force_rate"


def test_model_rate_is_the_force_rate_on_the_nominal_plant() -> None:
    """Physics: with beta = beta_n, alpha = alpha_n, no noise and a fast valve the model's rate
    of the applied command is the plant's own dF/dt (central difference of the true force).
    """
    env = ResidualForceEnv(config="paper_rig", residual_space="gain", residual_scale=10.0, base_obs="model_rate",
                           beta=0.7023, alpha=1.1999, pressure_noise=0.0, position_noise=0.0, valve_frequency=1000.0)
    env.reset(seed=0, options={"reference": Reference("sine", 60.0, 2.0)})
    f, r = [], []
    for _ in range(600):
        obs, _, _, _, info = env.step(np.array([0.0], dtype=np.float32))
        f.append(info["force_true"])
        r.append(float(obs[10]) * env.config.force_rate_scale)
    d = np.gradient(np.array(f), 1e-3)[100:]
    rr = np.array(r)[100:]
    assert np.max(np.abs(d)) > 500.0  # a real force rate, N/s
    assert np.sqrt(np.mean((d - rr) ** 2)) < 0.06 * np.sqrt(np.mean(d ** 2))
    # on a plant with twice beta_n the rate is twice the model's linearizing part:
    # dF/dt = 2 (m + alpha_n g) - alpha g with m the observed model rate and alpha = alpha_n
    env2 = ResidualForceEnv(config="paper_rig", residual_space="gain", residual_scale=10.0, base_obs="model_rate",
                            beta=2 * 0.7023, alpha=1.1999, pressure_noise=0.0, position_noise=0.0,
                            valve_frequency=1000.0)
    env2.reset(seed=0, options={"reference": Reference("sine", 60.0, 2.0)})
    f2, pred = [], []
    for _ in range(600):
        obs, _, _, _, info = env2.step(np.array([0.0], dtype=np.float32))
        f2.append(info["force_true"])
        m, g = float(obs[10]) * env2.config.force_rate_scale, float(env2._cs[CL.CS_G])
        pred.append(2.0 * (m + 1.1999 * g) - 1.1999 * g)
    d2 = np.gradient(np.array(f2), 1e-3)[100:]
    p2 = np.array(pred)[100:]
    assert np.sqrt(np.mean((d2 - p2) ** 2)) < 0.08 * np.sqrt(np.mean(d2 ** 2))
    assert np.sqrt(np.mean((d2 - np.array(pred)[100:] / 2) ** 2)) > 0.3 * np.sqrt(np.mean(d2 ** 2))


def test_base_obs_is_checked() -> None:
    with pytest.raises(ConfigError, match="base_obs"):
        ResidualForceEnv(config="paper_rig", residual_space="gain", residual_scale=10.0, base_obs="rate")
    with pytest.raises(ConfigError, match="Design 1"):
        ResidualForceEnv(config="paper_rig", base="design2", base_obs="model_rate")
