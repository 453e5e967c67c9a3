"""Rig variants for checks on rigs no policy was trained on: shipped presets with a few datasheet
values changed (bore, stroke, supply, valve bandwidth, dead volumes).

:func:`rig_path` writes a variant as a preset file (its ``nominal:`` block follows the changed
datasheet values: areas, stroke, supply and valve bandwidth; beta and the dead volumes stay the
engineer's estimate), so that ``load_config`` and ``nominal_model`` read it like any preset.

* ``big_bore``: paper_rig with a 40 mm bore, 0.3 m stroke, 4 bar gauge supply;
* ``slow_valve``: second_rig with a 40 Hz valve;
* ``small_dead``: paper_rig with a third of its dead volumes and a 150 Hz valve.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from pneumatic_env.config import preset_path

__all__ = ["VARIANTS", "rig_path"]

VARIANTS = {
    "big_bore": ("paper_rig", {"area_left": 1.257e-3, "area_right": 1.257e-3, "stroke": 0.3,
                               "supply_pressure": 501e3, "initial_position": 0.15, "spring_position": 0.15,
                               "motion_center": 0.15}),
    "slow_valve": ("second_rig", {"valve_frequency": 40.0}),
    "small_dead": ("paper_rig", {"dead_volume_left": 5e-6, "dead_volume_right": 5e-6, "valve_frequency": 150.0}),
}


def rig_path(name: str, tmp: Path) -> Path:
    """The preset file of a rig: a shipped preset, or a variant written into ``tmp``."""
    if name not in VARIANTS:
        return preset_path(name)
    base, change = VARIANTS[name]
    data = yaml.safe_load(preset_path(base).read_text())
    data["default"]["plant"].update(change)
    nominal = data.setdefault("nominal", {}) or {}
    for k in ("area_left", "area_right", "stroke", "supply_pressure", "valve_frequency"):
        if k in change:  # the datasheet follows the rig; beta, dead volumes stay the engineer's estimate
            nominal[k] = change[k]
    data["nominal"] = nominal
    out = tmp / f"{name}.yaml"
    out.write_text(yaml.safe_dump(data))
    return out
