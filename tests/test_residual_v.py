"""The residual in Design 1's linearized coordinates (residual_space "v") and the history option.

Guards: a zero v-residual is Design 1 bit for bit (single env, vector env, hardware loop on
the emulator); a v-residual step changes dF/dt by the same amount near an end stop and at
mid-stroke while a spool residual's effect grows with h; the observation history stacks as
documented, resets per episode and is the same in training and inference; old (format 1,
spool-space) policy files still load and run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.evaluate import design1_logs, policy_logs
from agents.history import History
from agents.policy import LoadedPolicy, config_block, feature_map, load_policy, save_policy
from pneumatic_env import closed_loop as CL
from pneumatic_env.config import load_config
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError, PolicyLoadError
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceEnv, ResidualForceVectorEnv

ROOT = Path(__file__).resolve().parent.parent


def _policy(space: str = "v", scale: float = 5000.0, frames: int = 1, stride: int = 1, bias: float = 0.0,
            preview_steps: int = 2, hidden: int = 8) -> LoadedPolicy:
    cfg = load_config("wide")
    n = 11 + preview_steps
    kw = {"config": config_block(cfg), "base": "design1", "residual_scale": scale, "agent_period": 1e-3,
          "preview_steps": preview_steps, "preview_dt": 5e-3, "residual_space": space}
    rng = np.random.default_rng(0)
    w = n * frames
    layers = [(rng.standard_normal((hidden, w)), rng.standard_normal(hidden)), (np.zeros((1, hidden)), np.array([bias]))]
    return LoadedPolicy(env_kwargs=kw, feature_matrix=feature_map(n, preview_steps), obs_mean=np.zeros(w),
                        obs_var=np.ones(w), clip_obs=10.0, epsilon=1e-8, layers=layers, log_std=np.array([-1.0]),
                        history_frames=frames, history_stride=stride)


# ---- zero residual = Design 1 --------------------------------------------------------------
@pytest.mark.parametrize("frames", [1, 4])
def test_zero_v_residual_reproduces_design1_bit_for_bit(frames: int) -> None:
    pol = _policy(frames=frames, stride=2)
    plants = draw_plants("wide", 2, seed=21)
    refs = [Reference("sine", 90.0, 3.0), Reference("tooth", 90.0, 1.0)]
    a = policy_logs(pol, plants, refs, [7, 8], duration=0.4)
    b = design1_logs(plants, refs, [7, 8], duration=0.4, nominal=load_config("wide").plant)
    assert np.array_equal(a, b)


def test_nonzero_v_residual_changes_the_command() -> None:
    pol = _policy(bias=0.2)
    plants = draw_plants("wide", 1, seed=21)
    ref = [Reference("sine", 90.0, 1.0)]
    a = policy_logs(pol, plants, ref, [7], duration=0.05)
    b = design1_logs(plants, ref, [7], duration=0.05, nominal=load_config("wide").plant)
    assert not np.allclose(a[..., 3], b[..., 3])


@pytest.mark.parametrize(("space", "scale"), [("v", 3000.0), ("gain", 10.0)])
def test_vector_env_v_and_gain_spaces_match_single_env(space: str, scale: float) -> None:
    kw = {"config": "wide", "base": "design1", "residual_space": space, "residual_scale": scale}
    venv = ResidualForceVectorEnv(num_envs=2, max_episode_steps=50, **kw)
    obs_v, _ = venv.reset(seed=5)
    envs = [ResidualForceEnv(**kw) for _ in range(2)]
    obs_s = np.stack([e.reset(seed=5 + i)[0] for i, e in enumerate(envs)])
    assert np.array_equal(obs_v, obs_s)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, (2, 1)).astype(np.float32)
        obs_v, _, _, _, info_v = venv.step(a)
        out = [e.step(a[i]) for i, e in enumerate(envs)]
        assert np.array_equal(obs_v, np.stack([o[0] for o in out]))
        assert np.allclose(info_v["u_residual"], [o[4]["u_residual"] for o in out], rtol=0, atol=0)


# ---- the residual's gain does not depend on position -------------------------------------------
def _force_change(space: str, scale: float, x0: float, a: float = 0.3, n: int = 3) -> float:
    """Change of the true force [N] after ``n`` ms of residual ``a`` (vs none), piston at ``x0``."""
    forces = []
    for act in (0.0, a):
        env = ResidualForceEnv(base="design1", residual_space=space, residual_scale=scale)
        env.reset(seed=0, options={"initial_position": x0, "noise_seed": 1,
                                   "reference": Reference("sine", 0.0, 1.0)})
        for _ in range(5):
            env.step(np.array([0.0], dtype=np.float32))
        for _ in range(n):
            info = env.step(np.array([act], dtype=np.float32))[4]
        forces.append(info["force_true"])
    return forces[1] - forces[0]


def test_v_residual_effect_on_force_rate_is_position_independent() -> None:
    """Nominal plant: the same v-residual moves F by the same amount 10/20 mm from a stop and mid-stroke.

    The spool residual of the same mid-stroke size moves it 2.4-4.4x more near the stops
    (h grows as a chamber shrinks), so the comparison can fail.
    """
    v = {x: _force_change("v", 2000.0, x) for x in (0.01, 0.02, 0.25, 0.48)}
    sp = {x: _force_change("spool", 0.4, x) for x in (0.01, 0.25)}
    assert v[0.25] > 0.5  # 600 N/s for 3 ms through the 100 Hz valve: ~0.85 N
    for x in (0.01, 0.02, 0.48):
        assert v[x] / v[0.25] == pytest.approx(1.0, abs=0.1)
    assert sp[0.01] / sp[0.25] > 2.0


def test_residual_space_is_checked() -> None:
    with pytest.raises(ConfigError, match="residual_space"):
        ResidualForceEnv(residual_space="force")
    with pytest.raises(ConfigError, match=r"\[0, 2\]"):
        ResidualForceEnv(residual_space="spool", residual_scale=5000.0)
    with pytest.raises(ConfigError, match="N/s"):
        ResidualForceEnv(residual_space="v", residual_scale=-1.0)
    with pytest.raises(ConfigError, match="Design 1"):
        ResidualForceEnv(base="design2", residual_space="v", residual_scale=100.0)
    with pytest.raises(ConfigError, match="residual_space"):
        ResidualForceVectorEnv(num_envs=2, residual_space="u")


def test_control_command_v_space_splits_base_and_residual() -> None:
    """u_base is Design 1's command without dv at the same h; u = u_base + u_res; spool unchanged."""
    from pneumatic_env import kernel as K
    from pneumatic_env.controllers.design1 import Design1

    pn, c = Design1().arrays()
    s = np.zeros(CL.N_ROW)
    s[K.S_PLM], s[K.S_PRM], s[K.S_XM], s[K.S_VF] = 3.6e5, 3.4e5, 0.2, 0.01
    s[CL.X_FD], s[CL.X_DFD] = 20.0, 300.0
    r = Reference().to_array()
    cs0, cs1 = np.zeros(CL.N_CSTATE), np.zeros(CL.N_CSTATE)
    u0 = CL.control_command(s, r, 0.0, 1, 1, 5000.0, pn, c, cs0, 1e-4, 2e-3)
    assert s[CL.X_URES] == 0.0 and s[CL.X_UBASE] == u0
    u1 = CL.control_command(s, r, 0.1, 1, 1, 5000.0, pn, c, cs1, 1e-4, 2e-3)
    assert s[CL.X_UBASE] == pytest.approx(u0, rel=1e-12)
    assert u1 - u0 == pytest.approx(500.0 / (c[CL.C_BETA_N] * cs1[CL.CS_H]), rel=1e-9)
    assert s[CL.X_UBASE] + s[CL.X_URES] == pytest.approx(u1, rel=1e-12)


