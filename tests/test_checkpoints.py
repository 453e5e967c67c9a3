"""Checkpoints and run folders (reliability: code never loaded from files, atomic writes): no code from files, atomic, never mixed.

Each test here fails without its guard in :mod:`agents.checkpoints` or :mod:`agents.policy`.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from agents import checkpoints as ckpt
from agents.policy import LoadedPolicy, feature_map, load_policy, save_policy
from agents.train import load_train_config, train
from pneumatic_env.exceptions import ConfigError, PolicyLoadError

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "configs" / "train" / "tiny.yaml"


class _Payload:
    """Unpickling this object creates the file ``marker`` (stands for arbitrary code)."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):  # noqa: ANN204
        return (open, (self.marker, "w"))


@pytest.fixture(scope="module")
def run(tiny_training_run: Path) -> Path:
    return tiny_training_run  # shared with tests/test_agents.py (conftest); tests that modify it copy it


def _copy(run: Path, dst: Path) -> Path:
    shutil.copytree(run, dst)
    return dst


def _cfg(total: int = 384):
    return dataclasses.replace(load_train_config(TINY), total_timesteps=total)


# ---- item 1: nothing executable is read -----------------------------------------------------
def test_run_folder_holds_no_pickle(run: Path) -> None:
    assert not list(run.rglob("*.pkl"))
    state = json.loads((run / "checkpoints" / "rl_model_128_steps.json").read_text())
    assert state["num_timesteps"] == 128 and state["train_config"]["policy"]["net_arch"] == [16]


def test_resume_never_unpickles_the_zips_data(run: Path, tmp_path: Path) -> None:
    """A checkpoint zip whose SB3 ``data`` carries a pickled payload resumes without running it."""
    r = _copy(run, tmp_path / "r")
    zp = r / "checkpoints" / "rl_model_256_steps.zip"
    marker = tmp_path / "pwned"
    with zipfile.ZipFile(zp) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    data = json.loads(entries["data"])
    data["clip_range"] = {":type:": "<class 'function'>",
                          ":serialized:": base64.b64encode(pickle.dumps(_Payload(marker))).decode()}
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(zp, "w") as z:
        for n, b in entries.items():
            z.writestr(n, b)
    # (the payload works: SB3's own loader runs it)
    from stable_baselines3.common.save_util import json_to_data

    json_to_data(json.dumps({"x": data["clip_range"]}))
    assert marker.exists()
    marker.unlink()
    summary = train(_cfg(), r, resume=zp, progress_bar=False, verbose=0)
    assert summary["timesteps"] == 384
    assert not marker.exists(), "resume unpickled the checkpoint's data"


