"""stable-baselines3 callbacks of the residual training.

:class:`ValidationCallback` is an ``EvalCallback`` for this problem: every ``every_steps``
environment steps it exports the current policy to the numpy format of
:mod:`agents.policy` (so what it measures is exactly what gets shipped), runs it on a fixed
validation set of (plant, reference, noise seed) rows at the 100 us resolution, and reports
the paper metrics, the mean peak and rms force errors [N], beside Design 1 alone on the same
rows.  It logs them (``eval/rms``, ``eval/peak``, ``eval/d1_rms``, ``eval/d1_peak``) to the
SB3 logger (TensorBoard, CSV), appends them to ``eval.csv`` and keeps the best policy so far
in ``best_policy/`` by one of two rules (``selection``):

* ``mean``: the lowest mean rms among the evaluations whose every reference keeps its mean
  peak at or below Design 1's (if none does yet, the lowest mean rms);
* ``worst_row``: the lowest *worst-row score*, the largest over the references of
  ``max(rms / rms_D1, peak / peak_D1, worst_peak / (1.1 worst_peak_D1))`` (means over the
  plants, worst = the worst plant): the benchmark verdict's per-row acceptance rules as one number,
  <= 1 when every row passes them; ties (within 1e-9) go to the lower mean rms.  Logged as
  ``eval/worst_row``.
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents.evaluate import design1_logs, metrics_from_logs, policy_logs
from agents.policy import save_policy
from pneumatic_env.env import make_config
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference

__all__ = ["ValidationCallback", "EVAL_COLUMNS"]

EVAL_COLUMNS = ("timesteps", "wall_time_s", "rms", "peak", "d1_rms", "d1_peak", "rms_ratio", "peak_ok",
                "worst_row")


class ValidationCallback(BaseCallback):
    """Validation on fixed plants with the paper metrics (see the module docstring).

    ``plants``, ``references``, ``seeds``: the rows (one list entry per row); ``duration``
    [s] and ``t_start`` [s]: the run and the metric window; ``env_kwargs``: the residual
    env of the policy; ``export``: ``model -> LoadedPolicy`` (binds the VecNormalize
    statistics); ``out_dir``: where ``eval.csv`` and ``best_policy/`` go; ``groups``: a
    label per row (its reference), for the per-reference rules (default: one group);
    ``selection``: ``"mean"`` or ``"worst_row"`` (module docstring).
    """

    def __init__(self, every_steps: int, plants: Sequence[PlantParams], references: Sequence[Reference],
                 seeds: Sequence[int], duration: float, t_start: float, env_kwargs: Mapping[str, Any],
                 export: Callable[[Any], Any], out_dir: str | Path, verbose: int = 0,
                 groups: Sequence[str] | None = None, selection: str = "mean") -> None:
        super().__init__(verbose)
        if selection not in ("mean", "worst_row"):
            raise ValueError(f"selection={selection!r}: must be 'mean' or 'worst_row'")
        self.selection = selection
        self.best_score = np.inf
        self.groups = list(groups) if groups is not None else ["all"] * len(plants)
        self.best_ok = False
        self._d1_rows: np.ndarray | None = None
        self.every_steps = int(every_steps)
        self.plants, self.references, self.seeds = list(plants), list(references), list(seeds)
        self.duration, self.t_start = float(duration), float(t_start)
        self.env_kwargs = dict(env_kwargs)
        self.export = export
        self.out_dir = Path(out_dir)
        self.best_rms = np.inf
        self._next = 0
        self._t0 = time.time()
        self.d1: tuple[float, float] | None = None
        self.history: list[dict[str, float]] = []

    def _init_callback(self) -> None:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        cfg = make_config(self.env_kwargs["config"])
        m = metrics_from_logs(design1_logs(self.plants, self.references, self.seeds, self.duration,
                                           self.env_kwargs.get("base", "design1"), cfg.plant), self.t_start)
        self.d1 = (float(m[:, 0].mean()), float(m[:, 1].mean()))
        self._d1_rows = m
        # the model's count (the callback's own is only set at the first step): right on resume
        self._next = (self.model.num_timesteps // self.every_steps + 1) * self.every_steps
        path = self.out_dir / "eval.csv"
        if not path.exists():
            with path.open("w", newline="") as f:
                csv.writer(f).writerow(EVAL_COLUMNS)
        best = self.out_dir / "best_policy" / "policy.json"
        if best.exists():  # resumed run: keep the best so far

            val = json.loads(best.read_text()).get("validation", {})
            self.best_rms = float(val.get("rms", np.inf))
            self.best_ok = bool(val.get("peak_ok", False))
            self.best_score = float(val.get("worst_row", np.inf))

    def evaluate(self) -> dict[str, float]:
        """Run the validation now; return and log the metrics.

        At a step already validated (the last periodic validation falls on the run's last
        step, which the final validation then asks for again) the row of that validation is
        returned: computed, printed and stored once.
        """
        if self.history and self.history[-1]["timesteps"] == float(self.num_timesteps):
            return self.history[-1]
        pol = self.export(self.model)
        m = metrics_from_logs(policy_logs(pol, self.plants, self.references, self.seeds, self.duration),
                              self.t_start)
        assert self.d1 is not None
        row = {"timesteps": float(self.num_timesteps), "wall_time_s": time.time() - self._t0,
               "rms": float(m[:, 1].mean()), "peak": float(m[:, 0].mean()),
               "d1_rms": self.d1[1], "d1_peak": self.d1[0]}
        row["rms_ratio"] = row["rms"] / row["d1_rms"]
        assert self._d1_rows is not None
        per_ref = []
        g = np.array(self.groups)
        scores = []
        for label in dict.fromkeys(self.groups):
            sel = g == label
            d1 = self._d1_rows[sel]
            per_ref.append((label, float(m[sel, 0].mean()), float(d1[:, 0].mean()),
                            float(m[sel, 1].mean()), float(d1[:, 1].mean())))
            scores.append(max(m[sel, 1].mean() / d1[:, 1].mean(), m[sel, 0].mean() / d1[:, 0].mean(),
                              m[sel, 0].max() / (1.1 * d1[:, 0].max())))
        ok = all(pk <= d1pk for _, pk, d1pk, _, _ in per_ref)
        row["peak_ok"] = float(ok)
        row["worst_row"] = float(max(scores))
        worst_label = list(dict.fromkeys(self.groups))[int(np.argmax(scores))]
        self.history.append(row)
        for k in ("rms", "peak", "d1_rms", "d1_peak", "rms_ratio", "peak_ok", "worst_row"):
            self.logger.record(f"eval/{k}", row[k])
        with (self.out_dir / "eval.csv").open("a", newline="") as f:
            csv.writer(f).writerow([row[c] for c in EVAL_COLUMNS])
        refs_path = self.out_dir / "eval_refs.csv"
        new = not refs_path.exists()
        with refs_path.open("a", newline="") as f:
            w = csv.writer(f)
            if new:
                w.writerow(("timesteps", "reference", "peak", "d1_peak", "rms", "d1_rms"))
            for label, pk, d1pk, rms, d1rms in per_ref:
                w.writerow((int(self.num_timesteps), label, pk, d1pk, rms, d1rms))
        if self.selection == "worst_row":
            sc = row["worst_row"]
            better = sc < self.best_score - 1e-9 or (abs(sc - self.best_score) <= 1e-9 and row["rms"] < self.best_rms)
        else:
            better = (ok and (not self.best_ok or row["rms"] < self.best_rms)) or \
                     (not ok and not self.best_ok and row["rms"] < self.best_rms)
        if better:
            self.best_rms, self.best_ok, self.best_score = row["rms"], ok, row["worst_row"]
            pol.meta["validation"] = {"timesteps": int(self.num_timesteps), "rms": row["rms"], "peak": row["peak"],
                                      "d1_rms": row["d1_rms"], "d1_peak": row["d1_peak"], "peak_ok": ok,
                                      "worst_row": row["worst_row"], "worst_reference": worst_label,
                                      "selection": self.selection,
                                      "per_reference": [dict(zip(("reference", "peak", "d1_peak", "rms", "d1_rms"), r,
                                                                 strict=True)) for r in per_ref]}
            save_policy(pol, self.out_dir / "best_policy")
        if self.verbose:
            print(f"[validation] {self.num_timesteps} steps: rms {row['rms']:.3f} N (Design 1 {row['d1_rms']:.3f}), "
                  f"peak {row['peak']:.2f} N (Design 1 {row['d1_peak']:.2f}), worst-row score "
                  f"{row['worst_row']:.3f} ({worst_label})", flush=True)
        return row

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.every_steps
            self.evaluate()
        return True
