"""``design1_tuned``: Design 1 with its gains retuned for a preset, and ``pneumatic-force tune``.

Design 1's paper gains (K = [177.8, 74.9], the project's kappa_rel = 0.5) were chosen for the
paper's rig. A learned residual must be compared with the best Design 1 an engineer could get
by tuning its gains on the same plant distribution, not only with the paper's. The procedure
(``pneumatic-force tune --preset P``), reproducible from the stored command and seed:

1. **Plants**: ``--plants N`` plants drawn from the preset with the tuning seed
   (:data:`pneumatic_env.seeds.TUNE_SEED`, benchmark convention: plants from
   ``default_rng(seed)``, plant i's noise from ``default_rng(seed + i)``): *training-side*
   plants, never the held-out test plants (:data:`pneumatic_env.seeds.TEST_SEED`).
2. **Scenarios**: ``--scenarios`` (default ``all``: the paper suite and the robustness suite),
   each scenario's overrides applied on top of each plant, the benchmark's 3 s runs and
   t >= 1 s window, on the preset's nominal model (:mod:`pneumatic_env.controllers.nominal`).
3. **Candidates**: stage 1 is a grid of K_1 = 177.8 x {1, 2, 4, 8, 16} 1/s^2,
   K_2 = 74.9 x {1, 2, 3} 1/s and kappa_rel in {0.5, 1.5} (30 candidates, the paper's gains
   among them as the grid's lower corner; P from eq. 18 for each K, h_min = 1e3 N/(s m) as
   Design 1's default). Gains below the paper's are not searched (the policy acceptance work found raising
   them is what helps; a limitation, kept to bound the cost on two shared cores); stage 2
   refines around the stage-1 winner: K_1 x {0.7, 1, 1.4} times K_2 x {0.8, 1, 1.25} at its
   kappa_rel, and kappa_rel x {0.5, 2} at its K (10 new candidates).
4. **Score**, relative to Design 1 with the paper's gains on the same rows: for each
   scenario, the ratio of the candidate's mean (over plants) rms to Design 1's. ``worst`` =
   the largest ratio over every scenario (the criterion: a tuned controller must not trade
   one row for another); ``mean`` = the mean ratio (the tie-break). Candidates within
   :data:`WORST_TOLERANCE` of the lowest ``worst`` form the shortlist; the one with the
   lowest ``mean`` wins. Peaks are reported, not scored (see :func:`score`).

The result goes to ``configs/tuned/design1_<preset>.yaml`` (the gains, the command, seed, plant
count, scenarios, both scores and the best candidates), which the benchmark's
``design1_tuned`` controller reads (the file format, reading and writing: :mod:`pneumatic_env.controllers.tuned`,
whose names this module re-exports).
"""

from __future__ import annotations

import argparse
import itertools
import math
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from evaluation.benchmark.run import run_classical
from evaluation.benchmark.suite import noise_seeds, resolve_scenarios
from pneumatic_env.config import load_config, preset_path
from pneumatic_env.controllers.design1 import PAPER_K, Design1
from pneumatic_env.controllers.nominal import nominal_model
from pneumatic_env.controllers.tuned import (
    TUNED_DIR,
    TUNED_FORMAT,
    load_tuned,
    preset_fingerprint,
    tuned_design1,
    tuned_path,
    write_tuned,
)
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import prepare_output_file
from pneumatic_env.seeds import TUNE_SEED, seed_role

__all__ = ["TUNED_DIR", "WORST_TOLERANCE", "Candidate", "tuned_path", "load_tuned", "tuned_design1", "write_tuned",
           "STAGE1_K1", "STAGE1_K2", "STAGE1_KAPPA", "stage1_grid", "stage2_grid", "score", "select", "tune",
           "add_arguments", "main"]

#: Shortlist: candidates whose worst-row ratio is within this of the best one [-].
WORST_TOLERANCE = 0.02
_PAPER_KAPPA_REL = 0.5
#: Stage-1 grid: factors on the paper's K_1 and K_2 [-], and kappa_rel values [-].
STAGE1_K1 = (1.0, 2.0, 4.0, 8.0, 16.0)
STAGE1_K2 = (1.0, 2.0, 3.0)
STAGE1_KAPPA = (0.5, 1.5)


@dataclass(frozen=True)
class Candidate:
    """Design 1 gains: K_1 [1/s^2], K_2 [1/s], kappa_rel [-], h_min [N/(s m)]."""

    k1: float
    k2: float
    kappa_rel: float
    h_min: float = 1e3

    @property
    def name(self) -> str:
        """Short id, e.g. ``K711.2_149.8_k0.5``."""
        return f"K{self.k1:.1f}_{self.k2:.1f}_k{self.kappa_rel:g}"

    def gains(self) -> dict[str, Any]:
        """Design1 keyword arguments."""
        return {"K": (self.k1, self.k2), "kappa_rel": self.kappa_rel, "h_min": self.h_min}


