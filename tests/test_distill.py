"""The distilled gain-space residual (agents.distill): teacher, data, export, refusals.

Guards: the teacher's action is log(beta_n / beta(t)) / log(scale) of every sub-env; a tiny
DAgger run writes a policy folder that ``load_policy`` reads back and that runs in the
gain space; bad settings, a non-gain config, an occupied output folder and plant seeds beyond
the training range are refused before any compute.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from agents.distill import DistillSettings, distill, teacher_action
from agents.policy import load_policy
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.residual import ResidualForceVectorEnv

ROOT = Path(__file__).resolve().parent.parent
GAIN = ROOT / "configs" / "train" / "residual_gain.yaml"


def test_teacher_action_is_the_exact_model_correction() -> None:
    venv = ResidualForceVectorEnv(num_envs=3, config="wide_full", residual_space="gain", residual_scale=10.0)
    venv.reset(seed=[1, 2, 3])
    venv.step(np.zeros((3, 1), dtype=np.float32))
    betas = np.array([p.beta for p in venv.plants])
    a = teacher_action(venv)
    # beta(t) varies by at most beta_variation (<= 0.1 in wide_full) about the plant's beta
    expect = np.clip(np.log10(0.7023 / betas), -1, 1)
    assert np.all(np.abs(a - expect) <= math.log10(1.1) + 1e-9)
    assert np.all(np.abs(a) <= 1.0)
    venv.close()


def test_tiny_distillation_writes_a_loadable_gain_policy(tmp_path: Path) -> None:
    out = tmp_path / "pol"
    s = DistillSettings(rounds=1, episodes=1, n_envs=4, epochs=1, steps=60, batch_size=64)
    summary = distill(GAIN, out, s, progress=False)
    assert [r["driver"] for r in summary["rounds"]] == ["teacher", "student"]
    assert summary["rounds"][1]["samples"] == 2 * 4 * 30
    pol = load_policy(out)
    assert pol.env_kwargs["residual_space"] == "gain" and pol.history_frames == 16
    env = pol.make_env()
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(5):
        act = pol.predict(obs)
        assert act.shape == (1,) and -1.0 <= act[0] <= 1.0
        obs, *_ = env.step(act.astype(np.float32))
    env.close()
    assert json.loads((out / "distill.json").read_text())["agent_steps"] == 2 * 60 * 4


def test_distill_refuses_bad_input_before_compute(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="needs env.residual_space .gain."):
        distill(ROOT / "configs" / "train" / "residual_v.yaml", tmp_path / "a", DistillSettings(steps=5), progress=False)
    occupied = tmp_path / "b"
    occupied.mkdir()
    (occupied / "keep.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not empty"):
        distill(GAIN, occupied, DistillSettings(steps=5), progress=False)
    assert (occupied / "keep.txt").read_text() == "mine"
    with pytest.raises(ConfigError, match="training-seed limit"):
        distill(GAIN, tmp_path / "c", DistillSettings(seed=690, n_envs=64), progress=False)
    for bad in ({"rounds": -1}, {"noise": 2.0}, {"epochs": 0}, {"steps": 0}, {"learning_rate": float("nan")}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            DistillSettings(**bad)


def test_shipped_residual_gain_loads_and_runs_on_sim_and_vector_envs() -> None:
    """Regression: the previous shipped policy (kept in history/) loads, acts in the gain space, and the vector env agrees."""
    pol = load_policy(ROOT / "history" / "policies" / "residual_gain")
    assert pol.env_kwargs["residual_space"] == "gain" and pol.meta["algo"] == "distill"
    acts = _sim_and_vector_agree(pol)
    assert np.all(np.isfinite(acts)) and max(abs(x) for x in acts) > 0.0  # it acts, within [-1, 1]


def _sim_and_vector_agree(pol, steps: int = 30) -> list[float]:
    """Run ``pol`` on its single env and its vector env side by side; they must agree bit for bit."""
    env = pol.make_env()
    venv = pol.make_vector_env(1, max_episode_steps=None)
    obs, _ = env.reset(seed=4)
    obs_v, _ = venv.reset(seed=4)
    assert np.array_equal(obs_v[0], obs)
    pol.reset()
    acts = []
    for _ in range(steps):
        a = pol.predict(obs[None, :])[0].astype(np.float32)
        acts.append(float(a[0]))
        obs, _, term, _, _ = env.step(a)
        obs_v, *_ = venv.step(a[None, :])
        assert np.array_equal(obs_v[0], obs) and not term
    env.close()
    venv.close()
    return acts


# ---------------------------------------------------------------------------------------
# the anticipation teacher (v space)

def _v_env(n: int) -> ResidualForceVectorEnv:
    return ResidualForceVectorEnv(num_envs=n, config="paper_rig", residual_space="v", residual_scale=30000.0,
                                  base={"kind": "design1", "adaptive": True},
                                  preview_steps=40, preview_dt=0.001)


def test_anticipation_teacher_starts_the_push_at_lag_plus_half_the_jump_over_the_rate() -> None:
    """A +60 N step at t = 0.5 s: no push 30 ms before, +1 from lag + 30 N / R before (R, lag
    from the true plant by hand), 0 on a sine and on a step beyond the 40 ms preview.
    """
    from agents.distill import _anticipate
    from pneumatic_env import kernel as K
    from pneumatic_env.references import Reference

    venv = _v_env(3)
    refs = [Reference("step", 60.0, offset=-30.0, t_step=0.5), Reference("sine", 90.0, 5.0),
            Reference("step", 60.0, offset=-30.0, t_step=2.0)]
    venv.reset(seed=[0, 0, 0], options={"reference": refs})
    zero = np.zeros((3, 1), dtype=np.float32)
    starts = []
    for k in range(500):
        a = teacher_action(venv, "anticipate")
        assert a[1] == 0.0 and a[2] == 0.0
        if a[0] != 0.0:
            starts.append((k, a[0]))
        if k == 470:                       # 30 ms before the step: the push has not started
            assert a[0] == 0.0
        if k == 490:                       # 10 ms before: T by hand from the true state
            s, p = venv._s[0], venv._p[0]
            h = K.force_h(s[K.S_PL], s[K.S_PR], s[K.S_X], 1.0, p)
            g = K.force_g(s[K.S_PL], s[K.S_PR], s[K.S_X], s[K.S_V], p)
            rate = s[K.S_BETA_T] * h * p[K.P_UMAX] - s[K.S_ALPHA_T] * g
            lag = 2 * p[K.P_VZ] / (2 * math.pi * p[K.P_VF])
            t_push = lag + 30.0 / rate
            assert 0.003 < t_push < 0.010
        venv.step(zero)
    first, a_first = starts[0]
    assert 0.0 < a_first <= 1.0 and all(v == 1.0 for _, v in starts[1:])
    assert 500 - first == pytest.approx(t_push * 1000, abs=1.5)   # in agent periods of 1 ms
    venv.step(zero)
    out = np.empty(3)
    _anticipate(venv._s, venv._p, venv._r, 0.04, 1e-3, out)       # after the step: nothing ahead
    assert out[0] == 0.0
    venv.close()


def test_anticipation_teacher_splits_the_error_around_a_jump() -> None:
    """Driven by the teacher, design1_adaptive meets a 90 N tooth's 180 N drop half-way: the
    peak error after t = 1 s falls from about the jump (180 N) to about half of it, and the rms
    falls too; a sine is untouched (a = 0 throughout, the same run bit for bit).
    """
    from pneumatic_env.references import Reference

    res = {}
    for mode in ("zero", "teacher"):
        venv = _v_env(2)
        venv.reset(seed=[0, 0], options={"reference": [Reference("tooth", 90.0, 1.0), Reference("sine", 90.0, 1.0)],
                                         "noise_seed": [5, 5]})
        err = []
        for k in range(3000):
            a = teacher_action(venv, "anticipate") if mode == "teacher" else np.zeros(2)
            _, _, _, _, info = venv.step(a.astype(np.float32)[:, None])
            if k >= 1000:
                err.append(info["force_measured"] - info["force_ref"])
        venv.close()
        res[mode] = np.array(err)
    z, t = res["zero"], res["teacher"]
    assert np.max(np.abs(z[:, 0])) > 150.0
    assert np.max(np.abs(t[:, 0])) < 0.62 * np.max(np.abs(z[:, 0]))
    assert np.sqrt(np.mean(t[:, 0] ** 2)) < 0.7 * np.sqrt(np.mean(z[:, 0] ** 2))
    np.testing.assert_array_equal(t[:, 1], z[:, 1])


def test_anticipate_teacher_needs_the_v_space(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="'anticipate' teacher needs env.residual_space 'v'"):
        distill(GAIN, tmp_path / "a", DistillSettings(steps=5, teacher="anticipate"), progress=False)
    with pytest.raises(ConfigError, match="'beta' teacher needs env.residual_space 'gain'"):
        distill(ROOT / "configs" / "train" / "residual_anticipate.yaml", tmp_path / "b", DistillSettings(steps=5),
                progress=False)


def test_increment_features_show_a_jump_as_one_entry() -> None:
    """feature_map(increments=True): preview k minus preview k - 1; a step 3 samples ahead is
    the single entry 3 (value J / force_scale), a ramp gives equal small entries.
    """
    from agents.policy import OBS_PREVIEW0, OBS_REF, feature_map

    n_prev = 6
    obs = np.zeros(OBS_PREVIEW0 + n_prev + 1)
    obs[OBS_REF] = 0.1
    obs[OBS_PREVIEW0:OBS_PREVIEW0 + n_prev] = [0.1, 0.1, 0.34, 0.34, 0.34, 0.34]   # +60 N / 250 N at slot 2
    obs[-1] = 0.3                                                                    # the estimate entry
    inc = feature_map(obs.size, n_prev, 1, increments=True) @ obs
    dif = feature_map(obs.size, n_prev, 1) @ obs
    np.testing.assert_allclose(inc[OBS_PREVIEW0:OBS_PREVIEW0 + n_prev], [0, 0, 0.24, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(dif[OBS_PREVIEW0:OBS_PREVIEW0 + n_prev], [0, 0, 0.24, 0.24, 0.24, 0.24], atol=1e-12)
    assert inc[-1] == dif[-1] == 0.3 and inc[OBS_REF] == 0.1
    ramp = obs.copy()
    ramp[OBS_PREVIEW0:OBS_PREVIEW0 + n_prev] = 0.1 + 0.01 * np.arange(1, n_prev + 1)
    np.testing.assert_allclose((feature_map(obs.size, n_prev, 1, True) @ ramp)[OBS_PREVIEW0:OBS_PREVIEW0 + n_prev],
                               0.01, atol=1e-12)


@pytest.mark.parametrize("variant", ["shipped", "preview40"])
def test_tiny_anticipation_distillation_writes_a_v_policy_with_its_features(tmp_path: Path, variant: str) -> None:
    """The anticipation config (the next jump, no raw preview) and a variant with a 40 ms raw
    preview in increments: the policy keeps its feature map, and the entries whose scale is
    known (preview, the jump's size: the reference's spread; the jump's time: already in
    [0, 1]) are not standardised by their own, mostly-zero spread.
    """
    import yaml

    from agents.policy import OBS_PREVIEW0, OBS_REF, feature_map

    cfg_path = ROOT / "configs" / "train" / "residual_anticipate.yaml"
    n_prev = 0
    if variant == "preview40":
        raw = yaml.safe_load(cfg_path.read_text())
        raw["env"]["overrides"].update(preview_steps=40, preview_dt=0.001, jump_preview=0.0)
        raw["policy"]["preview_features"] = "increments"
        cfg_path = tmp_path / "preview40.yaml"
        cfg_path.write_text(yaml.safe_dump(raw))
        n_prev = 40
    out = tmp_path / "ant"
    s = DistillSettings(rounds=1, episodes=1, n_envs=4, epochs=1, steps=60, batch_size=64, teacher="anticipate",
                        noise=0.03)
    distill(cfg_path, out, s, progress=False)
    pol = load_policy(out)
    assert pol.env_kwargs["residual_space"] == "v" and pol.env_kwargs["residual_scale"] == 30000.0
    # the gate from the distillation's own data: a dead zone below the teacher-zero samples' tail
    assert pol.gate is not None and pol.gate.low is not None and pol.gate.low.shape == pol.obs_mean.shape
    assert 0.0 <= pol.gate.dead_zone < 1.0 and pol.gate.info["teacher_zero_samples"] > 0
    assert pol.meta["base"]["controller"] == "design1_adaptive" and pol.meta["base"]["preset"] == "wide_geometry"
    assert pol.meta["base"]["follows_preset"] is True  # the recipe says so, as the shipped file does
    n = pol.feature_matrix.shape[0]
    extra = 5 if variant == "shipped" else 3              # estimate + 2 rate limits (+ 2 jump entries)
    np.testing.assert_array_equal(pol.feature_matrix, feature_map(n, n_prev, extra, increments=n_prev > 0))
    for f in range(pol.history_frames):
        ref_var = pol.obs_var[f * n + OBS_REF]
        assert ref_var > 0.0
        own = list(range(f * n + OBS_PREVIEW0, f * n + OBS_PREVIEW0 + n_prev))
        if variant == "shipped":
            own.append(f * n + n - 2)                      # the jump's size
            assert pol.obs_mean[f * n + n - 1] == 0.0 and pol.obs_var[f * n + n - 1] == 1.0
        assert np.all(pol.obs_mean[own] == 0.0) and np.all(pol.obs_var[own] == ref_var)
    env = pol.make_env()
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(5):
        obs, *_ = env.step(pol.predict(obs).astype(np.float32))
    env.close()


def test_unknown_preview_features_are_refused(tmp_path: Path) -> None:
    import yaml

    from agents.config import load_train_config

    raw = yaml.safe_load((ROOT / "configs" / "train" / "residual_anticipate.yaml").read_text())
    raw["policy"]["preview_features"] = "deltas"
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match="preview_features='deltas'"):
        load_train_config(p)


def test_ppo_training_with_increment_features_exports_them(tmp_path: Path) -> None:
    """The PPO path (training wrapper and export) uses the same increment map as the distiller."""
    import dataclasses

    from agents.config import load_train_config
    from agents.policy import feature_map
    from agents.train import train

    cfg = load_train_config(ROOT / "configs" / "train" / "tiny.yaml")
    cfg = dataclasses.replace(cfg, policy=dataclasses.replace(cfg.policy, preview_features="increments"),
                              validation=dataclasses.replace(cfg.validation, every_steps=10_000))
    train(cfg, tmp_path / "run", progress_bar=False, verbose=0)
    pol = load_policy(tmp_path / "run" / "policy")
    n = pol.feature_matrix.shape[0]
    np.testing.assert_array_equal(pol.feature_matrix, feature_map(n, 2, 0, increments=True))
    assert not np.array_equal(pol.feature_matrix, feature_map(n, 2, 0))


def test_shipped_residual_anticipate_loads_runs_and_meets_a_drop_half_way() -> None:
    """Regression: the shipped jump-anticipation policy loads (v space on design1_adaptive), the
    vector env agrees with the single env, and on paper_rig's 90 N tooth it pushes before the
    drop and cuts the peak error after t = 1 s from about 180 N to well below it.
    """
    from agents.evaluate import metrics_from_logs, policy_logs
    from pneumatic_env.config import load_config
    from pneumatic_env.controllers.nominal import nominal_model
    from pneumatic_env.references import Reference

    pol = load_policy(ROOT / "policies" / "residual_anticipate")
    assert pol.env_kwargs["residual_space"] == "v" and pol.meta["algo"] == "distill"
    assert pol.env_kwargs["base"]["adaptive"] is True
    _sim_and_vector_agree(pol)
    nom = nominal_model("paper_rig")
    plant = load_config("paper_rig").plant
    tooth = Reference("tooth", 90.0, 1.0)
    logs = policy_logs(pol, [plant], [tooth], [0], 2.0, nominal=nom.plant)
    peak, rms = metrics_from_logs(logs, 1.0)[0]
    lg = logs[0]
    before = lg[(lg[:, 0] > 1.49) & (lg[:, 0] < 1.4999)]
    assert np.min(before[:, 1] - before[:, 2]) < -40.0      # the force already moves down before the drop
    assert peak < 130.0 and rms < 12.0                     # design1: about 185 N and 16.5 N


def test_jumps_below_jump_min_are_neither_shown_nor_anticipated() -> None:
    """env.jump_min = 40 N: a 20 N step is invisible to the jump observation and the teacher
    leaves it to the base (a = 0 throughout); a 60 N step is shown and anticipated.
    """
    from pneumatic_env.references import Reference

    venv = ResidualForceVectorEnv(num_envs=2, config="paper_rig", residual_space="v", residual_scale=30000.0,
                                  base={"kind": "design1", "adaptive": True}, jump_preview=0.04, jump_min=40.0)
    obs, _ = venv.reset(seed=[0, 0], options={"reference": [Reference("step", 20.0, offset=-10.0, t_step=0.5),
                                                            Reference("step", 60.0, offset=-30.0, t_step=0.5)]})
    pushed = np.zeros(2, dtype=bool)
    shown = np.zeros(2, dtype=bool)
    for _ in range(520):
        pushed |= teacher_action(venv, "anticipate") != 0.0
        obs, *_ = venv.step(np.zeros((2, 1), dtype=np.float32))
        shown |= obs[:, -2] != 0.0
    assert list(pushed) == [False, True] and list(shown) == [False, True]
    venv.close()
    with pytest.raises(ConfigError, match="jump_min"):
        ResidualForceVectorEnv(num_envs=1, config="paper_rig", jump_min=1.0)
