"""Execution engines of the long jobs: ``local`` (this process) or ``ray`` (a Ray cluster).

Ray is an optional dependency (``pip install -e ".[distributed]"``): nothing here imports it
at module level, and :func:`require_ray` turns its absence into a
:class:`~pneumatic_env.exceptions.ConfigError` naming the extra.  :func:`ray_session`
connects to a cluster (``address``: ``"auto"``, ``"HOST:6379"``, ``"ray://HOST:10001"``) or,
without an address, starts a private Ray instance on this machine and shuts it down on exit;
a session that is already initialised (a test fixture, a user's notebook) is reused and
left running.

:func:`pack_folder` / :func:`unpack_folder` move a folder (a saved policy, a finished run
folder) through Ray's object store as bytes, so workers never need a shared file system:
a worker on another machine cannot open a path of the head node.

The job modules using this: :mod:`evaluation.benchmark.distributed` (``benchmark --engine ray``),
:mod:`agents.seeds` (``train --seeds``) and :mod:`agents.sweep` (``sweep``).
"""

from __future__ import annotations

import contextlib
import io
import os
import tarfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numba

from .exceptions import ConfigError, PneumaticForceError

__all__ = [
    "EngineError",
    "ENGINES",
    "RAY_EXTRA_HINT",
    "check_engine",
    "require_ray",
    "ray_session",
    "pack_folder",
    "unpack_folder",
    "add_engine_arguments",
    "worker_threads",
    "probe_address",
    "check_cpus_per_task",
    "gather",
    "TASK_RETRIES",
    "CONNECT_TIMEOUT_S",
]

#: times Ray re-runs a task whose worker process died (killed, out of memory, node lost)
TASK_RETRIES = 1
#: seconds to reach a cluster's address before giving up (Ray itself would retry for minutes)
CONNECT_TIMEOUT_S = 10.0

class EngineError(PneumaticForceError, RuntimeError):
    """Ray could not be started or reached (nothing has been computed yet)."""


#: Engine names accepted by ``--engine``.
ENGINES: tuple[str, ...] = ("local", "ray")
#: How to get Ray, quoted in every "Ray is missing" error.
RAY_EXTRA_HINT = 'pip install -e ".[distributed]"  (or: pip install "pneumatic-force[distributed]")'


def check_engine(engine: str, address: str | None = None) -> str:
    """Validate ``--engine`` (and that ``--address`` goes with ``ray``); return the engine."""
    if engine not in ENGINES:
        raise ConfigError(f"--engine {engine!r}: must be one of {list(ENGINES)}")
    if address is not None and engine != "ray":
        raise ConfigError(f"--address {address!r} is only used with --engine ray")
    if engine == "ray":
        require_ray()
    return engine


def require_ray() -> Any:
    """Import and return the ``ray`` module, or raise a ConfigError naming the extra."""
    try:
        import ray
    except ImportError as exc:
        raise ConfigError(f"--engine ray needs Ray, which is not installed ({exc}); install the "
                          f"optional extra: {RAY_EXTRA_HINT}") from exc
    return ray


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None,
                object_store_memory: int | None = None, cpus_per_task: float | None = None) -> Iterator[Any]:
    """Connect to Ray for the duration of a ``with`` block; yield the ``ray`` module.

    ``address=None`` starts a private instance on this machine with ``num_cpus`` CPUs
    (default: all) and no dashboard; it is shut down when the block ends, also on an
    exception or Ctrl-C.  With an address, the driver joins that cluster and only
    disconnects at the end (the cluster keeps running).  An already initialised session is
    used as it is and left running.  An address is probed first (:func:`probe_address`: an
    unreachable one fails within :data:`CONNECT_TIMEOUT_S`); ``cpus_per_task`` is checked
    against the cluster's nodes (:func:`check_cpus_per_task`) before any task is submitted.
    """
    ray = require_ray()
    if ray.is_initialized():
        if cpus_per_task is not None:
            check_cpus_per_task(ray, cpus_per_task)
        yield ray
        return
    if address is not None:
        probe_address(address)
    # address "local": a new private instance even if another Ray runs on this machine
    kwargs: dict[str, Any] = {"address": "local", "include_dashboard": False, "log_to_driver": True,
                              "configure_logging": True, "logging_level": "warning"}
    if address is None:
        if num_cpus is not None:
            kwargs["num_cpus"] = int(num_cpus)
        if object_store_memory is not None:
            kwargs["object_store_memory"] = int(object_store_memory)
    else:
        kwargs = {"address": address, "log_to_driver": True, "logging_level": "warning"}
    try:
        ray.init(**kwargs)
    except Exception as exc:  # ray.init raises plain Exception on a start-up timeout
        if ray.is_initialized():
            ray.shutdown()
        if address:
            raise EngineError(f"--engine ray: cannot connect to the Ray cluster at {address!r}: {exc}") from exc
        raise EngineError(f"--engine ray: cannot start a local Ray instance: {exc} (Ray gives its processes "
                          "30 s to start; on a heavily loaded machine retry, or use --engine local)") from exc
    try:
        if cpus_per_task is not None:
            check_cpus_per_task(ray, cpus_per_task)
        yield ray
    finally:
        ray.shutdown()


