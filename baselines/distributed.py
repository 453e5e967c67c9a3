"""The former home of the benchmark's Ray engine, now :mod:`baselines.benchmark.distributed`.

Kept so that ``from baselines.distributed import run_suite_ray`` (and the other public names)
keeps working; the engine lives inside the benchmark package because it runs the
benchmark's own batch runner (:mod:`baselines.benchmark.run`).
"""

from __future__ import annotations

from .benchmark.distributed import default_chunk_plants, plant_chunks, policy_bytes, run_suite_ray

__all__ = ["plant_chunks", "policy_bytes", "run_suite_ray", "default_chunk_plants"]
