"""PneumaticPosition-v0, the position references, the cascade and the spool PID."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_env  # noqa: F401  (registers the ids)
from pneumatic_env import position_loop as PL
from pneumatic_env.config import load_config
from pneumatic_env.controllers.cascade import (
    Cascade,
    PidSpool,
    force_loop_bandwidth,
    outer_gains,
    position_error_bound,
    position_metrics,
    simulate_position,
    simulate_position_batch,
)
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.exceptions import ActionError, ConfigError
from pneumatic_env.position import PneumaticPositionEnv, load_position_config
from pneumatic_env.position_refs import (
    MINJERK_APEAK,
    MINJERK_VPEAK,
    PositionReference,
    PositionTaskSpec,
    sample_position_reference,
)

PLANT = load_config("paper_rig").plant


# ---- references ---------------------------------------------------------------------------
@pytest.mark.parametrize("ref", [
    PositionReference("sine", 0.25, 0.1, 0.7, phase=0.3),
    PositionReference("moves", 0.25, 0.1, targets=(0.35, 0.1, 0.3), v_max=0.3, a_max=3.0, dwell=0.2),
    PositionReference("random", 0.25, 0.05, 1.0, components=((0.03, 0.4, 0.1), (0.02, 0.9, -1.0))),
])
def test_reference_derivatives_match_finite_differences(ref: PositionReference) -> None:
    t = np.linspace(0.05, 3.0, 2000)
    h = 1e-6
    x, v, a, j = ref(t)
    xp, vp, ap, _ = ref(t + h)
    xm, vm, am, _ = ref(t - h)
    np.testing.assert_allclose((xp - xm) / (2 * h), v, atol=1e-5)
    np.testing.assert_allclose((vp - vm) / (2 * h), a, atol=1e-4)
    np.testing.assert_allclose((ap - am) / (2 * h), j, atol=2e-2 * max(1.0, np.abs(j).max()))


def test_minjerk_moves_respect_and_reach_the_limits() -> None:
    ref = PositionReference("moves", 0.25, 0.1, targets=(0.4, 0.1), v_max=0.3, a_max=3.0, dwell=0.2)
    t = np.linspace(0.0, ref.end_time() + 0.5, 40001)
    x, v, a, _ = ref(t)
    assert np.abs(v).max() <= 0.3 * (1 + 1e-9) and np.abs(a).max() <= 3.0 * (1 + 1e-9)
    # one of the two limits is active on each move (the shortest duration within both)
    assert max(np.abs(v).max() / 0.3, np.abs(a).max() / 3.0) == pytest.approx(1.0, rel=1e-3)
    assert x[-1] == pytest.approx(0.1) and x[0] == pytest.approx(0.25)
    assert MINJERK_VPEAK == 1.875 and MINJERK_APEAK == pytest.approx(5.7735, rel=1e-4)


def test_reference_outside_the_stroke_is_refused() -> None:
    with pytest.raises(ConfigError, match="outside the stroke"):
        PositionReference("sine", 0.45, 0.1)
    with pytest.raises(ConfigError, match="kind"):
        PositionReference("square")
    with pytest.raises(ConfigError, match="finite"):
        PositionReference("sine", amplitude=float("nan"))
    with pytest.raises(ConfigError, match="unknown key"):
        PositionTaskSpec.from_dict({"amplitudes": [0.1, 0.2]})


def test_sampled_references_stay_inside_the_stroke() -> None:
    spec = PositionTaskSpec(amplitude=(0.05, 0.3))
    rng = np.random.default_rng(3)
    for _ in range(200):
        r = sample_position_reference(spec, rng, 0.5, start=float(rng.uniform(0.0, 0.5)))
        lo, hi = r.bounds()
        assert spec.margin - 1e-12 <= lo and hi <= 0.5 - spec.margin + 1e-12


# ---- the LuGre observer and the outer law: hand-checkable facts -----------------------------
def _pc(fc: bool = True) -> np.ndarray:
    return Cascade(inner=Design1(nominal=PLANT), friction_compensation=fc).arrays()[2]


@pytest.mark.parametrize("v", [0.004, 0.02, -0.05, 0.3])
def test_observer_steady_state_is_the_lugre_zss(v: float) -> None:
    """At constant velocity z-hat -> phi(v) sgn(v) / sigma_0 and f_hat -> phi(v) sgn(v) + sigma_2 v."""
    pc = _pc()
    pcs = np.zeros(PL.N_PCS)
    phi = PLANT.coulomb_friction + (PLANT.static_friction - PLANT.coulomb_friction) * math.exp(
        -(v / PLANT.stribeck_velocity) ** 2)
    n = int(40.0 / (PLANT.lugre_stiffness * abs(v) / phi * 1e-4)) + 1  # 40 time constants at 100 us
    for _ in range(n):  # x = x_d: no position feedback in the observer
        PL.cascade_objective(0.25, v, 0.25, v, 0.0, 0.0, pc, pcs, 1e-4, True)
    zss = phi * math.copysign(1.0, v) / PLANT.lugre_stiffness
    assert pcs[PL.PCS_Z] == pytest.approx(zss, rel=1e-9)
    assert PL.observer_zss(v, pc) == pytest.approx(zss, rel=1e-12)
    _, _, _, fhat = PL.cascade_objective(0.25, v, 0.25, v, 0.0, 0.0, pc, pcs, 1e-4, True)
    assert fhat == pytest.approx(math.copysign(phi, v) + PLANT.viscous_friction * v, rel=1e-9)


def test_outer_law_without_friction_compensation_is_the_pid_plus_feedforward() -> None:
    pc = _pc(fc=False)
    kp, kd, ki = pc[PL.PC_KP], pc[PL.PC_KD], pc[PL.PC_KI]
    pcs = np.zeros(PL.N_PCS)
    pcs[PL.PCS_I] = 1e-4
    fd, dfd, theta, fhat = PL.cascade_objective(0.26, 0.1, 0.25, 0.05, 2.0, 5.0, pc, pcs, 1e-4, False)
    m = PLANT.mass
    assert fd == pytest.approx(m * 2.0 - kp * 0.01 - kd * 0.05 - ki * 1e-4)
    assert dfd == pytest.approx(m * 5.0 - kp * 0.05 - ki * 0.01)
    assert theta == 0.0 and fhat == 0.0
    assert pcs[PL.PCS_I] == pytest.approx(1e-4 + 0.01 * 1e-4)
    # the integral action is clamped to integral_limit (60 N)
    pcs[PL.PCS_I] = 1.0
    PL.cascade_objective(0.26, 0.1, 0.25, 0.05, 2.0, 5.0, pc, pcs, 1e-4, False)
    assert ki * pcs[PL.PCS_I] == pytest.approx(60.0)
    # held (anti-windup): unchanged
    PL.cascade_objective(0.26, 0.1, 0.25, 0.05, 2.0, 5.0, pc, pcs, 1e-4, True)
    assert ki * pcs[PL.PCS_I] == pytest.approx(60.0)


def test_outer_gains_place_a_triple_pole() -> None:
    kp, kd, ki = outer_gains(0.326, 72.4)
    roots = np.roots([0.326, kd, kp, ki])
    np.testing.assert_allclose(roots.real, -72.4, rtol=1e-3)
    np.testing.assert_allclose(roots.imag, 0.0, atol=0.2)
    assert force_loop_bandwidth(Design1()) == pytest.approx(0.5 * (74.9 + math.sqrt(74.9**2 - 4 * 177.8)))
    with pytest.raises(ConfigError):
        outer_gains(-1.0, 10.0)


def test_position_error_bound_closed_form_for_a_triple_pole() -> None:
    m, w = 0.326, 50.0
    kp, kd, ki = outer_gains(m, w)
    assert position_error_bound(m, kp, kd, ki, 1.0) == pytest.approx(4 * math.exp(-2) / (m * w * w), rel=1e-3)
    with pytest.raises(ConfigError, match="not stable"):
        position_error_bound(m, kp, kd, 1e9, 1.0)


# ---- closed loops -------------------------------------------------------------------------
def test_cascade_is_stable_and_settles_on_the_nominal_plant() -> None:
    ref = PositionReference("step", 0.25, 0.05, t_step=0.1)
    for fc in (False, True):
        run = simulate_position(PLANT, ref, Cascade(inner=Design1(nominal=PLANT), friction_compensation=fc), 2.0)
        assert np.all(np.isfinite(run.log))
        pk, rms = position_metrics(run.log, 1.5)
        assert pk < 1e-3, (fc, pk)  # settled within 1 mm of 0.30 m
        assert np.abs(run.column("x") - 0.25).max() < 0.05 * 1.3  # overshoot below 30 %
    # the linear closed loop of the designed gains is Hurwitz
    kp, kd, ki = Cascade(inner=Design1(nominal=PLANT)).gains
    assert np.all(np.roots([PLANT.mass, kd, kp, ki]).real < 0)


def test_friction_compensation_helps_on_the_nominal_sine() -> None:
    ref = PositionReference("sine", 0.25, 0.1, 0.5)
    inner = Design1(nominal=PLANT)
    logs = simulate_position_batch([PLANT] * 3, [ref] * 3,
                                   [PidSpool(nominal=PLANT), Cascade(inner=inner, friction_compensation=False),
                                    Cascade(inner=inner, friction_compensation=True)], duration=2.0, seeds=[0] * 3)
    rms = [position_metrics(lg, 1.0)[1] for lg in logs]
    assert rms[2] < 0.01 * 0.1  # below 1 % of the amplitude
    assert rms[2] < 0.5 * rms[1]


def test_batch_row_equals_single_run() -> None:
    ref = PositionReference("moves", 0.25, 0.05, targets=(0.3, 0.2))
    c = Cascade(inner=Design1(nominal=PLANT))
    logs = simulate_position_batch([PLANT, PLANT], [ref, ref], [c, PidSpool(nominal=PLANT)], 0.5, seeds=[4, 5])
    np.testing.assert_array_equal(logs[0], simulate_position(PLANT, ref, c, 0.5, 4).log)
    np.testing.assert_array_equal(logs[1], simulate_position(PLANT, ref, PidSpool(nominal=PLANT), 0.5, 5).log)


def test_bad_controller_parameters_are_refused() -> None:
    with pytest.raises(ConfigError, match="kp, kd, ki"):
        Cascade(kp=1.0)
    with pytest.raises(ConfigError, match="bandwidth_ratio"):
        Cascade(bandwidth_ratio=-1.0)
    with pytest.raises(ConfigError, match="PidSpool.kd"):
        PidSpool(kd=float("nan"))
    with pytest.raises(ConfigError, match="outside the plant"):
        simulate_position(PLANT.replace(stroke=0.3, initial_position=0.15), PositionReference("sine", 0.25, 0.1),
                          PidSpool())


# ---- the env ------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ["PneumaticPosition-v0", "PneumaticPositionResidual-v0"])
def test_check_env_gymnasium_and_sb3(env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(gym.make(env_id), warn=True)


@pytest.mark.parametrize("env_id", ["PneumaticPosition-v0", "PneumaticPositionResidual-v0"])
def test_same_seed_same_rollout(env_id: str) -> None:
    def roll(seed: int) -> tuple[np.ndarray, list[float]]:
        env = gym.make(env_id, config="position_wide")
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out, rew = [obs], []
        for _ in range(150):
            obs, r, *_ = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
            out.append(obs)
            rew.append(r)
        return np.array(out), rew

    a, ra = roll(7)
    b, rb = roll(7)
    c, _ = roll(8)
    np.testing.assert_array_equal(a, b)
    assert ra == rb
    assert not np.array_equal(a, c)


def test_zero_residual_reproduces_the_cascade() -> None:
    ref = PositionReference("sine", 0.25, 0.08, 0.8)
    env = PneumaticPositionEnv(base="cascade_fc")
    env.set_trace_logging(True)
    env.reset(seed=0, options={"reference": ref, "noise_seed": 11})
    for _ in range(300):
        env.step(np.zeros(1, np.float32))
    run = simulate_position(PLANT, ref, Cascade(inner=Design1(nominal=PLANT)), 0.3, seed=11)
    np.testing.assert_array_equal(env.trace_log(), run.log)


def test_env_bad_inputs() -> None:
    env = PneumaticPositionEnv()
    env.reset(seed=0)
    before = env._s.copy()
    with pytest.raises(ActionError, match="not finite"):
        env.step(np.array([np.nan], np.float32))
    with pytest.raises(ActionError, match="shape"):
        env.step(np.zeros(2, np.float32))
    np.testing.assert_array_equal(env._s, before)
    with pytest.raises(ConfigError, match="unknown key"):
        env.reset(options={"colour": 1})
    with pytest.raises(ConfigError, match="outside the stroke"):
        env.reset(options={"reference": {"kind": "sine", "centre": 0.45, "amplitude": 0.1}})
    with pytest.raises(ConfigError, match="unknown argument"):
        PneumaticPositionEnv(frameskip=3)
    with pytest.raises(ConfigError, match="position controller"):
        PneumaticPositionEnv(base="lqr")
    with pytest.raises(ConfigError, match="residual_force"):
        PneumaticPositionEnv(base="cascade", residual_force=-1.0)
    with pytest.raises(ConfigError, match="unknown section"):
        from pneumatic_env.position import position_config_from_dict

        position_config_from_dict({"preset": "paper_rig", "rewards": {}})


def test_presets_load() -> None:
    assert load_position_config("position").base.randomize == {}
    wide = load_position_config("position_wide")
    assert "initial_position" in wide.base.randomize and "mass" in wide.base.randomize


# ---- residual RL on the position task -----------------------------------------------------
def test_position_residual_trains_exports_and_benchmarks(tmp_path) -> None:
    """A tiny PPO budget end to end: train, export (numpy format), load, predict, benchmark."""
    pytest.importorskip("stable_baselines3")
    import argparse

    from agents.policy import load_policy
    from agents.position_residual import train_position_residual
    from evaluation.position_benchmark import main as bench_main

    folder = train_position_residual(64, tmp_path / "run", seed=0, n_envs=1, n_steps=64, max_episode_steps=100)
    pol = load_policy(folder)
    assert pol.env_kwargs["task"] == "position" and pol.n_obs == PL.N_OBS_BASE + 3
    env = pol.make_env()
    obs, _ = env.reset(seed=0)
    a = pol.predict(obs)
    assert a.shape == (1,) and -1.0 <= float(a[0]) <= 1.0
    args = argparse.Namespace(controllers="cascade_fc", scenarios="step_10mm", plants=1, seed=0, preset="paper_rig",
                              policy=str(folder), out=str(tmp_path / "bench"), no_figures=True, no_progress=True,
                              duration=3.0, window_start=1.0)
    assert bench_main(args) == 0
    import json

    res = json.loads((tmp_path / "bench" / "results.json").read_text())
    assert {r["controller"] for r in res["rows"]} == {"cascade_fc", "policy"}


def test_position_benchmark_refuses_bad_arguments(tmp_path) -> None:
    import argparse

    from evaluation.position_benchmark import main as bench_main

    base = dict(controllers="cascade_fc", scenarios="step_10mm", plants=1, seed=0, preset="paper_rig", policy=None,
                out=str(tmp_path / "b"), no_figures=True, no_progress=True, duration=3.0, window_start=1.0)
    for bad, match in ((dict(controllers="design1"), "not a position controller"),
                       (dict(scenarios="sine_90N_1Hz"), "not a position group"),
                       (dict(plants=0), "--plants"), (dict(duration=5.0), "per scenario"),
                       (dict(preset="no_such_preset"), "no such file")):
        with pytest.raises(ConfigError, match=match):
            bench_main(argparse.Namespace(**{**base, **bad}))
    assert not (tmp_path / "b").exists()  # nothing written for a refused run


@pytest.mark.parametrize("env_id", ["PneumaticPosition-v0", "PneumaticPositionResidual-v0"])
def test_native_vector_env_equals_single_envs(env_id: str) -> None:
    """Sub-env i of reset(seed=s) is the single env of seed s + i, through an autoreset."""
    n, horizon = 3, 25
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", config="position_wide",
                        max_episode_steps=horizon)
    from pneumatic_env.position_vector import PneumaticPositionVectorEnv

    assert isinstance(venv.unwrapped, PneumaticPositionVectorEnv)
    singles = [gym.make(env_id, config="position_wide", max_episode_steps=horizon) for _ in range(n)]
    obs, _ = venv.reset(seed=20)
    sobs = [e.reset(seed=20 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.stack(sobs))
    rng = np.random.default_rng(1)
    done = [False] * n
    for _ in range(2 * horizon + 3):
        acts = rng.uniform(-1.2, 1.2, (n, 1)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(acts)
        for i, e in enumerate(singles):
            if done[i]:
                o, _ = e.reset()
                r, tr = 0.0, False
            else:
                o, r, _, tr, inf = e.step(acts[i])
                assert info["x"][i] == inf["x"] and info["action_clipped"][i] == inf["action_clipped"]
            done[i] = tr
            np.testing.assert_array_equal(obs[i], o)
            assert rew[i] == r and trunc[i] == tr
    with pytest.raises(ActionError, match="not finite"):
        venv.step(np.full((n, 1), np.nan, np.float32))
    venv.close()


def test_make_vec_gives_independent_sub_envs() -> None:
    """``gymnasium.make_vec`` (SyncVectorEnv): sub-env i of seed s is the single env of seed s + i."""
    venv = gym.make_vec("PneumaticPosition-v0", num_envs=2, config="position_wide")
    obs, _ = venv.reset(seed=5)
    single = gym.make("PneumaticPosition-v0", config="position_wide")
    for i in range(2):
        o, _ = single.reset(seed=5 + i)
        np.testing.assert_array_equal(obs[i], o)
    venv.close()


def test_python_face_matches_the_jitted_loop() -> None:
    """PositionControllerState (for rigs) issues the commands of the simulation's loop."""
    from pneumatic_env import kernel as K
    from pneumatic_env.controllers.cascade import PositionControllerState

    ref = PositionReference("sine", 0.25, 0.05, 1.0)
    for ctrl in (Cascade(inner=Design1(nominal=PLANT)), PidSpool(nominal=PLANT)):
        env = PneumaticPositionEnv(base=ctrl, frame_skip=1)
        env.set_trace_logging(True)
        env.reset(seed=0, options={"reference": ref, "noise_seed": 3})
        face = PositionControllerState(ctrl)
        for _ in range(200):
            s = env._s
            u = face.command(s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF], s[PL.Y_XD], s[PL.Y_VD], s[PL.Y_AD],
                             s[PL.Y_JD])
            env.step(np.zeros(1, np.float32))
            assert u == env._s[PL.Y_UBASE]
    with pytest.raises(ValueError, match="non-finite"):
        face.command(3e5, 3e5, float("nan"), 0.0, 0.25, 0.0)
