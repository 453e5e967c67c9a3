"""The privileged MPC teacher (agents.mpc): never worse than zero or the rule over a horizon,
its plans exact, its episode driver equal to the envs', better than the rule on a tooth, and
DAgger with it end to end.

Guards: a plan scores no worse than the zero residual and than the anticipation rule, each
rolled out here independently with closed_loop.step_row; applying a plan reproduces its
predicted cost; ``episode_logs`` with the zero residual equals ``policy_logs``; on a tooth
the teacher's rms and peak are below the rule's; ``distill --teacher mpc`` writes a policy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.anticipation import anticipate_row
from agents.distill import DistillSettings, distill
from agents.evaluate import metrics_from_logs, policy_logs
from agents.mpc import N_CAND, MpcSettings, episode_logs, plan_row
from agents.policy import load_policy
from pneumatic_env import closed_loop as CL
from pneumatic_env.env import draw_plants
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceVectorEnv

ROOT = Path(__file__).resolve().parent.parent
POLICY = ROOT / "policies" / "residual_anticipate"


def _venv(refs: list[Reference]) -> ResidualForceVectorEnv:
    """The shipped anticipation policy's env (v space on design1_adaptive, the next-jump preview)."""
    pol = load_policy(POLICY)
    venv = ResidualForceVectorEnv(num_envs=len(refs), max_episode_steps=None, **pol.env_kwargs)
    venv.reset(seed=list(range(len(refs))), options={"reference": refs, "noise_seed": list(range(len(refs)))})
    return venv


def _cost_by_hand(venv, i: int, actions, rule: bool, settings: MpcSettings, a_prev: float) -> float:
    """J of the zero residual or of the rule from sub-env i's state, stepped here with step_row."""
    s, cs, cfg = venv._s[i].copy(), venv._cs[i].copy(), venv._cfg[i].copy()
    obs = np.zeros(venv._obs.shape[1])
    n = int(cfg[CL.G_N])
    log = np.empty((n, CL.N_LOG))
    cost, prev, peak = 0.0, a_prev, 0.0
    for k in range(settings.horizon):
        a = anticipate_row(s, venv._p[i], venv._r[i], venv.config.jump_preview, venv.agent_period,
                           venv.config.jump_min) if rule else actions[k]
        if cfg[CL.G_K0] + n > venv._noise.shape[1]:
            cfg[CL.G_K0] = 0
        cost += CL.step_row(s, venv._p[i], venv._r[i], venv._noise[i], a, venv._pn[i], venv._c[i], cs, cfg, obs,
                            log) + settings.rate_weight * n * (a - prev) ** 2
        peak = max(peak, float(np.max((log[:, 1] - log[:, 2]) ** 2)))
        prev = a
    return cost + settings.peak_weight * peak


def test_a_plan_is_never_worse_than_zero_or_the_rule_over_its_horizon_and_is_exact() -> None:
    """States before and at a tooth's drop, a step and on a fast sine: the chosen plan's J is
    at most the zero residual's and the rule's J (computed here, not by the teacher), some
    plans are strictly better than both, and stepping the env with the plan costs what the
    teacher predicted.
    """
    settings = MpcSettings()
    refs = [Reference("tooth", 90.0, 1.0), Reference("step", 60.0, offset=-30.0, t_step=0.3),
            Reference("sine", 90.0, 5.0)]
    venv = _venv(refs)
    SET = settings.packed(venv.config.jump_preview, venv.config.jump_min, venv.agent_period)
    strictly = 0
    for k in range(520):
        if k in (280, 292, 300, 490, 496, 510):
            for i in range(len(refs)):
                plan, costs = np.zeros(settings.horizon), np.empty(N_CAND)
                best = plan_row(venv._s[i], venv._p[i], venv._r[i], venv._noise[i], venv._pn[i], venv._c[i],
                                venv._cs[i], venv._cfg[i], 0.0, plan, False, SET, plan, costs)
                zero = _cost_by_hand(venv, i, np.zeros(settings.horizon), False, settings, 0.0)
                rule = _cost_by_hand(venv, i, None, True, settings, 0.0)
                assert costs[best] == costs.min() and np.isfinite(costs[best])
                assert costs[best] <= zero * (1 + 1e-12) and costs[best] <= rule * (1 + 1e-12)
                assert _cost_by_hand(venv, i, plan, False, settings, 0.0) == pytest.approx(costs[best], rel=1e-12)
                strictly += costs[best] < min(zero, rule) * (1 - 1e-6)
        venv.step(np.zeros((len(refs), 1), dtype=np.float32))
    venv.close()
    assert strictly >= 3


def test_episode_driver_equals_policy_logs_with_the_zero_residual() -> None:
    pol = load_policy(POLICY)
    plants = draw_plants("wide_full", 2, 11)
    refs = [Reference("tooth", 90.0, 1.0), Reference("sine", 60.0, 5.0)]

    class Zero:
        env_kwargs = pol.env_kwargs

        def predict(self, obs, deterministic=True):
            return np.zeros(obs.shape[0])

    a = policy_logs(Zero(), plants, refs, [3, 4], 0.3)
    b = episode_logs(pol, plants, refs, [3, 4], 0.3, "base")
    np.testing.assert_array_equal(a, b)


def test_the_teacher_beats_the_rule_on_a_tooth() -> None:
    """A 90 N tooth (drops of 180 N at 0.5, 1.5, 2.5 s) on a held-out wide_full plant: over
    1.4-1.8 s, around one drop, the teacher's rms and peak error are below the anticipation
    rule's, which already cuts the base's rms by more than 30 %.
    """
    pol = load_policy(POLICY)
    plants = draw_plants("wide_full", 1, 7)
    ref = [Reference("tooth", 90.0, 1.0)]
    m = {mode: metrics_from_logs(episode_logs(pol, plants, ref, [7], 1.8, mode, plan_from=1.3), 1.4)[0]
         for mode in ("base", "rule", "mpc")}
    assert m["rule"][1] < 0.7 * m["base"][1]
    assert m["mpc"][1] < 0.97 * m["rule"][1]
    assert m["mpc"][0] < m["rule"][0]


@pytest.mark.slow
def test_tiny_distillation_with_the_mpc_teacher_runs_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "mpc"
    s = DistillSettings(rounds=1, episodes=1, n_envs=2, epochs=1, steps=40, batch_size=32, teacher="mpc",
                        noise=0.03, keep_every=4, mpc_horizon=10, mpc_every=2)
    summary = distill(ROOT / "configs" / "train" / "residual_anticipate.yaml", out, s, progress=False)
    assert [r["driver"] for r in summary["rounds"]] == ["teacher", "student"]
    assert summary["rounds"][1]["samples"] == 2 * 2 * 10
    pol = load_policy(out)
    assert pol.env_kwargs["residual_space"] == "v" and "mpc" in pol.meta["trained_by"]


def test_mpc_settings_are_checked() -> None:
    from pneumatic_env.exceptions import ConfigError

    with pytest.raises(ConfigError, match="every"):
        MpcSettings(horizon=4, every=5)
    with pytest.raises(ConfigError, match="delta"):
        MpcSettings(delta=0.0)
    with pytest.raises(ConfigError, match="horizon"):
        DistillSettings(teacher="mpc", mpc_horizon=0)
