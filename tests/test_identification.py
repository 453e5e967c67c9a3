"""hardware excite + identify: recovery on a known emulated truth, and bad logs refused."""

from __future__ import annotations

import argparse
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from pneumatic_env.config import load_config
from pneumatic_env.hardware.config import make_hardware_config
from pneumatic_env.hardware.excite import MANIFEST, InProcessRig, default_recipe, run_recipe
from pneumatic_env.identification import FitSpec, LogError, identify_logs, load_logs
from pneumatic_env.identification import cli as icli
from pneumatic_env.identification import outputs as iout

TRUTH = {"beta": 0.95, "alpha": 1.32, "dead_volume_left": 2.1e-5, "dead_volume_right": 1.2e-5,
         "coulomb_friction": 34.0, "static_friction": 50.0, "pressure_noise": 1200.0}


def _excite(out: Path, seconds: float, truth: dict, kinds: tuple[str, ...] | None = None, seed: int = 3) -> None:
    hw = make_hardware_config("emulated")
    plant = hw.emulated_plant().replace(**truth)
    segs = default_recipe(plant.stroke, hw.safety.stroke_margin, seconds)
    if kinds is not None:
        segs = [s for s in segs if s.kind in kinds]
    out.mkdir(parents=True, exist_ok=True)
    run_recipe(InProcessRig(plant, hw.calibration, hw.control_period, seed=seed), hw, segs, out, echo=lambda s: None)


@pytest.fixture(scope="module")
def logs_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("logs")
    _excite(d, 10.0, TRUTH)
    return d


@pytest.fixture(scope="module")
def nominal():
    return make_hardware_config("emulated").plant


def test_recipe_fits_the_envelope_and_writes_the_replay_format(logs_dir: Path) -> None:
    man = json.loads((logs_dir / MANIFEST).read_text())
    assert man["complete"] and len(man["segments"]) == 16
    hw = make_hardware_config("emulated")
    lim = hw.safety
    for e in man["segments"]:
        assert e["max_abs_force_N"] < lim.force_max
        assert lim.stroke_margin <= e["x_range_m"][0] and e["x_range_m"][1] <= hw.plant.stroke - lim.stroke_margin
        head = (logs_dir / e["file"]).read_text().splitlines()[0].split(",")
        assert head[:2] == ["t_s", "u_m"]
    # what `simulate --input` reads
    from pneumatic_env.replay import read_commands

    log = read_commands(logs_dir / man["segments"][2]["file"], hw.plant)
    assert np.all(log.u[: man["segments"][2]["neutral_rows"]] == 0.0)  # neutral start
    assert np.any(log.u != 0.0)


def test_identify_recovers_beta_and_alpha(logs_dir: Path, nominal) -> None:
    logs = load_logs(logs_dir, nominal)
    spec = FitSpec(fit=("beta", "alpha", "dead_volume_left", "dead_volume_right", "pressure_noise"))
    res = identify_logs(logs, nominal, spec, n_boot=20, max_nfev=12, progress=False)
    for n in ("beta", "alpha"):
        assert abs(res.params[n].value / TRUTH[n] - 1) < 0.03, (n, res.params[n].value)
    for n in ("dead_volume_left", "dead_volume_right"):
        assert abs(res.params[n].value / TRUTH[n] - 1) < 0.10, (n, res.params[n].value)
    assert abs(res.params["pressure_noise"].value / TRUTH["pressure_noise"] - 1) < 0.10
    # the fit started at the nominal 0.7023 / 1.1999, outside its own 95 % interval
    lo, hi = res.params["beta"].ci
    assert lo < res.params["beta"].value < hi and not lo <= nominal.beta <= hi
    assert res.validation["summary"]["heldout_pressure_ratio"] < 1.3


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _rewrite(path: Path, fn) -> None:
    lines = path.read_text().splitlines()
    path.write_text("\n".join(fn(lines)) + "\n")


def _col(lines: list[str], name: str) -> int:
    return lines[0].split(",").index(name)


def _edit_cell(lines: list[str], row: int, col: int, text: str) -> list[str]:
    f = lines[row].split(",")
    f[col] = text
    lines[row] = ",".join(f)
    return lines


