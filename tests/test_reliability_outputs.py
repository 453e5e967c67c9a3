"""Where commands write: names stay names, one output-folder rule, a lock, atomic writes.

Paths chosen by a file's content cannot leave their place; every command that writes a
folder refuses a non-empty one before computing (``--overwrite`` removes only its own
files), a second command into the same folder fails at once, and a full disk leaves the
previous results intact with a clean error (:mod:`pneumatic_env.outdir`).
"""

from __future__ import annotations

import errno
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from agents import checkpoints as ckpt
from agents.config import config_from_mapping, load_train_config
from pneumatic_env import cli, outdir
from pneumatic_env.exceptions import ConfigError, OutputError, PolicyLoadError

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "configs" / "train" / "tiny.yaml"


@pytest.fixture(autouse=True)
def _release_locks():
    yield
    outdir.release_output_dirs()


def _content(p: Path) -> list[str]:
    return sorted(str(q.relative_to(p)) for q in p.rglob("*")
                  if not any(part.startswith(".pneumatic-force") for part in q.relative_to(p).parts))


# ---- paths ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["../../x", "a/b", "..", "a\\b", ".hidden", "C:evil", ""])
def test_a_training_name_is_a_name_not_a_path(name: str) -> None:
    with pytest.raises(ConfigError, match="must be a plain name"):
        config_from_mapping({"name": name})


def test_train_with_a_escaping_name_is_refused_and_writes_nothing(tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """``name: ../../x`` (train and train --seeds, no -o) would put the run outside runs/."""
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    cfg = yaml.safe_load(TINY.read_text())
    cfg["name"] = "../../escaped"
    (work / "bad.yaml").write_text(yaml.safe_dump(cfg))
    for extra in ([], ["--seeds", "0,1"]):
        assert cli.main(["train", "--config", "bad.yaml", "--no-progress", *extra]) == 2
    assert not (tmp_path / "escaped").exists() and not (tmp_path / "escaped_seeds").exists()
    assert not (work / "runs").exists()


@pytest.mark.parametrize("path", ["/tmp/elsewhere", "../up", "runs/../../up"])
def test_a_folder_chosen_by_a_file_stays_below_the_working_directory(path: str, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="below the working directory"):
        config_from_mapping({"output_dir": path})
    sweep = yaml.safe_load((ROOT / "configs" / "sweep" / "tiny.yaml").read_text())
    sweep.update(train_config=str(TINY), output=path)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sweep))
    from agents.sweep import load_sweep

    with pytest.raises(ConfigError, match="below the working directory"):
        load_sweep(tmp_path / "s.yaml")


def test_a_sweep_cannot_vary_the_trial_name_into_a_path(tmp_path: Path) -> None:
    from agents.sweep import load_sweep

    sweep = {"train_config": str(TINY), "method": "grid", "parameters": {"name": {"values": ["../../evil"]}}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sweep))
    with pytest.raises(ConfigError, match="plain name"):
        load_sweep(tmp_path / "s.yaml")


