"""The newcomer path: CLI spellings, packaged data, threads, plain-SB3 wrappers, docs commands."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_env
from pneumatic_env import cli
from pneumatic_env.exceptions import ConfigError, PolicyLoadError
from pneumatic_env.resources import (
    RETIRED_POLICIES,
    config_dir,
    data_dir,
    policies_dir,
    resolve_policy_path,
    shipped_policies,
)

ROOT = Path(__file__).resolve().parent.parent


def _load(name: str, path: Path):  # noqa: ANN202
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


docs_commands = _load("docs_commands", ROOT / ".ci" / "docs_commands.py")


# ---- one CLI style ----------------------------------------------------------------------
def _parse(argv: list[str]) -> dict:
    ns = vars(cli.build_parser().parse_args(argv))
    ns.pop("_main", None)
    return ns


@pytest.mark.parametrize(("new", "old"), [
    (["benchmark", "--output", "x"], ["benchmark", "--out", "x"]),
    (["benchmark", "-o", "x"], ["benchmark", "--out", "x"]),
    (["synthesize", "--preset", "wide", "-o", "d"], ["synthesize", "--config", "wide", "--out", "d"]),
    (["simulate", "--preset", "wide", "--input", "a.csv", "-o", "b.csv"],
     ["simulate", "--config", "wide", "--input", "a.csv", "--output", "b.csv"]),
    (["train", "--config", "tiny", "-o", "r"], ["train", "--config", "tiny", "--out", "r"]),
    (["hardware", "run", "--preset", "emulated", "--output", "t.csv"],
     ["hardware", "run", "--config", "emulated", "--csv", "t.csv"]),
])
def test_old_spellings_are_aliases_of_the_new_ones(new: list[str], old: list[str]) -> None:
    assert _parse(new) == _parse(old)


def test_every_subcommand_names_its_output_option_output() -> None:
    for name in cli.SUBCOMMANDS:
        text = cli.build_parser()._subparsers._group_actions[0].choices[name].format_help()
        assert "-o " in text and "--output" in text, name  # every subcommand writes somewhere


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"pneumatic-force {pneumatic_env.__version__}"


# ---- packaged data ----------------------------------------------------------------------
def test_data_dirs_in_a_checkout_are_the_repository_folders() -> None:
    assert config_dir() == ROOT / "configs"
    assert policies_dir() == ROOT / "policies"
    assert "residual_anticipate" in shipped_policies()
    assert not set(RETIRED_POLICIES) & set(shipped_policies())
    with pytest.raises(ValueError, match="kind"):
        data_dir("figures")


def test_a_shipped_policy_is_found_by_name_from_any_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert resolve_policy_path("residual_anticipate") == ROOT / "policies" / "residual_anticipate"
    assert resolve_policy_path("policies/residual_anticipate") == ROOT / "policies" / "residual_anticipate"
    (tmp_path / "residual_anticipate").mkdir()  # an existing path wins
    assert resolve_policy_path("residual_anticipate") == Path("residual_anticipate")
    assert resolve_policy_path("no_such_policy") == Path("no_such_policy")


@pytest.mark.parametrize("name", ["residual_ppo", "policies/residual_gain"])
def test_a_retired_policy_name_is_refused_saying_where_it_went(name: str, tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    stem = Path(name).name
    with pytest.raises(PolicyLoadError, match=rf"no longer a shipped policy.*history/policies/{stem}.*residual_anticipate"):
        resolve_policy_path(name)
    assert (ROOT / RETIRED_POLICIES[stem] / "policy.json").is_file()  # the record is where the message says
    (tmp_path / name).mkdir(parents=True)  # an existing path still wins
    assert resolve_policy_path(name) == Path(name)


def test_the_benchmark_refuses_a_retired_policy_name_naming_the_argument() -> None:
    from evaluation.benchmark.run import load_policy_arg

    with pytest.raises(PolicyLoadError, match=r"history/policies/residual_ppo"):
        load_policy_arg("residual_ppo")


def test_a_training_config_is_found_by_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from agents.train import load_train_config

    monkeypatch.chdir(tmp_path)
    assert load_train_config("tiny").total_timesteps == 256
    with pytest.raises(ConfigError, match=r"no such file or name .*tiny"):
        load_train_config("no_such_config")


def test_the_build_maps_every_file_of_configs_and_policies(tmp_path: Path) -> None:
    setup = _load("pf_setup", ROOT / "setup.py")
    repo = tmp_path / "repo"
    (repo / "configs" / "new_folder").mkdir(parents=True)
    (repo / "configs" / "a.yaml").write_text("default: {}\n")
    (repo / "configs" / "new_folder" / "b.yaml").write_text("default: {}\n")
    (repo / "configs" / "__pycache__").mkdir()
    (repo / "configs" / "__pycache__" / "x.pyc").write_bytes(b"")
    (repo / "policies" / "p").mkdir(parents=True)
    (repo / "policies" / "p" / "policy.json").write_text("{}")
    build = tmp_path / "build"
    written = setup.copy_data(build, repo)
    rel = sorted(str(p.relative_to(build)) for p in written)
    assert rel == ["pneumatic_env/_data/configs/a.yaml", "pneumatic_env/_data/configs/new_folder/b.yaml",
                   "pneumatic_env/_data/policies/p/policy.json"]
    # and every preset of this repository is in the list a wheel would carry
    here = {str(p.relative_to(ROOT / "configs")) for p in (ROOT / "configs").rglob("*.yaml")}
    got = {str(p.relative_to(build / "pneumatic_env/_data/configs"))
           for p in setup.copy_data(build) if "/_data/configs/" in str(p)}
    assert here <= got and "train/residual_ppo.yaml" in got and "hardware/emulated.yaml" in got


@pytest.mark.slow
def test_a_built_wheel_carries_the_presets_and_the_policy(tmp_path: Path) -> None:
    """``pip wheel`` of a copy of the tree; slow (about 30 s): ``pytest -m slow``."""
    import zipfile

    src = tmp_path / "src"
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if (ROOT / f).is_file():
            (src / f).parent.mkdir(parents=True, exist_ok=True)
            (src / f).write_bytes((ROOT / f).read_bytes())
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w",
                    str(tmp_path / "dist"), str(src)], check=True, capture_output=True)
    (whl,) = (tmp_path / "dist").glob("*.whl")
    names = set(zipfile.ZipFile(whl).namelist())
    assert "pneumatic_env/_data/configs/paper_rig.yaml" in names
    assert "pneumatic_env/_data/configs/train/residual_ppo.yaml" in names
    assert "pneumatic_env/_data/policies/residual_anticipate/policy.npz" in names
    assert not any(n.startswith(("pneumatic_env/_data/policies/residual_ppo/", "history/")) for n in names)


# ---- threads ----------------------------------------------------------------------------
def test_set_threads_after_torch_is_imported() -> None:
    import torch

    before = torch.get_num_threads()
    try:
        done = pneumatic_env.set_threads(1)
        assert torch.get_num_threads() == 1
        assert done["torch_threads"] == 1 and done["omp_effective"] is False
    finally:
        torch.set_num_threads(before)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="thread count"):
            pneumatic_env.set_threads(bad)  # type: ignore[arg-type]


def test_the_cli_sets_passive_openmp_before_torch_loads() -> None:
    code = ("import os, sys\nos.environ.pop('OMP_WAIT_POLICY', None)\nfrom pneumatic_env import cli\n"
            "try:\n    cli.main(['--version'])\nexcept SystemExit:\n    pass\n"
            "print(os.environ.get('OMP_WAIT_POLICY'), 'torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.split()[-2:] == ["PASSIVE", "False"]


# ---- plain SB3 gets the CLI's setting ---------------------------------------------------
def test_training_reward_matches_the_cli_trainers_vec_wrapper() -> None:
    from agents.train import _make_vec_env, env_kwargs_of, load_train_config
    from agents.wrappers import make_training_env

    cfg = load_train_config("tiny")
    import dataclasses

    cfg = dataclasses.replace(cfg, n_envs=1)
    venv = _make_vec_env(cfg, env_kwargs_of(cfg))
    env = make_training_env("tiny")
    rng = np.random.default_rng(0)
    venv.seed(5)
    o_v = venv.reset()
    o_s, _ = env.reset(seed=5)
    np.testing.assert_allclose(o_v[0], o_s, rtol=1e-6, atol=1e-6)
    for _ in range(30):
        a = rng.uniform(-1.2, 1.2, size=(1, 1)).astype(np.float32)
        o_v, r_v, _, _ = venv.step(a)
        o_s, r_s, term, trunc, info = env.step(a[0])
        np.testing.assert_allclose(o_v[0], o_s, rtol=1e-5, atol=1e-5)
        assert r_s == pytest.approx(float(r_v[0]), rel=1e-5, abs=1e-6)
        assert "env_reward" in info
    venv.close()


def test_training_reward_refuses_bad_settings() -> None:
    from agents.wrappers import TrainingReward

    base = gym.make("PneumaticForceResidual-v0")
    for kw, msg in (({"kind": "mse"}, "kind"), ({"scale": 0.0}, "scale"), ({"scale": float("nan")}, "scale"),
                    ({"action_rate_penalty": -1.0}, "action_rate_penalty")):
        with pytest.raises(ConfigError, match=msg):
            TrainingReward(base, **kw)


def test_plain_ppo_on_the_training_env_exports_the_same_policy() -> None:
    from stable_baselines3 import PPO

    from agents.export import export_sb3
    from agents.wrappers import make_training_env, training_env_kwargs

    env = make_training_env("tiny")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu",
                policy_kwargs={"net_arch": [8]})
    model.learn(64)
    kw, _ = training_env_kwargs("tiny")
    pol = export_sb3(model, None, kw)
    raw = env.unwrapped
    obs_raw, _ = raw.reset(seed=1)
    feat = env.observation(obs_raw)  # FeatureObservation is the outermost wrapper
    a_sb3, _ = model.predict(feat, deterministic=True)
    a_pol = pol.predict(obs_raw[None, :])
    np.testing.assert_allclose(np.ravel(a_pol), np.ravel(a_sb3), rtol=1e-5, atol=1e-5)


def test_sb3_zip_error_prints_a_fix_that_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The fix printed for an SB3 zip imports what it names and exports a saved train zip."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents import checkpoints as ckpt
    from agents.policy import load_policy
    from agents.wrappers import make_training_env, training_env_kwargs
    from pneumatic_env.exceptions import PolicyLoadError

    kw, cfg = training_env_kwargs("tiny")
    venv = VecNormalize(DummyVecEnv([lambda: make_training_env("tiny", reward=False)]))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu",
                policy_kwargs={"net_arch": [8]})
    model.learn(64)
    z = tmp_path / "model.zip"
    ckpt.save_checkpoint(model, z, cfg.to_dict())  # as pneumatic-force train saves model.zip
    with pytest.raises(PolicyLoadError) as exc:
        load_policy(z)
    fix = re.search(r"in Python: (.*?)  \(docs", str(exc.value))
    assert fix is not None, str(exc.value)
    monkeypatch.chdir(tmp_path)
    exec(fix.group(1), {})  # noqa: S102 - the printed line, as a user would paste it
    pol = load_policy(tmp_path / "model_policy")
    assert json.loads(json.dumps(pol.env_kwargs)) == json.loads(json.dumps(kw))  # tuples vs lists
    obs_raw, _ = pol.make_env().reset(seed=1)
    feat = venv.normalize_obs(make_training_env("tiny", reward=False).observation(obs_raw))
    a_sb3, _ = model.predict(feat, deterministic=True)
    np.testing.assert_allclose(np.ravel(pol.predict(obs_raw[None, :])), np.ravel(a_sb3), rtol=1e-5, atol=1e-5)


# ---- dependencies -----------------------------------------------------------------------
def test_training_curve_without_pandas_on_a_short_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from agents.train import plot_training_curve

    monkeypatch.setitem(sys.modules, "pandas", None)  # any `import pandas` now fails
    (tmp_path / "eval.csv").write_text("timesteps,rms,peak,d1_rms,d1_peak\n128,2.0,6.0,2.5,7.0\n")
    (tmp_path / "progress.csv").write_text("time/total_timesteps,train/loss\n128,0.1\n")
    (tmp_path / "train_config.yaml").write_text("env: {max_episode_steps: 100, agent_period: 0.001}\n")
    png = plot_training_curve(tmp_path, tmp_path / "curve.png")
    assert png.stat().st_size > 1000


def test_tensorboard_missing_falls_back_to_csv(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util as iu

    from agents.train import _logger_formats

    real = iu.find_spec
    monkeypatch.setattr(iu, "find_spec", lambda name, *a: None if name == "tensorboard" else real(name, *a))
    assert _logger_formats(["csv", "tensorboard"]) == ["csv"]
    assert _logger_formats(["tensorboard"]) == ["csv"]
    assert "pneumatic-force[tensorboard]" in capsys.readouterr().out


def test_core_dependencies_are_lean() -> None:
    text = (ROOT / "pyproject.toml").read_text()
    core = text.split("dependencies = [", 1)[1].split("]", 1)[0]
    assert "pandas" not in core and "tensorboard" not in core
    assert re.search(r'^dev = \[.*tensorboard', text, re.M)


# ---- render -----------------------------------------------------------------------------
def test_render_frames_follow_the_trace() -> None:
    env = gym.make("PneumaticForce-v0", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(200):
        env.step(np.array([0.3], dtype=np.float32))
    second = env.render()
    for _ in range(200):
        env.step(np.array([-0.3], dtype=np.float32))
    third = env.render()
    assert first.shape == second.shape == third.shape == (480, 640, 3) and third.dtype == np.uint8
    assert np.any(second != third) and np.any(first != second)


# ---- the docs-commands check ------------------------------------------------------------
def test_shortening_rules() -> None:
    s = docs_commands.shorten
    assert s("pneumatic-force train --config configs/train/residual_ppo.yaml")[0].endswith("--total-timesteps 4096")
    assert s("pneumatic-force train --config x --total-timesteps 100")[0].endswith("--total-timesteps 100")
    assert s("pneumatic-force benchmark --plants 100 --preset wide")[0] == "pneumatic-force benchmark --plants 2 --preset wide"
    assert s("pneumatic-force benchmark --preset wide")[0] == "pneumatic-force benchmark --preset wide"
    assert s("python -m pytest -q   # in the venv")[0] is None
    assert s("a && python -m pytest -q && b")[0] == "a && true && b"
    assert s('echo "# not a comment" # a comment')[0] == 'echo "# not a comment"'


def test_extract_joins_continuations_and_reads_only_bash(tmp_path: Path) -> None:
    md = tmp_path / "x.md"
    md.write_text("text\n```bash\n# comment\necho a \\\n  b\n\necho c\n```\n```text\nnot run\n```\n"
                  "```python\nprint(1)\n```\n")
    assert docs_commands.extract(md, tmp_path) == [(4, "echo a b"), (7, "echo c")]


def test_a_failing_command_is_named_with_file_line_and_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    md = tmp_path / "page.md"
    md.write_text("```bash\necho first-line-out\nls no-such-file-xyz\necho never\n```\n")
    rc = docs_commands.main(["--file", str(md)])
    out = capsys.readouterr().out
    assert rc == 1
    assert f"ok   {md}:2" in out and "first output: first-line-out" in out
    assert f"FAIL {md}:3" in out and "no-such-file-xyz" in out.split("FAIL", 1)[1]
    assert "not run: an earlier command failed" in out or "1 failed" in out


def test_docs_have_no_leftovers() -> None:
    for f in docs_commands.pages(ROOT):
        text = f.read_text()
        # spelled in pieces so that this file does not itself hold the strings it looks for
        for bad in ("MODEL" + ".md", ".." + "/shared", "/wo" + "rk/", "/ro" + "ot/", "until the lead",
                    "the issue"):
            assert bad not in text, f"{f.name}: {bad!r}"


# ---- figures ------------------------------------------------------------------------------
def test_every_controller_of_a_figure_gets_its_own_colour() -> None:
    """design1_tuned used to fall on matplotlib's cycle, whose first colour is Design 1's."""
    from evaluation.benchmark.figures import controller_colors

    ids = ["design1", "design1_tuned", "design1_adaptive", "design1_preview", "design2", "policy", "none"]
    cols = controller_colors(ids)
    assert len(set(cols.values())) == len(ids)
    assert cols["design1"] == "C0" and cols["policy"] == "C2"  # the fixed ones stay where they were


def test_the_valve_panel_mean_keeps_the_length_and_the_average() -> None:
    from evaluation.benchmark.figures import _moving_mean

    t = np.arange(1000) * 1e-4
    log = np.column_stack([t, np.zeros_like(t)])
    x = np.sin(2 * np.pi * t) + np.where(np.arange(1000) % 2, 0.5, -0.5)  # a sine under a +-0.5 chatter
    m = _moving_mean(x, 5e-3, log)
    assert m.shape == x.shape
    assert np.max(np.abs(m[50:-50] - np.sin(2 * np.pi * t[50:-50]))) < 0.02  # the chatter averaged out


# ---- the command line ---------------------------------------------------------------------
def test_a_mistyped_option_prints_the_subcommands_usage(capsys: pytest.CaptureFixture[str]) -> None:
    from pneumatic_env.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["benchmark", "--plantz", "3"])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert "usage: pneumatic-force benchmark" in err and "unrecognized arguments: --plantz 3" in err


def test_the_top_level_help_is_plain_text(capsys: pytest.CaptureFixture[str]) -> None:
    from pneumatic_env.cli import main

    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "pneumatic-force COMMAND --help" in out
    assert not any(m in out for m in ("``", ":mod:", ":func:", ":class:"))


def test_suite_table_results_print_as_their_table() -> None:
    from evaluation.policy_table import SuiteTable, SuiteTableRow

    row = SuiteTableRow(table="3", label="sine 90 N 1 Hz", d1_peak=3.0, d1_rms=1.0, pol_peak=2.5, pol_rms=0.8,
                        pol_rms_std=0.1, d1_rms_std=0.1)
    res = SuiteTable((row,), 2, 7, 9, 3.0, 1.0, "wide", {})
    assert str(res) == res.to_markdown() and "| table | reference |" in str(res)


def test_the_paper_bands_are_not_applied_to_another_rig(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from pneumatic_env.cli import main

    assert main(["benchmark", "--preset", "second_rig", "--scenarios", "sine_75N_1Hz", "--duration", "1.2",
                 "--window-start", "0.5", "--no-figures", "--no-progress", "-o", str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "not applied (preset 'second_rig' is not the paper's rig" in out and "FAIL" not in out
    assert "is not the paper's rig" in (tmp_path / "b" / "report.md").read_text()


def test_synthesize_prints_the_d_stable_interval_readably() -> None:
    from baselines.lmi.report import _dstable_text

    assert _dstable_text(None) == "D-stable for no b in the envelope"
    assert _dstable_text([2125858.8287977567, 38453932.42798527]) == "D-stable for b in [2.126e+06, 3.845e+07] N/(s m)"


def test_distill_prints_its_rounds_before_its_summary() -> None:
    from agents.distill_cli import format_summary

    summary = {"output": "runs/x", "wall_time_s": 12.5, "agent_steps": 480, "agent_steps_per_s": 38.4,
               "rounds": [{"round": k, "driver": "teacher" if k == 0 else "student", "samples": 100,
                           "fit_rms_a": 0.1, "behaviour_rms_error_N": 2.0} for k in range(2)]}
    lines = format_summary(summary).splitlines()
    assert lines[0].startswith("round 0 (teacher)") and lines[1].startswith("round 1 (student)")
    assert lines[2].startswith("policy written to runs/x") and json.loads(lines[-1])["agent_steps"] == 480


def test_a_local_sweep_or_seed_run_shows_progress(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """Each local training gets its step bar (whatever its config's logging says) under a jobs bar."""
    import agents.seeds as S
    import agents.train as T
    from agents.config import load_train_config

    seen = []

    def fake_train(cfg: object, out: Path, progress_bar: object = None, verbose: int = 1) -> dict:
        seen.append(progress_bar)
        Path(out).mkdir(parents=True)
        return {"timesteps": 1}

    monkeypatch.setattr(T, "train", fake_train)
    cfg = load_train_config("tiny")
    S.run_trainings([(k, cfg, tmp_path / f"t{k}") for k in (0, 1)], engine="local", progress=True)
    assert seen == [True, True]
    assert "local: 2 trainings" in capsys.readouterr().err


def test_wide_tables_are_split_to_100_columns_without_losing_a_cell() -> None:
    from pneumatic_env.terminal import fit_width

    header = "scenario" + "".join(f"  {'column_' + str(k):>14s}" for k in range(12))
    rows = [f"{'row' + str(r):>8s}" + "".join(f"  {r * 100 + k:14d}" for k in range(12)) for r in range(3)]
    text = "Title of the table\n" + "\n".join([header, *rows]) + "\n\n" + "word " * 60
    out = fit_width(text)
    assert max(len(ln) for ln in out.splitlines()) <= 100
    assert out.startswith("Title of the table\n")
    for r in range(3):  # every cell still there, each group led by the row's name
        for k in range(12):
            assert str(r * 100 + k) in out
        assert out.count(f"row{r}") >= 2
    assert fit_width("short\n  a  b  c") == "short\n  a  b  c"  # narrow text untouched


def test_no_documented_command_writes_into_the_tracked_tree() -> None:
    """A reader running the docs' commands must not rewrite docs/figures, configs or policies."""
    sys.path.insert(0, str(ROOT / ".ci"))
    try:
        import docs_commands as DC
    finally:
        sys.path.pop(0)
    bad = []
    for page in DC.pages(ROOT):
        for line, cmd in DC.extract(page, ROOT):
            m = re.search(r"(?:--output|--out|-o)[ =](\S+)", cmd)
            if m and m.group(1).startswith(("docs/", "configs/", "policies/", "pneumatic_env/")):
                bad.append(f"{page.name}:{line}: {cmd}")
    assert not bad, bad


def test_a_progress_bar_label_stays_short_for_many_controllers() -> None:
    from evaluation.benchmark.run import bar_label

    assert bar_label(["design1", "design2"]) == "design1+design2"
    assert bar_label([f"candidate_{k}" for k in range(20)]) == "20 controllers"
