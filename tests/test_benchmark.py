"""Tests of the paper benchmark (evaluation/benchmark/, ``pneumatic-force benchmark``).

Runs are short (0.3 s, window from 0.1 s) so the whole file stays fast; the full-length
default run is timed by scripts/bench_paper_suite.py.
"""

from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from evaluation import benchmark as B
from evaluation.benchmark import pipeline as BP
from pneumatic_env import cli
from pneumatic_env.config import load_config
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError, PolicyLoadError
from pneumatic_env.rollout import force_metrics, simulate

SHORT = ["--duration", "0.3", "--window-start", "0.1", "--no-progress"]

# The paper's Tables 3 and 4, typed again column by column from the paper's text
# (seed/force-control-paper.md), independently of evaluation.benchmark.
T3_AMPS = [75, 80, 85, 90, 95, 100]
T3_D1_PEAK = [9.04, 10.74, 9.63, 10.35, 9.53, 9.91]
T3_D2_PEAK = [22.28, 22.77, 23.26, 23.85, 26.11, 26.71]
T3_D1_RMS = [4.21, 5.25, 3.94, 4.21, 3.82, 3.93]
T3_D2_RMS = [16.83, 17.24, 17.66, 18.25, 19.15, 20.29]
T4_FREQS = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
T4_D1_PEAK = [9.54, 10.35, 9.35, 9.74, 10.42, 10.50]
T4_D2_PEAK = [19.70, 23.85, 28.50, 32.99, 37.63, 42.47]
T4_D1_RMS = [4.33, 4.21, 3.46, 3.35, 4.23, 4.84]
T4_D2_RMS = [14.50, 18.25, 20.23, 23.07, 25.32, 28.30]


# A small randomized preset (configs/ belongs to the calibration; this one is the tests' own).
RANDOM_PRESET = """\
default:
  plant: {}
  randomize:
    beta: [0.5, 0.9]
    mass: [0.3, 1.0]
    static_friction: [45.0, 75.0]
    dead_volume_left: [1.0e-5, 3.0e-5]
    pressure_noise: [500.0, 2000.0]
  reference: {kinds: [sine]}
"""


@pytest.fixture
def random_preset(tmp_path: Path) -> str:
    """Write a YAML preset with a randomize block into tmp_path; return its path."""
    path = tmp_path / "randomized.yaml"
    path.write_text(RANDOM_PRESET)
    return str(path)


def _run(tmp_path: Path, *extra: str, name: str = "out", short: tuple[str, ...] | list[str] = tuple(SHORT)) -> dict:
    """``pneumatic-force benchmark`` into ``tmp_path / name`` with the ``short`` settings; its results.json."""
    out = tmp_path / name
    assert cli.main(["benchmark", "--out", str(out), *short, *extra]) == 0
    return json.loads((out / "results.json").read_text())


def _row(res: dict, scenario: str, controller: str) -> dict:
    (row,) = [r for r in res["rows"] if r["scenario"] == scenario and r["controller"] == controller]
    return row


# ---- the paper's numbers -----------------------------------------------------------------
def test_paper_tables_are_the_papers() -> None:
    """PAPER_TABLE3/4 equal the independently typed copy of the paper's tables."""
    assert sorted(B.PAPER_TABLE3) == T3_AMPS
    assert sorted(B.PAPER_TABLE4) == T4_FREQS
    for i, a in enumerate(T3_AMPS):
        r = B.PAPER_TABLE3[a]
        assert (r.design1_peak, r.design2_peak, r.design1_rms, r.design2_rms) == (
            T3_D1_PEAK[i], T3_D2_PEAK[i], T3_D1_RMS[i], T3_D2_RMS[i])
    for i, f in enumerate(T4_FREQS):
        r = B.PAPER_TABLE4[f]
        assert (r.design1_peak, r.design2_peak, r.design1_rms, r.design2_rms) == (
            T4_D1_PEAK[i], T4_D2_PEAK[i], T4_D1_RMS[i], T4_D2_RMS[i])
    # spot checks, in the paper's words
    assert B.PAPER_TABLE3[80.0].design1_rms == 5.25
    assert B.PAPER_TABLE4[3.0].design2_peak == 42.47
    # the 90 N 1 Hz experiment is the same row in both tables
    assert B.PAPER_TABLE3[90.0] == B.PAPER_TABLE4[1.0]


