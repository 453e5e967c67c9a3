"""The residual's gate (agents.gate): exactly zero in the dead zone and out of distribution,
stored in the policy file, flagged in the runtime's info, kept by every consumer.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from agents.gate import DEFAULT_RAMP, Gate, gate_from_samples
from agents.policy import LoadedPolicy, save_policy
from pneumatic_env.exceptions import PolicyLoadError


def _policy(gate: Gate | None = None, bias: float = 0.0) -> LoadedPolicy:
    rng = np.random.default_rng(0)
    n = 13
    return LoadedPolicy(env_kwargs={"config": "wide", "base": "design1", "residual_scale": 0.5, "agent_period": 1e-3,
                                    "preview_steps": 2, "preview_dt": 0.005},
                        feature_matrix=np.eye(n), obs_mean=np.zeros(n), obs_var=np.ones(n), clip_obs=10.0,
                        epsilon=1e-8, layers=[(rng.normal(0, 1, (8, n)), np.zeros(8)),
                                              (rng.normal(0, 0.2, (1, 8)), np.array([bias]))], gate=gate)


def test_dead_zone_is_exactly_zero_below_and_identity_above_the_blend() -> None:
    g = Gate(dead_zone=0.2, ramp=0.05)
    a = np.array([[0.0], [0.1], [-0.2], [0.2000001], [0.225], [0.25], [0.6], [-0.4], [-1.0], [1.0]])
    out, info = g.apply(a, np.zeros((10, 3)))
    assert np.all(out[:3] == 0.0) and np.all(info["gated"][:3]) and not info["gated"][3:].any()
    # the blend: 0 at a0, identity at a0 + w, linear in between (continuous at both ends)
    np.testing.assert_allclose(out[3:6, 0], [0.25 * 1e-7 / 0.05, 0.125, 0.25], rtol=1e-6)
    # above the band a partial push is the network's own, not shrunk
    assert out[6:, 0].tolist() == [0.6, -0.4, -1.0, 1.0]
    assert not info["ood"].any()
    fine = np.linspace(-1, 1, 20001)[:, None]
    assert np.max(np.abs(np.diff(g.shape(fine)[:, 0]))) < 0.01  # no jump anywhere
    hard = Gate(dead_zone=0.2, ramp=0.0).shape(a)[:, 0]
    assert hard[:3].tolist() == [0.0, 0.0, 0.0] and hard[3:].tolist() == a[3:, 0].tolist()


def test_files_without_a_ramp_keep_the_shrink() -> None:
    """A policy file written before the blend (no ``ramp``) keeps the rule it was measured with."""
    g = Gate.from_meta({"dead_zone": 0.2}, {})
    assert g.ramp is None
    out = g.shape(np.array([[0.1], [0.6], [-1.0]]))[:, 0]
    np.testing.assert_allclose(out, [0.0, 0.5, -1.0])  # (|a| - a0) / (1 - a0): a partial push shrunk
    assert Gate.from_meta(g.to_meta(), {}).ramp is None
    assert Gate.from_meta(Gate(dead_zone=0.2, ramp=0.05).to_meta(), {}).ramp == 0.05


def test_out_of_distribution_rows_are_zero_and_flagged() -> None:
    g = Gate(low=np.array([-1.0, 0.0]), high=np.array([1.0, 2.0]), margin=0.25)  # box [-1.5, 1.5] x [-0.5, 2.5]
    z = np.array([[0.0, 1.0], [1.4, 2.4], [1.6, 1.0], [0.0, -0.6]])
    out, info = g.apply(np.full((4, 1), 0.7), z)
    assert info["ood"].tolist() == [False, False, True, True]
    assert out[:, 0].tolist() == [0.7, 0.7, 0.0, 0.0]


def test_gate_from_samples_uses_the_teacher_zero_samples() -> None:
    rng = np.random.default_rng(1)
    teacher = np.where(rng.random(10_000) < 0.9, 0.0, 1.0)
    a = np.where(teacher == 0, rng.uniform(-0.05, 0.05, teacher.size), 0.9)
    g = gate_from_samples(rng.normal(size=(10_000, 4)), a, teacher, quantile=0.99)
    assert 0.045 < g.dead_zone < 0.05 and g.info["teacher_zero_samples"] == int((teacher == 0).sum())
    assert g.ramp == DEFAULT_RAMP  # a new gate blends; it never shrinks
    assert gate_from_samples(np.zeros((5, 2)), np.ones(5), None).dead_zone == 0.0


def test_gate_round_trips_through_the_policy_file_and_flags_in_predict(tmp_path: Path) -> None:
    pol = _policy(bias=0.05)
    obs = np.random.default_rng(2).normal(0, 0.5, (64, 13))
    raw = pol.predict(obs)
    gate = Gate(dead_zone=float(np.quantile(np.abs(raw), 0.5)), low=np.full(13, -2.0), high=np.full(13, 2.0),
                info={"note": "test"})
    gated = dataclasses.replace(pol, gate=gate)
    save_policy(gated, tmp_path / "p")
    meta = json.loads((tmp_path / "p" / "policy.json").read_text())
    assert meta["gate"]["dead_zone"] == pytest.approx(gate.dead_zone) and meta["gate"]["box"] is True
    with np.load(tmp_path / "p" / "policy.npz") as z:
        back = Gate.from_meta(meta["gate"], {k: z[k].astype(np.float64) for k in z.files})
    np.testing.assert_array_equal(back.low, gate.low)
    a, info = gated.predict(obs, return_info=True)
    zero = np.abs(raw[:, 0]) <= gate.dead_zone
    assert zero.any() and (~zero).any()
    assert np.all(a[zero] == 0.0) and np.all(a[~zero] != 0.0) and info["gated"].tolist() == zero.tolist()
    far = obs.copy()
    far[0, 4] = 50.0  # out of the box
    a2 = gated.predict(far)
    assert a2[0, 0] == 0.0 and gated.last_info["ood"][0] and not gated.last_info["ood"][1:].any()
    single, flags = gated.predict(far[0], return_info=True)
    assert single.shape == (1,) and bool(flags["ood"]) is True
    # no gate: all flags False, the raw output
    b, info = pol.predict(obs, return_info=True)
    np.testing.assert_array_equal(b, raw)
    assert not info["ood"].any() and not info["gated"].any()


@pytest.mark.parametrize("meta, arrays, match", [
    ({"dead_zone": 1.5}, {}, "dead_zone"),
    ({"dead_zone": 0.1, "box": True}, {}, "gate_low"),
    ({"dead_zone": 0.1, "margin": -1}, {}, "margin"),
    ({"dead_zone": 0.9, "ramp": 0.2}, {}, "ramp"),
    ({"dead_zone": 0.1, "ramp": -0.01}, {}, "ramp"),
    ({"box": True}, {"gate_low": np.array([1.0]), "gate_high": np.array([0.0])}, "low <= high"),
    ("x", {}, "mapping"),
])
def test_bad_gates_are_refused(meta, arrays, match) -> None:
    with pytest.raises(PolicyLoadError, match=match):
        Gate.from_meta(meta, arrays)


def test_gate_bounds_must_fit_the_policy() -> None:
    with pytest.raises(PolicyLoadError, match="gate bounds"):
        _policy(gate=Gate(low=np.zeros(3), high=np.ones(3)))


def test_the_shipped_gate_keeps_a_smooth_reference_on_an_unseen_rig_at_its_base() -> None:
    """second_rig with a 40 Hz valve (outside every training draw), a 90 N 4 Hz sine: the
    ungated network costs rms against its base, the gated one is within 0.5 %; a jump still
    gets its push.
    """
    import tempfile

    from agents.policy import load_policy
    from evaluation.benchmark.run import run_policy
    from evaluation.benchmark.suite import noise_seeds, resolve_scenarios
    from evaluation.rig_variants import rig_path
    from pneumatic_env.config import load_config
    from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal
    from pneumatic_env.env import draw_plants

    with tempfile.TemporaryDirectory() as tmp:
        path = rig_path("slow_valve", Path(tmp))
        cfg, nom = load_config(path), nominal_model(path)
    pol = load_policy("policies/residual_anticipate")
    assert pol.gate is not None and 0 < pol.gate.dead_zone < 0.5
    assert pol.gate.ramp is not None and pol.gate.shape(np.array([0.5, -0.7])).tolist() == [0.5, -0.7]  # no shrink
    scen = resolve_scenarios("sine_90N_4Hz,tooth_90N_1Hz")
    plants, seeds = draw_plants(cfg, 1, 0), noise_seeds(0, 1)
    rms = {name: run_policy(policy_on_nominal(p, nom), scen, plants, seeds).rms[0, :, 0]
           for name, p in (("gated", pol), ("ungated", dataclasses.replace(pol, gate=None)), ("base", pol.zeroed()))}
    s, t = [s.id for s in scen].index("sine_90N_4Hz"), [s.id for s in scen].index("tooth_90N_1Hz")
    assert rms["ungated"][s] > 1.005 * rms["base"][s]  # the bias the gate removes (the test can fail)
    assert rms["gated"][s] <= 1.005 * rms["base"][s]
    assert rms["gated"][t] < 0.8 * rms["base"][t]  # the tooth's drop: the push is kept
