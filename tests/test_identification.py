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
    (the rig's preset knows only the linear valve); the linear part (beta, alpha) stays right."""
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