def stage1_grid() -> list[Candidate]:
    """Stage 1: 5 x 3 x 2 candidates from the paper's gains up (module docstring)."""
    return [Candidate(PAPER_K[0] * a, PAPER_K[1] * b, k)
            for a, b, k in itertools.product(STAGE1_K1, STAGE1_K2, STAGE1_KAPPA)]


def stage2_grid(best: Candidate) -> list[Candidate]:
    """Stage 2 around ``best`` (its own point included): K_1 x {0.7, 1, 1.4} times
    K_2 x {0.8, 1, 1.25} at its kappa_rel, and kappa_rel x {0.5, 2} at its K (11 points).
    """
    out = [Candidate(best.k1 * a, best.k2 * b, best.kappa_rel, best.h_min)
           for a, b in itertools.product((0.7, 1.0, 1.4), (0.8, 1.0, 1.25))]
    out += [Candidate(best.k1, best.k2, best.kappa_rel * f, best.h_min) for f in (0.5, 2.0)]
    return out


def score(rms: np.ndarray, base_rms: np.ndarray) -> tuple[float, float]:
    """(worst, mean) of one candidate from its per-scenario mean rms [N] and Design 1's.

    worst = max over scenarios of rms / base_rms; mean = the mean of rms / base_rms.  Peaks
    are not scored: on most rows the peak of 20 001 noisy samples is mostly sensor noise
    (docs/benchmark.md, "Metrics"), so a higher gain raises some row's peak by a few percent
    and a peak criterion keeps the paper's gains whatever the rms gains (measured: the first
    wide_full search scored on peaks and rms kept the paper's gains).  Pure function.
    """
    r = np.asarray(rms, float) / np.asarray(base_rms, float)
    if r.ndim != 1 or r.size == 0 or np.shape(base_rms) != r.shape:
        raise ValueError("score: one mean rms per scenario for the candidate and for design1")
    if not np.all(np.isfinite(r)):
        return math.inf, math.inf
    return float(r.max()), float(r.mean())


def select(scores: Sequence[tuple[float, float]], tolerance: float = WORST_TOLERANCE) -> int:
    """Index of the winner: lowest mean among the candidates within ``tolerance`` of the best worst."""
    if not scores:
        raise ValueError("select: no candidates")
    best_worst = min(w for w, _ in scores)
    short = [i for i, (w, _) in enumerate(scores) if w <= best_worst + tolerance]
    return min(short, key=lambda i: (scores[i][1], scores[i][0], i))


# ---- the search ------------------------------------------------------------------------------
def _evaluate(cands: Sequence[Candidate], nominal: Any, scenarios: Sequence[Any], plants: Sequence[Any],
              seeds: Sequence[int], progress: bool, base: tuple[np.ndarray, np.ndarray] | None,
              adaptive: bool = False
              ) -> tuple[list[tuple[float, float]], tuple[np.ndarray, np.ndarray], np.ndarray]:
    ctrls: dict[str, Design1] = {}
    if base is None:
        ctrls["design1"] = nominal.design1()  # the reference is always the paper's Design 1
    for c in cands:
        ctrls[c.name] = nominal.design1(**c.gains(), adaptive=adaptive)
    res = run_classical(ctrls, scenarios, plants, seeds, progress=progress)
    rms = res.rms.mean(axis=2)  # [controller, scenario]
    peak = res.peak.mean(axis=2)
    off = 0
    if base is None:
        base = (rms[0], peak[0])
        off = 1
    out = [score(rms[off + i], base[0]) for i in range(len(cands))]
    return out, base, np.stack([rms[off:], peak[off:]], axis=-1)


