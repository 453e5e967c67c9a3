"""``env.nominal_follows``: a base controller's nominal model that takes each drawn rig's
datasheet geometry (configs/wide_geometry.yaml), in the single env, the vector env, the
benchmark's classical and policy rows, and never silently on another preset.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from agents.evaluate import policy_logs
from evaluation.benchmark.run import run_classical, run_policy
from evaluation.scenarios import PAPER_SCENARIOS
from pneumatic_env.config import FOLLOWABLE, config_from_dict, follow_indices, load_config
from pneumatic_env.controllers.factory import make_controllers
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.residual import ResidualForceEnv, ResidualForceVectorEnv
from tests.test_residual_gain import _policy

FOLLOW = ["area_left", "area_right", "supply_pressure", "port_width"]
BLOCK = {"plant": {}, "randomize": {"area_left": [4.5e-4, 9e-4], "area_right": [4.5e-4, 9e-4],
                                    "supply_pressure": [5e5, 7.5e5], "port_width": [0.004, 0.011],
                                    "beta": [0.3, 1.2], "dead_volume_left": [1e-5, 4e-5]},
         "env": {"nominal_follows": FOLLOW}}


@pytest.mark.parametrize("bad, word", [(["beta"], "cannot follow"), (["dead_volume_left"], "cannot follow"),
                                       (["area_left", "area_left"], "repeated"), ([3], "names"),
                                       (["no_such"], "cannot follow")])
def test_nominal_follows_is_checked(bad: list, word: str) -> None:
    with pytest.raises(ConfigError, match=word):
        config_from_dict({"env": {"nominal_follows": bad}})


def test_the_model_takes_the_drawn_geometry_and_keeps_the_rest() -> None:
    cfg = config_from_dict(BLOCK)
    fi = follow_indices(cfg.nominal_follows)
    env = ResidualForceEnv(config=cfg, residual_space="gain", residual_scale=10.0)
    pn0 = env.base_controller.arrays()[0]
    for seed in (3, 4):
        env.reset(seed=seed)
        assert np.array_equal(env._pn[fi], env._p[fi])
        assert env.plant.area_left != PlantParams().area_left
        rest = np.setdiff1d(np.arange(pn0.size), fi)
        assert np.array_equal(env._pn[rest], pn0[rest])  # alpha_n, beta_n, dead volumes: the model's
    # the vector env's sub-env i is the single env reset with seed s + i, model included
    venv = ResidualForceVectorEnv(num_envs=3, config=cfg, residual_space="gain", residual_scale=10.0)
    venv.reset(seed=3)
    env.reset(seed=4)
    assert np.array_equal(venv._pn[1], env._pn)
    assert np.array_equal(venv._p[1], env._p)


def test_without_follows_the_model_stays_fixed() -> None:
    env = ResidualForceEnv(config={**BLOCK, "env": {}}, residual_space="gain", residual_scale=10.0)
    pn0 = env.base_controller.arrays()[0]
    env.reset(seed=3)
    assert np.array_equal(env._pn, pn0)
    assert not np.array_equal(env._p[follow_indices(tuple(FOLLOW))], pn0[follow_indices(tuple(FOLLOW))])


def test_following_equals_building_design1_on_the_rigs_geometry() -> None:
    """A classical row with ``follow`` = Design 1 constructed on a model with that rig's geometry."""
    base = PlantParams()
    rig = base.replace(area_left=8.0e-4, area_right=7.0e-4, supply_pressure=7.0e5, port_width=0.009, beta=0.5)
    sc = [s for s in PAPER_SCENARIOS if s.id in ("sine_90N_1Hz", "tooth_90N_1Hz")]
    followed = run_classical(make_controllers(["design1"], base), sc, [rig], [11], duration=0.6, t_start=0.1,
                             follow=FOLLOW)
    model = rig.replace(beta=base.beta, dead_volume_left=base.dead_volume_left)
    built = run_classical(make_controllers(["design1"], model), sc, [rig], [11], duration=0.6, t_start=0.1)
    fixed = run_classical(make_controllers(["design1"], base), sc, [rig], [11], duration=0.6, t_start=0.1)
    assert np.array_equal(followed.rms, built.rms) and np.array_equal(followed.peak, built.peak)
    assert not np.allclose(followed.rms, fixed.rms, rtol=0.05)  # the wrong model is visibly different


def test_policy_rows_follow_only_when_told() -> None:
    pol = _policy(bias=0.2)
    base = PlantParams()
    rig = base.replace(area_left=8.0e-4, area_right=8.0e-4, port_width=0.009)
    ref = [Reference("sine", 60.0, 2.0)]
    a = policy_logs(pol, [rig], ref, [5], duration=0.3, nominal=base, follow=FOLLOW)
    b = policy_logs(pol, [rig], ref, [5], duration=0.3, nominal=base.replace(area_left=8.0e-4, area_right=8.0e-4,
                                                                              port_width=0.009))
    c = policy_logs(pol, [rig], ref, [5], duration=0.3, nominal=base)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    sc = [s for s in PAPER_SCENARIOS if s.id == "sine_90N_1Hz"]
    r = run_policy(pol, sc, [rig], [5], duration=0.4, t_start=0.1, follow=FOLLOW)
    assert np.isfinite(r.rms).all()


def test_a_policy_run_on_a_preset_uses_the_presets_model_not_the_draws() -> None:
    """policy_on_nominal drops the training preset's follows: on second_rig its nominal block rules."""
    pol = _policy()
    kw = dict(pol.env_kwargs)
    kw["config"] = {**kw["config"], "env": {**kw["config"]["env"], "nominal_follows": FOLLOW}}
    pol = dataclasses.replace(pol, env_kwargs=kw)
    nom = nominal_model("second_rig")
    run = policy_on_nominal(pol, nom)
    assert "nominal_follows" not in run.env_kwargs["config"]["env"]
    assert pol.env_kwargs["config"]["env"]["nominal_follows"] == FOLLOW  # the loaded policy is untouched


def test_the_training_preset_loads_and_follows_only_datasheet_fields() -> None:
    cfg = load_config("wide_geometry")
    assert set(cfg.nominal_follows) <= set(FOLLOWABLE)
    assert set(cfg.nominal_follows) <= set(cfg.randomize)
    assert "dead_volume_left" not in cfg.nominal_follows and "beta" not in cfg.nominal_follows


def test_ray_engine_refuses_a_following_preset(tmp_path) -> None:
    import argparse

    from evaluation.benchmark.cli import add_arguments
    from evaluation.benchmark.plan import prepare

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--preset", "wide_geometry", "--plants", "1", "--engine", "ray",
                              "--output", str(tmp_path / "o"), "--no-progress"])
    with pytest.raises(ConfigError, match="nominal_follows"):
        prepare(args)
    assert not (tmp_path / "o").exists()  # refused before any output


def test_overlapping_friction_ranges_are_refused_at_load() -> None:
    """Found while building wide_geometry: ranges whose corners are valid plants but whose mixed
    draws are not (static < Coulomb friction) failed at the first reset, not at load.
    """
    with pytest.raises(ConfigError, match="static >= coulomb"):
        config_from_dict({"randomize": {"static_friction": [45.0, 100.0], "coulomb_friction": [25.0, 70.0]}})
    with pytest.raises(ConfigError, match="static >= coulomb"):
        config_from_dict({"plant": {"static_friction": 50.0}, "randomize": {"coulomb_friction": [25.0, 55.0]}})
    config_from_dict({"randomize": {"static_friction": [60.0, 110.0], "coulomb_friction": [25.0, 60.0]}})
