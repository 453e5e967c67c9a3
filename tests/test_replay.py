"""``pneumatic-force simulate``: open-loop replay of a logged command CSV (pneumatic_env.replay)."""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import pneumatic_env  # noqa: F401  (registers the ids)
from pneumatic_env import cli
from pneumatic_env import kernel as K
from pneumatic_env import replay as R
from pneumatic_env.params import PlantParams

ROOT = Path(__file__).resolve().parent.parent
DT = 1e-4
UMAX = 0.002


def write_csv(path: Path, header: str, rows: list[list[object]] | np.ndarray, comment: str = "") -> Path:
    lines = ([comment] if comment else []) + [header]
    lines += [",".join(repr(float(v)) if isinstance(v, float | np.floating) else str(v) for v in row)
              for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def read_out(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def config_file(tmp_path: Path, plant: dict[str, object], name: str = "rig.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"default": {"plant": plant}}))
    return path


def simulate(*argv: str) -> int:
    """Run the CLI in-process (the same path as the console script)."""
    return cli.main(["simulate", *argv])


# ---------------------------------------------------------------------------------------
# known answers and parity


def test_choked_fill_known_answer(tmp_path: Path) -> None:
    """10 V into a chamber at P_e, piston held, ideal valve: dP_l/dt = beta sqrt(R T_a) W u_max P_s C1 / V_l."""
    cfg = config_file(tmp_path, {"load_mode": "motion", "motion_amplitude": 0.0, "valve_order": 0,
                                 "initial_pressure_left": 101000.0, "initial_pressure_right": 101000.0})
    t = np.arange(6) * DT
    inp = write_csv(tmp_path / "cmd.csv", "t_s,u_V", [[f"{ti:.4f}", 10.0] for ti in t])
    out = tmp_path / "states.csv"
    assert simulate("--config", str(cfg), "--input", str(inp), "--output", str(out)) == 0
    s = read_out(out)
    zeta = 1.3997
    c1 = math.sqrt(zeta * (2 / (zeta + 1)) ** ((zeta + 1) / (zeta - 1)))
    rate = 0.7023 * math.sqrt(287.0 * 295.0) * 0.005 * UMAX * 608e3 * c1 / (1.5e-5 + 4.9e-4 * 0.25)
    np.testing.assert_allclose(s["p_left_Pa"], 101e3 + rate * t, rtol=1e-9)
    np.testing.assert_array_equal(s["p_right_Pa"], 101e3)
    np.testing.assert_allclose(s["spool_command_m"], UMAX)
    np.testing.assert_array_equal(s["spool_m"], UMAX)  # ideal valve: the spool is the command
    assert np.all(s["mdot_left_kg_s"] > 0) and np.all(s["mdot_right_kg_s"] == 0)
    np.testing.assert_array_equal(s["t_s"], np.round(t, 4))


def _env_run(n: int, noise_seed: int | None, config: Path) -> tuple[np.ndarray, list[dict]]:
    env = gym.make("PneumaticForce-v0", config=str(config))
    opts = {"noise_seed": noise_seed} if noise_seed is not None else None
    _, info = env.reset(seed=0, options=opts)
    rng = np.random.default_rng(2)
    actions = np.clip(np.repeat(rng.uniform(-1.1, 1.1, n // 250 + 1), 250)[:n], -1, 1).astype(np.float32)
    infos = [info]
    for a in actions:
        infos.append(env.step(np.array([a]))[4])
    return actions, infos


@pytest.mark.parametrize("noise", [False, True])
def test_replay_reproduces_the_env(tmp_path: Path, noise: bool) -> None:
    """The env's own commands, replayed open loop, give its trajectory exactly.

    With ``--noise --seed k`` the sensor noise is the env's ``reset(options={"noise_seed": k})``
    stream (the same draws in the same order), so even the measured values agree.
    """
    n = 5000  # more than the env's 4096-row noise block
    plant = {} if noise else {"pressure_noise": 0.0, "position_noise": 0.0}
    cfg = config_file(tmp_path, plant)
    actions, infos = _env_run(n, 7 if noise else None, cfg)
    t = np.arange(n + 1) * DT
    u = np.concatenate([actions.astype(np.float64) * UMAX, [0.0]])
    inp = write_csv(tmp_path / "cmd.csv", "t_s,u_m", [[f"{ti:.4f}", ui] for ti, ui in zip(t, u, strict=True)])
    out = tmp_path / "states.csv"
    args = ["--config", str(cfg), "--input", str(inp), "--output", str(out)]
    if noise:
        args += ["--noise", "--seed", "7"]
    assert simulate(*args) == 0
    s = read_out(out)
    for col, key in (("p_left_Pa", "p_left"), ("p_right_Pa", "p_right"), ("x_m", "x"), ("v_m_s", "v"),
                     ("p_left_measured_Pa", "p_left_measured"), ("x_measured_m", "x_measured"),
                     ("v_filtered_m_s", "v_filtered"), ("spool_m", "spool"), ("alpha", "alpha"),
                     ("force_measured_N", "force_measured"), ("force_N", "force_true")):
        want = np.array([i[key] for i in infos])
        np.testing.assert_allclose(s[col], want, rtol=1e-10, atol=1e-10, err_msg=col)
    assert np.ptp(s["x_m"]) > 0.01  # the piston moved


def test_volts_and_metres_agree(tmp_path: Path) -> None:
    t = np.arange(400) * DT
    volts = 5.0 + 4.0 * np.sin(2 * np.pi * 20 * t)
    metres = (volts - 5.0) / 5.0 * UMAX
    a = write_csv(tmp_path / "v.csv", "t_s,u_V", [[f"{x:.4f}", v] for x, v in zip(t, volts, strict=True)])
    b = write_csv(tmp_path / "m.csv", "t_s,u_m", [[f"{x:.4f}", m] for x, m in zip(t, metres, strict=True)])
    assert simulate("--input", str(a), "--output", str(tmp_path / "a.csv")) == 0
    assert simulate("--input", str(b), "--output", str(tmp_path / "b.csv")) == 0
    sa, sb = read_out(tmp_path / "a.csv"), read_out(tmp_path / "b.csv")
    for col in R.OUTPUT_COLUMNS:
        np.testing.assert_allclose(sa[col], sb[col], rtol=1e-9, atol=1e-12, err_msg=col)
    np.testing.assert_allclose(sa["spool_command_V"], volts, rtol=1e-10)


def test_zero_order_hold_over_coarse_samples(tmp_path: Path) -> None:
    """A 1 ms log equals a 100 us log that repeats each command ten times (at the 1 ms rows)."""
    rng = np.random.default_rng(0)
    cmds = rng.uniform(1.0, 9.0, 50)
    coarse = write_csv(tmp_path / "c.csv", "t_s,u_V",
                       [[f"{k * 1e-3:.4f}", v] for k, v in enumerate(cmds)])
    fine = write_csv(tmp_path / "f.csv", "t_s,u_V",
                     [[f"{k * 1e-4:.4f}", cmds[k // 10]] for k in range(491)])
    assert simulate("--input", str(coarse), "--output", str(tmp_path / "co.csv")) == 0
    assert simulate("--input", str(fine), "--output", str(tmp_path / "fo.csv")) == 0
    co, fo = read_out(tmp_path / "co.csv"), read_out(tmp_path / "fo.csv")
    assert len(co["t_s"]) == 50 and len(fo["t_s"]) == 491
    for col in ("p_left_Pa", "p_right_Pa", "x_m", "v_filtered_m_s", "spool_m"):
        np.testing.assert_allclose(co[col], fo[col][::10], rtol=1e-10, atol=1e-12, err_msg=col)


def test_logged_load_force(tmp_path: Path) -> None:
    """A logged constant load equals load_mode 'force' with that offset; spring mode refuses."""
    t = np.arange(2000) * DT
    inp = write_csv(tmp_path / "l.csv", "t_s,u_V,load_force_N",
                    [[f"{x:.4f}", 6.0, 50.0] for x in t])
    cfg = str(config_file(tmp_path, {}))  # the PlantParams defaults
    assert simulate("--config", cfg, "--input", str(inp), "--output", str(tmp_path / "o.csv")) == 0
    s = read_out(tmp_path / "o.csv")
    np.testing.assert_array_equal(s["load_force_N"], 50.0)
    pp = PlantParams(load_mode="force", load_force_offset=50.0)
    p = pp.to_array()
    st = np.zeros(K.N_STATE)
    K.reset_state(st, p, 0.0, 0.0, 0.0)
    for _ in range(len(t) - 1):
        K.rk4_period(st, 0.2 * UMAX, p)
    assert s["x_m"][-1] == pytest.approx(st[K.S_X], rel=1e-12)
    assert s["p_left_Pa"][-1] == pytest.approx(st[K.S_PL], rel=1e-12)
    # the load changes the motion (the test is not vacuous)
    assert simulate("--config", cfg, "--input", str(write_csv(tmp_path / "n.csv", "t_s,u_V", [[f"{x:.4f}", 6.0] for x in t])),
                    "--output", str(tmp_path / "n_o.csv")) == 0
    assert abs(read_out(tmp_path / "n_o.csv")["x_m"][-1] - s["x_m"][-1]) > 1e-3
    spring = config_file(tmp_path, {"load_mode": "spring"}, "spring.yaml")
    with pytest.raises(R.ConfigError, match="load_mode"):
        R.main(_ns(config=str(spring), input=inp, output=tmp_path / "s.csv"))


def _ns(**kw: object) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    R.add_arguments(parser)
    argv = []
    for k, v in kw.items():
        if v is True:
            argv.append(f"--{k}")
        else:
            argv += [f"--{k}", str(v)]
    return parser.parse_args(argv)


def test_comments_extra_columns_and_overrides(tmp_path: Path) -> None:
    inp = write_csv(tmp_path / "c.csv", "t_s, p_meas_Pa, u_V",
                    [[f"{k * 1e-4:.4f}", 1e5, 5.0] for k in range(20)], comment="# rig log 2026-01-01")
    out = tmp_path / "o.csv"
    assert simulate("--input", str(inp), "--output", str(out), "--set", "initial_pressure_left=200000",
                    "--set", "valve_order=1", "--set", "initial_position=0.1") == 0
    s = read_out(out)
    assert s["p_left_Pa"][0] == 2e5 and s["x_m"][0] == 0.1
    assert list(s) == list(R.OUTPUT_COLUMNS)


def test_noise_seed_changes_only_the_measurements(tmp_path: Path) -> None:
    inp = write_csv(tmp_path / "c.csv", "t_s,u_V", [[f"{k * 1e-4:.4f}", 7.0] for k in range(300)])
    outs = []
    for i, extra in enumerate((["--noise", "--seed", "1"], ["--noise", "--seed", "1"], ["--noise", "--seed", "2"])):
        out = tmp_path / f"o{i}.csv"
        assert simulate("--input", str(inp), "--output", str(out), *extra) == 0
        outs.append(read_out(out))
    np.testing.assert_array_equal(outs[0]["p_left_measured_Pa"], outs[1]["p_left_measured_Pa"])
    assert not np.array_equal(outs[0]["p_left_measured_Pa"], outs[2]["p_left_measured_Pa"])
    np.testing.assert_array_equal(outs[0]["p_left_Pa"], outs[2]["p_left_Pa"])  # open loop: same plant


# ---------------------------------------------------------------------------------------
# refused input


_GOOD = [["0.0000", 5.0], ["0.0001", 6.0], ["0.0002", 4.0]]


@pytest.mark.parametrize("header,rows,match", [
    ("time,u_V", _GOOD, "missing column 't_s'"),
    ("t_s,volts", _GOOD, "exactly one command column"),
    ("t_s,u_V,u_m", [r + [0.0] for r in _GOOD], "found both"),
    ("t_s,u_V,u_V", [r + [1.0] for r in _GOOD], "duplicate"),
    ("t_s,u_V", [["0.0000", 5.0], ["0.0001", "abc"], ["0.0002", 4.0]], r"line 3, column 'u_V': 'abc' is not a number"),
    ("t_s,u_V", [["0.0000", 5.0], ["0.0001", "nan"], ["0.0002", 4.0]], r"line 3, column 'u_V': 'nan' is not finite"),
    ("t_s,u_V", [["0.0000", 5.0], ["inf", 5.0]], r"column 't_s': 'inf' is not finite"),
    ("t_s,u_V,load_force_N", [["0.0000", 5.0, 1.0], ["0.0001", 5.0, "NaN"]], "load_force_N"),
    ("t_s,u_V", [["0.0000", 5.0], ["0.0002", 5.0], ["0.0001", 5.0]], r"line 4: t_s=0.0001 s does not come after"),
    ("t_s,u_V", [["0.0000", 5.0], ["0.0001", 5.0], ["0.0001", 5.0]], "increase strictly"),
    ("t_s,u_V", [["0.0000", 5.0], ["0.00015", 5.0]], "off the grid"),
    ("t_s,u_V", [["0.0000", 5.0]], "at least two data rows"),
    ("t_s,u_V", [], "at least two data rows"),
    ("t_s,u_V", [["0.0000", 5.0, 3.0], ["0.0001", 5.0]], "line 2: 3 fields"),
])
def test_bad_csv_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], header: str,
                         rows: list, match: str) -> None:
    inp = write_csv(tmp_path / "bad.csv", header, rows)
    with pytest.raises(R.ReplayInputError, match=match):
        R.read_commands(inp, PlantParams())
    out = tmp_path / "o.csv"
    assert simulate("--input", str(inp), "--output", str(out)) == 2
    err = capsys.readouterr().err
    assert "simulate: error:" in err and str(inp) in err
    assert not out.exists()


def test_empty_and_missing_files(tmp_path: Path) -> None:
    empty = tmp_path / "empty.csv"
    empty.write_text("# only a comment\n\n")
    with pytest.raises(R.ReplayInputError, match="empty file"):
        R.read_commands(empty, PlantParams())
    with pytest.raises(R.ReplayInputError, match="no such file"):
        R.read_commands(tmp_path / "nope.csv", PlantParams())


def test_out_of_range_commands_are_clipped_with_a_warning(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    inp = write_csv(tmp_path / "c.csv", "t_s,u_V", [["0.0000", 5.0], ["0.0001", 10.02], ["0.0002", -1.0],
                                                    ["0.0003", 10.0]])
    with pytest.warns(R.ReplayWarning, match=r"2 command\(s\) outside the valve range \[0.0, 10.0\] V"):
        log = R.read_commands(inp, PlantParams())
    np.testing.assert_array_equal(log.clipped, [False, True, True, False])
    np.testing.assert_allclose(log.u, [0.0, UMAX, -UMAX, UMAX])
    out = tmp_path / "o.csv"
    assert simulate("--input", str(inp), "--output", str(out)) == 0
    err = capsys.readouterr().err
    assert err.startswith("warning: ") and "2 command(s) outside" in err and "line 3: 10.02" in err
    s = read_out(out)
    np.testing.assert_array_equal(s["command_clipped"], [0, 1, 1, 0])
    np.testing.assert_allclose(s["spool_command_V"], [5.0, 10.0, 0.0, 10.0])
    # --strict refuses instead
    assert simulate("--input", str(inp), "--output", str(tmp_path / "s.csv"), "--strict") == 2
    assert "outside the valve range" in capsys.readouterr().err
    # metres: the range is +-u_max
    inp_m = write_csv(tmp_path / "m.csv", "t_s,u_m", [["0.0000", 0.0], ["0.0001", 0.0025]])
    with pytest.warns(R.ReplayWarning, match="1 command"):
        assert R.read_commands(inp_m, PlantParams()).u[1] == UMAX


def test_grid_tolerance_accepts_printed_times(tmp_path: Path) -> None:
    """Times printed with 6 decimals (1 us jitter = 1 % of a period) are accepted and rounded."""
    t = np.arange(30) * DT + np.where(np.arange(30) % 2, 1e-6, -1e-6)
    t[0] = 0.0
    inp = write_csv(tmp_path / "c.csv", "t_s,u_V", [[f"{x:.6f}", 5.5] for x in t])
    log = R.read_commands(inp, PlantParams())
    np.testing.assert_array_equal(log.periods, np.arange(30))


def test_bad_overrides(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    inp = write_csv(tmp_path / "c.csv", "t_s,u_V", _GOOD)
    for bad, msg in (("mass", "NAME=VALUE"), ("mas=1", "unknown plant parameter"),
                     ("mass=heavy", "not a number"), ("substeps=2.5", "integer"), ("mass=-1", "mass")):
        assert simulate("--input", str(inp), "--output", str(tmp_path / "o.csv"), "--set", bad) == 2
        assert msg in capsys.readouterr().err


# ---------------------------------------------------------------------------------------
# output safety


def test_output_written_atomically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "states.csv"
    out.write_text("precious earlier result\n")
    # a bad input: the old file is untouched
    bad = write_csv(tmp_path / "bad.csv", "t_s,u_V", [["0.0000", 5.0], ["0.0000", 5.0]])
    assert simulate("--input", str(bad), "--output", str(out)) == 2
    assert out.read_text() == "precious earlier result\n"
    # a crash in the middle of writing: the old file is untouched, no temporary file left
    good = write_csv(tmp_path / "good.csv", "t_s,u_V", _GOOD)

    def crash(fh: object, *a: object, **k: object) -> None:
        fh.write("t_s,half a line")  # type: ignore[attr-defined]
        raise OSError("disk full")

    monkeypatch.setattr(R.np, "savetxt", crash)
    with pytest.raises(OSError, match="disk full"):
        R.main(_ns(input=good, output=out))
    monkeypatch.undo()
    assert out.read_text() == "precious earlier result\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "good.csv", "states.csv"]
    # a good run replaces it
    assert simulate("--input", str(good), "--output", str(out)) == 0
    assert out.read_text().startswith(",".join(R.OUTPUT_COLUMNS))


def test_output_may_not_be_the_input_or_in_a_missing_directory(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    inp = write_csv(tmp_path / "c.csv", "t_s,u_V", _GOOD)
    before = inp.read_text()
    assert simulate("--input", str(inp), "--output", str(inp)) == 2
    assert "is the input file" in capsys.readouterr().err
    assert inp.read_text() == before
    assert simulate("--input", str(inp), "--output", str(tmp_path / "no" / "dir" / "o.csv")) == 2
    assert "does not exist" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------
# documentation and the real command line


def test_every_output_column_is_documented() -> None:
    doc = R.__doc__ or ""
    model_md = (ROOT / "docs" / "model.md").read_text()
    for col in R.OUTPUT_COLUMNS:
        assert f"``{col}``" in doc, col
        assert f"`{col}`" in model_md, col
    for col in (R.TIME_COLUMN, R.VOLT_COLUMN, R.METRE_COLUMN, R.LOAD_COLUMN):
        assert f"``{col}``" in doc and f"`{col}`" in model_md


def test_console_command_end_to_end(tmp_path: Path) -> None:
    inp = write_csv(tmp_path / "c.csv", "t_s,u_V", [[f"{k * 1e-4:.4f}", 7.5] for k in range(100)])
    out = tmp_path / "o.csv"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    run = subprocess.run([sys.executable, "-m", "pneumatic_env.cli", "simulate", "--config", "paper_rig",
                          "--input", str(inp), "--output", str(out)], capture_output=True, text=True,
                         env=env, timeout=120, check=False)
    assert run.returncode == 0, run.stderr
    assert "100 rows" in run.stdout
    assert read_out(out)["p_left_Pa"][-1] > 354.5e3  # 7.5 V fills the left chamber
    bad = subprocess.run([sys.executable, "-m", "pneumatic_env.cli", "simulate", "--input",
                          str(tmp_path / "missing.csv"), "--output", str(out)], capture_output=True,
                         text=True, env=env, timeout=120, check=False)
    assert bad.returncode == 2 and "no such file" in bad.stderr
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read_out(out)["t_s"][-1] == pytest.approx(99e-4)
