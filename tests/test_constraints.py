"""Constraint/termination options: off by default, terminate or flag+penalise when set."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_env  # noqa: F401
from pneumatic_env.constraints import Constraints, make_constraints
from pneumatic_env.env import INFO_KEYS
from pneumatic_env.exceptions import ConfigError


def _run(env, n, a=0.3):
    env.reset(seed=3)
    out = []
    for _ in range(n):
        obs, r, te, tr, info = env.step(np.array([a], np.float32))
        out.append((obs.copy(), r, te, info))
        if te:
            break
    return out


def test_off_by_default_and_unchanged() -> None:
    plain = _run(gym.make("PneumaticForce-v0"), 300)
    inactive = _run(gym.make("PneumaticForce-v0", constraints={"mode": "penalize"}), 300)  # no limit set
    assert len(plain) == len(inactive) == 300
    for (o1, r1, t1, i1), (o2, r2, t2, i2) in zip(plain, inactive, strict=True):
        assert np.array_equal(o1, o2) and r1 == r2 and not t1 and not t2
        assert set(i1) == set(i2) == set(INFO_KEYS)
    assert gym.make("PneumaticForce-v0").unwrapped.constraints is None


def test_terminate_on_force_error() -> None:
    steps = _run(gym.make("PneumaticForce-v0", constraints={"force_error_max": 20.0}), 3000, a=1.0)
    obs, r, te, info = steps[-1]
    assert te and info["constraint_violated"] and info["constraint_violations"] == ("force_error_max",)
    assert abs(info["force_error"]) > 20.0
    assert all(not s[3]["constraint_violated"] for s in steps[:-1])


def test_penalize_flags_without_terminating() -> None:
    lim = Constraints(pressure_max=4.0e5, mode="penalize", penalty=0.5)
    pen = _run(gym.make("PneumaticForce-v0", constraints=lim), 400, a=1.0)
    base = _run(gym.make("PneumaticForce-v0"), 400, a=1.0)
    assert len(pen) == 400 and not any(s[2] for s in pen)
    flagged = [s[3]["constraint_violated"] for s in pen]
    assert any(flagged)
    for (_, r, _, info), (_, r0, _, _info0) in zip(pen, base, strict=True):
        viol = max(info["p_left_measured"], info["p_right_measured"]) > 4.0e5
        assert info["constraint_violated"] == viol
        assert r == pytest.approx(r0 - (0.5 if viol else 0.0), abs=1e-12)


def test_stop_margin_and_residual_env() -> None:
    env = gym.make("PneumaticForceResidual-v0", constraints={"stop_margin": 0.26})  # x0 = 0.25 m
    env.reset(seed=0)
    _, _, te, _, info = env.step(np.zeros(1, np.float32))
    assert te and "stop_margin" in info["constraint_violations"]


def test_validation() -> None:
    with pytest.raises(ConfigError, match="unknown"):
        make_constraints({"pressure_maximum": 1e5})
    with pytest.raises(ConfigError, match="pressure_max"):
        Constraints(pressure_max=float("nan"))
    with pytest.raises(ConfigError, match="mode"):
        Constraints(force_error_max=1.0, mode="warn")
    with pytest.raises(ConfigError, match="below"):
        Constraints(pressure_min=5e5, pressure_max=4e5)
    with pytest.raises(ConfigError):
        gym.make("PneumaticForce-v0", constraints=[1, 2])


def test_vector_env_matches_the_single_env_and_autoresets() -> None:
    lim = {"force_error_max": 20.0}
    vec = gym.make_vec("PneumaticForce-v0", num_envs=2, vectorization_mode="vector_entry_point", constraints=lim)
    single = gym.make("PneumaticForce-v0", constraints=lim)
    vec.reset(seed=5)
    single.reset(seed=5)
    a = np.ones((2, 1), np.float32)
    for _ in range(3000):
        o, r, te, tr, info = vec.step(a)
        o1, r1, te1, _, i1 = single.step(a[0])
        assert np.array_equal(o[0], o1) and r[0] == r1 and te[0] == te1
        assert info["constraint_violations"][0] == i1["constraint_violations"]
        if te1:
            break
    assert te[0] and not tr[0]
    o, r, te, tr, info = vec.step(a)  # next-step autoreset of the terminated sub-env
    assert r[0] == 0.0 and not te[0] and vec.unwrapped.elapsed_steps[0] == 0
    plain = gym.make_vec("PneumaticForce-v0", num_envs=2, vectorization_mode="vector_entry_point")
    plain.reset(seed=5)
    _, _, te, _, info = plain.step(a)
    assert "constraint_violated" not in info and not te.any()
    vres = gym.make_vec("PneumaticForceResidual-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        constraints={"stop_margin": 0.26})
    vres.reset(seed=0)
    assert vres.step(np.zeros((2, 1), np.float32))[2].all()
