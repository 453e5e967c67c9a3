"""One nominal model: a preset's ``nominal:`` block is part of the loaded config, and every
place that builds a base controller from a config takes the model from there.

Each builder runs on ``second_rig`` (beta_n 0.85 and 2.5e-5 m^3 dead volumes in its block,
where its plant block has the true beta and dead volumes) and must give the controller arrays
of :func:`pneumatic_env.controllers.nominal.nominal_model` of that preset.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import pneumatic_env  # noqa: F401  (registers the ids)
from agents.config import config_from_mapping, env_kwargs_of
from agents.policy import make_residual_env
from evaluation.benchmark.cli import add_arguments
from evaluation.benchmark.plan import prepare
from pneumatic_env.config import config_from_dict, load_config
from pneumatic_env.controllers.factory import controller_state, make_controllers
from pneumatic_env.controllers.nominal import nominal_model
from pneumatic_env.env import make_config
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.position import PneumaticPositionEnv, PositionConfig
from pneumatic_env.residual import ResidualForceEnv, ResidualForceVectorEnv

ROOT = Path(__file__).resolve().parents[1]
PRESET = "second_rig"


def _block() -> dict:
    return yaml.safe_load((ROOT / "configs" / f"{PRESET}.yaml").read_text())["nominal"]


def _same(design, want) -> None:
    pn, c = design.arrays()
    np.testing.assert_array_equal(pn, want[0])
    np.testing.assert_array_equal(c, want[1])


@pytest.fixture(scope="module")
def want() -> tuple[np.ndarray, np.ndarray]:
    model = nominal_model(PRESET)
    block = _block()
    assert model.beta_n == block["beta"] == 0.85
    assert model.plant.dead_volume_left == block["dead_volume_left"]
    assert load_config(PRESET).plant.beta != 0.85  # the true plant differs: the test can fail
    return model.design1().arrays()


def test_the_block_is_part_of_the_loaded_config() -> None:
    cfg = load_config(PRESET)
    assert cfg.nominal == _block()
    assert nominal_model(cfg).plant == nominal_model(PRESET).plant


def test_residual_env_vector_env_and_gym_make(want) -> None:
    _same(ResidualForceEnv(config=PRESET).base_controller, want)
    _same(ResidualForceVectorEnv(2, config=PRESET).base_controller, want)
    env = gym.make("PneumaticForceResidual-v0", config=PRESET)
    _same(env.unwrapped.base_controller, want)
    env.close()


def test_training_env_and_its_validation_rows(want) -> None:
    cfg = config_from_mapping({"env": {"config": PRESET}, "total_timesteps": 64})
    kw = env_kwargs_of(cfg)
    assert kw["config"]["nominal"] == _block()  # the saved policy carries the block
    _same(make_residual_env(kw).unwrapped.base_controller, want)
    # the validation callback's base rows: nominal_model of the policy's config block
    _same(nominal_model(make_config(kw["config"])).design1(), want)


def test_benchmark_plan(want, tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    plan = prepare(parser.parse_args(["--preset", PRESET, "-o", str(tmp_path / "b"), "--no-figures"]))
    _same(make_controllers(["design1"], plan.nominal)["design1"], want)


def test_hardware_loop_and_position_env(want) -> None:
    cfg = load_config(PRESET)
    _same(controller_state("design1", cfg.plant, nominal=cfg.nominal).design, want)
    pos = PneumaticPositionEnv(config=PositionConfig(base=cfg), base="cascade")
    _same(pos.base_controller.inner, want)


def test_a_bad_block_is_refused_on_load(tmp_path: Path) -> None:
    p = tmp_path / "rig.yaml"
    p.write_text("default: {plant: {}}\nnominal: {area_lft: 1.0e-3}\n")
    with pytest.raises(ConfigError, match="area_lft"):
        load_config(p)
    with pytest.raises(ConfigError, match="nominal"):
        config_from_dict({"nominal": {"beta": -1.0}})
    with pytest.raises(ConfigError, match="nominal"):
        dataclasses.replace(load_config(PRESET), nominal=[1, 2])
