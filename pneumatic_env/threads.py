"""CPU threads of torch and OpenMP: one call that works before and after ``import torch``.

On a small machine stable-baselines3 with torch's default thread pool runs several times
slower than with one torch thread: the simulation is serial, the networks are tiny (64x64),
and torch's OpenMP workers, plus numba's when its parallel loops have run, spin on the cores
the simulation needs (measured in ``scripts/bench_sb3_threads.py``, figures in
``docs/performance.md``).  Two things help:

* ``OMP_WAIT_POLICY=PASSIVE`` (idle OpenMP threads sleep), which OpenMP reads once, when its
  runtime starts: it must be set before torch or numba's OpenMP layer loads;
* ``torch.set_num_threads(n)``, which works at any time.

:func:`set_threads` does both (the first only while it can still act) and reports what it did.
The command line (``pneumatic-force ...``) sets the OpenMP default before anything loads.
"""

from __future__ import annotations

import os
import sys

__all__ = ["set_threads", "omp_passive_default"]


def omp_passive_default() -> bool:
    """Set ``OMP_WAIT_POLICY=PASSIVE`` unless the user set it; True if it can still act.

    It acts only if no OpenMP runtime has started in this process (torch not imported yet).
    """
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    return "torch" not in sys.modules


def set_threads(n: int = 1) -> dict[str, object]:
    """Use ``n`` torch intra-op threads (and at most ``n`` OpenMP/MKL threads in new runtimes).

    Call it once at the top of a training script, before or after ``import torch``::

        import pneumatic_env
        pneumatic_env.set_threads(1)

    Returns what was set (``torch_threads``, ``omp_wait_policy``, ``omp_effective``: False
    when torch was already imported, so the OpenMP variables no longer apply but
    ``torch.set_num_threads`` still does).  Numba's thread count (``NUMBA_NUM_THREADS``, used
    by the benchmark's parallel plants) is left alone.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"set_threads({n!r}): the thread count must be an integer >= 1")
    effective = omp_passive_default()
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(n)
    done: dict[str, object] = {"omp_wait_policy": os.environ["OMP_WAIT_POLICY"], "omp_effective": effective}
    if "torch" in sys.modules:  # already loaded: its pool is resized directly
        torch = sys.modules["torch"]
        torch.set_num_threads(n)
        done["torch_threads"] = int(torch.get_num_threads())
    else:
        done["torch_threads"] = n  # OMP_NUM_THREADS sizes torch's pool when it loads
    return done