def probe_address(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Raise :class:`EngineError` within ``timeout`` [s] if ``HOST:PORT`` / ``ray://HOST:PORT`` is unreachable.

    ``auto`` (find the cluster this machine runs) is left to Ray, which fails at once when
    there is none.
    """
    import socket

    if address == "auto":
        return
    hostport = address.split("://", 1)[-1]
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise EngineError(f"--address {address!r}: expected auto, HOST:PORT or ray://HOST:PORT")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise EngineError(f"--engine ray: the Ray cluster at {address!r} is unreachable ({exc}; tried for "
                          f"{timeout:g} s); is the head node running (ray start --head) and the port open?") from exc


def check_cpus_per_task(ray: Any, cpus_per_task: float) -> None:
    """Raise :class:`EngineError` if no alive node has ``cpus_per_task`` CPUs (the tasks would wait forever)."""
    nodes = [n for n in ray.nodes() if n.get("Alive", n.get("alive", False))]
    largest = max((float(n.get("Resources", {}).get("CPU", 0.0)) for n in nodes), default=0.0)
    if cpus_per_task > largest:
        raise EngineError(f"--cpus-per-task {cpus_per_task:g}: the largest node of the Ray cluster has {largest:g} "
                          f"CPU(s) ({len(nodes)} node(s), {float(ray.cluster_resources().get('CPU', 0.0)):g} in "
                          "all); a task must fit on one node, so it would never start. Use at most "
                          f"{largest:g}")


def _system_failure(ray: Any, exc: BaseException) -> bool:
    """Whether ``exc`` (from ``ray.get``) means the task's process or node was lost, not that it failed."""
    ex = ray.exceptions
    kinds = tuple(getattr(ex, n) for n in ("WorkerCrashedError", "NodeDiedError", "ObjectLostError",
                                           "OwnerDiedError", "OutOfMemoryError", "RaySystemError",
                                           "LocalRayletDiedError", "TaskUnschedulableError",
                                           "ActorUnschedulableError") if hasattr(ex, n))
    return isinstance(exc, kinds)


def gather(ray: Any, refs: dict[Any, str], on_result: Any) -> list[str]:
    """Wait for every task of ``refs`` (ref -> label naming it); call ``on_result(ref, value)`` as each ends.

    A task whose worker died even after :data:`TASK_RETRIES` re-runs is *lost*: the others
    go on and their results land (``on_result``); at the end an :class:`EngineError` names
    every lost task and what killed it. A task that raised (a bad config, a divergence) stops
    the rest (cancelled) and its exception propagates, as does Ctrl-C.
    """
    pending = list(refs)
    lost: list[str] = []
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    value = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 - sorted just below
                    if not _system_failure(ray, exc):
                        raise
                    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                    lost.append(f"{refs[ref]} ({type(exc).__name__}: {first[:200]})")
                    continue
                on_result(ref, value)
    except BaseException:
        for ref in pending:  # Ctrl-C or a failed task: stop the rest, lose nothing computed here
            ray.cancel(ref, force=True)
        raise
    if lost:
        raise EngineError(f"--engine ray: {len(lost)} of {len(refs)} task(s) lost, their worker process died "
                          f"(after {TASK_RETRIES} retry): " + "; ".join(lost) + ". The other tasks' results "
                          "were kept; rerun the same command to redo only the lost ones, or use --engine local")
    return lost


def pack_folder(path: str | Path) -> bytes:
    """The files of ``path`` (recursively) as an uncompressed tar archive in memory.

    A symbolically linked file is stored as its content (as a local run reads it); a broken
    link is a :class:`ConfigError` naming it.
    """
    root = Path(path)
    if not root.is_dir():
        raise ConfigError(f"{str(path)!r}: not a folder")
    buf = io.BytesIO()
    # dereference: a symlinked file travels as its content, so the worker reads what a local
    # run would read through the link (a link target is a path of this machine only)
    with tarfile.open(fileobj=buf, mode="w", dereference=True) as tar:
        for f in sorted(root.rglob("*")):
            if f.is_symlink() and not f.exists():
                raise ConfigError(f"{f}: a broken symbolic link (its target {os.readlink(f)!r} does not exist)")
            if f.is_file():
                tar.add(f, arcname=str(f.relative_to(root)), recursive=False)
    return buf.getvalue()


def unpack_folder(data: bytes, dest: str | Path) -> Path:
    """Extract a :func:`pack_folder` archive into ``dest`` (created); return ``dest``.

    Only plain files with relative paths inside ``dest`` are accepted (the ``data`` filter
    of :mod:`tarfile`).
    """
    out = Path(dest)
    out.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r") as tar:
        tar.extractall(out, filter="data")
    return out


def add_engine_arguments(parser: Any, unit: str) -> None:
    """``--engine``, ``--address`` and ``--cpus-per-task`` of a subcommand (``unit``: what a task runs)."""
    parser.add_argument("--engine", default="local", choices=ENGINES,
                        help="local: this process (default); ray: Ray tasks, one per " + unit +
                             " (needs the [distributed] extra)")
    parser.add_argument("--address", default=None, metavar="ADDR",
                        help="Ray cluster to join (auto, HOST:6379 or ray://HOST:10001; "
                             "default: start a private Ray instance on this machine)")
    parser.add_argument("--cpus-per-task", type=_cpus, default=1.0, metavar="N",
                        help="CPUs Ray reserves for each " + unit + " (default 1)")


def _cpus(text: str) -> float:
    """``--cpus-per-task``: a finite number > 0 (argparse type)."""
    import argparse
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and 0 < v <= 1024):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a number in (0, 1024] (CPUs per task)")
    return v


def _cpu_threads(num_cpus: float) -> int:
    """Threads a task may use inside its CPU reservation (at least 1)."""
    return max(1, int(num_cpus))


def worker_threads(num_cpus: float) -> None:
    """Limit numba's parallel loops in a worker to its CPU reservation (no oversubscription)."""
    n = min(_cpu_threads(num_cpus), numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n)
    os.environ["OMP_NUM_THREADS"] = str(n)
