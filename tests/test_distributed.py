"""Multi-seed training, sweeps and engines without Ray (Ray itself: tests/test_ray.py).

The missing-Ray error, the t-interval, plant chunks, folder transport, sweep files and their
errors, and a sweep interrupted after its first trial and resumed (the finished trial is
neither rerun nor lost).
"""

from __future__ import annotations

import io
import json
import math
import sys
import tarfile
from pathlib import Path

import pytest
import yaml

from agents.seeds import aggregate_seeds, parse_seeds, t_interval
from agents.sweep import load_sweep, run_sweep, trial_params
from evaluation.benchmark.distributed import default_chunk_plants, plant_chunks
from pneumatic_env.engines import check_engine, pack_folder, unpack_folder
from pneumatic_env.exceptions import ConfigError

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "configs" / "train" / "tiny.yaml"


# ---- engines ------------------------------------------------------------------------------
def test_engine_ray_without_ray_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ConfigError, match=r"\[distributed\]"):
        check_engine("ray")
    assert check_engine("local") == "local"  # the local engine never needs Ray


def test_cli_engine_ray_without_ray_is_a_clean_error(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    from pneumatic_env.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)
    rc = main(["benchmark", "--engine", "ray", "--out", str(tmp_path / "b"), "--no-figures", "--no-progress"])
    assert rc == 2
    assert "[distributed]" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()  # refused before anything ran or was written
    rc = main(["train", "--config", str(TINY), "--seeds", "0,1", "--engine", "ray", "--output", str(tmp_path / "t")])
    assert rc == 2
    assert "[distributed]" in capsys.readouterr().err
    for extra, msg in ((["--address", "auto"], "give --seeds"), (["--seeds", "0,1", "--seed", "3"], "exclude"),
                       (["--seeds", "0,0"], "twice")):
        assert main(["train", "--config", str(TINY), "--output", str(tmp_path / "t"), *extra]) == 2
        assert msg in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


def test_engine_arguments_are_checked() -> None:
    with pytest.raises(ConfigError, match="--engine"):
        check_engine("dask")
    with pytest.raises(ConfigError, match="--address"):
        check_engine("local", "auto")


def test_plant_chunks_cover_every_plant_once_in_order() -> None:
    for n, c in ((1, 1), (7, 3), (400, 50), (5, 10)):
        ch = plant_chunks(n, c)
        assert [i for a, b in ch for i in range(a, b)] == list(range(n))
        assert all(0 < b - a <= c for a, b in ch)
    with pytest.raises(ValueError):
        plant_chunks(4, 0)
    assert default_chunk_plants(400, 2.0, 1.0) == 50  # 4 tasks per slot
    assert default_chunk_plants(3, 64.0, 1.0) == 1


def test_folder_round_trip_and_unsafe_archives_refused(tmp_path: Path) -> None:
    src = tmp_path / "src"
    (src / "sub").mkdir(parents=True)
    (src / "a.txt").write_text("alpha")
    (src / "sub" / "b.bin").write_bytes(bytes(range(256)))
    out = unpack_folder(pack_folder(src), tmp_path / "dst")
    assert (out / "a.txt").read_text() == "alpha"
    assert (out / "sub" / "b.bin").read_bytes() == bytes(range(256))
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        info = tarfile.TarInfo("../escape.txt")
        info.size = 1
        tar.addfile(info, io.BytesIO(b"x"))
    with pytest.raises(tarfile.TarError):
        unpack_folder(buf.getvalue(), tmp_path / "evil")
    assert not (tmp_path / "escape.txt").exists()
    with pytest.raises(ConfigError, match="not a folder"):
        pack_folder(tmp_path / "missing")


# ---- seeds ---------------------------------------------------------------------------------
def test_parse_seeds() -> None:
    assert parse_seeds("0,1,2") == [0, 1, 2]
    assert parse_seeds(" 5 , 3") == [5, 3]
    for bad, msg in (("0,x", "not an integer"), ("1,1", "twice"), ("-1", ">= 0"), (",", "no seed")):
        with pytest.raises(ConfigError, match=msg):
            parse_seeds(bad)


