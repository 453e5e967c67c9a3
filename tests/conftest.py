"""Shared test settings."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def tiny_training_run(tmp_path_factory: pytest.TempPathFactory):
    """One tiny training run (configs/train/tiny.yaml, 256 steps) shared by the test files; read-only."""
    from pathlib import Path

    from agents.train import load_train_config, train

    out = tmp_path_factory.mktemp("tiny_shared") / "run"
    train(load_train_config(Path(__file__).resolve().parent.parent / "configs" / "train" / "tiny.yaml"), out,
          progress_bar=False, verbose=0)
    return out
