"""Silent divergence (reliability): a derived stability limit, and a guard on every path.

Plants the limit refuses cannot be built; the runtime guard is tested with a plant that
slipped past validation (built, then changed in place), standing for a nonlinear corner the
linearized limit does not cover.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

from pneumatic_env.config import config_from_dict, load_config
from pneumatic_env.env import PneumaticForceEnv, divergence_reward, sample_plant
from pneumatic_env.exceptions import ConfigError, DivergenceError
from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference
from pneumatic_env.stability import check_stability, rk4_radius, stiff_modes


def _unvalidated(**changes: float) -> PlantParams:
    """A plant the validation would refuse (changed after construction)."""
    p = PlantParams(initial_position=0.45)
    for k, v in changes.items():
        object.__setattr__(p, k, v)
    return p


# ---- the limit -------------------------------------------------------------------------------
def test_rk4_radius_is_inside_both_axis_bounds() -> None:
    r = rk4_radius()
    amp = lambda z: abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)  # noqa: E731
    assert 2.5 < r < 2.785  # the real-axis bound is 2.785, the imaginary one 2 sqrt(2)
    assert amp(-2.78) < 1 < amp(-2.79) and amp(2.82j) < 1 < amp(2.84j)
    # r is on the boundary in some left-half-plane direction, and inside in all of them
    th = np.linspace(math.pi / 2, math.pi, 721)
    vals = [amp(0.999 * r * np.exp(1j * t)) for t in th]
    assert max(vals) <= 1 + 1e-9
    assert max(amp(1.003 * r * np.exp(1j * t)) for t in th) > 1


@pytest.mark.parametrize(("changes", "mode", "named"), [
    ({"mass": 0.005}, "end-stop contact", "mass=0.005 kg"),
    ({"mass": 0.01}, "end-stop contact", "substeps >= 10"),
    ({"stop_stiffness": 1e9}, "end-stop contact", "stop_stiffness=1e+09"),
    ({"lugre_stiffness": 5e8, "mass": 0.1}, "contact", "lugre_stiffness=5e+08"),
    ({"valve_frequency": 1e4}, "spool", "valve_frequency=10000 Hz"),
    ({"load_mode": "spring", "spring_stiffness": 5e9}, "contact", "spring 5e+09"),
])
def test_validation_refuses_plants_beyond_the_limit(changes: dict, mode: str, named: str) -> None:
    with pytest.raises(ConfigError, match="RK4 integrator would diverge") as exc:
        PlantParams(**changes)
    assert mode in str(exc.value) and named in str(exc.value) and f"{rk4_radius():.4f}" in str(exc.value)


def test_the_suggested_substeps_make_it_stable_and_finite() -> None:
    from pneumatic_env.controllers.design1 import Design1
    from pneumatic_env.rollout import simulate

    plant = PlantParams(mass=0.005, substeps=19, initial_position=0.45, load_mode="force", load_force_offset=-200.0)
    assert check_stability(plant.to_dict()) is None
    run = simulate(plant, Reference(kind="sine", amplitude=90, frequency=1), Design1(), duration=0.3)
    assert np.all(np.isfinite(run.log))
    assert run.column("x").max() > plant.stroke  # it did press into the right end stop


def test_a_randomize_box_whose_stiffest_corner_diverges_is_refused() -> None:
    box = {"randomize": {"mass": [0.02, 1.0], "stop_damping": [0.0, 2.0e4]}}
    for corner in ({"mass": 0.02, "stop_damping": 0.0}, {"mass": 1.0, "stop_damping": 2.0e4}):
        PlantParams(**corner)  # each end alone is a valid plant
    with pytest.raises(ConfigError, match="stiffest corner"):
        config_from_dict(box)


@pytest.mark.parametrize("preset", ["wide", "wide_stops", "wide_full", "paper_rig"])
def test_every_draw_of_the_shipped_presets_validates(preset: str) -> None:
    """Property: 400 draws per preset (plus the box's corners, checked at load) all validate."""
    cfg = load_config(preset)
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(400):
        plant = sample_plant(cfg, rng)  # raises ConfigError if a draw is refused
        h = plant.control_period / plant.substeps
        worst = max(worst, h * max(r for _, r, _ in stiff_modes(plant.to_dict())) / rk4_radius())
    assert worst < 1.0


# ---- the runtime guard -----------------------------------------------------------------------
def _bad_env_step_until_diverged(env: PneumaticForceEnv):
    obs, _ = env.reset(seed=0, options={"plant": _unvalidated(mass=0.005)})
    for k in range(20000):
        prev = obs
        obs, reward, term, trunc, info = env.step(np.array([1.0], dtype=np.float32))
        if term:
            return k, prev, obs, reward, info
    raise AssertionError("did not diverge")


def test_single_env_ends_the_episode_with_a_flag() -> None:
    env = PneumaticForceEnv()
    k, prev, obs, reward, info = _bad_env_step_until_diverged(env)
    assert info["diverged"] is True and info["plant"]["mass"] == 0.005
    assert np.array_equal(obs, prev) and np.all(np.isfinite(obs))  # the last finite observation
    assert reward == divergence_reward(env.config) == -62500.0
    with pytest.raises(DivergenceError, match="call reset"):
        env.step(np.array([0.0], dtype=np.float32))
    obs, _ = env.reset(seed=1)
    assert np.all(np.isfinite(env.step(np.array([0.0], dtype=np.float32))[0]))


def test_vector_env_terminates_the_diverged_sub_env_only() -> None:
    from pneumatic_env.vector import PneumaticForceVectorEnv

    venv = PneumaticForceVectorEnv(3, autoreset_mode="next_step")
    good = PlantParams()
    venv.reset(seed=0, options={"plant": [good, _unvalidated(mass=0.005), good]})
    a = np.ones((3, 1), dtype=np.float32)
    for _ in range(20000):
        obs, rew, term, trunc, info = venv.step(a)
        assert np.all(np.isfinite(obs))
        if term.any():
            break
    assert term.tolist() == [False, True, False]
    assert info["diverged"].tolist() == [False, True, False] and rew[1] == -62500.0
    obs, rew, term, trunc, info = venv.step(a)  # next-step autoreset of sub-env 1
    assert not term.any() and rew[1] == 0.0 and np.all(np.isfinite(obs))


def test_quantizer_keeps_nan_a_nan() -> None:
    from pneumatic_env import kernel as K

    assert math.isnan(K._quantize(float("nan"), 30.5)) and math.isinf(K._quantize(float("inf"), 30.5))


def test_simulate_and_benchmark_fail_naming_plant_and_time() -> None:
    from evaluation.benchmark import SCENARIOS, run_classical
    from pneumatic_env.controllers.design1 import Design1
    from pneumatic_env.rollout import simulate, simulate_batch

    bad = _unvalidated(mass=0.005)
    ref = Reference(kind="sine", amplitude=90, frequency=1, offset=150)
    with pytest.raises(DivergenceError, match=r"non-finite at t = 0\.\d+ s.*mass=0.005"):
        simulate(bad, ref, Design1(), duration=1.0)
    with pytest.raises(DivergenceError, match="simulate_batch row 1.*mass=0.005"):
        simulate_batch([PlantParams(), bad], [ref, ref], [Design1(), Design1()], duration=1.0)
    with pytest.raises(DivergenceError, match=r"benchmark: d1 on scenario .*plant 1 \(mass=0.005.*between t = "):
        run_classical({"d1": Design1()}, SCENARIOS[:1], [PlantParams(), bad], [0, 1], duration=2.0,
                      t_start=1.0)


def test_simulate_command_refuses_the_plant_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from pneumatic_env.cli import main
    from pneumatic_env.replay import read_commands, replay

    t = np.arange(2000) * 1e-4
    (tmp_path / "in.csv").write_text("t_s,u_V\n" + "\n".join(f"{x:.4f},10.0" for x in t) + "\n")
    assert main(["simulate", "--config", "paper_rig", "--input", str(tmp_path / "in.csv"), "--output",
                 str(tmp_path / "out.csv"), "--set", "mass=0.005"]) == 2
    assert "RK4 integrator would diverge" in capsys.readouterr().err
    assert not (tmp_path / "out.csv").exists()
    bad = _unvalidated(mass=0.005)
    with pytest.raises(DivergenceError, match="simulate: .*non-finite at t = "):
        replay(bad, read_commands(tmp_path / "in.csv", PlantParams()))


# ---- the position stack: the force stack's guards ----------------------------------------------
def _position_until_diverged(env, action: float = 1.0, steps: int = 4000):  # noqa: ANN001, ANN202
    obs, _ = env.reset(seed=0, options={"plant": _unvalidated(mass=0.005)})
    for k in range(steps):
        prev = obs
        obs, reward, term, trunc, info = env.step(np.array([action], dtype=np.float32))
        if term:
            return k, prev, obs, reward, info
    raise AssertionError("did not diverge")


@pytest.mark.parametrize("base", [None, "cascade_fc"])
def test_position_env_ends_the_episode_with_a_flag(base: str | None) -> None:
    """The single and the residual position env: terminated, the flag, finite obs, the worst reward."""
    from pneumatic_env.position import PneumaticPositionEnv, position_divergence_reward

    env = PneumaticPositionEnv(base=base)
    _, prev, obs, reward, info = _position_until_diverged(env)
    assert info["diverged"] is True and info["plant"]["mass"] == 0.005
    assert np.array_equal(obs, prev) and np.all(np.isfinite(obs))
    assert reward == position_divergence_reward(env.config) == -400.0
    with pytest.raises(DivergenceError, match="call reset"):
        env.step(np.array([0.0], dtype=np.float32))
    env.reset(seed=1)
    assert np.all(np.isfinite(env.step(np.array([0.0], dtype=np.float32))[0]))


def test_position_vector_env_terminates_the_diverged_sub_env_only() -> None:
    from pneumatic_env.position_vector import PneumaticPositionVectorEnv

    venv = PneumaticPositionVectorEnv(3)
    good = PlantParams(initial_position=0.25)
    venv.reset(seed=0, options={"plant": good})
    venv.envs[1].reset(seed=1, options={"plant": _unvalidated(mass=0.005)})  # its row of the batch
    a = np.ones((3, 1), dtype=np.float32)
    for _ in range(4000):
        obs, rew, term, trunc, info = venv.step(a)
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
        if term.any():
            break
    assert term.tolist() == [False, True, False]
    assert info["diverged"].tolist() == [False, True, False] and rew[1] == -400.0
    obs, rew, term, trunc, info = venv.step(a)  # next-step autoreset of sub-env 1
    assert not term.any() and rew[1] == 0.0 and np.all(np.isfinite(obs))


def _position_state(env) -> tuple:  # noqa: ANN001
    return (env.plant, env.reference, env._p.copy(), env._s.copy(), env.np_random.bit_generator.state["state"])


@pytest.mark.parametrize("options", [
    {"mass": 0.9, "reference": {"centre": 0.6, "amplitude": 0.3}},   # the mass applies, the reference is refused
    {"mass": 0.9, "noise_seed": -1},
    {"mass": 0.9, "reference": 3.0},
])
def test_a_refused_position_reset_changes_nothing(options: dict) -> None:
    from pneumatic_env.position import PneumaticPositionEnv

    ref, env = PneumaticPositionEnv(), PneumaticPositionEnv()
    ref.reset(seed=0)
    env.reset(seed=0)
    before = _position_state(env)
    with pytest.raises(ConfigError):
        env.reset(options=options)
    after = _position_state(env)
    assert after[0] == before[0] and after[1] == before[1] and after[4] == before[4]
    assert np.array_equal(after[2], before[2]) and np.array_equal(after[3], before[3])
    o1, _ = ref.reset()
    o2, _ = env.reset()  # the next reset draws what it would have drawn
    assert env.plant == ref.plant and np.array_equal(o1, o2)


def test_a_refused_position_vector_reset_changes_no_sub_env() -> None:
    from pneumatic_env.position_vector import PneumaticPositionVectorEnv

    venv = PneumaticPositionVectorEnv(2)
    venv.reset(seed=0)
    before = [_position_state(e) for e in venv.envs]
    with pytest.raises(ConfigError):
        venv.reset(options={"mass": 0.9, "reference": {"centre": 0.6, "amplitude": 0.3}})
    for e, b in zip(venv.envs, before, strict=True):
        a = _position_state(e)
        assert a[0] == b[0] and a[4] == b[4] and np.array_equal(a[2], b[2]) and np.array_equal(a[3], b[3])


def test_position_simulation_and_benchmark_raise_on_divergence(monkeypatch: pytest.MonkeyPatch) -> None:
    from evaluation.position_benchmark import resolve_position_scenarios, run_position
    from pneumatic_env.controllers.cascade import (
        make_position_controller,
        simulate_position,
        simulate_position_batch,
    )
    from pneumatic_env.position_refs import PositionReference

    bad = _unvalidated(mass=0.005, initial_position=0.25)
    ctrl = make_position_controller("pid", PlantParams())
    ref = PositionReference(centre=0.25, amplitude=0.2, kind="sine", frequency=2.0, stroke=0.5)
    with pytest.raises(DivergenceError, match=r"simulate_position.*mass=0.005"):
        simulate_position(bad, ref, ctrl, duration=1.0)
    with pytest.raises(DivergenceError, match=r"simulate_position_batch row 1.*mass=0.005"):
        simulate_position_batch([PlantParams(initial_position=0.25), bad], [ref, ref], [ctrl, ctrl], duration=1.0)
    sc = resolve_position_scenarios("all")[:1]
    orig = PlantParams.replace

    def replace(self: PlantParams, **kw: object) -> PlantParams:  # the benchmark's replace keeps it broken
        if self.mass != 0.005:
            return orig(self, **kw)
        q = copy.copy(self)
        for k, v in kw.items():
            object.__setattr__(q, k, v)
        return q

    monkeypatch.setattr(PlantParams, "replace", replace)
    with pytest.raises(DivergenceError, match="mass=0.005"):
        run_position(["pid"], sc, [PlantParams(), bad], [0, 1], PlantParams())
