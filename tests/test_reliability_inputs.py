"""Bad files and folders, bounded allocations, validation gaps: a clear error, never a traceback.

Input that is not UTF-8 text, YAML built to exhaust the reader, an output that cannot be
written, corrupted side files of a resumable job, settings that would allocate or run without
bound, and values that make a learned policy or a training run return NaN are refused with a
typed error naming the file or the setting.
"""

from __future__ import annotations

import codecs
import gzip
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from gymnasium.error import ResetNeeded

from agents.config import config_from_mapping, load_train_config
from pneumatic_env import cli, outdir
from pneumatic_env.config import load_config
from pneumatic_env.exceptions import ConfigError, PolicyLoadError

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "configs" / "train" / "tiny.yaml"
PAPER = ROOT / "configs" / "paper_rig.yaml"
CSV = "t_s,u_V\n0,5\n0.0001,5.5\n0.0002,6\n"


@pytest.fixture(autouse=True)
def _release_locks():
    yield
    outdir.release_output_dirs()


def _encoded(kind: str, text: str) -> bytes:
    if kind == "gzip":
        return gzip.compress(text.encode())
    if kind == "utf-16":
        return codecs.BOM_UTF16_LE + text.encode("utf-16-le")
    if kind == "utf-16-nobom":
        return text.encode("utf-16-le")
    if kind == "latin-1":
        return ("# Kraftregelung für den Prüfstand\n" + text).encode("latin-1")
    return bytes(range(256)) * 8 + text.encode()  # binary


KINDS = {"gzip": "gzip", "utf-16": "UTF-16", "utf-16-nobom": "UTF-16", "latin-1": "not UTF-8", "binary": "binary"}


# ---- bad files -----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", list(KINDS))
def test_a_preset_that_is_not_utf8_names_the_file_and_encoding(kind: str, tmp_path: Path) -> None:
    p = tmp_path / "rig.yaml"
    p.write_bytes(_encoded(kind, PAPER.read_text()))
    with pytest.raises(ConfigError, match=rf"rig\.yaml.*{KINDS[kind]}"):
        load_config(p)


