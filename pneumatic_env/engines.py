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
]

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
                object_store_memory: int | None = None) -> Iterator[Any]:
    """Connect to Ray for the duration of a ``with`` block; yield the ``ray`` module.

    ``address=None`` starts a private instance on this machine with ``num_cpus`` CPUs
    (default: all) and no dashboard; it is shut down when the block ends, also on an
    exception or Ctrl-C.  With an address, the driver joins that cluster and only
    disconnects at the end (the cluster keeps running).  An already initialised session is
    used as it is and left running.
    """
    ray = require_ray()
    if ray.is_initialized():
        yield ray
        return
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
        yield ray
    finally:
        ray.shutdown()


def pack_folder(path: str | Path) -> bytes:
    """The files of ``path`` (recursively) as an uncompressed tar archive in memory."""
    root = Path(path)
    if not root.is_dir():
        raise ConfigError(f"{str(path)!r}: not a folder")
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        for f in sorted(root.rglob("*")):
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
    parser.add_argument("--cpus-per-task", type=float, default=1.0, metavar="N",
                        help="CPUs Ray reserves for each " + unit + " (default 1)")


def _cpu_threads(num_cpus: float) -> int:
    """Threads a task may use inside its CPU reservation (at least 1)."""
    return max(1, int(num_cpus))


def worker_threads(num_cpus: float) -> None:
    """Limit numba's parallel loops in a worker to its CPU reservation (no oversubscription)."""
    n = min(_cpu_threads(num_cpus), numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n)
    os.environ["OMP_NUM_THREADS"] = str(n)