def test_hardware_loop_uses_the_same_v_rule() -> None:
    """The emulated rig's residual env in the v space: zero residual = Design 1's command rule."""
    import gymnasium as gym

    import pneumatic_env  # noqa: F401  (registers the ids)

    env = gym.make("PneumaticForceHardware-v0", config="emulated", base="design1", residual_space="v",
                   residual_scale=2000.0).unwrapped
    try:
        env.reset(seed=0, options={"reference": {"kind": "sine", "amplitude": 50.0, "frequency": 1.0}})
        for a in (0.0, 0.5):
            info = env.step(np.array([a], dtype=np.float32))[4]
            if a == 0.0:
                assert info["u_residual"] == 0.0
            else:
                assert info["u_residual"] != 0.0
                assert info["u_applied"] == pytest.approx(
                    np.clip(info["u_base"] + info["u_residual"], -2e-3, 2e-3), rel=1e-12)
    finally:
        env.close()
    with pytest.raises(ConfigError, match="N/s"):
        gym.make("PneumaticForceHardware-v0", config="emulated", base="design1", residual_space="v",
                 residual_scale=-5.0)


# ---- history --------------------------------------------------------------------------------
def test_history_stacks_newest_first_with_stride_and_resets() -> None:
    h = History(2, 1, frames=3, stride=2)
    out = h.reset(np.array([[1.0], [10.0]]))
    assert out.tolist() == [[1, 1, 1], [10, 10, 10]]
    for k in range(2, 6):
        out = h.push(np.array([[float(k)], [10.0 * k]]))
    assert out[0].tolist() == [5, 3, 1] and out[1].tolist() == [50, 30, 10]
    out = h.reset(np.array([[7.0], [0.0]]), mask=np.array([True, False]))
    assert out[0].tolist() == [7, 7, 7] and out[1].tolist() == [50, 30, 10]
    with pytest.raises(ConfigError, match="frames"):
        History(1, 1, frames=0)
    with pytest.raises(ConfigError, match="shape"):
        h.push(np.zeros((3, 1)))


