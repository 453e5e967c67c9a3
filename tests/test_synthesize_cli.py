"""Tests of ``pneumatic-force synthesize`` (baselines/synthesize_cli.py)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
from pathlib import Path
from typing import get_args

import numpy as np
import pytest

from baselines import lmi, synthesize_cli
from pneumatic_env import cli
from pneumatic_env.params import PlantParams

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``pneumatic-force <argv>`` run in-process."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


def poles_by_formula(k: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Roots of s^2 + b k_2 s + b k_1 (the characteristic polynomial of A - b B K)."""
    c, d = b * k[1], b * k[0]
    disc = np.sqrt((c * c / 4.0 - d).astype(complex))
    return np.concatenate([-c / 2.0 - disc, -c / 2.0 + disc])


def inside(poles: np.ndarray, lo: float, hi: float, zeta: float) -> bool:
    """All poles in the strip [lo, hi] and the sector of damping >= zeta (rad/s, -)."""
    re, im = poles.real, np.abs(poles.imag)
    tan = math.tan(math.acos(zeta))
    return bool(np.all((re >= lo) & (re <= hi) & (im <= tan * (-re) + 1e-9)))


@pytest.fixture(scope="module")
def default_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, str, Path]:
    """One run with the defaults (paper_rig, paper region, feasibility)."""
    out = tmp_path_factory.mktemp("synth") / "out"
    rc, stdout, _ = run_cli(["synthesize", "--out", str(out)])
    return rc, stdout, out


def test_objectives_match_lmi() -> None:
    """The parser's choices are exactly the objectives baselines.lmi accepts."""
    assert synthesize_cli.OBJECTIVES == get_args(lmi.Objective)


def test_default_run_prints_k_p_poles_and_writes_files(default_run: tuple) -> None:
    """Exit 0; K, P and the poles are printed; the PNGs and the JSON are written."""
    rc, stdout, out = default_run
    assert rc == 0
    for needle in ("K = [", "P (trace 1)", "poles at beta~_min", "poles at beta~_max",
                   "Paper K = [177.8, 74.9]", "Design 2 envelope"):
        assert needle in stdout, needle
    for name in ("dregion_design1.png", "dregion_design2.png"):
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, name
    report = json.loads((out / "synthesis.json").read_text())
    assert report["config"] == "paper_rig"
    assert report["objective"] == "feasibility"
    assert sorted(Path(f).name for f in report["figures"]) == ["dregion_design1.png",
                                                               "dregion_design2.png"]


def test_default_run_gain_is_d_stable_and_matches_print(default_run: tuple) -> None:
    """The printed K is D-stable over the beta~ range; the paper's K is not.

    The K in synthesis.json is the one printed, P is SPD with trace 1, and the closed-loop
    poles (by the quadratic formula) stay in the paper's D-region on a fine beta~ grid,
    while the paper's K leaves it at beta~_max (fast pole at about -139.4 rad/s).
    """
    _, stdout, out = default_run
    d1 = json.loads((out / "synthesis.json").read_text())["design1"]
    k = np.array(d1["synthesised"]["K"])
    m = re.search(r"K = \[([-\d.eE+]+), ([-\d.eE+]+)\]", stdout)
    assert m is not None
    np.testing.assert_allclose([float(m.group(1)), float(m.group(2))], k, rtol=1e-4)
    p = np.array(d1["synthesised"]["P"])
    assert np.trace(p) == pytest.approx(1.0) and np.all(np.linalg.eigvalsh(p) > 0)
    b = np.linspace(*lmi.BETA_TILDE_RANGE, 2001)
    assert inside(poles_by_formula(k, b), -120.0, -2.0, 0.7)
    paper = poles_by_formula(np.array([177.8, 74.9]), b)
    assert not inside(paper, -120.0, -2.0, 0.7)
    assert paper.real.min() == pytest.approx(-139.4, abs=0.1)
    assert "OUTSIDE" in stdout


def test_config_path_region_and_objective(tmp_path: Path) -> None:
    """A YAML path, the region and the objective options reach the synthesis.

    Another supply pressure changes the Design 2 envelope; the region and the objective are
    recorded in the JSON and the poles lie inside the requested region.
    """
    cfg = tmp_path / "low_supply.yaml"
    cfg.write_text("default:\n  plant: {supply_pressure: 500000.0}\n")
    out = tmp_path / "out"
    rc, stdout, _ = run_cli(["synthesize", "--config", str(cfg), "--out", str(out),
                             "--objective", "min_gain", "--lambda-min", "-200",
                             "--lambda-max", "-3", "--min-damping", "0.6"])
    assert rc == 0, stdout
    report = json.loads((out / "synthesis.json").read_text())
    assert report["objective"] == "min_gain"
    assert report["region"]["lambda_min"] == -200.0 and report["region"]["lambda_max"] == -3.0
    assert report["region"]["theta"] == pytest.approx(math.acos(0.6))
    k = np.array(report["design1"]["synthesised"]["K"])
    assert inside(poles_by_formula(k, np.linspace(*lmi.BETA_TILDE_RANGE, 2001)), -200.0, -3.0, 0.6)
    env_default = lmi.design2_envelope(PlantParams())
    h_max = report["design2"]["envelope"]["h_max"]
    assert h_max < 0.99 * env_default.h_max  # a lower supply fills slower


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        (["--config", "no_such_preset"], "no_such_preset"),
        (["--min-damping", "1.0"], "min-damping"),
        (["--min-damping", "0"], "min-damping"),
        (["--lambda-max", "1"], "lambda_max"),
        (["--lambda-min", "-1", "--lambda-max", "-2"], "lambda_min"),
        # strip ratio 2 < beta~_max / beta~_min = 17.7: no K fits
        (["--lambda-min", "-10", "--lambda-max", "-5"], "Design 1"),
    ],
)
def test_bad_input_exits_2_with_message(tmp_path: Path, extra: list[str], word: str) -> None:
    """Bad options give exit code 2 and a one-line error naming the problem, no traceback."""
    rc, _, stderr = run_cli(["synthesize", "--out", str(tmp_path / "o"), *extra])
    assert rc == 2
    assert stderr.startswith("pneumatic-force synthesize: error:")
    assert word in stderr


def test_out_is_a_file(tmp_path: Path) -> None:
    """--out pointing at an existing file is refused before any work."""
    f = tmp_path / "file.txt"
    f.write_text("x")
    rc, _, stderr = run_cli(["synthesize", "--out", str(f)])
    assert rc == 2 and "not a folder" in stderr


def test_unknown_objective_is_an_argparse_error() -> None:
    """Argparse refuses an objective outside the choices (exit status 2)."""
    with contextlib.redirect_stderr(io.StringIO()), pytest.raises(SystemExit) as exc:
        cli.main(["synthesize", "--objective", "fastest"])
    assert exc.value.code == 2


def test_build_region_defaults_to_paper() -> None:
    """No options: the paper's D-region (-120, -2 rad/s, theta = arccos 0.7)."""
    r = synthesize_cli.build_region(None, None, None)
    p = lmi.DRegion.paper()
    assert (r.lambda_min, r.lambda_max) == (p.lambda_min, p.lambda_max)
    assert r.theta == pytest.approx(p.theta)
