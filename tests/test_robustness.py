"""Tests of the policy acceptance evaluation: the robustness suite, second_rig and nominal models,
design1_tuned, the seeds, and the verdict (evaluation/scenarios.py, nominal.py, tuning.py,
verdict.py, pneumatic_env/seeds.py).

Runs are short (0.3 s, window from 0.1 s); the full-length figures are in docs/benchmark.md.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_benchmark import _row
from test_benchmark import _run as _benchmark

from evaluation import benchmark as B
from evaluation import tuning as T
from evaluation.scenarios import ALL_SCENARIOS, PAPER_SCENARIOS, ROBUSTNESS_SCENARIOS
from evaluation.verdict import Rules, format_verdict, policy_verdict
from pneumatic_env import cli
from pneumatic_env import seeds as SEEDS
from pneumatic_env.config import load_config
from pneumatic_env.controllers import tuned as TD
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.nominal import (
    base_on_nominal,
    nominal_model,
    policy_on_nominal,
)
from pneumatic_env.env import draw_plants
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.rollout import force_metrics, simulate

SHORT = ["--duration", "0.3", "--window-start", "0.1", "--no-progress", "--no-figures"]
ROOT = Path(__file__).resolve().parent.parent


def _run(tmp_path: Path, *extra: str, name: str = "out") -> dict:
    """The benchmark (test_benchmark's runner) with this file's SHORT settings: no figures."""
    return _benchmark(tmp_path, *extra, name=name, short=SHORT)


#: The documented ids (docs/benchmark.md); an id never changes meaning, so this list only grows.
ROBUSTNESS_IDS = [
    "sine_90N_4Hz", "sine_90N_5Hz", "sine_20N_1Hz", "sine_50N_2Hz", "sine_150N_1Hz", "chirp_90N_0.5to5Hz",
    "step_up_60N_1.5s", "step_down_60N_1.5s", "random_80N_3Hz", "random_120N_5Hz",
    "stop_right_sine_40N_off60N_1Hz", "stop_left_sine_40N_off-60N_1Hz", "stop_right_sine_90N_off30N_2Hz",
    "start_left_sine_90N_1Hz", "start_right_sine_90N_0.5Hz", "load_const_40N_sine_90N_1Hz",
    "load_const_-40N_sine_90N_1Hz", "load_sine_30N_2Hz_sine_90N_1Hz", "spring_2kNpm_sine_90N_1Hz",
    "spring_10kNpm_sine_90N_2Hz", "contact_20kNpm_sine_40N_off60N_1Hz", "contact_200kNpm_sine_40N_off60N_2Hz",
    "motion_50mm_0.5Hz_sine_90N_1Hz", "motion_20mm_2Hz_sine_90N_1Hz",
]


def _zero_policy(tmp_path: Path, train_cfg: str = "paper_rig") -> Path:
    """A saved policy whose residual is zero, trained (nominally) on ``train_cfg``."""
    policy_mod = pytest.importorskip("agents.policy")
    n_obs = 11  # residual env: 10 observations + the base command, no preview
    pol = policy_mod.LoadedPolicy(
        env_kwargs={"config": policy_mod.config_block(load_config(train_cfg)), "base": "design1",
                    "residual_scale": 0.2, "agent_period": 1e-3},
        feature_matrix=np.eye(n_obs), obs_mean=np.zeros(n_obs), obs_var=np.ones(n_obs), clip_obs=10.0,
        epsilon=1e-8, layers=[(np.zeros((1, n_obs)), np.zeros(1))])
    return policy_mod.save_policy(pol, tmp_path / "zero_policy")


# ---- the suite ---------------------------------------------------------------------------
def test_robustness_ids_are_the_documented_ones() -> None:
    """Ids are stable and unique, documented in docs/benchmark.md, and the groups resolve."""
    assert [s.id for s in ROBUSTNESS_SCENARIOS] == ROBUSTNESS_IDS
    assert len({s.id for s in ALL_SCENARIOS}) == len(ALL_SCENARIOS) == 13 + len(ROBUSTNESS_IDS)
    doc = (ROOT / "docs" / "benchmark.md").read_text()
    missing = [i for i in ROBUSTNESS_IDS if f"`{i}`" not in doc]
    assert not missing, f"robustness ids not documented: {missing}"
    assert [s.id for s in B.resolve_scenarios("robustness")] == ROBUSTNESS_IDS
    assert [s.id for s in B.resolve_scenarios("all")] == [s.id for s in ALL_SCENARIOS]
    assert B.resolve_scenarios("paper") == list(PAPER_SCENARIOS)


@pytest.mark.parametrize("preset", ["paper_rig", "second_rig", "wide_full"])
def test_every_scenario_fits_every_preset(preset: str) -> None:
    """Overrides give valid plants on each preset (positions scale with the stroke)."""
    cfg = load_config(preset)
    for p in draw_plants(cfg, 4, 5):
        for s in ALL_SCENARIOS:
            q = s.plant_for(p)
            assert 0.0 <= q.initial_position <= q.stroke
            for k, f in s.plant_frac:
                assert getattr(q, k) == pytest.approx(f * p.stroke)
            for k, v in s.plant:
                assert getattr(q, k) == v
            untouched = {k for k, _ in s.plant} | {k for k, _ in s.plant_frac}
            assert all(getattr(q, k) == getattr(p, k) for k in ("beta", "mass", "pressure_noise") if k not in untouched)


def test_overrides_are_applied_on_top_of_each_plant() -> None:
    """A robustness row equals simulate() on the scenario's plant (overrides applied) exactly."""
    cfg = load_config("wide_full")
    plants = draw_plants(cfg, 2, 8)
    seeds = B.noise_seeds(8, 2)
    scen = B.resolve_scenarios("stop_right_sine_40N_off60N_1Hz,contact_20kNpm_sine_40N_off60N_1Hz,chirp_90N_0.5to5Hz")
    nom = nominal_model("wide_full")
    ctrls = {"design1": nom.design1()}
    dur, t0 = 0.25, 0.05
    res = B.run_classical(ctrls, scen, plants, seeds, dur, t0)
    for si, s in enumerate(scen):
        for pi, (pl, sd) in enumerate(zip(plants, seeds, strict=True)):
            peak, rms = force_metrics(simulate(s.plant_for(pl), s.reference(), ctrls["design1"], dur, sd).log, t0)
            assert res.peak[0, si, pi] == pytest.approx(peak, rel=1e-12)
            assert res.rms[0, si, pi] == pytest.approx(rms, rel=1e-12)
    # and the override matters: without it the contact row (wall, start position) is another number
    plain = force_metrics(simulate(plants[0], scen[1].reference(), ctrls["design1"], dur, seeds[0]).log, t0)
    assert plain[1] != pytest.approx(res.rms[0, 1, 0], rel=1e-6)


def test_stop_scenarios_pin_the_piston() -> None:
    """The stop scenarios hold a free piston at its stop over the metric window (paper rig)."""
    cfg = load_config("paper_rig")
    by = {s.id: s for s in ROBUSTNESS_SCENARIOS}
    for sid, at in (("stop_right_sine_40N_off60N_1Hz", cfg.plant.stroke), ("stop_left_sine_40N_off-60N_1Hz", 0.0)):
        s = by[sid]
        run = simulate(s.plant_for(cfg.plant), s.reference(), Design1(nominal=cfg.plant), 1.5, 0)
        x = run.column("x")[run.column("t") >= 1.0]
        assert np.all(np.abs(x - at) < 1e-3), sid


@pytest.mark.slow
def test_every_scenario_runs_on_every_controller_and_a_policy(tmp_path: Path) -> None:
    """--scenarios all with all controllers and a zero policy: the policy row is design1's."""
    path = _zero_policy(tmp_path)
    res = _run(tmp_path, "--scenarios", "all", "--controllers", "design1,design2,none", "--policy", str(path))
    for s in ALL_SCENARIOS:
        assert _row(res, s.id, "policy")["per_plant"]["rms"] == pytest.approx(
            _row(res, s.id, "design1")["per_plant"]["rms"], rel=1e-12)


def test_robustness_rows_run_on_classical_and_policy(tmp_path: Path) -> None:
    """A few robustness rows through the CLI: controllers, policy, results.json fields, report table."""
    path = _zero_policy(tmp_path)
    ids = "stop_left_sine_40N_off-60N_1Hz,motion_20mm_2Hz_sine_90N_1Hz,random_120N_5Hz"
    res = _run(tmp_path, "--scenarios", ids, "--controllers", "design1,design2,none", "--policy", str(path))
    for sid in ids.split(","):
        assert _row(res, sid, "policy")["per_plant"]["peak"] == pytest.approx(
            _row(res, sid, "design1")["per_plant"]["peak"], rel=1e-12)
        assert _row(res, sid, "design1")["suite"] == "robustness"
    sc = {s["id"]: s for s in res["scenarios"]}
    assert sc["stop_left_sine_40N_off-60N_1Hz"]["plant_overrides"] == {"load_mode": "free"}
    assert sc["motion_20mm_2Hz_sine_90N_1Hz"]["reference"]["amplitude"] == 90.0
    report = (tmp_path / "out" / "report.md").read_text()
    assert "Robustness suite" in report and "| stop_left_sine_40N_off-60N_1Hz |" in report
    B.check_results_schema(res)


# ---- nominal models, second_rig -----------------------------------------------------------
def test_second_rig_is_a_different_rig_with_its_own_nominal() -> None:
    """second_rig: other area, stroke, supply, mass, valve; nominal model differs from its true plant."""
    rig, paper = load_config("second_rig").plant, load_config("paper_rig").plant
    for f in ("area_left", "stroke", "supply_pressure", "mass", "port_width"):
        assert getattr(rig, f) != getattr(paper, f), f
    nom = nominal_model("second_rig")
    assert nom.plant.area_left == rig.area_left and nom.plant.supply_pressure == rig.supply_pressure
    assert nom.beta_n == 0.85 and rig.beta == 0.62
    assert nom.plant.dead_volume_left != rig.dead_volume_left
    # within Table 2's uncertainty ratio beta/beta_n in [0.1068, 1.8933]
    assert 0.1068 <= rig.beta / nom.beta_n <= 1.8933
    assert rig.area_left * (rig.supply_pressure - rig.exhaust_pressure) > 150.0 * 2  # 150 N references fit
    assert "nominal block" in nom.source


def test_paper_rig_nominal_is_the_old_rule() -> None:
    """No nominal block: the preset's plant with Table 2's alpha_n, beta_n, i.e. Design1(nominal=plant)."""
    cfg = load_config("paper_rig")
    nom = nominal_model("paper_rig")
    assert (nom.alpha_n, nom.beta_n) == (1.1999, 0.7023) and cfg.plant.beta == 1.15
    a, b = nom.design1().arrays(), Design1(nominal=cfg.plant).arrays()
    np.testing.assert_array_equal(a[1], b[1])
    run_a = simulate(cfg.plant, B.SCENARIOS[0].reference(), nom.design1(), 0.2, 1)
    run_b = simulate(cfg.plant, B.SCENARIOS[0].reference(), Design1(nominal=cfg.plant), 0.2, 1)
    np.testing.assert_array_equal(run_a.log, run_b.log)


def test_bad_nominal_blocks_are_refused(tmp_path: Path) -> None:
    """Unknown field or impossible value in a nominal block: ConfigError naming it."""
    cfg = load_config("paper_rig")
    with pytest.raises(ConfigError, match="nominal: unknown plant parameter"):
        dataclasses.replace(cfg, nominal={"bore": 0.032})
    with pytest.raises(ConfigError, match="beta"):
        dataclasses.replace(cfg, nominal={"beta": -1.0})
    p = tmp_path / "rig.yaml"
    p.write_text("default: {plant: {}}\nnominal: {area_lft: 1.0e-3}\n")
    with pytest.raises(ConfigError, match="area_lft"):
        nominal_model(p)


def test_base_on_nominal_keeps_gains_swaps_the_model() -> None:
    """Whatever the base spec, the nominal model is the preset's; the gains are the policy's."""
    nom = nominal_model("second_rig")
    trained = Design1(K=(500.0, 100.0), kappa_rel=1.0, nominal=PlantParams())
    for spec in (trained, {"kind": "design1", "K": [500.0, 100.0], "kappa_rel": 1.0}):
        d = base_on_nominal(spec, nom)
        assert d.K == (500.0, 100.0) and d.kappa_rel == 1.0
        assert d.nominal == nom.plant and d.beta_n == nom.beta_n
    assert base_on_nominal("design1", nom).nominal == nom.plant
    assert base_on_nominal("design2", nom).nominal == nom.plant
    with pytest.raises(ConfigError):
        base_on_nominal("design3", nom)


def test_policy_base_uses_the_presets_nominal_not_the_training_rigs(tmp_path: Path) -> None:
    """A zero policy trained on the paper's geometry, run on second_rig, equals design1 on second_rig.

    The training rig's nominal (0.49e-3 m^2, 608 kPa, beta_n 0.7023) would give other numbers:
    the second half shows they differ, so a leak fails the first half.
    """
    path = _zero_policy(tmp_path, "paper_rig")
    res = _run(tmp_path, "--preset", "second_rig", "--scenarios", "sine_90N_1Hz", "--controllers", "design1",
               "--policy", str(path))
    d1, pr = _row(res, "sine_90N_1Hz", "design1"), _row(res, "sine_90N_1Hz", "policy")
    assert pr["per_plant"]["rms"] == pytest.approx(d1["per_plant"]["rms"], rel=1e-12)
    info = res["controllers"]["policy"]["base_controller"]
    assert info["nominal"]["beta_n"] == 0.85
    assert {"area_left", "supply_pressure", "beta"} <= set(info["training_nominal_differs"])
    # the leak, made on purpose: the policy's own env (training rig's nominal) gives another error
    from agents.evaluate import policy_logs
    from agents.policy import load_policy

    pol = load_policy(path)
    rig = load_config("second_rig").plant
    ref = B.resolve_scenarios("sine_90N_1Hz")[0].reference()
    leak = force_metrics(policy_logs(pol, [rig], [ref], [0], 0.3)[0], 0.1)[1]
    fixed = force_metrics(policy_logs(policy_on_nominal(pol, nominal_model("second_rig")), [rig], [ref], [0],
                                      0.3)[0], 0.1)[1]
    assert fixed == pytest.approx(d1["per_plant"]["rms"][0], rel=1e-12)
    assert abs(leak - fixed) > 1e-3 * fixed


def test_hardware_base_uses_the_hardware_plant() -> None:
    """The hardware loop's base controller is rebuilt on the hardware config's plant."""
    from pneumatic_env.hardware.loop import make_base_controller

    hw_plant = load_config("second_rig").plant.replace(control_period=1e-3)
    ctrl = make_base_controller(Design1(K=(300.0, 90.0), nominal=PlantParams()), hw_plant)
    assert ctrl.design.nominal.area_left == hw_plant.area_left
    assert ctrl.design.K == (300.0, 90.0) and ctrl.design.beta_n == 0.7023


# ---- design1_tuned -------------------------------------------------------------------------
def test_tuning_score_and_select_on_crafted_numbers() -> None:
    """worst = largest rms ratio; shortlist within the tolerance; lowest mean wins."""
    base_r = np.array([2.0, 4.0])
    assert T.score(np.array([1.0, 4.4]), base_r) == (pytest.approx(1.1), pytest.approx(0.8))
    assert T.score(np.array([np.nan, 1.0]), base_r)[0] == np.inf
    scores = [(1.0, 1.0), (1.05, 0.5), (1.01, 0.8), (1.015, 0.9)]
    assert T.select(scores, 0.02) == 2  # 1.05 is out of the shortlist despite its mean
    assert T.select(scores, 0.1) == 1
    with pytest.raises(ValueError):
        T.score(np.ones(2), np.ones(3))
    assert T.Candidate(177.8, 74.9, 0.5) in T.stage1_grid()  # the paper's gains are a candidate


def test_design1_tuned_reads_its_file_and_errors_clearly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Missing file: a ConfigError naming the tune command; present: the gains are used."""
    monkeypatch.setattr(TD, "TUNED_DIR", tmp_path / "tuned")
    nom = nominal_model("paper_rig")
    with pytest.raises(ConfigError, match="pneumatic-force tune --preset paper_rig"):
        T.tuned_design1("paper_rig", nom)
    assert cli.main(["benchmark", "--controllers", "design1_tuned", "--out", str(tmp_path / "o"), *SHORT]) == 2
    assert not (tmp_path / "o").exists()
    data = {"format": "pneumatic-force design1_tuned gains", "preset": "paper_rig", "command": ["x"],
            "gains": {"K": [700.0, 150.0], "kappa_rel": 1.5, "h_min": 1000.0}}
    T.write_tuned(data, T.tuned_path("paper_rig"))
    d = T.tuned_design1("paper_rig", nom)
    assert d.K == (700.0, 150.0) and d.kappa_rel == 1.5
    res = _run(tmp_path, "--scenarios", "sine_90N_2Hz", "--controllers", "design1,design1_tuned")
    rig = load_config("paper_rig").plant
    peak, rms = force_metrics(simulate(rig, B.resolve_scenarios("sine_90N_2Hz")[0].reference(), d, 0.3, 0).log, 0.1)
    assert _row(res, "sine_90N_2Hz", "design1_tuned")["rms_mean"] == pytest.approx(rms, rel=1e-12)
    assert res["controllers"]["design1_tuned"]["params"]["K"] == [700.0, 150.0]
    bad = dict(data, gains={"K": [1.0, 2.0], "gain": 3})
    T.write_tuned(bad, T.tuned_path("paper_rig"))
    with pytest.raises(ConfigError, match="unknown key"):
        T.load_tuned("paper_rig")


@pytest.mark.parametrize("preset", ["wide_full", "paper_rig", "second_rig"])
def test_committed_tuned_gains_load(preset: str) -> None:
    """The committed tuned-gains files exist, name their command and seed, and build a Design1."""
    path = T.tuned_path(preset)
    if not path.exists():
        pytest.skip(f"{path.name} not generated yet")
    data = T.load_tuned(preset)
    assert data["command"][:2] == ["pneumatic-force", "tune"] and data["seed"] == SEEDS.TUNE_SEED
    assert data["score"]["worst_ratio"] <= data["paper_gains_score"]["worst_ratio"] + T.WORST_TOLERANCE
    T.tuned_design1(preset, nominal_model(preset))


# ---- seeds ---------------------------------------------------------------------------------
def test_default_seed_streams_are_disjoint() -> None:
    """Training, validation, tuning and test streams (and the plants drawn) never coincide."""
    from agents.config import TrainConfig, ValidationSection  # the defaults

    top, val = TrainConfig(), ValidationSection()
    train: set[int] = set()
    val_plant, val_noise = set(), set()
    for p in sorted((ROOT / "configs" / "train").glob("*.yaml")):
        d = yaml.safe_load(p.read_text())
        v = d.get("validation") or {}
        train |= SEEDS.training_streams(d.get("seed", top.seed), d.get("n_envs", top.n_envs))
        val_plant.add(v.get("plant_seed", val.plant_seed))
        val_noise |= {v.get("noise_seed0", val.noise_seed0) + i for i in range(v.get("n_plants", val.n_plants))}
    assert max(train) < SEEDS.TRAINING_SEED_LIMIT
    assert val_plant == {SEEDS.VALIDATION_PLANT_SEED}
    tune = set().union(*SEEDS.benchmark_streams(SEEDS.TUNE_SEED, 50))
    test = set().union(*SEEDS.benchmark_streams(SEEDS.TEST_SEED, 100))
    sets = {"train": train, "validation": val_plant | val_noise, "tune": tune, "test": test}
    names = list(sets)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert not sets[a] & sets[b], (a, b)
    # the plants themselves (training env i draws from default_rng(seed + i) first)
    cfg = load_config("wide_full")
    key = lambda p: (p.beta, p.alpha, p.mass)  # noqa: E731
    drawn = {
        "train": {key(draw_plants(cfg, 1, s)[0]) for s in train},
        "validation": {key(p) for p in draw_plants(cfg, 20, SEEDS.VALIDATION_PLANT_SEED)},
        "tune": {key(p) for p in draw_plants(cfg, 12, SEEDS.TUNE_SEED)},
        "test": {key(p) for p in draw_plants(cfg, 30, SEEDS.TEST_SEED)},
    }
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert not drawn[a] & drawn[b], (a, b)
    assert SEEDS.seed_role(SEEDS.TEST_SEED, 30).startswith("test")
    assert "training" in SEEDS.seed_role(0, 30) and "tuning" in SEEDS.seed_role(SEEDS.TUNE_SEED + 3, 5)


# ---- the verdict ---------------------------------------------------------------------------
def _rows(spec: dict[str, dict[str, tuple[float, float, float]]]) -> list[dict]:
    """scenario -> controller -> (rms_mean, peak_mean, peak_worst) as benchmark rows."""
    return [{"scenario": s, "controller": c, "rms_mean": v[0], "peak_mean": v[1], "peak_worst": v[2]}
            for s, d in spec.items() for c, v in d.items()]


def _checks(v: dict) -> dict[str, bool | None]:
    return {c["name"]: c["passed"] for c in v["checks"]}


def test_verdict_passes_a_clear_improvement() -> None:
    """40 % lower rms everywhere, peaks lower: every rule passes."""
    rows = _rows({"a": {"policy": (0.6, 3.0, 4.0), "design1": (1.0, 5.0, 6.0), "design1_tuned": (0.8, 4.0, 5.0)},
                  "b": {"policy": (1.2, 6.0, 8.0), "design1": (2.0, 9.0, 10.0), "design1_tuned": (1.5, 8.0, 9.0)}})
    v = policy_verdict(rows)
    assert v["passed"] is True and all(_checks(v).values())
    assert v["overall"]["rms_change_vs_design1"] == pytest.approx(1.8 / 3.0 - 1)
    assert v["overall"]["rms_change_vs_tuned"] == pytest.approx(1.8 / 2.3 - 1)
    assert v["failing_rows"] == []
    assert "PASS" in format_verdict(v) and "| a |" in format_verdict(v, markdown=True)


def test_verdict_rules_fail_one_by_one() -> None:
    """Each rule fails on the crafted input that breaks it, and only that one."""
    d1, tu = (1.0, 5.0, 6.0), (0.75, 4.0, 5.0)
    # mean rms only 20 % below design1 (rule 1), and not 10 % below tuned (rule 2)
    v = policy_verdict(_rows({"a": {"policy": (0.8, 4.0, 5.0), "design1": d1, "design1_tuned": tu}}))
    c = _checks(v)
    assert c["mean rms >= 30% below design1"] is False and c["mean rms >= 10% below design1_tuned"] is False
    assert c["no row with a mean rms worse than design1"] is True
    # one row worse in rms (rule 3), although the mean is far better
    v = policy_verdict(_rows({"a": {"policy": (0.1, 1.0, 1.0), "design1": d1, "design1_tuned": tu},
                              "b": {"policy": (1.01, 4.0, 5.0), "design1": d1, "design1_tuned": tu}}))
    c = _checks(v)
    assert c["no row with a mean rms worse than design1"] is False and v["failing_rows"] == ["b"]
    assert c["no row with a mean peak worse than design1"] is True
    # a row's mean peak worse (rule 4)
    v = policy_verdict(_rows({"a": {"policy": (0.5, 5.01, 6.0), "design1": d1, "design1_tuned": tu}}))
    assert _checks(v)["no row with a mean peak worse than design1"] is False
    # worst-case peak 11 % worse fails, 9 % worse passes (rule 5)
    v = policy_verdict(_rows({"a": {"policy": (0.5, 4.0, 6.66), "design1": d1, "design1_tuned": tu}}))
    assert _checks(v)["no row with a worst-case peak > 10% worse than design1"] is False
    v = policy_verdict(_rows({"a": {"policy": (0.5, 4.0, 6.54), "design1": d1, "design1_tuned": tu}}))
    assert _checks(v)["no row with a worst-case peak > 10% worse than design1"] is True
    assert v["passed"] is True


def test_verdict_without_the_controllers_it_needs() -> None:
    """No design1_tuned rows: rule 2 not evaluated (None); no policy: nothing evaluated."""
    v = policy_verdict(_rows({"a": {"policy": (0.5, 4.0, 5.0), "design1": (1.0, 5.0, 6.0)}}))
    assert _checks(v)["mean rms >= 10% below design1_tuned"] is None and v["passed"] is True
    v = policy_verdict(_rows({"a": {"design1": (1.0, 5.0, 6.0)}}))
    assert v["passed"] is None and "no policy" in v["checks"][0]["detail"]
    v = policy_verdict(_rows({"a": {"policy": (0.9, 5.5, 6.0), "design1": (1.0, 5.0, 6.0)}}), Rules.for_rig())
    assert list(_checks(v)) == ["no row with a mean rms worse than design1", "no row with a mean peak worse than design1"]
    assert v["passed"] is False


def test_benchmark_stores_the_verdict(tmp_path: Path) -> None:
    """--policy: results.json and report.md carry the verdict; a zero policy is not 30 % better."""
    path = _zero_policy(tmp_path)
    res = _run(tmp_path, "--scenarios", "sine_90N_1Hz,stop_right_sine_40N_off60N_1Hz", "--controllers", "design1",
               "--policy", str(path), "--preset", "wide_full", "--plants", "2", "--seed", str(SEEDS.TEST_SEED))
    v = res["verdict"]
    assert v["rule_set"].startswith("held-out") and res["seed_role"].startswith("test")
    c = _checks(v)
    assert c["mean rms >= 30% below design1"] is False  # equal to design1
    assert c["no row with a mean rms worse than design1"] is True  # equal is not worse
    report = (tmp_path / "out" / "report.md").read_text()
    assert "Verdict on the policy" in report and "FAIL" in report
    assert yaml.safe_load(json.dumps(v)) == v


def test_verdict_reports_design1_adaptive_beside_the_policy_without_a_rule() -> None:
    """design1_adaptive rows add an informational comparison; the rules and the result stay the same."""
    base = {"a": {"policy": (0.6, 3.0, 4.0), "design1": (1.0, 5.0, 6.0), "design1_tuned": (0.8, 4.0, 5.0)},
            "b": {"policy": (1.2, 6.0, 8.0), "design1": (2.0, 9.0, 10.0), "design1_tuned": (1.5, 8.0, 9.0)}}
    with_adapt = {s: {**d, "design1_adaptive": (0.5, 3.0, 4.0)} for s, d in base.items()}
    v0, v1 = policy_verdict(_rows(base)), policy_verdict(_rows(with_adapt))
    assert v0["passed"] is v1["passed"] is True and _checks(v0) == _checks(v1)
    assert "rms_change_vs_adaptive" not in v0["overall"]
    assert v1["overall"]["rms_change_vs_adaptive"] == pytest.approx(1.8 / 1.0 - 1)
    assert "design1_adaptive 0.500 N" in format_verdict(v1) and "not a rule" in format_verdict(v1)