def test_stateful_predict_resets_per_episode_and_matches_a_manual_stack() -> None:
    pol = _policy(frames=3, stride=2, bias=0.05)
    w0, b0 = pol.layers[0]
    pol.layers[-1] = (np.random.default_rng(3).standard_normal((1, 8)) * 0.1, np.array([0.05]))
    obs = np.random.default_rng(1).uniform(-1, 1, (6, 2, pol.n_obs))
    acts = [pol.predict(o) for o in obs]
    feats = [o @ pol.feature_matrix.T for o in obs]
    for t in (0, 5):  # t = 0: all three frames are the first one
        idx = [max(t - 2 * k, 0) for k in range(3)]
        x = np.concatenate([feats[i] for i in idx], axis=1)
        h = np.tanh(np.clip(x, -10, 10) @ w0.T + b0)
        w, b = pol.layers[-1]
        assert np.allclose(acts[t], np.clip(h @ w.T + b, -1, 1))
    pol.reset()
    assert np.array_equal(pol.predict(obs[0]), acts[0])
    pol.reset()
    fresh = pol.predict(obs[1])
    pol.predict(obs[3])
    assert np.array_equal(pol.predict(obs[1], episode_start=np.array([True, True])), fresh)
    assert pol.predict(obs[0][:1]).shape == (1, 1)  # a new batch size starts a fresh history