def test_resume_refuses_a_pickled_vecnormalize(run: Path, tmp_path: Path) -> None:
    """Checkpoints of the old format (VecNormalize .pkl) are refused, not unpickled."""
    r = tmp_path / "old"
    (r / "checkpoints").mkdir(parents=True)
    shutil.copy(run / "checkpoints" / "rl_model_128_steps.zip", r / "checkpoints" / "rl_model_128_steps.zip")
    marker = tmp_path / "pwned"
    (r / "checkpoints" / "rl_model_vecnormalize_128_steps.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    with pytest.raises(ConfigError, match="older version.*refused"):
        train(_cfg(), tmp_path / "new", resume=r / "checkpoints" / "rl_model_128_steps.zip",
              progress_bar=False, verbose=0)
    assert not marker.exists()


def test_vecnormalize_npz_is_checked(run: Path, tmp_path: Path) -> None:
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    class E(gym.Env):
        observation_space = gym.spaces.Box(-1, 1, (13,), np.float32)
        action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

    good = dict(np.load(run / "model.vecnormalize.npz"))
    venv = DummyVecEnv([E])
    assert ckpt.load_vecnormalize(run / "model.vecnormalize.npz", venv).obs_rms.mean.shape == (13,)
    for bad, match in (({"obs_var": np.full(13, np.nan)}, "non-finite"),
                       ({"obs_mean": np.zeros(12)}, "shape"),
                       ({"obs_var": -np.ones(13)}, "negative variance"),
                       ({"obs_mean": np.array([_Payload(tmp_path / "x")] * 13, dtype=object)}, "plain numpy")):
        np.savez(tmp_path / "v.npz", **{**good, **bad})
        with pytest.raises(ConfigError, match=match):
            ckpt.load_vecnormalize(tmp_path / "v.npz", venv)
    assert not (tmp_path / "x").exists()


# ---- the numpy policy format: its three guards ------------------------------------------------
def _policy(hidden: int = 4) -> LoadedPolicy:
    from agents.policy import config_block
    from pneumatic_env.config import load_config

    n = 13
    kw = {"config": config_block(load_config("wide")), "base": "design1", "residual_scale": 0.5,
          "agent_period": 1e-3, "preview_steps": 2, "preview_dt": 5e-3}
    rng = np.random.default_rng(0)
    return LoadedPolicy(env_kwargs=kw, feature_matrix=feature_map(n, 2), obs_mean=np.zeros(n), obs_var=np.ones(n),
                        clip_obs=10.0, epsilon=1e-8,
                        layers=[(rng.standard_normal((hidden, n)), np.zeros(hidden)), (np.zeros((1, hidden)), np.zeros(1))],
                        log_std=np.array([-1.0]))


def _rewrite_npz(folder: Path, **changes: object) -> None:
    with np.load(folder / "policy.npz") as z:
        arrs = {k: z[k] for k in z.files}
    arrs.update(changes)
    np.savez(folder / "policy.npz", **arrs)


def test_policy_npz_with_a_pickled_array_is_refused(tmp_path: Path) -> None:
    """``allow_pickle=False``: an object array in policy.npz is refused and never unpickled."""
    save_policy(_policy(), tmp_path / "p")
    marker = tmp_path / "pwned"
    _rewrite_npz(tmp_path / "p", b0=np.array([_Payload(marker)] * 4, dtype=object))
    with pytest.raises(PolicyLoadError, match="cannot read the weights"):
        load_policy(tmp_path / "p")
    assert not marker.exists()


def test_policy_with_non_finite_weights_is_refused(tmp_path: Path) -> None:
    save_policy(_policy(), tmp_path / "p")
    w = np.zeros((1, 4))
    w[0, 2] = np.inf
    _rewrite_npz(tmp_path / "p", w1=w)
    with pytest.raises(PolicyLoadError, match="non-finite"):
        load_policy(tmp_path / "p")


def test_policy_with_mismatched_layer_shapes_is_refused(tmp_path: Path) -> None:
    save_policy(_policy(), tmp_path / "p")
    _rewrite_npz(tmp_path / "p", w1=np.zeros((1, 5)))
    with pytest.raises(PolicyLoadError, match=r"layer 1: weight \(1, 5\).*do not chain"):
        load_policy(tmp_path / "p")


# ---- item 4: atomic writes, run folders, changed network -------------------------------------
def test_atomic_write_keeps_the_old_file_when_killed_mid_save(tmp_path: Path) -> None:
    target = tmp_path / "rl_model_1_steps.zip"
    target.write_bytes(b"previous checkpoint")
    with pytest.raises(KeyboardInterrupt), ckpt.atomic_write(target) as f:
        f.write(b"half a ")
        raise KeyboardInterrupt  # SIGTERM/Ctrl-C in the middle of model.save
    assert target.read_bytes() == b"previous checkpoint"
    assert [p.name for p in tmp_path.iterdir()] == [target.name]


def test_checkpoint_without_run_state_is_not_resumed(run: Path, tmp_path: Path) -> None:
    r = _copy(run, tmp_path / "r")
    (r / "checkpoints" / "rl_model_256_steps.json").unlink()  # the save was killed before its last file
    with pytest.raises(ConfigError, match="incomplete checkpoint"):
        train(_cfg(), r, resume=r / "checkpoints" / "rl_model_256_steps.zip", progress_bar=False, verbose=0)


def test_a_new_run_never_mixes_with_an_old_one(run: Path, tmp_path: Path) -> None:
    r = _copy(run, tmp_path / "r")
    (r / "notes.txt").write_text("mine")
    before = (r / "best_policy" / "policy.npz").read_bytes()
    with pytest.raises(ConfigError, match="already holds a training run.*--overwrite"):
        train(_cfg(128), r, progress_bar=False, verbose=0)
    assert (r / "best_policy" / "policy.npz").read_bytes() == before  # nothing touched
    summary = train(dataclasses.replace(_cfg(128), seed=11), r, progress_bar=False, verbose=0, overwrite=True)
    assert summary["timesteps"] == 128
    assert (r / "notes.txt").read_text() == "mine"  # not a file of the trainer's
    assert not (r / "checkpoints" / "rl_model_256_steps.zip").exists()  # the old run's checkpoint is gone
    ev = np.loadtxt(r / "eval.csv", delimiter=",", skiprows=1, ndmin=2)
    assert ev[:, 0].max() == 128 and len(ev) == 2  # the 128-step validation and the final one, no old rows


def test_resume_from_an_older_checkpoint_into_its_run_is_refused(run: Path, tmp_path: Path) -> None:
    r = _copy(run, tmp_path / "r")
    with pytest.raises(ConfigError, match="already went on to 256 agent steps"):
        train(_cfg(), r, resume=r / "checkpoints" / "rl_model_128_steps.zip", progress_bar=False, verbose=0)
    summary = train(_cfg(256), tmp_path / "branch", resume=r / "checkpoints" / "rl_model_128_steps.zip",
                    progress_bar=False, verbose=0)
    assert summary["timesteps"] == 256
    ev = np.loadtxt(tmp_path / "branch" / "eval.csv", delimiter=",", skiprows=1, ndmin=2)
    assert ev[0, 0] == 256  # the branch's own rows only


def test_resume_with_a_changed_network_is_refused(run: Path, tmp_path: Path) -> None:
    cfg = load_train_config(TINY)
    for changed in (dataclasses.replace(cfg, policy=dataclasses.replace(cfg.policy, net_arch=[32])),
                    dataclasses.replace(cfg, policy=dataclasses.replace(cfg.policy, activation="relu")),
                    dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, residual_scale=0.2)),
                    dataclasses.replace(cfg, normalize=dataclasses.replace(cfg.normalize, clip_obs=5.0))):
        with pytest.raises(ConfigError, match="changes what the checkpoint was trained as"):
            train(changed, tmp_path / "x", resume=run / "checkpoints" / "rl_model_256_steps.zip",
                  progress_bar=False, verbose=0)
    assert not (tmp_path / "x").exists()  # refused before the folder was made


