"""Configuration: presets load, and every kind of bad value is refused with a ConfigError
that names it (unknown key, wrong type, physically impossible value)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest
import yaml

import pneumatic_env  # noqa: F401  (registers the ids)
from pneumatic_env.config import CONFIG_DIR, EnvConfig, config_from_dict, load_config
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PARAM_FIELDS, PlantParams, describe

ROOT = Path(__file__).resolve().parent.parent


def write(tmp_path: Path, block: Any, name: str = "c.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"default": block}))
    return path


# ---------------------------------------------------------------------------------------
# presets


_PRESETS = sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))


@pytest.mark.parametrize("name", _PRESETS)
def test_every_preset_loads_and_makes_an_env(name: str) -> None:
    cfg = load_config(name)
    assert isinstance(cfg, EnvConfig)
    env = gym.make("PneumaticForce-v0", config=name)
    env.reset(seed=0)


def test_paper_rig_is_the_table_2_plant() -> None:
    """Table 2 values everywhere; only the documented rig calibration differs from the defaults."""
    cfg = load_config("paper_rig")
    assert cfg.randomize == {}
    p = cfg.plant
    assert (p.stroke, p.area_left, p.supply_pressure, p.exhaust_pressure, p.mass) == (
        0.5, 4.9e-4, 608e3, 101e3, 0.326)
    assert (p.alpha, p.zeta, p.spool_max, p.port_width) == (1.1999, 1.3997, 0.002, 0.005)
    assert 0.075 <= p.beta <= 1.3297  # the rig's true beta, inside Table 2's interval
    calibrated = {"beta", "pressure_noise", "static_friction", "coulomb_friction", "viscous_friction"}
    default = PlantParams()
    changed = {f.name for f in dataclasses.fields(PlantParams) if getattr(p, f.name) != getattr(default, f.name)}
    assert changed == calibrated
    assert PlantParams().beta == 0.7023


def test_load_config_by_path_and_block(tmp_path: Path) -> None:
    path = tmp_path / "two.yaml"
    path.write_text(yaml.safe_dump({"default": {"plant": {"mass": 0.5}},
                                    "heavy": {"plant": {"mass": 5.0}, "env": {"frame_skip": 10}}}))
    assert load_config(path).plant.mass == 0.5
    heavy = load_config(str(path), block="heavy")
    assert heavy.plant.mass == 5.0 and heavy.frame_skip == 10


def test_yaml_numbers_with_exponent_and_integers(tmp_path: Path) -> None:
    """Signed exponents are floats; integer-valued floats are accepted for integer fields."""
    cfg = load_config(write(tmp_path, {"plant": {"lugre_stiffness": 5.0e4, "substeps": 8.0}}))
    assert cfg.plant.lugre_stiffness == 5e4 and cfg.plant.substeps == 8


# ---------------------------------------------------------------------------------------
# unknown keys


@pytest.mark.parametrize("block,match", [
    ({"reference": {"random_phase": "yes"}}, "random_phase"),
    ({"reference": {"step_time": "soon"}}, "step_time"),
    ({"reference": {"random_components": 2.5}}, "random_components"),
    ({"reference": {"chirp_f1": "3"}}, "chirp_f1"),
    ({"env": {"action_rate_penalty": "x"}}, "action_rate_penalty"),
    ({"randomize": [["mass", 0.3, 0.5]]}, "randomize"),
    ({"reference": {"offset": [1.0, "2"]}}, "offset"),
])
def test_wrong_type_reference_and_env_fields(block: dict, match: str) -> None:
    """Type errors in the reference/env blocks must be ConfigErrors naming the field."""
    try:
        config_from_dict(block)
    except ConfigError as exc:
        assert match in str(exc), str(exc)
        return
    pytest.fail(f"{block} accepted")


def test_config_error_is_a_value_error() -> None:
    assert issubclass(ConfigError, ValueError)


# ---------------------------------------------------------------------------------------
# parameter documentation


def test_every_field_has_a_unit_doc_and_source() -> None:
    for f in dataclasses.fields(PlantParams):
        assert f.metadata.get("unit"), f.name
        assert f.metadata.get("doc"), f.name
        assert f.metadata.get("source"), f.name
    table = describe()
    for name in PARAM_FIELDS:
        assert f"| `{name}` |" in table


def test_docs_model_md_carries_the_current_parameter_table() -> None:
    """docs/model.md pastes ``describe()``; regenerate it when a parameter changes."""
    text = (ROOT / "docs" / "model.md").read_text()
    assert describe() in text


def test_default_plant_round_trips_through_a_dict() -> None:
    d = PlantParams().to_dict()
    assert config_from_dict({"plant": d}).plant == PlantParams()
    assert PlantParams(**d) == PlantParams()
