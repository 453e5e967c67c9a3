"""The training CLI's guarantees: the zero residual validated at step 0 (so the kept policy is
never worse than the base), the kept policy's score against the base printed, the rounding of
``total_timesteps`` to whole rollouts said, and the last validation run and stored once.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from agents.policy import load_policy
from agents.train import kept_line, load_train_config, rollout_steps, rounding_note, train

TINY = Path(__file__).resolve().parent.parent / "configs" / "train" / "tiny.yaml"


def _rows(run: Path) -> list[dict[str, str]]:
    with (run / "eval.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_step0_validates_the_zero_residual_and_the_last_validation_is_stored_once(tiny_training_run: Path) -> None:
    rows = _rows(tiny_training_run)
    assert float(rows[0]["zero_residual"]) == 1.0 and float(rows[0]["timesteps"]) == 0
    # the zero residual is the base: same rms and peak as the base on the same rows
    assert float(rows[0]["rms"]) == float(rows[0]["d1_rms"]) and float(rows[0]["peak"]) == float(rows[0]["d1_peak"])
    steps = [float(r["timesteps"]) for r in rows[1:]]
    assert steps == sorted(set(steps)), f"a validation stored twice: {steps}"
    summary = json.loads((tiny_training_run / "summary.json").read_text())
    assert summary["final_validation"]["timesteps"] == steps[-1] == summary["timesteps"]
    kept = summary["kept"]
    assert kept["rms"] <= float(rows[0]["d1_rms"])  # never worse than the base by the selection rule


def test_kept_policy_is_the_zero_residual_when_training_never_beats_the_base(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A model whose every exported policy pushes a constant residual (worse than the base)."""
    import agents.train as T

    real = T.export_sb3

    def biased(*args, **kwargs):
        pol = real(*args, **kwargs)
        w, b = pol.layers[-1]
        pol.layers[-1] = (w, b + 0.8)  # a constant 0.8 of the residual authority
        return pol

    monkeypatch.setattr(T, "export_sb3", biased)
    cfg = dataclasses.replace(load_train_config(TINY), total_timesteps=128)
    summary = train(cfg, tmp_path / "run", progress_bar=False, verbose=1)
    out = capsys.readouterr().out
    rows = _rows(tmp_path / "run")
    assert [(float(r["timesteps"]), float(r["zero_residual"])) for r in rows[:3]] == [(0, 1), (0, 0), (128, 0)]
    assert float(rows[1]["rms"]) > float(rows[0]["rms"])  # the biased policy is worse than the base
    best = load_policy(tmp_path / "run" / "best_policy")
    assert best.is_zero() and best.meta["validation"]["zero_residual"] is True
    assert np.all(best.predict(np.zeros((3, best.n_obs))) == 0.0)
    assert summary["kept"]["zero_residual"] is True
    assert "the zero residual, i.e. the base controller itself" in out


def test_rounding_to_whole_rollouts_is_said() -> None:
    cfg = load_train_config(TINY)  # PPO, 2 envs x 64 steps
    assert rollout_steps(cfg) == 128
    assert rounding_note(cfg, 256) == ""
    note = rounding_note(cfg, 200)
    assert "200" in note and "256" in note and "128" in note
    sac = dataclasses.replace(cfg, algo="sac", algo_kwargs={"train_freq": 4})
    assert rollout_steps(sac) == 8 and "16" in rounding_note(sac, 10)


def test_kept_line_names_the_score_against_the_base() -> None:
    kept = {"timesteps": 512, "rms": 2.0, "d1_rms": 2.5, "peak": 5.0, "d1_peak": 6.0, "worst_row": 0.9,
            "source": "model", "zero_residual": False}
    line = kept_line(kept, Path("r/best_policy"))
    assert "step 512" in line and "-20.0 %" in line and "2.500 N" in line
    assert "zero residual" in kept_line({**kept, "zero_residual": True, "rms": 2.5}, Path("x"))


def test_worst_row_selection_treats_scores_within_one_percent_as_ties(tmp_path: Path) -> None:
    """The base scores exactly 1; a policy 40 % lower in mean rms whose worst row is 0.003 % above
    the base's wins; a later evaluation 3 % worse on its worst row does not, however low its rms.
    """
    from agents.callbacks import ValidationCallback

    cb = ValidationCallback(1, [], [], [], 1.0, 0.0, {}, lambda m: None, tmp_path, selection="worst_row")

    def offer(score: float, rms: float) -> bool:
        won = cb._better(score, rms, True)
        if won:
            cb.best_score, cb.best_rms = score, rms
        return won

    assert offer(1.0, 12.2)            # the zero residual
    assert offer(1.00003, 7.0)         # the student: a tie on the score, much lower rms
    assert not offer(1.003, 7.01)      # a tie, higher rms
    assert not offer(1.03, 5.0)        # outside the tolerance
    assert offer(0.95, 7.5)            # a clearly better score wins whatever its rms
    assert not offer(1.0, 6.0)         # now 1.0 is outside 0.95 + 1 %