def test_a_policy_file_cannot_point_its_preset_at_a_path(tmp_path: Path) -> None:
    import shutil

    from agents.policy import load_policy

    dst = tmp_path / "pol"
    shutil.copytree(ROOT / "history" / "policies" / "residual_ppo", dst)
    meta = json.loads((dst / "policy.json").read_text())
    meta["env_kwargs"]["config"] = "../../../etc/some_preset.yaml"
    (dst / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(PolicyLoadError, match="env_kwargs.config"):
        load_policy(dst)


# ---- one output-folder rule ----------------------------------------------------------------
def _mine(tmp_path: Path) -> Path:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("do not lose me")
    return out


@pytest.mark.parametrize("argv", [
    ["freqresp", "--no-progress", "--freqs", "5"],
    ["step", "--no-progress"],
    ["benchmark", "--task", "position", "--no-progress", "--plants", "1", "--scenarios", "step_100mm"],
    ["distill", "--no-progress", "--rounds", "0", "--episodes", "1", "--n-envs", "2", "--steps", "10"],
    ["sweep", "--no-progress", "--config", str(ROOT / "configs" / "sweep" / "tiny.yaml")],
    ["train", "--no-progress", "--config", str(TINY), "--seeds", "0"],
    ["train", "--no-progress", "--config", str(TINY)],
    ["synthesize"],
])
def test_every_command_refuses_a_non_empty_folder_before_computing(argv: list[str], tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = _mine(tmp_path)
    t0 = time.perf_counter()
    assert cli.main([*argv, "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert "not empty" in err and "thesis.tex" in err and "--overwrite" in err, err
    assert _content(out) == ["thesis.tex"] and (out / "thesis.tex").read_text() == "do not lose me"
    assert time.perf_counter() - t0 < 120  # a refusal, not a run (loose: imports on a loaded host)


def test_overwrite_removes_only_the_commands_own_files(tmp_path: Path) -> None:
    """Inside figures/, checkpoints/ and policy/ a user's file stays."""
    out = tmp_path / "o"
    for name in ("results.json", "figures/fig5_sine.png", "figures/photo.png", "figures/notes.txt"):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("x")
    from evaluation.benchmark import BENCHMARK_OUTPUTS

    outdir.prepare_output_dir(out, True, BENCHMARK_OUTPUTS)
    assert _content(out) == ["figures", "figures/notes.txt", "figures/photo.png"]
    run = tmp_path / "run"
    for name in ("checkpoints/rl_model_128_steps.zip", "checkpoints/my_notes.md", "policy/policy.json",
                 "policy/policy.npz", "policy/README.md", "summary.json", "eval.csv"):
        (run / name).parent.mkdir(parents=True, exist_ok=True)
        (run / name).write_text("x")
    ckpt.prepare_run_folder(run, overwrite=True, echo=lambda m: None)
    assert _content(run) == ["checkpoints", "checkpoints/my_notes.md", "policy", "policy/README.md"]


def test_train_seeds_refuses_a_folder_holding_a_single_run(tmp_path: Path) -> None:
    from agents.seeds import train_seeds

    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text("{}")
    (run / "eval.csv").write_text("timesteps\n")
    with pytest.raises(ConfigError, match="holds a single training run"):
        train_seeds(load_train_config(TINY), [0, 1], run)
    assert sorted(p.name for p in run.iterdir()) == ["eval.csv", "summary.json"]


def test_a_new_run_into_a_folder_of_other_files_is_refused(tmp_path: Path) -> None:
    out = _mine(tmp_path)
    with pytest.raises(ConfigError, match="not empty"):
        ckpt.prepare_run_folder(out)


def test_a_second_command_into_the_same_folder_fails_while_the_first_runs(tmp_path: Path) -> None:
    """Two runs started at once into one new folder: the second gets a clear error, not a mix."""
    out = tmp_path / "shared"
    code = ("import sys, time; from pneumatic_env.outdir import prepare_output_dir; "
            f"prepare_output_dir({str(out)!r}); print('locked', flush=True); time.sleep(60)")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    first = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert first.stdout is not None and first.stdout.readline().strip() == "locked"
        with pytest.raises(ConfigError, match=rf"another pneumatic-force command \(process {first.pid}\)"):
            outdir.prepare_output_dir(out)
        with pytest.raises(ConfigError, match="another pneumatic-force command"):
            ckpt.prepare_run_folder(out)
    finally:
        first.kill()
        first.wait()
    assert outdir.prepare_output_dir(out) == out  # the kernel dropped the dead process's lock


def test_the_default_folder_moves_on_when_another_command_holds_it(tmp_path: Path) -> None:
    out = tmp_path / "out" / "benchmark"
    out.mkdir(parents=True)
    import fcntl

    fd = os.open(out / outdir.LOCK_NAME, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)  # another open file description: as another process
    try:
        assert outdir.prepare_output_dir(out, auto_fresh=True, echo=lambda m: None) == tmp_path / "out" / "benchmark_2"
    finally:
        os.close(fd)


# ---- atomic writes, a full disk --------------------------------------------------------------
def _full_disk(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_space(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(outdir.os, "fsync", no_space)


def test_a_full_disk_keeps_the_old_file_and_says_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "results.json"
    outdir.write_json(target, {"old": True})
    _full_disk(monkeypatch)
    for write in (lambda: outdir.write_json(target, {"new": 1}), lambda: outdir.write_csv(target, [[1]], ["a"]),
                  lambda: outdir.write_text(target, "new")):
        with pytest.raises(OutputError, match="results.json: cannot write it: no space left on device"):
            write()
    assert json.loads(target.read_text()) == {"old": True}
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]  # no temporary file left


def test_a_full_disk_during_a_command_is_a_clean_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "step"
    assert cli.main(["step", "--no-progress", "--duration", "0.2", "--output", str(out)]) == 0
    old = (out / "step.json").read_text()
    outdir.release_output_dirs()
    _full_disk(monkeypatch)
    assert cli.main(["step", "--no-progress", "--duration", "0.2", "--output", str(out), "--overwrite"]) == 2
    assert "no space left on device" in capsys.readouterr().err
    assert (out / "step.json").read_text() == old  # set aside by --overwrite, put back after the failure
    assert cli.main(["step", "--no-progress", "--duration", "0.2", "--output", str(out), "--overwrite"]) == 2
    assert _content(out) == ["step.csv", "step.json", "step.png"]


def test_there_is_one_atomic_write_helper() -> None:
    """No module writes its own temporary-file-and-rename twin (they all use pneumatic_env.outdir)."""
    pattern = re.compile(r"mkstemp\(|os\.replace\(|\btmp\.replace\(|\.with_suffix\([^)]*\.tmp")
    allowed = {"pneumatic_env/outdir.py",
               "agents/checkpoints.py",  # os.replace there renames progress.csv aside, not a write
               "pneumatic_env/identification/outputs.py"}  # a whole set staged, then moved: all or nothing
    found = []
    for pkg in ("pneumatic_env", "agents", "evaluation", "baselines"):
        for f in (ROOT / pkg).rglob("*.py"):
            rel = str(f.relative_to(ROOT))
            if rel not in allowed and pattern.search(f.read_text()):
                found.append(rel)
    assert not found, f"atomic-write twins outside pneumatic_env.outdir: {found}"
