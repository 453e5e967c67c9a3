"""The Ray engine on a local Ray instance of 2 CPUs (skipped without the [distributed] extra).

* ``benchmark --engine ray``: plant chunks through the local batch runner give results bit for
  bit equal to the local engine, with a policy shipped as bytes; every worker loads the
  compiled kernels from the numba disk cache once and never compiles per task.
* ``train --seeds 0,1 --engine ray`` (slow: ``python -m pytest -q -m slow tests/test_ray.py``):
  two tiny trainings as Ray tasks, their run folders gathered on the driver, the aggregate,
  and the same seeding as the local engine.

The instance is started once for the module and always shut down.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

ray = pytest.importorskip("ray")

from evaluation import benchmark as B  # noqa: E402
from evaluation.benchmark.distributed import run_suite_ray  # noqa: E402
from pneumatic_env.controllers.nominal import policy_on_nominal  # noqa: E402
from pneumatic_env.env import draw_plants  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TINY = ROOT / "configs" / "train" / "tiny.yaml"
POLICY = ROOT / "history" / "policies" / "residual_ppo"
SHIPPED = ROOT / "policies" / "residual_anticipate"


@pytest.fixture(scope="module")
def ray_cluster() -> Iterator[object]:
    assert not ray.is_initialized()
    ray.init(address="local", num_cpus=2, include_dashboard=False, object_store_memory=80 * 1024 ** 2, log_to_driver=False,
             logging_level="warning")
    try:
        yield ray
    finally:
        ray.shutdown()


def _plan(tmp: Path, *extra: str) -> B.BenchmarkPlan:
    p = argparse.ArgumentParser()
    B.add_arguments(p)
    return B.prepare(p.parse_args(["--preset", "wide", "--plants", "5", "--seed", "11", "--duration", "0.5",
                                   "--window-start", "0.1", "--scenarios", "sine_90N_1Hz,tooth_90N_1Hz",
                                   "--controllers", "design1,design2", "--out", str(tmp), "--no-progress",
                                   *extra]))


def test_benchmark_on_ray_is_bit_identical_to_local(ray_cluster: object, tmp_path: Path) -> None:
    plan = _plan(tmp_path, "--policy", str(POLICY))
    plants = draw_plants(plan.config, plan.n_plants, plan.seed)
    seeds = B.noise_seeds(plan.seed, plan.n_plants)
    trace = ["tooth_90N_1Hz"]
    local = B.run_classical(B.make_controllers(plan.controller_ids, plan.config.plant), plan.scenarios, plants,
                            seeds, plan.duration, plan.window_start, trace)
    local = local.merge(B.run_policy(plan.policy, plan.scenarios, plants, seeds, plan.duration,
                                     plan.window_start, trace))
    res, info = run_suite_ray(plan, plants, seeds, trace, chunk_plants=2)
    assert info["tasks"] == 3 + 1  # plants [0,2) [2,4) [4,5) + one policy batch group
    assert res.controllers == local.controllers == ["design1", "design2", "policy"]
    for k in ("peak", "rms", "saturation"):
        assert np.array_equal(getattr(res, k), getattr(local, k)), k  # bit for bit
    assert res.traces.keys() == local.traces.keys()
    assert all(np.array_equal(res.traces[k], local.traces[k]) for k in local.traces)
    # numba: the kernels come from the disk cache (compiled above by this process), once per worker
    diag = info["diagnostics"]
    assert all(d["cache_misses"] == 0 for d in diag)
    first_per_pid: dict[int, int] = {}
    for d in diag:
        if d["kind"] == "classical" and not d["compiled_before"]:
            first_per_pid[d["pid"]] = first_per_pid.get(d["pid"], 0) + 1
    assert all(v == 1 for v in first_per_pid.values())
    assert len({d["numba_cache_dir"] for d in diag}) == 1 and "pneumatic-force" in diag[0]["numba_cache_dir"]


def test_ray_policy_rows_run_on_the_scenarios_plant_overrides(ray_cluster: object, tmp_path: Path) -> None:
    """A load case (plant overrides) reaches the policy's rows on Ray as locally, bit for bit."""
    plan = _plan(tmp_path, "--policy", str(POLICY), "--scenarios", "load_const_40N_sine_90N_1Hz",
                 "--controllers", "design1", "--plants", "2")
    plants = draw_plants(plan.config, plan.n_plants, plan.seed)
    seeds = B.noise_seeds(plan.seed, plan.n_plants)
    local = B.run_policy(policy_on_nominal(plan.policy, plan.nominal), plan.scenarios, plants, seeds,
                         plan.duration, plan.window_start)
    res, _ = run_suite_ray(plan, plants, seeds, [], chunk_plants=1)
    pol = res.controllers.index("policy")
    assert np.array_equal(res.rms[pol:pol + 1], local.rms) and np.array_equal(res.peak[pol:pol + 1], local.peak)
    free = B.run_policy(policy_on_nominal(plan.policy, plan.nominal), B.resolve_scenarios("sine_90N_1Hz"),
                        plants, seeds, plan.duration, plan.window_start)
    assert not np.array_equal(free.rms, local.rms)  # the load case changes the rows