def test_gauge_pressures_are_refused_and_nothing_is_written(logs_dir: Path, nominal, tmp_path: Path) -> None:
    """Every segment logged as gauge pressure (absolute minus the exhaust's) passes the unit checks
    (2-5 bar is a plausible absolute pressure) but no plant replays it: the fit is refused by its
    held-out residual and no output is written.
    """
    d = _copy(logs_dir, tmp_path / "gauge")

    def to_gauge(ls: list[str]) -> list[str]:
        for name in ("p_left_measured_Pa", "p_right_measured_Pa"):
            c = _col(ls, name)
            for i in range(1, len(ls)):
                f = ls[i].split(",")
                f[c] = repr(float(f[c]) - nominal.exhaust_pressure)
                ls[i] = ",".join(f)
        return ls

    for e in json.loads((d / MANIFEST).read_text())["segments"]:
        _rewrite(d / e["file"], to_gauge)
    out = tmp_path / "out"
    with pytest.raises(LogError, match="gauge"):
        icli.main(_args(d, out))
    assert not (out / "identified.yaml").exists() and not (out / "identification.json").exists()


@pytest.mark.parametrize("case", ["truncated", "nan", "bar", "saturated", "time", "missing", "no_manifest"])
def test_bad_logs_are_refused_naming_the_problem(logs_dir: Path, nominal, tmp_path: Path, case: str) -> None:
    d = _copy(logs_dir, tmp_path / "bad")
    seg = d / json.loads((d / MANIFEST).read_text())["segments"][2]["file"]
    if case == "truncated":
        _rewrite(seg, lambda ls: ls[:-40])
        words = "truncated"
    elif case == "nan":
        _rewrite(seg, lambda ls: _edit_cell(ls, 50, _col(ls, "p_left_measured_Pa"), "nan"))
        words = "not finite"
    elif case == "bar":
        def to_bar(ls: list[str]) -> list[str]:
            for name in ("p_left_measured_Pa", "p_right_measured_Pa"):
                c = _col(ls, name)
                for i in range(1, len(ls)):
                    f = ls[i].split(",")
                    f[c] = repr(float(f[c]) / 1e5)
                    ls[i] = ",".join(f)
            return ls
        _rewrite(seg, to_bar)
        words = "bar"
    elif case == "saturated":
        def sat(ls: list[str]) -> list[str]:
            c = _col(ls, "p_left_measured_Pa")
            for i in range(200, 212):
                _edit_cell(ls, i, c, "1101000")
            return ls
        _rewrite(seg, sat)
        words = "saturated"
    elif case == "time":
        def swap(ls: list[str]) -> list[str]:
            ls[30], ls[31] = ls[31], ls[30]
            return ls
        _rewrite(seg, swap)
        words = "time must increase"
    elif case == "missing":
        seg.unlink()
        words = "missing"
    else:
        (d / MANIFEST).unlink()
        words = MANIFEST
    with pytest.raises(LogError, match=words):
        load_logs(d, nominal)


def test_a_log_without_excitation_names_the_undetermined_parameters(tmp_path: Path, nominal) -> None:
    d = tmp_path / "holds"
    _excite(d, 14.0, TRUTH, kinds=("hold",))
    logs = load_logs(d, nominal)
    res = identify_logs(logs, nominal, FitSpec(fit=("beta", "alpha", "coulomb_friction", "pressure_noise")),
                        n_boot=10, max_nfev=5, progress=False)
    text = " ".join(res.warnings)
    for n in ("beta", "alpha", "coulomb_friction"):
        assert f"{n}" in text and not res.params[n].determined
    assert res.params["beta"].value == pytest.approx(nominal.beta)  # not moved
    assert res.params["pressure_noise"].determined


def test_identify_refuses_a_log_that_does_not_determine_beta_and_alpha(tmp_path: Path) -> None:
    """Holds only (valve centred): beta and alpha are not determined, so no preset is written
    (it would carry values the fit left at its bounds); --allow-misfit writes it, flagged.
    """
    d = tmp_path / "holds"
    _excite(d, 14.0, TRUTH, kinds=("hold",))
    out = tmp_path / "out"
    with pytest.raises(LogError, match="do not determine beta, alpha"):
        icli.main(_args(d, out))
    assert not (out / "identified.yaml").exists() and not (out / "identification.json").exists()
    assert icli.main(_args(d, tmp_path / "forced", **{"allow-misfit": True})) == 0
    rec = json.loads((tmp_path / "forced" / "identification.json").read_text())
    assert not rec["parameters"]["beta"]["determined"]


def _args(logs: Path, out: Path, **kw) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    icli.add_arguments(p)
    argv = ["--logs", str(logs), "--output", str(out), "--no-progress", "--fit", "beta,alpha,pressure_noise",
            "--bootstrap", "10", "--max-nfev", "6"]
    for k, v in kw.items():
        argv += [f"--{k}"] + ([] if v is True else [str(v)])
    return p.parse_args(argv)


