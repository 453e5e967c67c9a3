"""Half-applied resets and lenient inputs (reliability).

A refused ``reset(options=...)`` leaves the env exactly as it was (plant, simulated plant,
random streams); bool/str/complex actions, infinite penalties/preview spacings and
mis-indented config sections are refused with errors naming them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pneumatic_env.config import load_config
from pneumatic_env.env import PneumaticForceEnv
from pneumatic_env.exceptions import ActionError, ConfigError
from pneumatic_env.residual import ResidualForceEnv
from pneumatic_env.vector import PneumaticForceVectorEnv

A = np.array([0.2], dtype=np.float32)
BAD_OPTIONS = [
    ({"reference": "sine"}, "must be a Reference or a dict"),
    ({"reference": {"kind": "sine", "amplitud": 3}}, "reference"),
    ({"static_friction": 10.0}, "static_friction"),  # below the drawn Coulomb friction
    ({"mass": 0.2, "noise_seed": "7"}, "noise_seed"),
    ({"mass": 0.004}, "RK4"),
    ({"plant": "paper_rig"}, "PlantParams"),
    ({"masss": 1.0}, "unknown key"),
]


def _run(env, n: int = 30) -> np.ndarray:
    return np.array([env.step(A)[0] for _ in range(n)])


@pytest.mark.parametrize("make", [lambda: PneumaticForceEnv(config="wide"),
                                  lambda: ResidualForceEnv(config="wide", residual_scale=0.2)],
                         ids=["single", "residual"])
@pytest.mark.parametrize(("options", "match"), BAD_OPTIONS)
def test_refused_reset_changes_nothing(make, options: dict, match: str) -> None:
    ref, env = make(), make()
    ref.reset(seed=3)
    env.reset(seed=3)
    with pytest.raises(ConfigError, match=match):
        env.reset(options=options)
    assert env.plant == ref.plant and np.array_equal(env._p, env.plant.to_array())  # simulated = reported
    np.testing.assert_array_equal(_run(env), _run(ref))  # same state, same noise stream
    env.reset()
    ref.reset()  # the random stream was not advanced by the refused reset
    assert env.plant == ref.plant
    np.testing.assert_array_equal(_run(env, 5), _run(ref, 5))


def test_refused_reset_with_a_seed_keeps_the_old_generator() -> None:
    ref, env = PneumaticForceEnv(config="wide"), PneumaticForceEnv(config="wide")
    ref.reset(seed=3)
    env.reset(seed=3)
    with pytest.raises(ConfigError):
        env.reset(seed=99, options={"static_friction": 10.0})
    env.reset()
    ref.reset()
    assert env.plant == ref.plant


@pytest.mark.parametrize(("options", "match"), [
    ({"static_friction": [100.0, 10.0, 100.0]}, "static_friction"),  # only sub-env 1's draw is refused
    ({"mass": [0.5, 0.5, 0.004]}, "RK4"),
    ({"reference": [None, None, "x"]}, "Reference"),
    ({"noise_seed": [1, 2, 1.5]}, "noise_seed"),
])
def test_vector_refused_reset_changes_no_sub_env(options: dict, match: str) -> None:
    ref, env = PneumaticForceVectorEnv(3, config="wide"), PneumaticForceVectorEnv(3, config="wide")
    ref.reset(seed=5)
    env.reset(seed=5)
    with pytest.raises(ConfigError, match=match):
        env.reset(options=options)
    for i in range(3):
        assert env.plants[i] == ref.plants[i] and np.array_equal(env._p[i], env.plants[i].to_array())
    a = np.full((3, 1), 0.2, dtype=np.float32)
    for _ in range(20):
        np.testing.assert_array_equal(env.step(a)[0], ref.step(a)[0])
    env.reset()
    ref.reset()
    assert env.plants == ref.plants


# ---- actions -----------------------------------------------------------------------------------
@pytest.mark.parametrize("action", [True, np.array([True]), "0.5", np.array(["0.5"]), 0.5 + 0j,
                                    np.array([0.5 + 0j]), [None], np.array([0.5], dtype=object)],
                         ids=["bool", "bool-array", "str", "str-array", "complex", "complex-array", "none", "object"])
def test_non_real_actions_are_refused(action: object) -> None:
    env = PneumaticForceEnv()
    env.reset(seed=0)
    t = env._s[7]
    with pytest.raises(ActionError, match="real number"):
        env.step(action)
    assert env._s[7] == t  # not advanced
    venv = PneumaticForceVectorEnv(1)
    venv.reset(seed=0)
    with pytest.raises(ActionError, match="real numbers|not a numeric"):
        venv.step(np.array([action], dtype=object) if not isinstance(action, np.ndarray) else action[None])


def test_int_actions_still_work() -> None:
    env = PneumaticForceEnv()
    env.reset(seed=0)
    assert env.step(0)[4]["action_clipped"] is False and env.step(np.array([2]))[4]["action_clipped"] is True


# ---- config values -----------------------------------------------------------------------------
@pytest.mark.parametrize(("key", "value"), [("action_rate_penalty", float("inf")), ("action_rate_penalty", float("nan")),
                                            ("preview_dt", float("inf")), ("force_scale", float("inf")),
                                            ("obs_clip", float("nan"))])
def test_infinite_env_settings_are_refused(key: str, value: float) -> None:
    with pytest.raises(ConfigError, match=f"env.{key}=.*finite"):
        PneumaticForceEnv(**{key: value, "preview_steps": 2})


def _yaml(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "c.yaml"
    p.write_text(text)
    return p


def test_a_plant_block_outside_default_is_refused(tmp_path: Path) -> None:
    p = _yaml(tmp_path, "default:\n  env: {frame_skip: 2}\nplant:\n  mass: 0.5\n")
    with pytest.raises(ConfigError, match=r"\['plant'\] at the top level.*indent under 'default'"):
        load_config(p)
    p = _yaml(tmp_path, "default:\n  plant: {}\nmass: 0.5\n")
    with pytest.raises(ConfigError, match=r"\['mass'\] at the top level"):
        load_config(p)


def test_a_plant_parameter_dedented_out_of_plant_is_refused_with_a_hint(tmp_path: Path) -> None:
    p = _yaml(tmp_path, "default:\n  plant:\n  mass: 0.5\n  frame_skip: 2\n")
    with pytest.raises(ConfigError, match=r"\['mass'\] are plant parameters: indent them under 'plant:'.*"
                                          r"\['frame_skip'\] are env settings"):
        load_config(p)
