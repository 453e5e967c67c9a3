"""stable-baselines3 callbacks of the residual training.

:class:`ValidationCallback` is an ``EvalCallback`` for this problem: every ``every_steps``
environment steps it exports the current policy to the numpy format of
:mod:`agents.policy` (so what it measures is exactly what gets shipped), runs it on a fixed
validation set of (plant, reference, noise seed) rows at the 100 us resolution, and reports
the paper metrics, the mean peak and rms force errors [N], beside its base alone on the same
rows (the zero residual through the policy's own env: the base controller exactly as the policy
runs on it, its model following each draw where the preset says so).  It logs them (``eval/rms``, ``eval/peak``, ``eval/d1_rms``, ``eval/d1_peak``) to the
SB3 logger (TensorBoard, CSV), appends them to ``eval.csv`` and keeps the best policy so far
in ``best_policy/`` by one of two rules (``selection``):

* ``mean``: the lowest mean rms among the evaluations whose every reference keeps its mean
  peak at or below Design 1's (if none does yet, the lowest mean rms);
* ``worst_row``: the lowest *worst-row score*, the largest over the references of
  ``max(rms / rms_D1, peak / peak_D1, worst_peak / (1.1 worst_peak_D1))`` (means over the
  plants, worst = the worst plant): the benchmark verdict's per-row acceptance rules as one number,
  <= 1 when every row passes them; scores within :data:`WORST_ROW_TOLERANCE` (1 %) of the lowest
  seen are ties, won by the lower mean rms.  Logged as
  ``eval/worst_row``.

**Step 0: the zero residual.**  A new run first validates the *zero residual* (the policy
with its output layer zeroed, which is the base controller bit for bit) as a candidate of
its own, and, when the model's own step-0 policy is not zero (``train --init-from``, or
``policy.zero_init: false``), that policy too.  So ``best_policy/`` is never worse than the
base by the selection rule: if no later checkpoint beats it, ``best_policy/`` *is* the zero
residual (its ``validation.zero_residual`` is true) and :meth:`ValidationCallback.kept`
says so.  The columns ``d1_*`` are the base controller alone (``env.base`` with its gains).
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
from tqdm.auto import tqdm

from agents.evaluate import metrics_from_logs, policy_logs
from agents.policy import LoadedPolicy, save_policy
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference

__all__ = ["ValidationCallback", "EVAL_COLUMNS"]

#: worst-row scores this close to the best one seen are ties, decided by the mean rms (1 %: the
#: acceptance rules' tolerance on a row's rms against the policy's own base)
WORST_ROW_TOLERANCE = 0.01

EVAL_COLUMNS = ("timesteps", "wall_time_s", "rms", "peak", "d1_rms", "d1_peak", "rms_ratio", "peak_ok",
                "worst_row", "zero_residual")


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
        self.min_score = np.inf  # the lowest worst-row score seen (selection worst_row)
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
        self.best_row: dict[str, Any] | None = None  # the validation of best_policy/
        self.progress = False  # a progress bar for the validations outside the training loop (step 0, final)

    def _on_training_start(self) -> None:
        # after _init_callback (which SB3 runs in init_callback, before the logger is bound)
        if self.model.num_timesteps == 0 and self.best_row is None:
            self._validate_step0()

    def _init_callback(self) -> None:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        # the base's rows: the zero residual through the policy's own env, so exactly the base
        # as the policy runs on it (a preset whose model follows each draw included)
        self._zero = self.export(self.model).zeroed()
        m = self._metrics(self._zero, self.progress)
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
            self.min_score = self.best_score
            self.best_row = dict(val) if val else None

    def _validate_step0(self) -> None:
        """Validate the zero residual (the base) and, if it differs, the model's step-0 policy."""
        pol = self.export(self.model)
        self.evaluate(self._zero, source="zero residual (the base)", metrics=self._d1_rows)
        if not pol.is_zero():
            self.evaluate(pol, source="the initial policy", progress=self.progress)

    def _metrics(self, pol: Any, progress: bool) -> np.ndarray:
        """(rows, 2) (peak, rms) of ``pol``: one policy_logs call per reference group (a bar if asked)."""
        g = np.array(self.groups)
        out = np.zeros((len(self.plants), 2))
        with tqdm(total=len(self.plants), desc="validation: rollouts", unit="rollout", disable=not progress,
                  dynamic_ncols=True, leave=False) as bar:
            for label in dict.fromkeys(self.groups):
                idx = np.flatnonzero(g == label)
                logs = policy_logs(pol, [self.plants[i] for i in idx], [self.references[i] for i in idx],
                                   [self.seeds[i] for i in idx], self.duration)
                out[idx] = metrics_from_logs(logs, self.t_start)
                bar.update(len(idx))
        return out

    def final(self, progress: bool = False) -> dict[str, float]:
        """The validation of the model as it ends: the last one if it ran at this step, else a new
        one (with a progress bar if ``progress``), so the last validation is never run or stored twice.
        """
        if self.history and int(self.history[-1]["timesteps"]) == int(self.model.num_timesteps) \
                and self.history[-1].get("source") == "model":
            return self.history[-1]
        return self.evaluate(progress=progress)

    def kept(self) -> dict[str, Any] | None:
        """What ``best_policy/`` holds: its validation (``zero_residual`` true when it is the base)."""
        return self.best_row

    def _better(self, score: float, rms: float, ok: bool) -> bool:
        """True when an evaluation (worst-row ``score``, mean ``rms`` [N], peaks ``ok``) beats the kept one."""
        if self.selection == "worst_row":
            # scores within WORST_ROW_TOLERANCE of the best seen are ties, won by the lower mean rms:
            # the base (score exactly 1) must not beat a policy 40 % better on the mean for a
            # 0.003 % worse peak on one row
            self.min_score = min(self.min_score, score)
            cut = self.min_score + WORST_ROW_TOLERANCE
            return score <= cut and (self.best_score > cut or rms < self.best_rms)
        return (ok and (not self.best_ok or rms < self.best_rms)) or \
            (not ok and not self.best_ok and rms < self.best_rms)

    def evaluate(self, policy: LoadedPolicy | None = None, source: str = "model",
                 progress: bool = False, metrics: np.ndarray | None = None) -> dict[str, Any]:
        """Run the validation now on the model (or on ``policy``); return and log the metrics.

        ``source``: what is validated (``"model"``, or the step-0 candidates' names); a
        ``policy`` other than the model's is a candidate for ``best_policy/`` as any other.
        ``metrics``: its (rows, 2) figures when already computed.
        """
        pol = self.export(self.model) if policy is None else policy
        m = self._metrics(pol, progress) if metrics is None else metrics
        assert self.d1 is not None
        row: dict[str, Any] = {"timesteps": float(self.num_timesteps if policy is None else self.model.num_timesteps),
                               "wall_time_s": time.time() - self._t0,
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
        row["zero_residual"] = float(pol.is_zero())
        self.history.append(row)
        for k in ("rms", "peak", "d1_rms", "d1_peak", "rms_ratio", "peak_ok", "worst_row"):
            self.logger.record(f"eval/{k}", row[k])
        with (self.out_dir / "eval.csv").open("a", newline="") as f:
            csv.writer(f).writerow([row[c] for c in EVAL_COLUMNS])
        row["source"] = source  # in the history and summary only: eval.csv stays numeric
        refs_path = self.out_dir / "eval_refs.csv"
        new = not refs_path.exists()
        with refs_path.open("a", newline="") as f:
            w = csv.writer(f)
            if new:
                w.writerow(("timesteps", "reference", "peak", "d1_peak", "rms", "d1_rms"))
            for label, pk, d1pk, rms, d1rms in per_ref:
                w.writerow((int(row["timesteps"]), label, pk, d1pk, rms, d1rms))
        better = self._better(row["worst_row"], row["rms"], ok)
        if better:
            self.best_rms, self.best_ok, self.best_score = row["rms"], ok, row["worst_row"]
            pol.meta["validation"] = {"timesteps": int(row["timesteps"]), "rms": row["rms"], "peak": row["peak"],
                                      "d1_rms": row["d1_rms"], "d1_peak": row["d1_peak"], "peak_ok": ok,
                                      "worst_row": row["worst_row"], "worst_reference": worst_label,
                                      "selection": self.selection,
                                      "per_reference": [dict(zip(("reference", "peak", "d1_peak", "rms", "d1_rms"), r,
                                                                 strict=True)) for r in per_ref],
                                      "source": source, "zero_residual": pol.is_zero()}
            save_policy(pol, self.out_dir / "best_policy")
            self.best_row = dict(pol.meta["validation"])
        if self.verbose:
            what = "" if source == "model" else f" ({source})"
            print(f"[validation] {int(row['timesteps'])} steps{what}: rms {row['rms']:.3f} N (base {row['d1_rms']:.3f}), "
                  f"peak {row['peak']:.2f} N (base {row['d1_peak']:.2f}), worst-row score "
                  f"{row['worst_row']:.3f} ({worst_label})", flush=True)
        return row

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.every_steps
            self.evaluate()
        return True