def test_ray_runs_a_policy_whose_base_follows_the_preset(ray_cluster: object, tmp_path: Path) -> None:
    """The shipped policy (base.follows_preset) on Ray: the preset's tuned base, as locally, bit for bit."""
    p = argparse.ArgumentParser()
    B.add_arguments(p)
    plan = B.prepare(p.parse_args(["--preset", "paper_rig", "--plants", "2", "--seed", "5", "--duration", "0.5",
                                   "--window-start", "0.1", "--scenarios", "step_up_60N_1.5s",
                                   "--policy", str(SHIPPED), "--out", str(tmp_path), "--no-progress",
                                   "--engine", "ray"]))
    plants = draw_plants(plan.config, plan.n_plants, plan.seed)
    seeds = B.noise_seeds(plan.seed, plan.n_plants)
    local = B.run_policy(policy_on_nominal(plan.policy, plan.nominal, plan.preset_path), plan.scenarios, plants,
                         seeds, plan.duration, plan.window_start)
    trained = B.run_policy(policy_on_nominal(plan.policy, plan.nominal), plan.scenarios, plants, seeds,
                           plan.duration, plan.window_start)
    assert not np.array_equal(local.rms, trained.rms)  # the preset's gains are not the training gains
    res, _ = run_suite_ray(plan, plants, seeds, [], chunk_plants=1)
    pol = res.controllers.index("policy")
    assert np.array_equal(res.rms[pol:pol + 1], local.rms) and np.array_equal(res.peak[pol:pol + 1], local.peak)