def test_unwritable_output_is_refused_before_compute(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    with pytest.raises(ConfigError, match="not writable|not a folder"):
        ckpt.prepare_run_folder(tmp_path / "file" / "run")
    with pytest.raises(ConfigError, match="not a folder"):
        ckpt.prepare_run_folder(tmp_path / "file")


def test_fine_tuning_on_another_plant_preset_may_resume(run: Path, tmp_path: Path) -> None:
    """env.config (the plants) may change on resume, as in the shipped policy's phase 2."""
    cfg = load_train_config(TINY)
    ft = dataclasses.replace(cfg, total_timesteps=384, env=dataclasses.replace(cfg.env, config="wide_stops"))
    summary = train(ft, tmp_path / "ft", resume=run / "checkpoints" / "rl_model_256_steps.zip",
                    progress_bar=False, verbose=0)
    assert summary["timesteps"] == 384 and summary["resumed_from"].endswith("rl_model_256_steps.zip")


def test_resume_refuses_nan_optimizer_moments(run: Path, tmp_path: Path) -> None:
    """The optimizer's Adam moments are checked too (a NaN there gives NaN weights at the first update)."""
    import torch
    from stable_baselines3.common.save_util import load_from_zip_file, save_to_zip_file

    r = _copy(run, tmp_path / "r")
    zp = r / "checkpoints" / "rl_model_256_steps.zip"
    data, params, variables = load_from_zip_file(str(zp), load_data=True)
    state = params["policy.optimizer"]["state"]
    first = next(iter(state.values()))
    first["exp_avg_sq"] = torch.full_like(first["exp_avg_sq"], float("nan"))
    save_to_zip_file(str(zp), data=data, params=params, pytorch_variables=variables)
    with pytest.raises(ConfigError, match=r"optimizer.*non-finite"):
        train(_cfg(), tmp_path / "new", resume=zp, progress_bar=False, verbose=0)
