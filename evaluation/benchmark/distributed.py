"""``pneumatic-force benchmark --engine ray``: the paper benchmark split into Ray tasks.

The classical rows (Design 1, Design 2, "none") are split **by plants**: task j gets plants
``[a_j, b_j)`` with their own noise seeds ``seed + i`` and runs the same jitted batch runner
as the local engine (:func:`evaluation.benchmark.run.run_classical`) on them.  Every row's
rollout depends only on its (plant, reference, controller, noise seed), so the gathered
arrays are bit for bit the local engine's (``tests/test_distributed.py``).  A learned
policy's rows are split into groups of the local engine's own policy batches
(``evaluation.benchmark.run.POLICY_CHUNK`` rows, scenario-major) through the local engine's own
loop (:func:`evaluation.benchmark.run.policy_rows`), so every call of the policy sees the same
batch as locally and its float results are the same too.

Workers: a worker imports this module to run its first task, and with it the project (which
registers the Gymnasium ids and points numba at the project's cache
``~/.cache/pneumatic-force/numba/``, keyed per jitted module: :mod:`pneumatic_env.numba_cache`),
so a worker loads the compiled kernels from that disk cache on its first task and keeps
them in memory for every later task (Ray reuses worker processes); each task limits
numba's threads to its CPU reservation.  The policy goes to the workers as the bytes of its
folder through Ray's object store (one ``ray.put``), never as a path, and is loaded once
per worker.  What stays on the head node: drawing the plants, the plan, gathering the
arrays, the tables, figures and every output file.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import socket
import tarfile
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numba
import numpy as np

from agents.policy import load_policy
from evaluation.benchmark.run import (
    BATCH_LOOP,
    N_ACC,
    POLICY_CHUNK,
    SuiteResult,
    accumulate,
    finish_stats,
    make_controllers,
    policy_rows,
    progress_bar,
    run_classical,
)
from evaluation.benchmark.suite import POLICY_ID
from pneumatic_env.controllers.nominal import policy_on_nominal
from pneumatic_env.engines import TASK_RETRIES, gather, ray_session, unpack_folder, worker_threads
from pneumatic_env.exceptions import PolicyLoadError

__all__ = ["plant_chunks", "policy_bytes", "run_suite_ray", "default_chunk_plants"]


def plant_chunks(n_plants: int, chunk: int) -> list[tuple[int, int]]:
    """``[a, b)`` plant ranges of at most ``chunk`` plants covering ``range(n_plants)`` in order."""
    if chunk < 1:
        raise ValueError(f"chunk={chunk}: must be >= 1 plant")
    return [(a, min(a + chunk, n_plants)) for a in range(0, n_plants, chunk)]


def default_chunk_plants(n_plants: int, cluster_cpus: float, cpus_per_task: float) -> int:
    """Plants per task: about 4 tasks per task slot of the cluster (load balance vs overhead)."""
    slots = max(1, int(cluster_cpus // max(cpus_per_task, 1e-9)))
    return max(1, math.ceil(n_plants / (4 * slots)))


def policy_bytes(path: str | Path) -> bytes:
    """A saved policy (folder, or its policy.json / policy.npz) as a tar of its two files."""
    p = Path(path)
    jpath, npath = (p / "policy.json", p / "policy.npz") if p.is_dir() else (p.with_suffix(".json"),
                                                                             p.with_suffix(".npz"))
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w", dereference=True) as tar:  # a symlinked file: its content
        for f in (jpath, npath):
            if not f.is_file():
                raise PolicyLoadError(f"--policy {str(path)!r}: missing {f.name}")
            tar.add(f, arcname=f.name, recursive=False)
    return buf.getvalue()


# ---- worker side -------------------------------------------------------------------------
_WORKER_POLICIES: dict[str, Any] = {}


def _policy_from_bytes(data: bytes) -> Any:
    """Load (once per worker process) the policy shipped as :func:`policy_bytes`."""
    key = hashlib.sha256(data).hexdigest()
    if key not in _WORKER_POLICIES:
        with tempfile.TemporaryDirectory(prefix="pneumatic-policy-") as tmp:
            _WORKER_POLICIES[key] = load_policy(unpack_folder(data, tmp))
    return _WORKER_POLICIES[key]


def _diagnostics(dispatcher: Any, compiled_before: bool) -> dict[str, Any]:
    st = dispatcher.stats
    return {"pid": os.getpid(), "host": socket.gethostname(), "numba_cache_dir": str(numba.config.CACHE_DIR),
            "compiled_before": compiled_before, "cache_hits": int(sum(st.cache_hits.values())),
            "cache_misses": int(sum(st.cache_misses.values()))}


def _classical_task(ids: list[str], nominal: Any, preset: str, scenarios: list[Any], plants: list[Any],
                    seeds: list[int], duration: float, t_start: float, trace: list[str],
                    num_cpus: float) -> dict[str, Any]:
    """One chunk of plants through :func:`evaluation.benchmark.run.run_classical` (runs in a worker)."""
    worker_threads(num_cpus)
    before = len(BATCH_LOOP.overloads) > 0
    res = run_classical(make_controllers(ids, nominal, preset), scenarios, plants, seeds, duration, t_start,
                        trace)
    return {"peak": res.peak, "rms": res.rms, "saturation": res.saturation, "traces": res.traces,
            "diag": _diagnostics(BATCH_LOOP, before)}


def _policy_task(data: bytes, nominal: Any, jobs: list[tuple[int, int]], scenarios: list[Any],
                 plants: list[Any], seeds: list[int], duration: float, t_start: float, trace: list[str],
                 chunk_rows: int, num_cpus: float) -> dict[str, Any]:
    """Policy rows ``jobs`` [(scenario, plant)], in the local engine's batches of ``chunk_rows``;
    the policy's base controller runs on the preset's ``nominal`` model, as in the local engine.
    """
    worker_threads(num_cpus)
    before = len(accumulate.overloads) > 0
    policy = policy_on_nominal(_policy_from_bytes(data), nominal)
    acc = np.zeros((len(jobs), N_ACC))
    traces: dict[tuple[str, str], np.ndarray] = {}
    policy_rows(policy, jobs, scenarios, plants, seeds, duration, t_start, chunk_rows, acc, traces, trace)
    return {"acc": acc, "traces": traces, "diag": _diagnostics(accumulate, before)}


# ---- driver side ---------------------------------------------------------------------------
def _gather(ray: Any, refs: list[Any], bar: Any, sizes: dict[Any, int], labels: dict[Any, str]) -> dict[Any, Any]:
    """Wait for every task (:func:`pneumatic_env.engines.gather`), advancing ``bar`` as each finishes."""
    out: dict[Any, Any] = {}

    def done(ref: Any, value: Any) -> None:
        out[ref] = value
        bar.update(sizes[ref])

    gather(ray, {r: labels[r] for r in refs}, done)
    return out


def run_suite_ray(plan: Any, plants: Sequence[Any], seeds: Sequence[int], traced: Sequence[str],
                  address: str | None = None, cpus_per_task: float = 1.0,
                  chunk_plants: int | None = None) -> tuple[Any, dict[str, Any]]:
    """Run ``plan`` (a :class:`evaluation.benchmark.BenchmarkPlan`) on Ray; (SuiteResult, engine info).

    The result is the one :func:`evaluation.benchmark.run.run_classical` /
    :func:`~evaluation.benchmark.run.run_policy` give locally on the same plants and seeds.
    """
    ids = list(plan.controller_ids)
    scen = list(plan.scenarios)
    ns, npl = len(scen), len(plants)
    info: dict[str, Any] = {"name": "ray", "address": address, "cpus_per_task": cpus_per_task}
    with ray_session(address, cpus_per_task=cpus_per_task) as ray:
        cluster_cpus = float(ray.cluster_resources().get("CPU", 1.0))
        chunk = chunk_plants or default_chunk_plants(npl, cluster_cpus, cpus_per_task)
        info.update({"cluster_cpus": cluster_cpus, "chunk_plants": chunk})
        remote_c = ray.remote(_classical_task).options(num_cpus=cpus_per_task, max_retries=TASK_RETRIES)
        remote_p = ray.remote(_policy_task).options(num_cpus=cpus_per_task, max_retries=TASK_RETRIES)
        refs, sizes, kinds = [], {}, {}
        nominal = plan.nominal  # pneumatic_env.controllers.nominal.NominalModel of the preset (set by benchmark.run)
        if ids:
            for a, b in plant_chunks(npl, chunk):
                ref = remote_c.remote(ids, nominal, str(plan.preset_path), scen, list(plants[a:b]),
                                      list(seeds[a:b]), plan.duration,
                                      plan.window_start, list(traced) if a == 0 else [], cpus_per_task)
                refs.append(ref)
                sizes[ref] = len(ids) * ns * (b - a)
                kinds[ref] = ("classical", a, b)
        if plan.policy is not None:
            data_ref = ray.put(policy_bytes(plan.policy_path))
            jobs = [(s, p) for s in range(ns) for p in range(npl)]
            per_task = POLICY_CHUNK * max(1, math.ceil(chunk * ns / POLICY_CHUNK))
            for j0 in range(0, len(jobs), per_task):
                part = jobs[j0:j0 + per_task]
                ref = remote_p.remote(data_ref, nominal, part, scen, list(plants), list(seeds), plan.duration,
                                      plan.window_start, list(traced), POLICY_CHUNK, cpus_per_task)
                refs.append(ref)
                sizes[ref] = len(part)
                kinds[ref] = ("policy", j0, j0 + len(part))
        bar = progress_bar(sum(sizes.values()), f"ray: {len(refs)} tasks", plan.progress, "rollout")
        with bar:
            labels = {r: f"{kinds[r][0]} rows {kinds[r][1]}..{kinds[r][2] - 1}" for r in refs}
            got = _gather(ray, refs, bar, sizes, labels)
    info["tasks"] = len(refs)
    info["workers"] = sorted({(g["diag"]["host"], g["diag"]["pid"]) for g in got.values()})
    info["diagnostics"] = [got[r]["diag"] | {"kind": kinds[r][0], "range": list(kinds[r][1:])} for r in refs]
    res = None
    if ids:
        parts = [got[r] for r in refs if kinds[r][0] == "classical"]
        traces: dict[tuple[str, str], np.ndarray] = {}
        for g in parts:
            traces.update(g["traces"])
        res = SuiteResult(ids, scen, *(np.concatenate([g[k] for g in parts], axis=2)
                                         for k in ("peak", "rms", "saturation")), traces)
    if plan.policy is not None:
        parts = [got[r] for r in refs if kinds[r][0] == "policy"]
        acc = np.concatenate([g["acc"] for g in parts])
        traces = {}
        for g in parts:
            traces.update(g["traces"])
        peak, rms, sat = finish_stats(acc, (1, ns, npl))
        pres = SuiteResult([POLICY_ID], scen, peak, rms, sat, traces)
        res = pres if res is None else res.merge(pres)
    return res, info