def tune(preset: str, n_plants: int, seed: int, scenarios: str = "all", progress: bool = True,
         log: Any = print, adaptive: bool = False) -> dict[str, Any]:
    """Run the two-stage search (module docstring); return the file's content (not written).

    ``adaptive``: the candidates are ``Design1(adaptive=True)`` (the gains of
    ``design1_adaptive``); the score stays relative to the paper's Design 1.
    """
    path = preset_path(preset)
    cfg = load_config(path)
    nominal = nominal_model(path)
    scs = resolve_scenarios(scenarios)
    plants = draw_plants(cfg, n_plants, seed)
    seeds = noise_seeds(seed, n_plants)
    log(f"tune: preset {path.stem}, {n_plants} plant(s), seed {seed} ({seed_role(seed, n_plants)}), "
        f"{len(scs)} scenarios; nominal model {nominal.summary()}")
    t0 = time.time()
    c1 = stage1_grid()
    s1, base, raw1 = _evaluate(c1, nominal, scs, plants, seeds, progress, None, adaptive)
    w1 = select(s1)
    log(f"stage 1: {len(c1)} candidates, best {c1[w1].name}: worst {s1[w1][0]:.3f}, mean {s1[w1][1]:.3f} "
        f"({time.time() - t0:.0f} s)")
    c2 = [c for c in stage2_grid(c1[w1]) if c not in c1]
    s2, _, raw2 = _evaluate(c2, nominal, scs, plants, seeds, progress, base, adaptive)
    cands, scores = c1 + c2, s1 + s2
    raw = np.concatenate([raw1, raw2]) if len(c2) else raw1
    win = select(scores)
    best = cands[win]
    paper = next(i for i, c in enumerate(cands) if c == Candidate(PAPER_K[0], PAPER_K[1], _PAPER_KAPPA_REL))
    log(f"stage 2: {len(c2)} candidates, winner {best.name}: worst {scores[win][0]:.3f}, mean {scores[win][1]:.3f}"
        f" ({time.time() - t0:.0f} s)")
    order = sorted(range(len(cands)), key=lambda i: (scores[i][0] > min(w for w, _ in scores) + WORST_TOLERANCE,
                                                      scores[i][1]))
    return {
        "format": TUNED_FORMAT,
        "preset": path.stem,
        "preset_sha256": preset_fingerprint(path),
        "command": ["pneumatic-force", "tune", "--preset", str(preset), "--plants", str(n_plants), "--seed",
                    str(seed), "--scenarios", scenarios] + (["--adaptive"] if adaptive else []),
        "adaptive": bool(adaptive),
        "seed": seed, "n_plants": n_plants, "scenarios": scenarios, "n_scenarios": len(scs),
        "nominal": nominal.summary(),
        "procedure": "evaluation/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row "
                     f"criterion with tolerance {WORST_TOLERANCE}, mean rms ratio as tie-break",
        "gains": {"K": [round(best.k1, 4), round(best.k2, 4)], "kappa_rel": float(best.kappa_rel),
                  "h_min": float(best.h_min)},
        "score": {"worst_ratio": round(scores[win][0], 4), "mean_rms_ratio": round(scores[win][1], 4)},
        "paper_gains_score": {"worst_ratio": round(scores[paper][0], 4),
                              "mean_rms_ratio": round(scores[paper][1], 4)},
        "design1_mean_rms_N": round(float(np.mean(base[0])), 4),
        "candidates_evaluated": len(cands),
        "best_candidates": [{"name": cands[i].name, "worst_ratio": round(scores[i][0], 4),
                             "mean_rms_ratio": round(scores[i][1], 4)} for i in order[:8]],
        "winner_rows": {sc.id: {"rms_N": round(float(raw[win, j, 0]), 4), "peak_N": round(float(raw[win, j, 1]), 4),
                                "design1_rms_N": round(float(base[0][j]), 4),
                                "design1_peak_N": round(float(base[1][j]), 4)} for j, sc in enumerate(scs)},
        "wall_time_s": round(time.time() - t0, 1),
        "code_commit": _commit(),
    }


def _commit() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).resolve().parent, capture_output=True,
                              text=True, timeout=5, check=True).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


# ---- command line ----------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pneumatic-force tune``."""
    parser.add_argument("--preset", default="wide_full", help="preset name in configs/ or a YAML path")
    parser.add_argument("--plants", type=int, default=6,
                        help="plants drawn from the preset (default 6; a fixed rig's plants differ only in noise)")
    parser.add_argument("--seed", type=int, default=TUNE_SEED,
                        help=f"plant and noise seed (default {TUNE_SEED}, the tuning stream)")
    parser.add_argument("--scenarios", default="all", help="benchmark scenario groups or ids (default all)")
    parser.add_argument("--output", "-o", default=None,
                        help="output YAML (default: for a shipped preset configs/tuned/design1_<preset>.yaml, for "
                             "a preset file of yours <its folder>/tuned/design1_<stem>.yaml; design1_adaptive_... "
                             "with --adaptive)")
    parser.add_argument("--adaptive", action="store_true",
                        help="tune design1_adaptive (Design 1 with the online beta estimate) instead")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    """Validate, search, write the gains file, print the winner; 0 on success."""
    if isinstance(args.plants, bool) or args.plants < 1:
        raise ConfigError(f"--plants={args.plants}: must be an integer >= 1")
    if args.seed < 0:
        raise ConfigError(f"--seed={args.seed}: must be >= 0")
    resolve_scenarios(args.scenarios)
    preset_path(args.preset)
    adaptive = bool(getattr(args, "adaptive", False))
    out = Path(args.output) if args.output else tuned_path(args.preset, adaptive)
    if not args.output and out.parent != TUNED_DIR:
        out.parent.mkdir(parents=True, exist_ok=True)  # <your preset's folder>/tuned/, beside the preset
    prepare_output_file(out)  # a folder, a missing or read-only place: refused before the search
    data = tune(args.preset, args.plants, args.seed, args.scenarios, progress=not args.no_progress,
                log=lambda m: print(m, file=sys.stderr), adaptive=adaptive)
    write_tuned(data, out)
    print(yaml.safe_dump({k: data[k] for k in ("preset", "gains", "score", "paper_gains_score")}, sort_keys=False))
    print(f"Wrote {out}")
    return 0