@pytest.mark.parametrize("kind", list(KINDS))
def test_a_replay_csv_or_training_config_that_is_not_utf8_is_refused(kind: str, tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "log.csv"
    log.write_bytes(_encoded(kind, CSV))
    assert cli.main(["simulate", "--input", str(log), "--output", str(tmp_path / "out.csv")]) == 2
    err = capsys.readouterr().err
    assert "log.csv" in err and KINDS[kind] in err and "Traceback" not in err
    assert not (tmp_path / "out.csv").exists()
    cfg = tmp_path / "train.yaml"
    cfg.write_bytes(_encoded(kind, TINY.read_text()))
    with pytest.raises(ConfigError, match=rf"train\.yaml.*{KINDS[kind]}"):
        load_train_config(cfg)


def _bomb() -> str:
    lines = ['a: &a ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    for i in range(1, 9):
        prev, cur = chr(96 + i), chr(97 + i)
        lines.append(f"{cur}: &{cur} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(("text", "match"), [
    ("default:\n  plant: " + "[" * 200 + "]" * 200 + "\n", "nested deeper"),
    ("default:\n  plant: {}\n" + _bomb(), "alias bomb"),
    ("default:\n  plant:\n    mass: 1" + "0" * 400 + "\n", "too large for a float"),
    ("default:\n  plant:\n    mass: 1" + "0" * 5000 + "\n", "too long"),
])
def test_yaml_built_to_exhaust_the_reader_is_a_config_error(text: str, match: str, tmp_path: Path) -> None:
    p = tmp_path / "evil.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=rf"evil\.yaml.*{match}"):
        load_config(p)
    with pytest.raises(ConfigError, match=match):
        load_train_config(p)


@pytest.mark.parametrize("argv", [
    ["freqresp", "--no-progress", "--freqs", "5"],
    ["step", "--no-progress"],
    ["benchmark", "--task", "position", "--no-progress", "--plants", "1", "--scenarios", "step_100mm"],
    ["distill", "--no-progress", "--rounds", "0", "--episodes", "1", "--n-envs", "2", "--steps", "10"],
])
def test_an_output_that_is_a_file_or_under_one_is_refused_before_compute(argv: list[str], tmp_path: Path,
                                                                         capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "a_file"
    f.write_text("mine")
    assert cli.main([*argv, "--output", str(f)]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert cli.main([*argv, "--output", str(f / "sub")]) == 2
    assert "not writable" in capsys.readouterr().err
    assert f.read_text() == "mine"


def test_single_file_outputs_are_checked_before_compute(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "log.csv"
    log.write_text(CSV)
    (tmp_path / "dir").mkdir()
    (tmp_path / "a_file").write_text("")
    for out, msg in ((tmp_path / "dir", "is a folder"), (tmp_path / "a_file" / "x.csv", "is a file, not a folder"),
                     (tmp_path / "missing" / "x.csv", "does not exist")):
        assert cli.main(["simulate", "--input", str(log), "--output", str(out)]) == 2
        assert msg in capsys.readouterr().err
        assert cli.main(["tune", "--preset", "paper_rig", "--plants", "1", "--scenarios", "sine_90N_1Hz",
                         "--no-progress", "--output", str(out)]) == 2
        assert msg in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only files")
def test_a_read_only_output_file_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "ro.csv"
    p.write_text("")
    p.chmod(0o444)
    with pytest.raises(ConfigError, match="not writable"):
        outdir.prepare_output_file(p)


# ---- corrupted side files of resumable jobs ---------------------------------------------------
def _finished_trial(folder: Path, rms: float) -> None:
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"timesteps": 256, "wall_time_s": 1.0,
                                                     "final_validation": {"rms": rms}}))
    (folder / "eval_refs.csv").write_text("timesteps,reference,peak,d1_peak,rms,d1_rms\n"
                                          f"256,sine,10,10,{rms},10\n")


def test_a_sweep_recomputes_logged_scores_and_skips_garbage_lines(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from agents.sweep import load_sweep, run_sweep, trial_params

    spec = load_sweep(ROOT / "configs" / "sweep" / "tiny.yaml")
    out = tmp_path / "sw"
    n = len(trial_params(spec))
    for k in range(n):
        _finished_trial(out / f"trial_{k}", 5.0 + k)
    from agents.sweep import _spec_record

    (out / "sweep.yaml").write_text(yaml.safe_dump(_spec_record(spec, trial_params(spec), None), sort_keys=False))
    edited = {"trial": 0, "params": trial_params(spec)[0], "metric": spec.metric, "score": 0.001}
    (out / "trials.jsonl").write_bytes(json.dumps(edited).encode() + b"\n[1, 2]\n\xff\xfe garbage\n"
                                       + b'{"trial": 99}\n{"trial": "x"}\n')
    rows = run_sweep(spec, out, progress=False)  # every trial finished: nothing trains
    assert {r["trial"]: r["score"] for r in rows} == {k: pytest.approx((5.0 + k) / 10) for k in range(n)}
    assert "differs from its folder" in capsys.readouterr().out


def test_a_corrupted_seed_summary_is_redone_and_a_broken_config_record_named(tmp_path: Path,
                                                                           capsys: pytest.CaptureFixture[str]) -> None:
    from agents.seeds import _check_same_config, _finished

    d = tmp_path / "seed_0"
    d.mkdir()
    for junk in (b"{\"timesteps\": 12", b"\x1f\x8b\x08\x00gz", b"[1, 2]"):
        (d / "summary.json").write_bytes(junk)
        assert not _finished(d)  # trained again, the folder kept aside
    assert "training seed_0 again" in capsys.readouterr().out
    for junk in (b"env: [unclosed", b"\xff\xfe\x00\x01", b"- a list"):
        (d / "train_config.yaml").write_bytes(junk)
        with pytest.raises(ConfigError, match=r"train_config\.yaml"):
            _check_same_config(d, load_train_config(TINY))


# ---- bounds ----------------------------------------------------------------------------------
def test_frame_skip_and_agent_period_are_bounded_before_any_allocation() -> None:
    import gymnasium as gym

    import pneumatic_env  # noqa: F401
    from pneumatic_env.position import PneumaticPositionEnv
    from pneumatic_env.residual import residual_config

    for fs in (10**9, 10**4 + 1):
        with pytest.raises(ConfigError, match="at most 1 s"):
            gym.make("PneumaticForce-v0", frame_skip=fs)
        with pytest.raises(ConfigError, match="at most 1 s"):
            PneumaticPositionEnv(frame_skip=fs)
    gym.make("PneumaticForce-v0", frame_skip=10**4).close()  # the limit itself is allowed
    for ap in (float("inf"), float("nan"), 1e300, 2.0):
        with pytest.raises(ConfigError, match="agent_period"):
            residual_config("wide", ap, 1.0)
    from agents.config import env_kwargs_of

    with pytest.raises(ConfigError, match="agent_period"):  # a training config's (and a policy's) agent_period
        env_kwargs_of(config_from_mapping({"env": {"agent_period": 5.0}}))


def test_a_replay_log_with_a_huge_time_gap_is_refused_before_allocating(tmp_path: Path) -> None:
    from pneumatic_env.replay import ReplayInputError, read_commands

    log = tmp_path / "gap.csv"
    log.write_text("t_s,u_V\n0,5\n0.0001,5\n1e9,5\n")
    with pytest.raises(ReplayInputError, match=r"limited to 3600 s.*line 4"):
        read_commands(log, load_config("paper_rig").plant)


@pytest.mark.parametrize(("argv", "match"), [
    (["--freqs", "0"], "finite values in"), (["--freqs", "inf"], "finite values in"),
    (["--freqs", "1e-6"], "lowest measured is 0.05 Hz"), (["--points", "100000000"], "--points"),
    (["--segments", "100000"], "segments"), (["--fmax", "inf"], "--fmax"),
    (["--freqs", "0.05,1", "--segments", "64", "--loop", "design1,design2"], "simulated seconds"),
])
def test_freqresp_frequencies_are_bounded_before_any_allocation(argv: list[str], match: str, tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["freqresp", "--no-progress", *argv, "--output", str(tmp_path / "fr")]) == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "fr").exists()


# ---- validation gaps -------------------------------------------------------------------------
def _my_preset(tmp_path: Path, mass: float = 0.9) -> Path:
    data = yaml.safe_load(PAPER.read_text())
    data["default"]["plant"]["mass"] = mass
    mine = tmp_path / "mine"
    mine.mkdir(exist_ok=True)
    (mine / "paper_rig.yaml").write_text(yaml.safe_dump(data))
    return mine / "paper_rig.yaml"


def test_tuned_gains_belong_to_the_preset_not_its_file_name(tmp_path: Path) -> None:
    from pneumatic_env.controllers.nominal import nominal_model
    from pneumatic_env.controllers.tuned import TUNED_DIR, tuned_design1, tuned_path

    preset = _my_preset(tmp_path)
    assert tuned_path(preset) == preset.parent / "tuned" / "design1_paper_rig.yaml"  # beside it, not shipped
    with pytest.raises(ConfigError, match="no tuned gains"):
        tuned_design1(preset, nominal_model(preset))
    (preset.parent / "tuned").mkdir()
    shutil.copy(TUNED_DIR / "design1_paper_rig.yaml", tuned_path(preset))  # the shipped rig's gains, copied
    with pytest.raises(ConfigError, match="tuned for another preset"):
        tuned_design1(preset, nominal_model(preset))
    tuned_design1("paper_rig", nominal_model("paper_rig"))  # the shipped preset keeps its gains


def test_tune_of_your_own_preset_never_writes_into_the_package(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    import evaluation.tuning as T

    preset = _my_preset(tmp_path)
    shipped = {p: p.read_bytes() for p in T.TUNED_DIR.glob("*.yaml")}
    fake = {"format": T.TUNED_FORMAT, "preset": "paper_rig", "preset_sha256": T.preset_fingerprint(preset),
            "command": ["pneumatic-force", "tune"], "gains": {"K": [700.0, 150.0]}, "score": {},
            "paper_gains_score": {}}
    monkeypatch.setattr(T, "tune", lambda *a, **k: fake)  # the search itself is tested elsewhere
    assert cli.main(["tune", "--preset", str(preset), "--no-progress"]) == 0
    assert {p: p.read_bytes() for p in T.TUNED_DIR.glob("*.yaml")} == shipped
    written = preset.parent / "tuned" / "design1_paper_rig.yaml"
    assert T.load_tuned(preset)["gains"]["K"] == [700.0, 150.0] and written.is_file()


@pytest.mark.parametrize("key,value", [("epsilon", -1e-8), ("epsilon", 0.0), ("obs_count", -5.0),
                                       ("ret_count", 0.0), ("obs_mean", np.nan), ("gamma", 1.5),
                                       ("clip_obs", 0.0)])
def test_resume_refuses_normalisation_statistics_that_make_nan(key: str, value: float, tmp_path: Path) -> None:
    from types import SimpleNamespace

    from gymnasium.spaces import Box

    from agents.checkpoints import load_vecnormalize

    a = {"obs_mean": np.zeros(3), "obs_var": np.ones(3), "obs_count": 10.0, "ret_mean": 0.0, "ret_var": 1.0,
         "ret_count": 10.0, "clip_obs": 10.0, "clip_reward": 10.0, "gamma": 0.99, "epsilon": 1e-8,
         "norm_obs": True, "norm_reward": True}
    a[key] = np.full(3, value) if key == "obs_mean" else value
    np.savez(tmp_path / "v.npz", **{k: np.asarray(v) for k, v in a.items()})
    venv = SimpleNamespace(observation_space=Box(-1, 1, (3,)))
    with pytest.raises(ConfigError, match=key):
        load_vecnormalize(tmp_path / "v.npz", venv)


def test_step_before_reset_on_the_env_classes_is_refused() -> None:
    from pneumatic_env.env import PneumaticForceEnv
    from pneumatic_env.position import PneumaticPositionEnv
    from pneumatic_env.residual import ResidualForceEnv

    for cls in (PneumaticForceEnv, PneumaticPositionEnv, ResidualForceEnv):
        env = cls()
        with pytest.raises(ResetNeeded, match="call reset"):
            env.step(0.0)
        env.reset(seed=0)
        env.step(0.0)
        env.close()


@pytest.mark.parametrize(("key", "value"), [
    ("gamma", 1.5), ("gamma", 0.0), ("gamma", -0.1), ("learning_rate", -3e-4), ("learning_rate", 0.0),
    ("gae_lambda", 1.2), ("n_steps", 0), ("batch_size", 1), ("n_epochs", 0), ("clip_range", -0.2),
    ("ent_coef", -0.01), ("max_grad_norm", 0.0), ("n_steps", 2.5),
])
def test_algorithm_settings_outside_their_ranges_are_refused_at_load(key: str, value: float) -> None:
    with pytest.raises(ConfigError, match=rf"algo_kwargs\.{key}"):
        config_from_mapping({"algo_kwargs": {key: value}})


def test_sac_settings_outside_their_ranges_are_refused_at_load() -> None:
    for key, value in (("tau", 0.0), ("tau", 2.0), ("buffer_size", 0), ("learning_starts", -1)):
        with pytest.raises(ConfigError, match=rf"algo_kwargs\.{key}"):
            config_from_mapping({"algo": "sac", "algo_kwargs": {key: value}})


def _policy_copy(tmp_path: Path) -> Path:
    dst = tmp_path / "pol"
    shutil.copytree(ROOT / "history" / "policies" / "residual_ppo", dst)
    return dst


@pytest.mark.parametrize(("field", "value"), [("clip_obs", 0.0), ("clip_obs", -1.0), ("epsilon", -1e-8)])
def test_policy_files_with_settings_that_make_nan_are_refused(field: str, value: float, tmp_path: Path) -> None:
    from agents.policy import load_policy

    dst = _policy_copy(tmp_path)
    meta = json.loads((dst / "policy.json").read_text())
    meta[field] = value
    (dst / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(PolicyLoadError, match=field):
        load_policy(dst)


@pytest.mark.parametrize("edit", ["inf_log_std", "complex_weight"])
def test_policy_files_with_infinite_log_std_or_complex_weights_are_refused(edit: str, tmp_path: Path) -> None:
    from agents.policy import load_policy

    dst = _policy_copy(tmp_path)
    with np.load(dst / "policy.npz") as z:
        arrs = {k: z[k] for k in z.files}
    if edit == "inf_log_std":
        arrs["log_std"] = np.full_like(arrs["log_std"], np.inf)
    else:
        arrs["w0"] = arrs["w0"].astype(np.complex128) + 1j
    np.savez(dst / "policy.npz", **arrs)
    with pytest.raises(PolicyLoadError, match="non-finite or complex|not real numbers"):
        load_policy(dst)


@pytest.mark.parametrize("argv", [
    ["distill", "--rounds", "0", "--episodes", "1", "--n-envs", "2", "--steps", "10"],
    ["step"], ["freqresp", "--freqs", "5"],
])
def test_a_negative_seed_is_refused(argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main([*argv, "--no-progress", "--seed", "-1", "--output", str(tmp_path / "o")]) == 2
    assert "--seed=-1" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
