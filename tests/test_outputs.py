"""``benchmark --out``: checked before any compute, never overwritten by surprise."""

from __future__ import annotations

from pathlib import Path

import pytest

from evaluation.benchmark import prepare
from pneumatic_env.cli import build_parser
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import LOCK_NAME, PREVIOUS


def _content(p: Path) -> list[str]:
    """The folder's entries without the output lock (a hidden file of the shared rule)."""
    return sorted(q.name for q in p.iterdir() if q.name not in (LOCK_NAME, PREVIOUS))


def _args(*argv: str):
    return build_parser().parse_args(["benchmark", "--no-progress", *argv])


def test_a_non_empty_output_folder_is_refused_before_any_compute(tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("do not lose me")
    with pytest.raises(ConfigError, match=r"--output .*not empty \(thesis.tex\).*--overwrite"):
        prepare(_args("--out", str(out)))
    assert (out / "thesis.tex").read_text() == "do not lose me" and len(list(out.iterdir())) == 1


def test_overwrite_replaces_only_the_benchmarks_files(tmp_path: Path) -> None:
    out = tmp_path / "res"
    (out / "figures").mkdir(parents=True)
    for name in ("results.json", "results.csv", "report.md", "figures/fig5_sine_90N_1Hz.png", "notes.txt",
                 "figures/my_photo.png"):
        (out / name).write_text("old")
    plan = prepare(_args("--out", str(out), "--overwrite"))
    assert plan.out == out and _content(out) == ["figures", "notes.txt"]
    assert _content(out / "figures") == ["my_photo.png"]  # a user's file inside figures/ stays


def test_an_unwritable_output_is_refused_before_any_compute(tmp_path: Path) -> None:
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ConfigError, match="not writable"):
        prepare(_args("--out", str(tmp_path / "a_file" / "res")))
    with pytest.raises(ConfigError, match="not a folder"):
        prepare(_args("--out", str(tmp_path / "a_file")))


def test_the_default_folder_moves_on_to_a_fresh_one(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out" / "benchmark").mkdir(parents=True)
    (tmp_path / "out" / "benchmark" / "results.json").write_text("{}")
    plan = prepare(_args())
    assert plan.out == Path("out/benchmark_2") and plan.out.is_dir()
    assert plan.command[plan.command.index("--output") + 1] == "out/benchmark_2"  # results.json names the real folder
