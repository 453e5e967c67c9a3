"""Configuration: presets load, and every kind of bad value is refused.

Each refusal is a ConfigError that names the value: unknown key, wrong type, physically
impossible value.
"""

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
    ({"plant": {"mas": 1.0}}, "mas"),
    ({"env": {"frameskip": 2}}, "frameskip"),
    ({"reference": {"kind": ["sine"]}}, "kind"),
    ({"randomize": {"alpah": [1.0, 1.2]}}, "alpah"),
    ({"plants": {}}, "plants"),
])
def test_unknown_key(tmp_path: Path, block: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        load_config(write(tmp_path, block))


def test_unknown_keyword_argument() -> None:
    with pytest.raises(ConfigError, match="frameskip"):
        gym.make("PneumaticForce-v0", frameskip=2)
    with pytest.raises(ConfigError, match="stroek"):
        PlantParams().replace(stroek=1.0)
    with pytest.raises(TypeError):
        PlantParams(stroek=1.0)  # type: ignore[call-arg]


def test_missing_block_file_and_bad_yaml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file or preset"):
        load_config("no_such_preset")
    path = tmp_path / "noblock.yaml"
    path.write_text(yaml.safe_dump({"other": {}}))
    with pytest.raises(ConfigError, match="default"):
        load_config(path)
    bad = tmp_path / "bad.yaml"
    bad.write_text("default:\n  plant: {mass: [1, 2\n")
    with pytest.raises(ConfigError, match="YAML"):
        load_config(bad)
    notmap = tmp_path / "list.yaml"
    notmap.write_text(yaml.safe_dump({"default": {"plant": [1, 2]}}))
    with pytest.raises(ConfigError, match="plant"):
        load_config(notmap)


# ---------------------------------------------------------------------------------------
# wrong types


@pytest.mark.parametrize("block,match", [
    ({"plant": {"mass": "heavy"}}, "mass"),
    ({"plant": {"mass": True}}, "mass"),
    ({"plant": {"mass": [1.0]}}, "mass"),
    ({"plant": {"lugre_stiffness": "5.0e4"}}, "lugre_stiffness"),
    ({"plant": {"valve_order": 1.5}}, "valve_order"),
    ({"plant": {"substeps": "4"}}, "substeps"),
    ({"plant": {"load_mode": 3}}, "load_mode"),
    ({"plant": {"load_mode": "pendulum"}}, "load_mode"),
    ({"env": {"frame_skip": 1.5}}, "frame_skip"),
    ({"env": {"preview_steps": "2"}}, "preview_steps"),
    ({"env": {"force_scale": "big"}}, "force_scale"),
    ({"randomize": {"mass": [0.3, 0.5, 0.7]}}, "mass"),
    ({"randomize": {"mass": ["0.3", "0.5"]}}, "mass"),
    ({"randomize": {"mass": {"low": 0.3}}}, "mass"),
    ({"randomize": {"valve_order": [0, 2]}}, "valve_order"),
    ({"randomize": {"load_mode": ["free", "sometimes"]}}, "sometimes"),
    ({"reference": {"kinds": ["pulse"]}}, "pulse"),
    ({"reference": {"amplitude": "ninety"}}, "amplitude"),
])
def test_wrong_type(tmp_path: Path, block: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        load_config(write(tmp_path, block))


# ---------------------------------------------------------------------------------------
# physically impossible values


@pytest.mark.parametrize("kw,match", [
    ({"dead_volume_left": -1e-5}, "dead_volume_left"),
    ({"dead_volume_right": -1e-6}, "dead_volume_right"),
    ({"dead_volume_left": 0.0}, "dead volume"),
    ({"stroke": -0.5}, "stroke"),
    ({"area_left": 0.0}, "area_left"),
    ({"mass": 0.0}, "mass"),
    ({"supply_pressure": 101e3}, "supply_pressure"),
    ({"supply_pressure": 90e3, "initial_pressure_left": 95e3, "initial_pressure_right": 95e3},
     "supply_pressure"),
    ({"exhaust_pressure": -1.0}, "exhaust_pressure"),
    ({"alpha": 0.99}, "alpha"),
    ({"alpha": 1.4}, "alpha"),
    ({"alpha": 1.3, "zeta": 1.25}, "alpha"),
    ({"zeta": 1.0}, "zeta"),
    ({"beta": 0.0}, "beta"),
    ({"ambient_temperature": -10.0}, "ambient_temperature"),
    ({"static_friction": 30.0}, "static_friction"),
    ({"viscous_friction": -1.0}, "viscous_friction"),
    ({"stribeck_velocity": 0.0}, "stribeck_velocity"),
    ({"spool_max": 0.0}, "spool_max"),
    ({"valve_order": 3}, "valve_order"),
    ({"substeps": 0}, "substeps"),
    ({"control_period": 0.0}, "control_period"),
    ({"initial_position": 0.6}, "initial_position"),
    ({"initial_pressure_left": 700e3}, "initial_pressure_left"),
    ({"initial_pressure_right": 50e3}, "initial_pressure_right"),
    ({"load_mode": "motion", "motion_center": 0.45, "motion_amplitude": 0.1}, "imposed motion"),
    ({"pressure_noise": -1.0}, "pressure_noise"),
    ({"mass": math.nan}, "mass"),
    ({"supply_pressure": math.inf}, "supply_pressure"),
])
def test_physically_impossible_plant(tmp_path: Path, kw: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        PlantParams(**kw)
    with pytest.raises(ConfigError, match=match):
        gym.make("PneumaticForce-v0", **kw)
    if all(isinstance(v, int | float | str) and not (isinstance(v, float) and not math.isfinite(v))
           for v in kw.values()):
        with pytest.raises(ConfigError, match=match):
            load_config(write(tmp_path, {"plant": kw}))


@pytest.mark.parametrize("rand,match", [
    ({"alpha": [1.0, 1.5]}, "alpha"),
    ({"alpha": [0.9, 1.2]}, "alpha"),
    ({"mass": [0.5, 0.3]}, "low"),
    ({"dead_volume_left": [-1e-5, 1e-5]}, "dead"),
    ({"supply_pressure": [90e3, 700e3]}, "supply_pressure"),
    ({"mass": [0.3, math.inf]}, "finite"),
])
def test_impossible_randomization_ranges(rand: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        config_from_dict({"randomize": rand})


@pytest.mark.parametrize("env,match", [
    ({"frame_skip": 0}, "frame_skip"),
    ({"preview_steps": -1}, "preview_steps"),
    ({"preview_steps": 65}, "preview_steps"),
    ({"preview_dt": 0.0}, "preview_dt"),
    ({"reward_force_scale": -1.0}, "reward_force_scale"),
    ({"action_rate_penalty": -0.1}, "action_rate_penalty"),
])
def test_impossible_env_values(env: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        config_from_dict({"env": env})


@pytest.mark.parametrize("ref,match", [
    ({"amplitude": [-10.0, 10.0]}, "amplitude"),
    ({"frequency": [-1.0, 1.0]}, "frequency"),
    ({"kinds": []}, "kind"),
    ({"random_components": 0}, "random_components"),
    ({"chirp_duration": 0.0}, "chirp_duration"),
])
def test_impossible_reference_spec(ref: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        config_from_dict({"reference": ref})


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