def test_t_interval_matches_the_textbook_value() -> None:
    r = t_interval([1.0, 2.0, 3.0])
    # s = 1, t_{0.975, 2} = 4.30265 (t tables), half width = t s / sqrt(3)
    assert r["mean"] == 2.0 and r["std"] == pytest.approx(1.0)
    assert r["half_width"] == pytest.approx(4.30265 / math.sqrt(3), rel=1e-5)
    assert r["low"] == pytest.approx(2.0 - r["half_width"]) and r["high"] == pytest.approx(2.0 + r["half_width"])
    one = t_interval([4.0])
    assert one["mean"] == 4.0 and one["std"] is None and one["low"] is None


def _fake_run(folder: Path, rms: list[float], d1_rms: float = 3.0) -> None:
    """A run folder with the files the aggregate reads (eval.csv, eval_refs.csv, summary.json)."""
    folder.mkdir(parents=True)
    lines = ["timesteps,wall_time_s,rms,peak,d1_rms,d1_peak,rms_ratio,peak_ok"]
    refs = ["timesteps,reference,peak,d1_peak,rms,d1_rms"]
    for i, r in enumerate(rms):
        t = 100 * (i + 1)
        lines.append(f"{t},0,{r},{2 * r},{d1_rms},6.0,{r / d1_rms},1")
        refs.append(f"{t},sine 90 N 1 Hz,{2 * r},6.0,{r},{d1_rms}")
    (folder / "eval.csv").write_text("\n".join(lines) + "\n")
    (folder / "eval_refs.csv").write_text("\n".join(refs) + "\n")
    fin = {"rms": rms[-1], "peak": 2 * rms[-1], "rms_ratio": rms[-1] / d1_rms, "d1_rms": d1_rms, "d1_peak": 6.0}
    (folder / "summary.json").write_text(json.dumps({"final_validation": fin, "best_validation_rms": min(rms)}))


def test_aggregate_of_seeds_is_the_t_interval_of_their_values(tmp_path: Path) -> None:
    _fake_run(tmp_path / "seed_0", [3.0, 2.0])
    _fake_run(tmp_path / "seed_1", [3.0, 2.5])
    _fake_run(tmp_path / "seed_2", [3.0, 1.5])
    doc = aggregate_seeds(tmp_path, [0, 1, 2], [tmp_path / f"seed_{s}" for s in range(3)])
    ref = t_interval([2.0, 2.5, 1.5])
    assert doc["stats"]["rms"] == ref
    last = doc["validation_curves"]["rms"][-1]
    assert last["timesteps"] == 200 and last["low"] == ref["low"] and last["high"] == ref["high"]
    assert doc["validation_curves"]["rms"][0]["half_width"] == 0.0  # identical at the first validation
    table = (tmp_path / "seeds_table.md").read_text()
    assert "| 2 | 1.500 |" in table and "95% interval" in table
    assert (tmp_path / "seeds_validation.png").stat().st_size > 0
    assert json.loads((tmp_path / "seeds.json").read_text())["seeds"] == [0, 1, 2]


# ---- sweep files ---------------------------------------------------------------------------
def _sweep(tmp_path: Path, **over: object) -> Path:
    data = {"train_config": str(TINY), "method": "grid",
            "parameters": {"algo_kwargs.learning_rate": {"values": [1.0e-3, 3.0e-4, 1.0e-4]}}}
    data.update(over)
    p = tmp_path / "sweep.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_sweep_file_errors_name_the_problem(tmp_path: Path) -> None:
    cases = [
        ({"bogus": 1}, "unknown key"),
        ({"method": "bayes"}, "grid or random"),
        ({"parameters": {"policy.nonsense": {"values": [1]}}}, "nonsense"),
        ({"parameters": {"algo_kwargs.learning_rate": {"low": 1e-4, "high": 1e-3}}}, "grid needs values"),
        ({"parameters": {"total_timesteps": {"values": [-5]}}}, "total_timesteps"),
        ({"method": "random", "parameters": {"policy.log_std_init": {"low": 1.0, "high": 0.0}}, "n_trials": 2},
         "low < high"),
        ({"metric": "best"}, "metric"),
        ({"train_config": "nowhere.yaml"}, "no such file"),
    ]
    for over, msg in cases:
        with pytest.raises(ConfigError, match=msg):
            load_sweep(_sweep(tmp_path, **over))


