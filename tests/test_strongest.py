"""The strongest classical row with a policy's information, the policy's base row, and their verdict rules."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from evaluation.benchmark.plan import _default_controllers
from evaluation.strongest import (
    BASE_ID,
    NO_PREVIEW_ROWS,
    PREVIEW_ROWS,
    candidate_rows,
    default_rows,
    observation_has_preview,
    policy_has_preview,
    strongest_row,
)
from evaluation.verdict import Rules, format_verdict, policy_verdict
from pneumatic_env import cli
from pneumatic_env.config import load_config


def _rows(spec: dict[str, dict[str, tuple[float, float, float]]]) -> list[dict]:
    """scenario -> controller -> (rms_mean, peak_mean, peak_worst) as benchmark rows."""
    return [{"scenario": s, "controller": c, "rms_mean": v[0], "peak_mean": v[1], "peak_worst": v[2]}
            for s, d in spec.items() for c, v in d.items()]


def _checks(v: dict) -> dict[str, bool | None]:
    return {c["name"]: c["passed"] for c in v["checks"]}


def _policy(tmp_path: Path, **env: object):
    """A saved zero-residual policy on Design 1; ``env`` entries go into its config's env block."""
    policy_mod = pytest.importorskip("agents.policy")
    block = policy_mod.config_block(load_config("paper_rig"))
    block["env"] = {**block.get("env", {}), **env}
    kw = {"config": block, "base": "design1", "residual_scale": 0.2, "agent_period": 1e-3}
    n_obs = policy_mod.make_residual_env(kw).observation_space.shape[0]
    pol = policy_mod.LoadedPolicy(env_kwargs=kw, feature_matrix=np.eye(n_obs), obs_mean=np.zeros(n_obs),
                                  obs_var=np.ones(n_obs), clip_obs=10.0, epsilon=1e-8,
                                  layers=[(np.zeros((1, n_obs)), np.zeros(1))])
    return policy_mod.save_policy(pol, tmp_path / "policy"), pol


def test_preview_is_read_from_the_observation_names(tmp_path: Path) -> None:
    assert not observation_has_preview(["force_ref", "force_ref_rate", "model_force_rate"])
    assert observation_has_preview(["force_ref", "force_ref_preview_1"])
    assert observation_has_preview(["force_ref", "next_jump", "next_jump_time"])
    _, plain = _policy(tmp_path)
    assert policy_has_preview(plain) is False
    _, jumps = _policy(tmp_path, jump_preview=0.02, jump_min=20.0)
    assert policy_has_preview(jumps) is True
    _, samples = _policy(tmp_path, preview_steps=3)
    assert policy_has_preview(samples) is True


def test_candidates_and_default_rows() -> None:
    assert candidate_rows(False) == NO_PREVIEW_ROWS and "design1_preview" not in NO_PREVIEW_ROWS
    assert set(NO_PREVIEW_ROWS) < set(PREVIEW_ROWS) and "design1_preview_ff" in PREVIEW_ROWS
    have = ["design1_tuned", "design1_adaptive", "design1_preview", "design1_preview_ff"]
    assert default_rows(True, have) == ["design1", *have, "design2"]
    assert default_rows(False, have) == ["design1", "design1_tuned", "design1_adaptive", "design2"]
    assert default_rows(True, []) == ["design1", "design2"]  # a preset without tuned gains


def test_benchmark_default_controllers_follow_the_policys_information() -> None:
    ns = argparse.Namespace(preset="paper_rig", policy="p")
    assert "design1_preview" in _default_controllers(ns, True).split(",")
    assert "design1_preview" not in _default_controllers(ns, False).split(",")
    assert _default_controllers(argparse.Namespace(preset="wide", policy="p"), True) == "design1,design2"
    assert _default_controllers(argparse.Namespace(preset="paper_rig", policy=None), True) == "design1,design2"


def test_strongest_row_is_the_lowest_mean_rms_on_every_scenario() -> None:
    rows = _rows({"a": {"design1": (2.0, 9, 9), "design1_adaptive": (1.0, 9, 9), "design1_preview": (0.5, 9, 9)},
                  "b": {"design1": (2.0, 9, 9), "design1_adaptive": (1.0, 9, 9), "design1_preview": (1.0, 9, 9)}})
    assert strongest_row(rows, PREVIEW_ROWS) == "design1_preview"
    assert strongest_row(rows, NO_PREVIEW_ROWS) == "design1_adaptive"
    # a candidate missing on one scenario does not compete; none at all gives None
    partial = [r for r in rows if not (r["controller"] == "design1_preview" and r["scenario"] == "b")]
    assert strongest_row(partial, PREVIEW_ROWS) == "design1_adaptive"
    assert strongest_row(rows, ("design1_tuned",)) is None
    # ties go to the earlier candidate
    tie = _rows({"a": {"design1": (1.0, 9, 9), "design1_adaptive": (1.0, 9, 9)}})
    assert strongest_row(tie, NO_PREVIEW_ROWS) == "design1"