def test_identify_writes_a_loadable_preset_or_nothing(logs_dir: Path, tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "out"
    assert icli.main(_args(logs_dir, out)) == 0
    cfg = load_config(out / "identified.yaml")
    rec = json.loads((out / "identification.json").read_text())
    assert cfg.plant.beta == pytest.approx(rec["parameters"]["beta"]["value"])
    lo, hi = cfg.randomize["beta"]
    assert lo < cfg.plant.beta < hi
    from pneumatic_env.controllers.nominal import nominal_model

    assert nominal_model(out / "identified.yaml").beta_n == pytest.approx(cfg.plant.beta)
    # a failure while writing leaves no output that looks finished
    out2 = tmp_path / "out2"

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(iout, "_figure", boom)
    with pytest.raises(RuntimeError):
        icli.main(_args(logs_dir, out2))
    assert not any(p.name in iout.OUTPUTS for p in out2.iterdir())
    assert not math.isnan(rec["residuals"]["heldout_pressure_ratio"])


#: a valve with a closed-centre overlap of 5 % of u_max and a centre leak of 0.1 % of its full area
CHARACTERISTIC = {"valve_characteristic": "piecewise", "valve_overlap": 1e-4, "valve_leakage_area": 1e-8}


def test_identify_recovers_the_valve_characteristic(tmp_path: Path, nominal) -> None:
    """Known truth: the overlap and the leakage of a piecewise valve, fitted when the spec asks
    (the rig's preset knows only the linear valve); the linear part (beta, alpha) stays right.
    """
    d = tmp_path / "logs"
    _excite(d, 10.0, {**TRUTH, **CHARACTERISTIC})
    logs = load_logs(d, nominal)
    assert nominal.valve_characteristic == "linear"
    spec = FitSpec.from_dict({"fit": ["beta", "alpha", "dead_volume_left", "dead_volume_right", "valve_null_offset",
                                      "valve_overlap", "valve_leakage_area", "pressure_noise"]})
    res = identify_logs(logs, nominal, spec, n_boot=20, max_nfev=20, progress=False)
    assert res.plant.valve_characteristic == "piecewise"
    ov, leak = res.params["valve_overlap"], res.params["valve_leakage_area"]
    assert abs(ov.value / CHARACTERISTIC["valve_overlap"] - 1) < 0.05, ov.value
    assert ov.ci[0] <= CHARACTERISTIC["valve_overlap"] <= ov.ci[1]
    assert abs(leak.value / CHARACTERISTIC["valve_leakage_area"] - 1) < 0.5, leak.value
    assert leak.ci[0] <= CHARACTERISTIC["valve_leakage_area"] <= leak.ci[1] and leak.determined
    for n in ("beta", "alpha"):
        assert abs(res.params[n].value / TRUTH[n] - 1) < 0.03, (n, res.params[n].value)
    assert res.validation["summary"]["heldout_pressure_ratio"] < 1.3


def test_every_segment_starts_with_the_piston_at_rest(logs_dir: Path) -> None:
    """The excitation settles the piston (valve neutral, unlogged) before each segment's log."""
    from pneumatic_env.hardware.excite import SETTLE_MAX

    man = json.loads((logs_dir / MANIFEST).read_text())
    for e in man["segments"][1:]:
        assert 0.0 < e["settle_s"] <= SETTLE_MAX
        x = np.loadtxt(logs_dir / e["file"], delimiter=",", skiprows=1, usecols=5)[: e["neutral_rows"]]
        h = len(x) // 2
        assert abs(x[h:].mean() - x[:h].mean()) < 1e-4, e["name"]  # under ~2 mm/s over the neutral start


def test_cluster_covariance_of_a_mean_by_hand() -> None:
    """Estimating a mean (J = ones): the cluster-robust variance is CR1 sum_c (sum_i r_ci)^2 / n^2;
    residuals equal inside each block make it the block count's variance, not the sample's.
    """
    from pneumatic_env.identification.lsq import cluster_covariance, intervals

    rng = np.random.default_rng(1)
    g, m = 40, 50
    r = np.repeat(rng.standard_normal(g), m)  # perfectly correlated inside each block of 50
    n = g * m
    J = np.ones((n, 1))
    cl = np.repeat(np.arange(g), m)
    cov = cluster_covariance(J, r, cl, np.linalg.pinv(J.T @ J))
    sums = r.reshape(g, m).sum(axis=1)
    hand = g / (g - 1) * (n - 1) / (n - 1) * float(sums @ sums) / n**2
    assert cov[0, 0] == pytest.approx(hand, rel=1e-12)
    white = float(r @ r) / (n - 1) / n
    assert cov[0, 0] > 20 * white  # 50 correlated samples count as one
    from scipy.stats import t as student_t

    # the interval: the wider of the cluster-robust one (t with 39 degrees of freedom) and the
    # AR(1)-inflated white one, here both computed by hand
    a, b = r[:-1] - r[:-1].mean(), r[1:] - r[1:].mean()
    rho = float(a @ b) / math.sqrt(float(a @ a) * float(b @ b))
    ar1 = white * (1 + rho) / (1 - rho)
    want = max(student_t.ppf(0.975, g - 1) * math.sqrt(hand), 1.96 * math.sqrt(ar1))
    ci_j, _, _, _ = intervals(J, r, cl, np.zeros(1), 0, rng, clusters=cl)
    assert ci_j[0, 1] == pytest.approx(want, rel=1e-12)
    # residuals alternating in sign inside each block: no lag-1 correlation to inflate by, but the
    # block sums still vary: the cluster-robust one is the wider
    r2 = r * np.tile([1.0, 1.0, -1.0, -1.0, 1.0], n // 5)
    cov2 = cluster_covariance(J, r2, cl, np.linalg.pinv(J.T @ J))
    ci2, _, _, _ = intervals(J, r2, cl, np.zeros(1), 0, rng, clusters=cl)
    assert ci2[0, 1] == pytest.approx(student_t.ppf(0.975, g - 1) * math.sqrt(cov2[0, 0]), rel=1e-12)


def test_intervals_are_clipped_to_the_physical_bounds() -> None:
    from pneumatic_env.identification.fit import _clip

    ci = np.array([[1.35, 1.45], [-3.0, 12.0], [np.nan, np.nan]])
    out = _clip(ci, np.array([1.0, 0.0, 0.0]), np.array([1.3997, 1000.0, 1.0]))
    assert out[0].tolist() == [1.35, 1.3997] and out[1].tolist() == [0.0, 12.0] and np.isnan(out[2]).all()


def test_randomize_follows_the_interval_asymmetric() -> None:
    from types import SimpleNamespace

    from pneumatic_env.identification.fit import ParamResult
    from pneumatic_env.params import PlantParams

    pr = {"alpha": ParamResult("alpha", 1.39, 1.2, "s1", (1.37, 1.3997), (1.38, 1.3997)),
          "beta": ParamResult("beta", 0.80, 0.7, "s1", (0.79, 0.83), (0.78, 0.82)),
          "valve_null_offset": ParamResult("valve_null_offset", 0.0, 0.0, "s1", (-1e-6, 1e-6))}
    out = iout._randomize(SimpleNamespace(plant=PlantParams(alpha=1.39, beta=0.8), params=pr))
    assert out["alpha"] == [1.37, 1.3997]  # the interval's own sides, not +-the larger half-width
    assert out["beta"] == [0.78, 0.83]
    assert "valve_null_offset" not in out


def test_a_bad_number_in_a_hardware_preset_is_named(tmp_path: Path, logs_dir: Path) -> None:
    from pneumatic_env.hardware.config import HARDWARE_CONFIG_DIR

    text = (HARDWARE_CONFIG_DIR / "emulated.yaml").read_text()
    bad = tmp_path / "rig.yaml"
    bad.write_text(text.replace("  plant: {}", "  plant: {beta: -0.5}", 1))
    with pytest.raises(icli.ConfigError, match=r"beta=-0\.5: must be > 0") as ei:
        icli.main(_args(logs_dir, tmp_path / "out", preset=bad))
    assert "unknown section" not in str(ei.value)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_intervals_of_parameters_in_very_different_units() -> None:
    """Two independent parameters whose Jacobian columns differ by 1e18 (m^3 against Hz, say):
    each interval is its own 1.96 sqrt(s^2 infl / |J_i|^2), none cut off by the other's scale.
    """
    from pneumatic_env.identification.lsq import _lag1, intervals

    rng = np.random.default_rng(2)
    n = 400
    x1 = rng.standard_normal(n)
    x2 = rng.standard_normal(n)
    x2 -= x1 * (x1 @ x2) / (x1 @ x1)  # orthogonal columns
    J = np.stack([1e-9 * x1, 1e9 * x2], axis=1)
    r = rng.standard_normal(n)
    ci, _, _, _ = intervals(J, r, np.zeros(n), np.zeros(2), 0, rng, scale=np.array([1e9, 1e-9]))
    s2 = float(r @ r) / (n - 2)
    rho = min(max(_lag1(r), 0.0), 0.99)
    for i in range(2):
        want = 1.96 * math.sqrt(s2 * (1 + rho) / (1 - rho) / float(J[:, i] @ J[:, i]))
        assert ci[i, 1] == pytest.approx(want, rel=1e-9)
