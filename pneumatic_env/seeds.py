"""The project's random streams, defined once, so that training, validation, tuning and test
plants never coincide.

Every plant set is drawn from ``numpy.random.default_rng(seed)`` (a Gymnasium env seeded with
``reset(seed=s)`` uses the very same stream: ``gymnasium.utils.seeding.np_random(s)`` is
``Generator(PCG64(SeedSequence(s)))``, as ``default_rng(s)`` is), so two sets share plants
exactly when they share a seed.  The roles and their streams:

| role | plant stream(s) | sensor-noise streams | used by |
|---|---|---|---|
| training | ``seed + i`` for env i < n_envs (training config ``seed``, default 0) | the env's own stream | ``pneumatic-force train`` |
| validation | :data:`VALIDATION_PLANT_SEED` (777) | :data:`VALIDATION_NOISE_SEED0` + i (900 000 + i) | the trainer's validation callback (``validation:`` section) |
| tuning | :data:`TUNE_SEED` (31 000 000) | ``TUNE_SEED + i`` | ``pneumatic-force tune`` (``design1_tuned``) |
| test | :data:`TEST_SEED` (20 240 917) | ``TEST_SEED + i`` | ``pneumatic-force benchmark --seed 20240917`` (the shipped figures) |
| suite table | :data:`TEST_SEED` | :data:`SUITE_NOISE_SEED0` + i (7 000 000 + i) | :func:`evaluation.policy_table.suite_table` |

The benchmark and the tuner follow the benchmark's convention (plants from ``default_rng(S)``,
plant i's noise from ``default_rng(S + i)``).  The suite table of a policy draws its plants
from :data:`TEST_SEED` too, so the benchmark's held-out plants are the residual evaluation's.  Keep training seeds below :data:`TRAINING_SEED_LIMIT`: every other stream lies
above it.
"""

from __future__ import annotations

__all__ = [
    "TRAINING_SEED_LIMIT",
    "VALIDATION_PLANT_SEED",
    "VALIDATION_NOISE_SEED0",
    "TUNE_SEED",
    "TEST_SEED",
    "SUITE_NOISE_SEED0",
    "MAX_PLANTS",
    "training_streams",
    "benchmark_streams",
    "seed_role",
]

#: Training env seeds (config ``seed`` + env index) stay below this.
TRAINING_SEED_LIMIT = 700
#: The trainer's validation plants and the first of their noise seeds.
VALIDATION_PLANT_SEED = 777
VALIDATION_NOISE_SEED0 = 900_000
#: ``pneumatic-force tune``: plants and noise (benchmark convention).
TUNE_SEED = 31_000_000
#: Held-out test plants of the shipped figures (benchmark convention).
TEST_SEED = 20_240_917
#: Noise seeds of the policy suite table: plant i's noise is ``SUITE_NOISE_SEED0 + i``.
SUITE_NOISE_SEED0 = 7_000_000
#: The largest plant count for which the streams above stay disjoint (noise seeds S + i).
MAX_PLANTS = 10_000


def training_streams(seed: int = 0, n_envs: int = 16) -> set[int]:
    """Streams of a training run: env i is seeded ``seed + i``."""
    return {seed + i for i in range(n_envs)}


def benchmark_streams(seed: int, n_plants: int) -> tuple[set[int], set[int]]:
    """(plant streams, noise streams) of a benchmark or tuning run with ``--seed seed``."""
    return {seed}, {seed + i for i in range(n_plants)}


def seed_role(seed: int, n_plants: int) -> str:
    """What a benchmark run's streams are: "test", "tuning", or a warning naming the overlap."""
    plants, noise = benchmark_streams(seed, n_plants)
    streams = plants | noise
    if seed == TEST_SEED and n_plants <= MAX_PLANTS:
        return "test (held-out: no training, validation or tuning stream)"
    if seed == TUNE_SEED and n_plants <= MAX_PLANTS:
        return "tuning (the plants design1_tuned was tuned on: not held-out)"
    clashes = []
    if min(streams) < TRAINING_SEED_LIMIT:
        clashes.append(f"training env seeds (< {TRAINING_SEED_LIMIT})")
    if VALIDATION_PLANT_SEED in streams or any(VALIDATION_NOISE_SEED0 <= s < VALIDATION_NOISE_SEED0 + MAX_PLANTS
                                               for s in streams):
        clashes.append("the validation streams")
    if any(TUNE_SEED <= s < TUNE_SEED + MAX_PLANTS for s in streams):
        clashes.append("the tuning streams")
    if any(TEST_SEED <= s < TEST_SEED + MAX_PLANTS for s in streams):
        clashes.append("the test streams")
    if clashes:
        return "overlaps " + " and ".join(clashes) + f": not held-out (use --seed {TEST_SEED})"
    return "other (no project stream)"
