"""The sampling (cross-entropy) MPC teacher (agents.mpc.cem_plan_row): deterministic, exact,
never worse than the zero residual or its warm start over what it scores.

Guards: the same state and seed give the same plan bit for bit and another seed another
plan; the plan's cost equals stepping the env with it (then the zero tail) by hand; that
cost is at most the zero residual's and the warm start's, each rolled out here
independently with closed_loop.step_row; and on a 60 N step the teacher improves on
design1_preview_ff, its base, over a short episode, and the DAgger teacher labels with
the same plans (the last two are marked slow: each compiles a parallel driver).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from agents.evaluate import metrics_from_logs
from agents.mpc import CemSettings, MpcSettings, cem_plan_row, episode_logs
from agents.policy import load_policy
from pneumatic_env import closed_loop as CL
from pneumatic_env.controllers.factory import make_controller
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceVectorEnv

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = CemSettings(horizon=20, tail=10, every=5, block=5, samples=8, iterations=2, elites=3)


def _ff_policy():
    """The shipped policy's env on paper_rig with design1_preview_ff as the base."""
    nom = nominal_model("paper_rig")
    p = policy_on_nominal(load_policy(ROOT / "policies" / "residual_anticipate"), nom)
    kw = dict(p.env_kwargs)
    kw["base"] = make_controller("design1_preview_ff", nom, preset="paper_rig")
    return dataclasses.replace(p, env_kwargs=kw), nom


def _cost_by_hand(venv, i: int, actions: np.ndarray, s: CemSettings, a_prev: float) -> float:
    """Sum of squared errors + action-rate term of ``actions`` then the zero tail, from sub-env i."""
    st, cs, cfg = venv._s[i].copy(), venv._cs[i].copy(), venv._cfg[i].copy()
    obs = np.zeros(venv._obs.shape[1])
    n = int(cfg[CL.G_N])
    log = np.empty((n, CL.N_LOG))
    cost, prev = 0.0, a_prev
    for k in range(s.horizon + s.tail):
        a = float(np.clip(actions[k], -1, 1)) if k < s.horizon else 0.0
        if cfg[CL.G_K0] + n > venv._noise.shape[1]:
            cfg[CL.G_K0] = 0
        cost += CL.step_row(st, venv._p[i], venv._r[i], venv._noise[i], a, venv._pn[i], venv._c[i], cs, cfg, obs,
                            log) + s.rate_weight * n * (a - prev) ** 2
        prev = a
    return cost


def test_a_plan_is_deterministic_exact_and_never_worse_than_zero_or_its_warm_start() -> None:
    pol, _ = _ff_policy()
    refs = [Reference("step", 60.0, offset=-30.0, t_step=0.25), Reference("sine", 90.0, 5.0)]
    venv = ResidualForceVectorEnv(num_envs=2, max_episode_steps=None, **pol.env_kwargs)
    venv.reset(seed=[0, 1], options={"reference": refs, "noise_seed": [0, 1]})
    SET = SETTINGS.packed(venv.config.jump_preview, venv.config.jump_min, venv.agent_period)
    other = dataclasses.replace(SETTINGS, seed=1).packed(venv.config.jump_preview, venv.config.jump_min,
                                                         venv.agent_period)
    strictly, differ = 0, 0
    warm = 0.2 * np.sin(np.arange(SETTINGS.horizon) / 3.0)  # a warm start that is neither zero nor good
    for k in range(260):
        if k in (200, 225, 240, 255):
            for i in range(2):
                args = (venv._s[i], venv._p[i], venv._r[i], venv._noise[i], venv._pn[i], venv._c[i], venv._cs[i],
                        venv._cfg[i], 0.0, warm, True)
                plan, plan2, plan3 = (np.zeros(SETTINGS.horizon) for _ in range(3))
                cost = cem_plan_row(*args, SET, plan)
                assert cem_plan_row(*args, SET, plan2) == cost
                np.testing.assert_array_equal(plan, plan2)
                cem_plan_row(*args, other, plan3)
                differ += not np.array_equal(plan, plan3)
                full = np.zeros(SETTINGS.horizon + SETTINGS.tail)
                full[:SETTINGS.horizon] = plan
                assert _cost_by_hand(venv, i, full, SETTINGS, 0.0) == pytest.approx(cost, rel=1e-12)
                zero = _cost_by_hand(venv, i, np.zeros_like(full), SETTINGS, 0.0)
                w = np.zeros_like(full)
                w[:SETTINGS.horizon] = warm
                ws = _cost_by_hand(venv, i, w, SETTINGS, 0.0)
                assert np.isfinite(cost) and cost <= zero * (1 + 1e-12) and cost <= ws * (1 + 1e-12)
                strictly += cost < min(zero, ws) * (1 - 1e-6)
        venv.step(np.zeros((2, 1), dtype=np.float32))
    venv.close()
    assert strictly >= 4 and differ >= 4


@pytest.mark.slow
def test_the_teacher_improves_on_design1_preview_ff_around_a_step() -> None:
    """A 60 N step at 0.25 s on paper_rig: over 0.2-0.35 s the teacher on design1_preview_ff
    (planning from 0.15 s) has a lower rms than design1_preview_ff alone, with the same noise.
    """
    pol, nom = _ff_policy()
    ref = [Reference("step", 60.0, offset=-30.0, t_step=0.25)]
    ff = metrics_from_logs(episode_logs(pol, [nom.plant], ref, [5], 0.35, "base", nominal=nom.plant), 0.2)[0]
    cem = metrics_from_logs(episode_logs(pol, [nom.plant], ref, [5], 0.35, "cem", SETTINGS, nominal=nom.plant,
                                         plan_from=0.15), 0.2)[0]
    assert cem[1] < 0.97 * ff[1]


def test_cem_settings_are_checked() -> None:
    with pytest.raises(ConfigError, match="elites"):
        CemSettings(samples=4, elites=5)
    with pytest.raises(ConfigError, match="every"):
        CemSettings(horizon=5, every=10)
    with pytest.raises(ConfigError, match="sigma"):
        CemSettings(sigma=-0.1)
    with pytest.raises(ConfigError, match="CemSettings"):
        pol, nom = _ff_policy()
        episode_logs(pol, [nom.plant], [Reference("sine", 90.0, 1.0)], [0], 0.01, "cem",
                     MpcSettings(), nominal=nom.plant)


@pytest.mark.slow
def test_the_dagger_teacher_with_cem_settings_labels_with_the_plan_of_cem_plan_row() -> None:
    from agents.mpc import MpcTeacher

    pol, _ = _ff_policy()
    refs = [Reference("step", 60.0, offset=-30.0, t_step=0.05), Reference("sine", 90.0, 5.0)]
    venv = ResidualForceVectorEnv(num_envs=2, max_episode_steps=None, **pol.env_kwargs)
    venv.reset(seed=[0, 1], options={"reference": refs, "noise_seed": [0, 1]})
    for _ in range(30):
        venv.step(np.zeros((2, 1), dtype=np.float32))
    teacher = MpcTeacher(venv, SETTINGS)
    a = teacher.act(venv)
    SET = SETTINGS.packed(venv.config.jump_preview, venv.config.jump_min, venv.agent_period)
    for i in range(2):
        plan = np.zeros(SETTINGS.horizon)
        cem_plan_row(venv._s[i], venv._p[i], venv._r[i], venv._noise[i], venv._pn[i], venv._c[i], venv._cs[i],
                     venv._cfg[i], 0.0, np.zeros(SETTINGS.horizon), False, SET, plan)
        assert a[i] == plan[0]
    assert np.any(a != 0.0)
    venv.close()