def test_sweep_trials_are_reproducible(tmp_path: Path) -> None:
    grid = load_sweep(_sweep(tmp_path, parameters={"algo_kwargs.learning_rate": {"values": [1e-3, 1e-4]},
                                                   "policy.log_std_init": {"values": [-2.0, -1.0]}}))
    assert trial_params(grid) == [
        {"algo_kwargs.learning_rate": 1e-3, "policy.log_std_init": -2.0},
        {"algo_kwargs.learning_rate": 1e-3, "policy.log_std_init": -1.0},
        {"algo_kwargs.learning_rate": 1e-4, "policy.log_std_init": -2.0},
        {"algo_kwargs.learning_rate": 1e-4, "policy.log_std_init": -1.0},
    ]
    rnd = _sweep(tmp_path, method="random", n_trials=5, seed=7,
                 parameters={"algo_kwargs.learning_rate": {"low": 1e-4, "high": 1e-2, "log": True},
                             "algo_kwargs.n_epochs": {"low": 1, "high": 3, "int": True}})
    a, b = trial_params(load_sweep(rnd)), trial_params(load_sweep(rnd))
    assert a == b and len(a) == 5
    assert all(1e-4 <= t["algo_kwargs.learning_rate"] <= 1e-2 and t["algo_kwargs.n_epochs"] in (1, 2, 3) for t in a)