def test_suite_covers_the_paper() -> None:
    """The suite holds every Table 3/4 sine once and the four figure references."""
    sines = [s for s in B.SCENARIOS if s.kind == "sine"]
    assert sorted(s.amplitude for s in sines if "3" in s.tables) == T3_AMPS
    assert all(s.frequency == 1.0 for s in sines if "3" in s.tables)
    assert sorted(s.frequency for s in sines if "4" in s.tables) == T4_FREQS
    assert all(s.amplitude == 90.0 for s in sines if "4" in s.tables)
    assert len({s.id for s in B.SCENARIOS}) == len(B.SCENARIOS) == 13
    figs = B.paper_figures()
    assert (figs["5"].kind, figs["5"].amplitude, figs["5"].frequency) == ("sine", 75.0, 1.0)
    assert (figs["6"].kind, figs["6"].amplitude, figs["6"].frequency) == ("sine", 90.0, 0.5)
    assert figs["7"].kind == "triangle" and figs["8"].kind == "tooth"


def test_printed_and_written_tables_carry_the_papers_numbers(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Rows and the printed tables put the paper's own figures beside each simulated row."""
    res = _run(tmp_path, "--scenarios", "table3,table4", "--no-figures")
    text = capsys.readouterr().out
    t3, t4 = text.split("Table 4")[0], text.split("Table 4")[1]
    for i, a in enumerate(T3_AMPS):
        row1, row2 = _row(res, f"sine_{a}N_1Hz", "design1"), _row(res, f"sine_{a}N_1Hz", "design2")
        assert (row1["paper_peak"], row1["paper_rms"]) == (T3_D1_PEAK[i], T3_D1_RMS[i])
        assert (row2["paper_peak"], row2["paper_rms"]) == (T3_D2_PEAK[i], T3_D2_RMS[i])
        (line,) = [ln for ln in t3.splitlines() if ln.strip().startswith(f"{a} N")]
        nums = [float(x) for x in re.findall(r"\d+\.\d\d", line)]
        # columns: peak design1, paper, peak design2, paper, rms design1, paper, rms design2, paper
        assert nums[1::2] == [T3_D1_PEAK[i], T3_D2_PEAK[i], T3_D1_RMS[i], T3_D2_RMS[i]]
        assert nums[0] == pytest.approx(row1["peak_mean"], abs=0.006)
    for i, f in enumerate(T4_FREQS):
        sid = f"sine_90N_{f:g}Hz"
        assert _row(res, sid, "design2")["paper_peak"] == T4_D2_PEAK[i]
        assert _row(res, sid, "design1")["paper_rms"] == T4_D1_RMS[i]
        (line,) = [ln for ln in t4.splitlines() if ln.strip().startswith(f"{f:g} Hz")]
        nums = [float(x) for x in re.findall(r"\d+\.\d\d", line)]
        assert nums[1::2] == [T4_D1_PEAK[i], T4_D2_PEAK[i], T4_D1_RMS[i], T4_D2_RMS[i]]
    # the 90 N 1 Hz scenario is simulated once and appears in both tables
    assert len([r for r in res["rows"] if r["scenario"] == "sine_90N_1Hz"]) == 2


# ---- results.json schema and the other outputs -------------------------------------------
def test_results_schema_and_outputs(tmp_path: Path) -> None:
    """results.json follows the documented schema; csv, report and figures are consistent."""
    res = _run(tmp_path, "--scenarios", "sine_75N_1Hz,tooth_90N_1Hz,sine_90N_3Hz", "--plants", "2")
    out = tmp_path / "out"
    B.check_results_schema(res)
    # the documented keys, checked here independently of check_results_schema
    for key in ("rows", "config", "seed", "versions", "n_plants", "window_s", "controllers", "plants"):
        assert key in res
    assert res["seed"] == 0 and res["n_plants"] == 2 and res["window_s"] == [0.1, 0.3]
    assert set(res["config"]) >= {"plant", "randomize", "reference"}
    assert res["versions"]["numpy"] == np.__version__
    assert len(res["rows"]) == 3 * 2
    for r in res["rows"]:
        for k in ("peak_mean", "peak_std", "peak_worst", "rms_mean", "rms_std", "rms_worst"):
            assert isinstance(r[k], float) and math.isfinite(r[k]) and r[k] >= 0
        assert r["peak_mean"] <= r["peak_worst"] and r["rms_mean"] <= r["rms_worst"] + 1e-12
        assert r["rms_mean"] <= r["peak_mean"]
        assert r["peak_worst"] == max(r["per_plant"]["peak"])
        assert r["scenario"] in {"sine_75N_1Hz", "tooth_90N_1Hz", "sine_90N_3Hz"}
        assert r["controller"] in {"design1", "design2"}
        if r["scenario"] == "tooth_90N_1Hz":
            assert r["paper_peak"] is None and r["paper_rms"] is None
        else:
            assert isinstance(r["paper_peak"], float) and isinstance(r["paper_rms"], float)
    with (out / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(res["rows"])
    assert float(rows[0]["peak_mean"]) == pytest.approx(res["rows"][0]["peak_mean"], rel=1e-12)
    report = (out / "report.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert set(links) == set(res["figures"])
    assert {"figures/fig5_sine_75N_1Hz.png", "figures/fig8_tooth_90N_1Hz.png",
            "figures/fig9_error_summary.png", "figures/tables_3_4.png"} <= set(links)
    for f in links:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Calibration verdicts" in report and "Table 3" in report


def test_schema_checker_refuses_broken_results(tmp_path: Path) -> None:
    """check_results_schema rejects missing keys, wrong versions, negative errors, no rows."""
    res = _run(tmp_path, "--scenarios", "sine_75N_1Hz", "--no-figures")
    B.check_results_schema(res)
    for mutate in (lambda d: d["rows"][0].pop("peak_mean"), lambda d: d.update(schema_version=99),
                   lambda d: d.pop("config"), lambda d: d["rows"][0].update(rms_worst=-1.0),
                   lambda d: d.update(rows=[])):
        bad = json.loads(json.dumps(res))
        mutate(bad)
        with pytest.raises(ValueError, match="schema"):
            B.check_results_schema(bad)


def test_read_results_loads_a_run_and_names_what_is_wrong(tmp_path: Path) -> None:
    """read_results gives back what the run wrote; a broken file is a ConfigError naming it."""
    res = _run(tmp_path, "--scenarios", "sine_75N_1Hz", "--no-figures")
    assert B.read_results(tmp_path / "out") == res == B.read_results(tmp_path / "out" / "results.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match="bad.json: not valid JSON"):
        B.read_results(bad)
    bad.write_text(json.dumps({**res, "rows": []}))
    with pytest.raises(ConfigError, match="results.rows: empty"):
        B.read_results(bad)
    with pytest.raises(ConfigError, match="cannot be read"):
        B.read_results(tmp_path / "missing.json")


def test_the_paper_suite_is_defined_once() -> None:
    """agents.evaluate tabulates the benchmark's own paper scenarios, in the paper's rows."""
    from evaluation.scenarios import PAPER_SCENARIOS, PAPER_SUITE

    assert [ref for _, _, ref in PAPER_SUITE] == [s.reference() for s in B.SCENARIOS]
    assert list(B.SCENARIOS) == list(PAPER_SCENARIOS)
    t3 = [(r.amplitude, r.frequency) for t, _, r in PAPER_SUITE if t == "Table 3"]
    t4 = [(r.amplitude, r.frequency) for t, _, r in PAPER_SUITE if t == "Table 4"]
    assert t3 == [(float(a), 1.0) for a in T3_AMPS]
    assert t4 == [(90.0, f) for f in T4_FREQS if f != 1.0]  # 90 N 1 Hz is Table 3's row
    assert [(t, lab) for t, lab, _ in PAPER_SUITE[-2:]] == [("Fig. 7", "triangle 90 N 1 Hz"),
                                                             ("Fig. 8", "tooth 90 N 1 Hz")]


# ---- determinism, plants and noise -------------------------------------------------------
def test_same_seed_same_numbers(tmp_path: Path, random_preset: str) -> None:
    """The same seed gives identical rows; another seed gives other numbers."""
    args = ("--preset", random_preset, "--plants", "3", "--scenarios", "sine_90N_2Hz,triangle_90N_1Hz", "--no-figures")
    a = _run(tmp_path, *args, "--seed", "7", name="a")
    b = _run(tmp_path, *args, "--seed", "7", name="b")
    c = _run(tmp_path, *args, "--seed", "8", name="c")
    assert a["rows"] == b["rows"] and a["plants"] == b["plants"]
    assert a["rows"] != c["rows"]
    # the preset randomizes: the three plants differ, and so do their noise seeds
    assert len({json.dumps(p["randomized"], sort_keys=True) for p in a["plants"]}) == 3
    assert len({p["noise_seed"] for p in a["plants"]}) == 3


def test_plant_draws_and_noise_seeds(random_preset: str) -> None:
    """Plant draws and noise seeds are prefix-stable in N and distinct."""
    rig = load_config("paper_rig")
    assert all(p == rig.plant for p in draw_plants(rig, 3, 0))
    wide = load_config(random_preset)
    five = draw_plants(wide, 5, 11)
    assert draw_plants(wide, 3, 11) == five[:3]  # the first draws do not depend on N
    assert B.noise_seeds(11, 3) == B.noise_seeds(11, 5)[:3]
    assert B.noise_seeds(5, 3) == [5, 6, 7]  # plant 0 of seed S is simulate(..., seed=S)
    assert len(set(B.noise_seeds(0, 50))) == 50


def test_lean_rollouts_match_simulate(random_preset: str) -> None:
    """Chunked, statistics-on-the-fly rows equal pneumatic_env.rollout.simulate + force_metrics."""
    wide = load_config(random_preset)
    plants = draw_plants(wide, 2, 3)
    seeds = B.noise_seeds(3, 2)
    scen = B.resolve_scenarios("sine_90N_2Hz,tooth_90N_1Hz")
    ctrls = {"design1": Design1(nominal=wide.plant), "design2": Design2(nominal=wide.plant)}
    dur, t0 = 0.25, 0.05  # 3 chunks, the last one partial
    res = B.run_classical(ctrls, scen, plants, seeds, dur, t0, trace_scenarios=["tooth_90N_1Hz"])
    for ci, c in enumerate(ctrls.values()):
        for si, s in enumerate(scen):
            for pi, (pl, sd) in enumerate(zip(plants, seeds, strict=True)):
                run = simulate(pl, s.reference(), c, dur, sd)
                peak, rms = force_metrics(run.log, t0)
                assert res.peak[ci, si, pi] == pytest.approx(peak, rel=1e-12)
                assert res.rms[ci, si, pi] == pytest.approx(rms, rel=1e-12)
                if pi == 0 and s.id == "tooth_90N_1Hz":
                    np.testing.assert_array_equal(res.traces[(s.id, list(ctrls)[ci])], run.log)


# ---- the sanity row ----------------------------------------------------------------------
def test_a_controller_that_does_nothing_has_a_large_error(tmp_path: Path) -> None:
    """The sanity row (valve centred) has an error of the size of the reference."""
    res = _run(tmp_path, "--controllers", "none,design1", "--scenarios", "sine_90N_1Hz", "--no-figures",
               "--duration", "1.0", "--window-start", "0.5")
    none, d1 = _row(res, "sine_90N_1Hz", "none"), _row(res, "sine_90N_1Hz", "design1")
    # valve centred: F stays near 0 N, so the error is the reference itself (90 N peak, 63.6 N rms)
    assert none["peak_mean"] > 0.9 * 90.0
    assert none["rms_mean"] > 0.6 * 90.0
    assert none["peak_mean"] > 5 * d1["peak_mean"] and none["rms_mean"] > 5 * d1["rms_mean"]
    assert none["paper_peak"] is None


# ---- calibration verdicts ----------------------------------------------------------------
def _paper_rows(scale: dict[tuple[str, str], float] | None = None) -> list[dict]:
    rows = []
    for s in B.SCENARIOS:
        pr = s.paper()
        if pr is None:
            continue
        for c in ("design1", "design2"):
            pk, rm = pr.get(c)
            k = (scale or {}).get((s.id, c), 1.0)
            rows.append({"scenario": s.id, "controller": c, "tables": list(s.tables),
                         "amplitude_N": s.amplitude, "frequency_Hz": s.frequency,
                         "peak_mean": pk * k, "rms_mean": rm * k, "paper_peak": pk, "paper_rms": rm})
    return rows


def test_calibration_checks_pass_on_the_papers_own_numbers() -> None:
    """Every check passes when the simulated numbers are the paper's own."""
    checks = B.calibration_checks(_paper_rows())
    assert len(checks) == 11 * 2 * 2 + 4
    assert all(c.passed for c in checks), [c for c in checks if not c.passed]


def test_calibration_checks_fail_where_they_should() -> None:
    """Band and trend checks fail exactly where the numbers leave the bands."""
    def failed(rows: list[dict]) -> set[str]:
        return {c.name for c in B.calibration_checks(rows) if c.passed is False}

    assert failed(_paper_rows({("sine_80N_1Hz", "design2"): 1.36})) == {
        "design2 peak sine_80N_1Hz within +-35% of the paper", "design2 rms sine_80N_1Hz within +-35% of the paper"}
    assert failed(_paper_rows({("sine_80N_1Hz", "design2"): 0.64})) != set()
    assert failed(_paper_rows({("sine_80N_1Hz", "design2"): 1.34})) == set()
    assert failed(_paper_rows({("sine_90N_2Hz", "design1"): 2.01})) == {
        "design1 peak sine_90N_2Hz within a factor 2 of the paper", "design1 rms sine_90N_2Hz within a factor 2 of the paper",
        "design1 peak roughly flat over frequency (Table 4)", "design1 rms roughly flat over frequency (Table 4)"}
    assert failed(_paper_rows({("sine_90N_2Hz", "design1"): 0.49})) >= {
        "design1 peak sine_90N_2Hz within a factor 2 of the paper"}
    # Design 2 flat over frequency: the band checks hold at 0.5 and 3 Hz but the trend fails
    flat = {(f"sine_90N_{f:g}Hz", "design2"): 23.85 / B.PAPER_TABLE4[f].design2_peak for f in T4_FREQS}
    assert {"design2 peak degrades as the frequency rises (Table 4)"} <= failed(_paper_rows(flat))
    # missing rows: not evaluated, not passed
    only3 = [r for r in _paper_rows() if "4" not in r["tables"] or "3" in r["tables"]]
    trend = [c for c in B.calibration_checks(only3) if "Table 4" in c.name]
    assert trend and all(c.passed is None for c in trend)


# ---- bad arguments: refused with a clear error before any work ---------------------------
@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make any simulation work fail the test."""
    def boom(*a: object, **k: object) -> None:
        raise AssertionError("simulation work started before the arguments were checked")

    for name in ("run_classical", "run_policy", "draw_plants"):
        monkeypatch.setattr(BP, name, boom)


def _garbage(tmp_path: Path) -> str:
    p = tmp_path / "garbage.zip"
    p.write_bytes(b"\x00\x01 not a policy \xff" * 10)
    return str(p)


@pytest.mark.parametrize(("argv", "needle"), [
    (["--scenarios", "sine_91N_1Hz"], "unknown scenario 'sine_91N_1Hz'"),
    (["--scenarios", "table5"], "unknown scenario 'table5'"),
    (["--controllers", "design3"], "unknown controller 'design3'"),
    (["--controllers", "policy"], "--policy PATH"),
    (["--policy", "{tmp}/no_such_policy"], "no_such_policy"),
    (["--policy", "{garbage}"], "garbage.zip"),
    (["--plants", "0"], "--plants=0"),
    (["--seed", "-1"], "--seed=-1"),
    (["--duration", "0.3", "--window-start", "0.3"], "--window-start"),
    (["--duration", "0.30005"], "multiples of the control period"),
    (["--preset", "no_such_preset"], "no_such_preset"),
])
def test_bad_arguments_are_refused_before_any_work(tmp_path: Path, no_work: None, capsys: pytest.CaptureFixture,
                                                   argv: list[str], needle: str) -> None:
    """Bad arguments exit with code 2 and a message naming the problem, before any work."""
    argv = [a.replace("{tmp}", str(tmp_path)).replace("{garbage}", _garbage(tmp_path)) for a in argv]
    out = tmp_path / "out"
    base = ["benchmark", "--out", str(out), "--no-progress", "--duration", "0.3", "--window-start", "0.1"]
    assert cli.main(base + argv) == 2
    err = capsys.readouterr().err
    assert "pneumatic-force benchmark: error:" in err and needle in err
    assert not out.exists()


def test_policy_errors_are_policy_load_errors(tmp_path: Path) -> None:
    """Policy-path failures are PolicyLoadError; an unknown scenario is a ConfigError."""
    with pytest.raises(PolicyLoadError, match="no such file"):
        B._load_policy(tmp_path / "missing")
    with pytest.raises(PolicyLoadError):
        B._load_policy(_garbage(tmp_path))
    with pytest.raises(ConfigError, match="unknown scenario"):
        B.resolve_scenarios("sine_75N_1Hz,bogus")


# ---- a learned policy row ------------------------------------------------------------------
def test_policy_row_uses_the_same_plants_and_noise(tmp_path: Path) -> None:
    """A policy whose residual is zero is Design 1: its row must equal Design 1's exactly."""
    policy_mod = pytest.importorskip("agents.policy")
    cfg = load_config("paper_rig")
    n_obs = 11  # residual env: 10 observations + the base command, no preview
    pol = policy_mod.LoadedPolicy(
        env_kwargs={"config": policy_mod.config_block(cfg), "base": "design1", "residual_scale": 0.2,
                    "agent_period": 1e-3},
        feature_matrix=np.eye(n_obs), obs_mean=np.zeros(n_obs), obs_var=np.ones(n_obs), clip_obs=10.0,
        epsilon=1e-8, layers=[(np.zeros((1, n_obs)), np.zeros(1))])
    path = policy_mod.save_policy(pol, tmp_path / "zero_policy")
    res = _run(tmp_path, "--policy", str(path), "--scenarios", "sine_90N_2Hz,tooth_90N_1Hz", "--plants", "2")
    assert "policy" in res["controllers"]
    for s in ("sine_90N_2Hz", "tooth_90N_1Hz"):
        d1, pr = _row(res, s, "design1"), _row(res, s, "policy")
        assert pr["per_plant"]["peak"] == pytest.approx(d1["per_plant"]["peak"], rel=1e-12)
        assert pr["per_plant"]["rms"] == pytest.approx(d1["per_plant"]["rms"], rel=1e-12)
        assert pr["paper_peak"] is None
    assert "figures/fig8_tooth_90N_1Hz.png" in res["figures"]
