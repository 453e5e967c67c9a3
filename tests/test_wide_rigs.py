"""configs/wide_rigs.yaml: training draws that cover what unseen rigs vary."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pneumatic_env.config import ReferenceSpec, load_config
from pneumatic_env.env import sample_plant, sample_reference
from pneumatic_env.exceptions import ConfigError


def test_wide_rigs_draws_cover_the_unseen_rigs() -> None:
    cfg = load_config("wide_rigs")
    rng = np.random.default_rng(1)
    plants = [sample_plant(cfg, rng) for _ in range(400)]
    for name, lo, hi in (("valve_frequency", 40, 150), ("stroke", 0.3, 0.6), ("supply_pressure", 4e5, 7.5e5),
                         ("area_left", 3.1e-4, 1.26e-3), ("dead_volume_left", 5e-6, 4.5e-5)):
        v = np.array([getattr(p, name) for p in plants])
        assert v.min() < lo + 0.1 * (hi - lo) and v.max() > hi - 0.1 * (hi - lo), name
    # positions inside every drawn stroke
    assert all(p.initial_position < p.stroke and p.motion_center + p.motion_amplitude < p.stroke for p in plants)
    assert {"area_left", "area_right", "stroke", "supply_pressure", "port_width"} <= set(cfg.nominal_follows)
    refs = [sample_reference(cfg.reference, rng) for _ in range(800)]
    spacing = [1 / (2 * r.frequency) for r in refs if r.kind == "square"]
    assert min(spacing) < 0.032  # jumps down to 30 ms apart
    assert max(r.frequency for r in refs if r.kind == "sine") <= 5.0  # smooth references keep their range


def test_square_frequency_defaults_to_frequency_and_is_checked() -> None:
    spec = ReferenceSpec(kinds=("square",), frequency=(1.0, 2.0))
    rng = np.random.default_rng(0)
    assert all(1.0 <= sample_reference(spec, rng).frequency <= 2.0 for _ in range(50))
    fast = dataclasses.replace(spec, square_frequency=(10.0, 12.0))
    assert all(10.0 <= sample_reference(fast, rng).frequency <= 12.0 for _ in range(50))
    with pytest.raises(ConfigError, match="square_frequency"):
        ReferenceSpec(kinds=("square",), square_frequency=(0.0, 1.0))