def test_sweep_interrupted_then_resumed_never_reruns_or_loses_a_finished_trial(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C during trial 1: trial 0 is kept; the rerun trains only trials 1 and 2.

    (128 agent steps per trial: one validation each, the least a scored trial needs.)
    """
    import agents.train as T

    spec = load_sweep(_sweep(tmp_path))
    out = tmp_path / "out"
    real_train = T.train
    calls: list[str] = []

    def interrupted_on_second(cfg, output_dir=None, *a, **k):  # noqa: ANN001, ANN002, ANN003, ANN202
        calls.append(cfg.name)
        if len(calls) == 2:
            Path(output_dir).mkdir(parents=True)
            (Path(output_dir) / "eval.csv").write_text("partial")
            raise KeyboardInterrupt
        return real_train(cfg, output_dir, *a, **k)

    monkeypatch.setattr(T, "train", interrupted_on_second)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, progress=False, total_timesteps=128)
    assert calls == ["tiny_trial0", "tiny_trial1"]
    lines = (out / "trials.jsonl").read_text().splitlines()
    assert [json.loads(x)["trial"] for x in lines] == [0]
    first = json.loads(lines[0])
    stamp = (out / "trial_0" / "summary.json").stat().st_mtime_ns
    assert not (out / "trial_1").exists() and (out / "trial_1.tmp").exists()

    calls.clear()
    monkeypatch.setattr(T, "train", lambda cfg, *a, **k: (calls.append(cfg.name), real_train(cfg, *a, **k))[1])
    rows = run_sweep(spec, out, progress=False, total_timesteps=128)
    assert calls == ["tiny_trial1", "tiny_trial2"]  # trial 0 not rerun
    assert (out / "trial_0" / "summary.json").stat().st_mtime_ns == stamp  # nor rewritten
    assert sorted(r["trial"] for r in rows) == [0, 1, 2]
    assert next(r for r in rows if r["trial"] == 0) == first  # nor lost
    assert (out / "trial_1.interrupted" / "eval.csv").read_text() == "partial"  # the partial attempt, kept
    table = (out / "results.md").read_text()
    assert "3 of 3 trials finished" in table
    assert rows[0]["score"] <= rows[1]["score"] <= rows[2]["score"]
    # a third run has nothing to do
    calls.clear()
    assert len(run_sweep(spec, out, progress=False, total_timesteps=128)) == 3 and calls == []
    # a changed sweep is refused on that folder
    other = load_sweep(_sweep(tmp_path, parameters={"algo_kwargs.learning_rate": {"values": [5e-4]}}))
    with pytest.raises(ConfigError, match="another sweep"):
        run_sweep(other, out, progress=False, total_timesteps=128)


def test_policy_travels_as_bytes_not_as_a_path(tmp_path: Path) -> None:
    """What a worker gets is the folder's bytes: it loads with the folder gone, once per process."""
    import shutil

    import numpy as np

    from agents.policy import load_policy
    from evaluation.benchmark import distributed as D

    src = tmp_path / "pol"
    shutil.copytree(ROOT / "history" / "policies" / "residual_ppo", src)
    data = D.policy_bytes(src)
    shutil.rmtree(src)
    pol = D._policy_from_bytes(data)
    assert D._policy_from_bytes(data) is pol  # cached in the worker process
    ref = load_policy(ROOT / "history" / "policies" / "residual_ppo")
    obs = np.random.default_rng(0).standard_normal((4, ref.n_obs))
    assert np.array_equal(pol.predict(obs), ref.predict(obs))
    from pneumatic_env.exceptions import PolicyLoadError

    with pytest.raises(PolicyLoadError, match="missing"):
        D.policy_bytes(tmp_path / "nothing")



@pytest.mark.parametrize("linked", ["policy.npz", "policy.json"])
def test_a_policy_folder_with_a_symlinked_file_travels_as_locally(tmp_path: Path, linked: str) -> None:
    """A symlinked file is shipped as its content (the link's target is a path of this machine)."""
    import shutil

    import numpy as np

    from agents.policy import load_policy
    from evaluation.benchmark import distributed as D
    from pneumatic_env.engines import pack_folder, unpack_folder

    store, src = tmp_path / "store", tmp_path / "pol"
    shutil.copytree(ROOT / "history" / "policies" / "residual_ppo", store)
    src.mkdir()
    for name in ("policy.json", "policy.npz"):
        if name == linked:
            (src / name).symlink_to(store / name)
        else:
            shutil.copy2(store / name, src / name)
    local = load_policy(src)
    obs = np.random.default_rng(1).standard_normal((3, local.n_obs))
    data = D.policy_bytes(src)
    D._WORKER_POLICIES.clear()
    assert np.array_equal(D._policy_from_bytes(data).predict(obs), local.predict(obs))
    out = unpack_folder(pack_folder(src), tmp_path / "unpacked")  # run folders travel the same way
    assert not (out / linked).is_symlink() and np.array_equal(load_policy(out).predict(obs), local.predict(obs))
    (src / "dangling").symlink_to(tmp_path / "gone")
    with pytest.raises(ConfigError, match="broken symbolic link"):
        pack_folder(src)


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "1e9", "x"])
def test_cpus_per_task_must_be_a_sensible_number(value: str, capsys: pytest.CaptureFixture[str]) -> None:
    import argparse

    from pneumatic_env.engines import add_engine_arguments

    p = argparse.ArgumentParser()
    add_engine_arguments(p, "seed")
    with pytest.raises(SystemExit):
        p.parse_args(["--cpus-per-task", value])
    assert "--cpus-per-task" in capsys.readouterr().err


def test_an_unreachable_address_fails_within_the_bound() -> None:
    import socket
    import time

    from pneumatic_env.engines import EngineError, probe_address

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.perf_counter()
    with pytest.raises(EngineError, match=f"127.0.0.1:{port}' is unreachable"):
        probe_address(f"127.0.0.1:{port}", timeout=2.0)
    assert time.perf_counter() - t0 < 10.0
    with pytest.raises(EngineError, match="expected auto, HOST:PORT"):
        probe_address("nonsense")