def test_benchmark_cli_with_engine_ray(ray_cluster: object, tmp_path: Path) -> None:
    """The CLI path writes the same rows as the local engine, and records the engine."""
    from pneumatic_env.cli import main

    args = ["benchmark", "--preset", "wide", "--plants", "3", "--duration", "0.5", "--window-start", "0.1",
            "--scenarios", "sine_90N_1Hz", "--no-figures", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    assert main([*args, "--out", str(tmp_path / "ray"), "--engine", "ray", "--chunk-plants", "1"]) == 0
    loc = json.loads((tmp_path / "local" / "results.json").read_text())
    dis = json.loads((tmp_path / "ray" / "results.json").read_text())
    assert dis["engine"]["name"] == "ray" and dis["engine"]["tasks"] == 3 and loc["engine"]["name"] == "local"
    assert [r["per_plant"] for r in dis["rows"]] == [r["per_plant"] for r in loc["rows"]]
    assert dis["command"][-2:] == ["--engine", "ray"]


@pytest.mark.slow
def test_two_seed_tiny_training_on_ray(ray_cluster: object, tmp_path: Path) -> None:
    """``train --seeds 0,1 --engine ray``: two trials in parallel, folders and aggregate on the driver."""
    from agents.seeds import train_seeds
    from agents.train import load_train_config, train

    cfg = load_train_config(TINY)
    doc = train_seeds(cfg, [0, 1], tmp_path / "seeds", engine="ray", progress=False)
    for s in (0, 1):
        run = tmp_path / "seeds" / f"seed_{s}"
        summary = json.loads((run / "summary.json").read_text())
        assert summary["timesteps"] == cfg.total_timesteps and summary["output_dir"] == str(run)
        assert (run / "policy" / "policy.json").is_file() and (run / "eval.csv").is_file()
    assert {json.loads((tmp_path / "seeds" / f"seed_{s}" / "summary.json").read_text())["worker"]["pid"]
            for s in (0, 1)}  # trained in workers
    assert doc["stats"]["rms"]["n"] == 2 and doc["stats"]["rms"]["low"] is not None
    assert (tmp_path / "seeds" / "seeds_validation.png").is_file()
    # same seeding rule as the local engine: seed 1 trained here gives the same validation
    local = train(dataclasses.replace(cfg, seed=1), tmp_path / "local1", progress_bar=False,
                  verbose=0)
    assert local["final_validation"]["rms"] == doc["per_seed"]["1"]["rms"]
    assert local["final_validation"]["peak"] == doc["per_seed"]["1"]["peak"]


@pytest.mark.slow
def test_sweep_on_ray_scores_like_the_local_engine(ray_cluster: object, tmp_path: Path) -> None:
    """Two grid trials as Ray tasks: same rows as the local engine, then a rerun does nothing."""
    import yaml

    from agents.sweep import load_sweep, run_sweep

    p = tmp_path / "sweep.yaml"
    p.write_text(yaml.safe_dump({"train_config": str(TINY), "method": "grid",
                                 "parameters": {"algo_kwargs.learning_rate": {"values": [1.0e-3, 3.0e-4]}}}))
    spec = load_sweep(p)
    on_ray = run_sweep(spec, tmp_path / "ray", engine="ray", progress=False, total_timesteps=128)
    local = run_sweep(spec, tmp_path / "local", engine="local", progress=False, total_timesteps=128)
    keys = ("trial", "params", "score", "worst_rms_ratio", "worst_peak", "mean_rms")
    assert [{k: r[k] for k in keys} for r in on_ray] == [{k: r[k] for k in keys} for r in local]
    lines = (tmp_path / "ray" / "trials.jsonl").read_text().splitlines()
    assert len(lines) == 2
    again = run_sweep(spec, tmp_path / "ray", engine="ray", progress=False, total_timesteps=128)
    assert again == on_ray and (tmp_path / "ray" / "trials.jsonl").read_text().splitlines() == lines


# ---- failures: a lost worker, a task too big for the cluster -------------------------------------
def test_a_killed_worker_is_named_and_the_finished_seeds_are_kept(ray_cluster: object, tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """Seed 1's worker dies at every attempt (retried once): a clear error naming it; seed 0 lands."""
    import agents.seeds as S
    from agents.train import load_train_config
    from pneumatic_env.engines import EngineError

    def fake_train_task(cfg: object, num_cpus: float) -> dict:  # nested: shipped to the worker by value
        import io
        import os
        import socket
        import tarfile

        if cfg.seed == 1:  # type: ignore[attr-defined]
            os._exit(1)  # the worker process dies (as under the OOM killer or a kill -9)
        buf = io.BytesIO()
        with tarfile.open(fileobj=buf, mode="w") as tar:
            ti = tarfile.TarInfo("eval.csv")
            ti.size = 2
            tar.addfile(ti, io.BytesIO(b"ok"))
        return {"summary": {"seed": cfg.seed}, "folder": buf.getvalue(),  # type: ignore[attr-defined]
                "host": socket.gethostname(), "pid": os.getpid(), "task_wall_s": 0.0}

    monkeypatch.setattr(S, "_train_task", fake_train_task)
    cfg = load_train_config(TINY)
    jobs = [(s, dataclasses.replace(cfg, seed=s), tmp_path / f"seed_{s}") for s in (0, 1)]
    with pytest.raises(EngineError, match=r"1 of 2 task\(s\) lost.*training 1 -> .*seed_1 \(WorkerCrashedError"):
        S.run_trainings(jobs, engine="ray", progress=False)
    assert json.loads((tmp_path / "seed_0" / "summary.json").read_text())["seed"] == 0  # kept
    assert not (tmp_path / "seed_1" / "summary.json").exists()


def test_cpus_per_task_larger_than_any_node_is_refused_before_any_task(ray_cluster: object, tmp_path: Path) -> None:
    from pneumatic_env.engines import EngineError

    plan = _plan(tmp_path)
    plants = draw_plants(plan.config, plan.n_plants, plan.seed)
    with pytest.raises(EngineError, match=r"--cpus-per-task 64: the largest node of the Ray cluster has 2 CPU"):
        run_suite_ray(plan, plants, B.noise_seeds(plan.seed, plan.n_plants), [], cpus_per_task=64.0)
