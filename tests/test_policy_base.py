"""A policy's base follows the preset: the policy file records the base it was trained on, and
a policy whose file says so runs on the preset's own tuned gains (the benchmark reports both).
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import pytest
import yaml

from agents.config import base_gains_of, base_record, env_kwargs_of, load_train_config
from agents.policy import load_policy
from evaluation.benchmark.schema import _policy_base_info
from pneumatic_env.config import preset_path
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal, preset_base
from pneumatic_env.controllers.tuned import tuned_path
from pneumatic_env.exceptions import ConfigError


def _tuned_gains(preset: str) -> dict:
    return yaml.safe_load(tuned_path(preset, True).read_text())["gains"]


def test_tuned_base_gains_come_from_the_training_presets_file() -> None:
    cfg = load_train_config("residual_anticipate")
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, base_gains="tuned_adaptive", base_follows_preset=True))
    gains, file = base_gains_of(cfg)
    assert file == "design1_adaptive_wide_geometry.yaml"
    assert gains["K"] == _tuned_gains("wide_geometry")["K"] and gains["adaptive"] is True
    rec = base_record(cfg)
    assert rec["controller"] == "design1_adaptive" and rec["tuned_file"].endswith(file)
    assert rec["preset"] == "wide_geometry" and rec["follows_preset"] is True
    assert env_kwargs_of(cfg)["base"]["K"] == gains["K"]
    with pytest.raises(ConfigError, match="base_gains"):
        base_gains_of(dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, base_gains="best")))


def test_a_policy_whose_base_follows_the_preset_runs_on_its_tuned_gains() -> None:
    pol = load_policy("policies/residual_anticipate")
    nom = nominal_model("second_rig")
    pol.meta["base"] = {"controller": "design1_adaptive", "gains": pol.env_kwargs["base"], "follows_preset": False}
    own, _ = preset_base(pol, preset_path("second_rig"), nom)
    assert list(own.K) == pol.env_kwargs["base"]["K"]  # a file that does not follow: its training gains
    pol.meta["base"] = {"controller": "design1_adaptive", "gains": pol.env_kwargs["base"], "follows_preset": True}
    follow, file = preset_base(pol, preset_path("second_rig"), nom)
    want = _tuned_gains("second_rig")
    assert file == "design1_adaptive_second_rig.yaml" and list(follow.K) == list(want["K"])
    assert follow.kappa_rel == want["kappa_rel"] and follow.adaptive
    assert list(follow.K) != list(own.K)  # the test can tell the two apart
    run = policy_on_nominal(pol, nom, preset_path("second_rig"))
    assert list(run.env_kwargs["base"].K) == list(want["K"])
    # the benchmark's results name both: what it runs on here and what it was trained on
    info = _policy_base_info(pol, SimpleNamespace(preset_path=preset_path("second_rig"), nominal=nom))
    assert info["gains_from"] == "configs/tuned/design1_adaptive_second_rig.yaml"
    assert info["trained_on"]["follows_preset"] is True
    # a preset without a tuned file keeps the policy's gains, and says so
    base, file = preset_base(pol, preset_path("wide"), nominal_model("wide"))
    assert file is None and list(base.K) == list(own.K)
    info = _policy_base_info(pol, SimpleNamespace(preset_path=preset_path("wide"), nominal=nominal_model("wide")))
    assert "follows the preset, but the preset has no tuned gains file" in info["gains_from"]


def test_gains_from_names_the_file_read_for_a_users_preset(tmp_path) -> None:
    """A preset outside the package reads ``<its folder>/tuned/``: results name that file."""
    import shutil

    pol = load_policy("policies/residual_anticipate")
    own = tmp_path / "my_rig.yaml"
    shutil.copy(preset_path("second_rig"), own)
    (tmp_path / "tuned").mkdir()
    shutil.copy(preset_path("second_rig").parent / "tuned" / "design1_adaptive_second_rig.yaml",
                tmp_path / "tuned" / "design1_adaptive_my_rig.yaml")
    info = _policy_base_info(pol, SimpleNamespace(preset_path=own, nominal=nominal_model(own)))
    assert info["gains_from"] == str(tmp_path / "tuned" / "design1_adaptive_my_rig.yaml")


def test_benchmark_policy_base_flag(tmp_path) -> None:
    """The shipped policy's file says its base follows the preset, so the default runs it on the
    preset's tuned gains; ``--policy-base trained`` keeps its training gains; ``preset`` follows.
    """
    import argparse

    from evaluation.benchmark.cli import add_arguments
    from evaluation.benchmark.plan import prepare

    def plan(*extra: str):
        p = argparse.ArgumentParser()
        add_arguments(p)
        out = tmp_path / f"o{len(list(tmp_path.iterdir()))}"
        return prepare(p.parse_args(["--preset", "second_rig", "--policy", "residual_anticipate", "--controllers",
                                     "design1", "-o", str(out), *extra]))

    default = plan()
    assert default.policy.meta["base"]["follows_preset"] is True
    base, file = preset_base(default.policy, default.preset_path, default.nominal)
    assert file == "design1_adaptive_second_rig.yaml" and list(base.K) == list(_tuned_gains("second_rig")["K"])
    trained = plan("--policy-base", "trained")
    base, file = preset_base(trained.policy, trained.preset_path, trained.nominal)
    assert file is None and list(base.K) == trained.policy.env_kwargs["base"]["K"]
    follow = plan("--policy-base", "preset")
    assert follow.policy.meta["base"]["follows_preset"] is True
    base, file = preset_base(follow.policy, follow.preset_path, follow.nominal)
    assert file == "design1_adaptive_second_rig.yaml"
    assert plan("--policy-base", "trained").policy.meta["base"]["follows_preset"] is False


def test_the_shipped_policy_records_its_training_base_and_follows_the_preset() -> None:
    """The shipped file names the base it was trained on (design1_adaptive, the wide_geometry
    tuned gains) and runs, on any preset with tuned gains, on that preset's own.
    """
    pol = load_policy("policies/residual_anticipate")
    rec = pol.meta["base"]
    assert rec["controller"] == "design1_adaptive" and rec["preset"] == "wide_geometry"
    assert rec["gains"]["K"] == _tuned_gains("wide_geometry")["K"] == pol.env_kwargs["base"]["K"]
    assert rec["follows_preset"] is True
    for preset in ("paper_rig", "second_rig", "wide_full"):
        base, file = preset_base(pol, preset_path(preset), nominal_model(preset))
        assert file == f"design1_adaptive_{preset}.yaml" and list(base.K) == list(_tuned_gains(preset)["K"])
