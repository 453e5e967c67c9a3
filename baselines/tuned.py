"""The tuned-gains files of ``design1_tuned``: where they live, how one is read, the Design 1 it gives.

``configs/tuned/design1_<preset>.yaml`` is written by ``pneumatic-force tune``
(:mod:`baselines.tuning`, the search) and read here by the controller factory
(:func:`baselines.controllers.make_controller`, id ``design1_tuned``) and the benchmark.  Kept
apart from the search so that building a controller never imports the benchmark.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from pneumatic_env.config import CONFIG_DIR
from pneumatic_env.exceptions import ConfigError

from .design1 import Design1

__all__ = ["TUNED_DIR", "tuned_path", "load_tuned", "tuned_design1"]

#: Folder of the tuned-gains files.
TUNED_DIR = CONFIG_DIR / "tuned"
#: The ``format`` line of a tuned-gains file.
_FORMAT = "pneumatic-force design1_tuned gains"


def tuned_path(preset: str | Path) -> Path:
    """``configs/tuned/design1_<preset stem>.yaml``."""
    return TUNED_DIR / f"design1_{Path(str(preset)).stem}.yaml"


def load_tuned(preset: str | Path) -> dict[str, Any]:
    """The tuned-gains file of ``preset`` as a dict; a clear error naming the command if absent."""
    path = tuned_path(preset)
    stem = Path(str(preset)).stem
    if not path.exists():
        raise ConfigError(f"design1_tuned: no tuned gains for preset {stem!r} ({path} does not exist); "
                          f"make them with `pneumatic-force tune --preset {preset}` (about a quarter of an "
                          "hour on two cores for a randomized preset)")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != _FORMAT or not isinstance(data.get("gains"), dict):
        raise ConfigError(f"{path}: not a design1_tuned gains file (format {_FORMAT!r} with a gains block)")
    g = data["gains"]
    bad = set(g) - {"K", "kappa_rel", "h_min"}
    if bad:
        raise ConfigError(f"{path}: gains: unknown key(s) {sorted(bad)}; allowed K, kappa_rel, h_min")
    return data


def tuned_design1(preset: str | Path, nominal: Any) -> Design1:
    """Design 1 with ``preset``'s tuned gains on the nominal model ``nominal`` (a NominalModel)."""
    g = dict(load_tuned(preset)["gains"])
    if "K" in g:
        k = g["K"]
        if not (isinstance(k, list | tuple) and len(k) == 2):
            raise ConfigError(f"{tuned_path(preset)}: gains.K must be [K_1, K_2]")
        g["K"] = (float(k[0]), float(k[1]))
    return nominal.design1(**g)