def test_history_policy_roundtrip_and_load_errors(tmp_path: Path) -> None:
    pol = _policy(frames=4, stride=2, bias=0.1)
    save_policy(pol, tmp_path / "p")
    back = load_policy(tmp_path / "p")
    assert back.history_frames == 4 and back.history_stride == 2 and back.stateful
    assert back.env_kwargs["residual_space"] == "v"
    obs = np.random.default_rng(0).uniform(-1, 1, (3, pol.n_obs))
    pol.reset()
    assert np.allclose(back.predict(obs), pol.predict(obs))
    import json

    meta = json.loads((tmp_path / "p" / "policy.json").read_text())
    meta["history"] = {"frames": 2, "stride": 2}
    (tmp_path / "p" / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(PolicyLoadError, match="frames"):
        load_policy(tmp_path / "p")


def test_old_spool_policy_file_still_loads_and_runs(tmp_path: Path) -> None:
    """A format-1 spool-space policy file (no residual_space, no history) loads and runs.

    Written as the format-1 writer did; plus, where the git history is at hand, the policy
    shipped before the v-space one, extracted from its commit.
    """
    import json
    import subprocess

    pol = _policy(space="spool", scale=1.0, bias=0.0)
    pol.env_kwargs.pop("residual_space")
    folder = save_policy(pol, tmp_path / "old")
    meta = json.loads((folder / "policy.json").read_text())
    meta["format_version"] = 1
    (folder / "policy.json").write_text(json.dumps(meta))
    back = load_policy(folder)
    assert not back.stateful and back.make_env().unwrapped.residual_space == "spool"
    plants = draw_plants("wide", 1, seed=3)
    ref = [Reference("sine", 90.0, 1.0)]
    assert np.array_equal(policy_logs(back, plants, ref, [1], duration=0.05),
                          design1_logs(plants, ref, [1], duration=0.05, nominal=load_config("wide").plant))
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    for name in ("policy.json", "policy.npz"):
        out = subprocess.run(["git", "show", f"dd6a201:policies/residual_ppo/{name}"], cwd=ROOT, capture_output=True)
        if out.returncode != 0:
            pytest.skip("the old shipped policy is not in this checkout's git history")
        (shipped / name).write_bytes(out.stdout)
    old = load_policy(shipped)
    assert old.meta["format_version"] == 1 and old.make_env().unwrapped.residual_space == "spool"
    logs = policy_logs(old, plants, ref, [1], duration=0.05)
    assert np.all(np.isfinite(logs))


def test_training_wrapper_history_matches_inference() -> None:
    """The training VecEnv wrapper stacks exactly as agents.history does, terminal frames included."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    from agents.sb3_vec import make_sb3_vec_env
    from agents.train import RewardSection, _TrainingWrapper

    class Recorder(VecEnvWrapper):
        def __init__(self, venv):  # noqa: ANN001
            super().__init__(venv)
            self.seen: list[tuple[np.ndarray, list]] = []

        def reset(self):  # noqa: ANN202
            obs = self.venv.reset()
            self.seen.append((obs.copy(), []))
            return obs

        def step_wait(self):  # noqa: ANN202
            obs, rew, done, infos = self.venv.step_wait()
            self.seen.append((obs.copy(), [(i, info["terminal_observation"].copy()) for i, info in enumerate(infos)
                                            if "terminal_observation" in info]))
            return obs, rew, done, infos

    kw = {"config": "wide", "base": "design1", "residual_space": "v", "residual_scale": 2000.0,
          "preview_steps": 2, "preview_dt": 5e-3}
    raw = Recorder(make_sb3_vec_env(ResidualForceVectorEnv, num_envs=2, monitor=False, step_info=False,
                                    max_episode_steps=7, **kw))
    venv = _TrainingWrapper(raw, 2, RewardSection(kind="abs"), 100.0, (3, 2))
    got = [(venv.reset(), {})]
    for _ in range(9):
        o, _, _, infos = venv.step(np.zeros((2, 1), dtype=np.float32))
        got.append((o, {i: info["terminal_observation"] for i, info in enumerate(infos)
                        if "terminal_observation" in info}))
    fm = feature_map(13, 2)
    hist = History(2, 13, 3, 2)
    n_ends = 0
    for t, (obs, ends) in enumerate(raw.seen):
        if t == 0:
            want = hist.reset(obs @ fm.T)
        else:
            x = obs @ fm.T
            for i, term in ends:
                x[i] = fm @ term
            want = hist.push(x)
            for i, _ in ends:
                assert np.allclose(got[t][1][i], want[i], atol=1e-5)
                n_ends += 1
            if ends:
                mask = np.zeros(2, dtype=bool)
                mask[[i for i, _ in ends]] = True
                want = hist.reset(obs @ fm.T, mask)
        assert np.allclose(got[t][0], want, atol=1e-5), t
    assert n_ends == 2  # both sub-envs finished their 7-step episode once


def test_tiny_training_with_v_space_and_history_exports_a_loadable_policy(tmp_path: Path) -> None:
    """train(): v space + history + worst-row selection -> best_policy/ loads and runs."""
    import yaml

    from agents.train import load_train_config, train

    cfg = {
        "algo": "ppo", "total_timesteps": 128, "seed": 1, "n_envs": 2, "vec_env": "native",
        "env": {"config": "wide_full", "base": "design1", "residual_space": "v", "residual_scale": 3000.0,
                "max_episode_steps": 40, "overrides": {"preview_steps": 2, "preview_dt": 0.005}},
        "reward": {"kind": "abs", "scale": 10.0, "action_rate_penalty": 0.1},
        "policy": {"net_arch": [8], "history_frames": 3, "history_stride": 2},
        "algo_kwargs": {"n_steps": 32, "batch_size": 32, "n_epochs": 1},
        "validation": {"every_steps": 64, "n_plants": 1, "duration": 0.1, "t_start": 0.05,
                       "selection": "worst_row", "references": [{"kind": "sine", "amplitude": 50, "frequency": 2}]},
        "checkpoint": {"every_steps": 64}, "logging": {"formats": ["csv"], "progress_bar": False},
    }
    path = tmp_path / "tiny_v.yaml"
    path.write_text(yaml.safe_dump(cfg))
    summary = train(load_train_config(path), tmp_path / "run", verbose=0)
    assert summary["timesteps"] >= 128
    pol = load_policy(tmp_path / "run" / "best_policy")
    assert pol.history_frames == 3 and pol.env_kwargs["residual_space"] == "v"
    assert pol.meta["validation"]["selection"] == "worst_row" and "worst_row" in pol.meta["validation"]
    logs = policy_logs(pol, draw_plants("wide_full", 1, seed=5), [Reference("sine", 50.0, 2.0)], [3], duration=0.05)
    assert np.all(np.isfinite(logs))
    bad = dict(cfg, policy={"history_frames": 0})
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match="history"):
        load_train_config(path)
    bad = dict(cfg, env=dict(cfg["env"], residual_space="force"))
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ConfigError, match="residual_space"):
        load_train_config(path)


def test_history_policy_on_the_vector_env_matches_policy_logs() -> None:
    """A stateful policy driven over the native vector env gives policy_logs' trajectories."""
    pol = _policy(frames=3, stride=2)
    pol.layers[-1] = (np.random.default_rng(4).standard_normal((1, 8)) * 0.2, np.array([0.02]))
    plants = draw_plants("wide", 2, seed=9)
    refs = [Reference("sine", 60.0, 2.0), Reference("triangle", 80.0, 1.0)]
    logs = policy_logs(pol, plants, refs, [11, 12], duration=0.03)
    venv = pol.make_vector_env(2, max_episode_steps=None)
    obs, _ = venv.reset(options={"plant": plants, "reference": refs, "noise_seed": [11, 12]})
    pol.reset()
    for _ in range(30):
        obs, _, _, _, info = venv.step(pol.predict(obs).astype(np.float32))
    assert np.array_equal(info["force_measured"], logs[:, -1, 1])


def test_tuned_base_recipe_with_zero_residual_is_the_benchmarks_design1_tuned_bit_for_bit() -> None:
    """history/configs/train/residual_v_tuned.yaml's base is the benchmark's design1_tuned for wide_full.

    A zero v-residual policy built from that recipe's env (its base_gains), run the way the
    benchmark runs a policy (base rebuilt on the preset's nominal model), gives the same logs
    as the benchmark's design1_tuned controller (gains read from configs/tuned/) alone.
    """
    from agents.train import env_kwargs_of, load_train_config
    from evaluation.tuning import tuned_design1
    from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal
    from pneumatic_env.rollout import simulate_batch

    cfg = load_train_config(ROOT / "history" / "configs" / "train" / "residual_v_tuned.yaml")
    kw = env_kwargs_of(cfg)
    n = 11 + int(kw["preview_steps"])
    frames = cfg.policy.history_frames
    w = n * frames
    pol = LoadedPolicy(env_kwargs=kw, feature_matrix=feature_map(n, int(kw["preview_steps"])), obs_mean=np.zeros(w),
                       obs_var=np.ones(w), clip_obs=10.0, epsilon=1e-8,
                       layers=[(np.ones((4, w)), np.zeros(4)), (np.zeros((1, 4)), np.zeros(1))],
                       log_std=np.array([-1.0]), history_frames=frames, history_stride=cfg.policy.history_stride)
    nom = nominal_model("wide_full")
    plants = draw_plants("wide_full", 2, seed=23)
    refs = [Reference("sine", 90.0, 3.0), Reference("tooth", 90.0, 1.0)]
    a = policy_logs(policy_on_nominal(pol, nom), plants, refs, [7, 8], duration=0.4)
    b = simulate_batch(plants, refs, [tuned_design1("wide_full", nom)] * 2, 0.4, [7, 8])
    assert np.array_equal(a, b)
    # and it is not the paper-gain Design 1 (the test could tell them apart)
    c = simulate_batch(plants, refs, [nom.design1()] * 2, 0.4, [7, 8])
    assert not np.allclose(a[..., 3], c[..., 3])