def test_verdict_against_the_strongest_row_and_the_base() -> None:
    d1, st, ba = (2.0, 10.0, 11.0), (1.0, 6.0, 7.0), (1.5, 8.0, 9.0)
    spec = {"a": {"policy": (0.85, 5.0, 6.0), "design1": d1, "design1_preview": st, BASE_ID: ba}}
    v = policy_verdict(_rows(spec), strongest="design1_preview", base=BASE_ID)
    c = _checks(v)
    name = "mean rms >= 10% below the strongest classical row with the policy's information (design1_preview)"
    assert c[name] is True  # 15 % below design1_preview's 1.0 N
    assert v["overall"]["rms_change_vs_strongest"] == pytest.approx(-0.15)
    v = policy_verdict(_rows({"a": {**spec["a"], "policy": (0.95, 5.0, 6.0)}}), strongest="design1_preview",
                       base=BASE_ID)
    assert _checks(v)[name] is False and v["passed"] is False
    v = policy_verdict(_rows({"a": {**spec["a"], "policy": (0.89, 5.0, 6.0)}}), strongest="design1_preview",
                       base=BASE_ID)
    assert _checks(v)[name] is True
    text = format_verdict(v)
    assert "Strongest classical row with the policy's information: design1_preview 1.000 N" in text
    assert "policy_base" in text and "d rms vs base" in text


def test_verdict_fails_rule_6_when_the_run_left_out_a_candidate() -> None:
    """The strongest row is measured among the rows run: a run without a buildable candidate
    (here design1_preview_ff) is not judged against a weaker one.
    """
    spec = {"a": {"policy": (0.85, 5.0, 6.0), "design1": (2.0, 10.0, 11.0), "design1_preview": (1.0, 6.0, 7.0),
                  BASE_ID: (1.5, 8.0, 9.0)}}
    name = "mean rms >= 10% below the strongest classical row with the policy's information (design1_preview)"
    assert _checks(policy_verdict(_rows(spec), strongest="design1_preview", base=BASE_ID))[name] is True
    v = policy_verdict(_rows(spec), strongest="design1_preview", base=BASE_ID, missing=["design1_preview_ff"])
    c = next(x for x in v["checks"] if x["name"] == name)
    assert c["passed"] is False and "design1_preview_ff" in c["detail"] and v["passed"] is False


def test_verdict_never_worse_than_the_base_row_by_row() -> None:
    d1 = (2.0, 10.0, 11.0)
    rms_name = "no row with a mean rms > 1% above the policy's own base (policy_base)"
    peak_name = "no row with a mean peak > 5% above the policy's own base (policy_base)"

    def verdict(p: tuple[float, float, float]) -> dict:
        return policy_verdict(_rows({"a": {"policy": (0.5, 4.0, 5.0), "design1": d1, BASE_ID: (0.5, 4.0, 5.0)},
                                     "b": {"policy": p, "design1": d1, BASE_ID: (1.0, 4.0, 5.0)}}),
                              Rules.for_rig(), base=BASE_ID)

    v = verdict((1.0099, 4.19, 5.0))
    assert _checks(v)[rms_name] is True and _checks(v)[peak_name] is True and v["passed"] is True
    v = verdict((1.0101, 4.0, 5.0))
    assert _checks(v)[rms_name] is False and v["failing_rows"] == ["b"]
    v = verdict((0.9, 4.21, 5.0))
    assert _checks(v)[peak_name] is False and _checks(v)[rms_name] is True
    # no base rows: named, not evaluated; without base= the rules are not part of the verdict
    v = policy_verdict(_rows({"a": {"policy": (0.5, 4.0, 5.0), "design1": d1}}), base=BASE_ID)
    assert _checks(v)[rms_name] is None
    v = policy_verdict(_rows({"a": {"policy": (0.5, 4.0, 5.0), "design1": d1}}))
    assert rms_name not in _checks(v) and v["controllers"]["base"] is None


def test_benchmark_policy_runs_its_base_and_names_the_strongest(tmp_path: Path) -> None:
    """--policy without --controllers: the candidate rows of its information, its base row; the
    zero residual equals its base (design1) exactly, and the verdict names the strongest row.
    """
    path, _ = _policy(tmp_path)
    out = tmp_path / "out"
    assert cli.main(["benchmark", "--output", str(out), "--preset", "paper_rig", "--plants", "1",
                     "--scenarios", "sine_90N_2Hz", "--duration", "1.5", "--no-figures", "--no-progress",
                     "--policy", str(path)]) == 0
    res = json.loads((out / "results.json").read_text())
    ctrl = {r["controller"]: r for r in res["rows"]}
    assert set(ctrl) == {"design1", "design1_tuned", "design1_adaptive", "design2", "policy", BASE_ID}
    assert ctrl[BASE_ID]["per_plant"]["rms"] == ctrl["design1"]["per_plant"]["rms"]
    assert ctrl["policy"]["rms_mean"] == pytest.approx(ctrl[BASE_ID]["rms_mean"], rel=1e-12)
    v = res["verdict"]
    best = min(NO_PREVIEW_ROWS, key=lambda c: ctrl[c]["rms_mean"])
    assert v["information"] == {"preview": False, "candidates": list(NO_PREVIEW_ROWS), "strongest": best,
                                "missing": []}
    assert v["controllers"]["strongest"] == best and v["controllers"]["base"] == BASE_ID
    assert "description" in res["controllers"][BASE_ID]
