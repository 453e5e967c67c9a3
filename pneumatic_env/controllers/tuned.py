"""The tuned-gains files of ``design1_tuned``: ``configs/tuned/design1_<preset>.yaml``.

Written by ``pneumatic-force tune`` (:mod:`evaluation.tuning`, which holds the search and its
command line) and read by the benchmark's ``design1_tuned`` controller: the file's gains on
the preset's nominal model (:mod:`pneumatic_env.controllers.nominal`).  Kept apart from the search so that the
benchmark, which the search runs, can read the files without importing the search.

**Gains belong to the preset itself, not to its file name.**  A shipped preset
(``configs/<name>.yaml``) has its gains in ``configs/tuned/``; a preset of your own
(``mine/paper_rig.yaml``) has them beside it, in ``mine/tuned/design1_paper_rig.yaml``
(where ``tune --preset mine/paper_rig.yaml`` writes them: never into the package's data).
Each file records ``preset_sha256``, a hash of the preset's ``plant`` and ``randomize``
blocks (:func:`preset_fingerprint`); gains whose hash differs from
the preset's (another mass, another beta) are refused, naming the command that retunes them.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import yaml

from pneumatic_env.config import CONFIG_DIR, preset_path, read_block
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import write_text
from pneumatic_env.textfile import read_yaml

__all__ = ["TUNED_DIR", "TUNED_FORMAT", "tuned_path", "preset_fingerprint", "load_tuned", "tuned_design1",
           "write_tuned"]

#: Folder of the tuned-gains files.
TUNED_DIR = CONFIG_DIR / "tuned"
#: The ``format`` field every tuned-gains file carries.
TUNED_FORMAT = "pneumatic-force design1_tuned gains"


def _shipped(path: Path) -> bool:
    return path.resolve().parent == CONFIG_DIR.resolve()


def tuned_path(preset: str | Path, adaptive: bool = False) -> Path:
    """Where the tuned gains of ``preset`` live (see the module docstring).

    A shipped preset: ``configs/tuned/design1_<name>.yaml``; a preset file of your own:
    ``<its folder>/tuned/design1_<stem>.yaml``; ``design1_adaptive_...`` with ``adaptive``.
    """
    name = f"design1_{'adaptive_' if adaptive else ''}{Path(str(preset)).stem}.yaml"
    try:
        path = preset_path(preset)
    except ConfigError:
        return TUNED_DIR / name
    return TUNED_DIR / name if _shipped(path) else path.parent / "tuned" / name


def preset_fingerprint(preset: str | Path) -> str:
    """SHA-256 of the preset's ``plant`` and ``randomize`` blocks (canonical JSON).

    What the tuned gains depend on; comments, key order and the file's name do not count.
    """
    block = read_block(preset_path(preset))
    part = {k: block.get(k) for k in ("plant", "randomize")} if isinstance(block, dict) else block
    return hashlib.sha256(json.dumps(part, sort_keys=True, default=str).encode()).hexdigest()


def load_tuned(preset: str | Path, adaptive: bool = False) -> dict[str, Any]:
    """The tuned-gains file of ``preset`` as a dict; a clear error naming the command if absent.

    ``adaptive``: the gains tuned for ``design1_adaptive`` (``pneumatic-force tune --adaptive``).
    """
    path = tuned_path(preset, adaptive)
    stem = Path(str(preset)).stem
    if not path.exists():
        who, opt = ("design1_adaptive", " --adaptive") if adaptive else ("design1_tuned", "")
        raise ConfigError(f"{who}: no tuned gains for preset {stem!r} ({path} does not exist); "
                          f"make them with `pneumatic-force tune --preset {preset}{opt}` (about a quarter of an "
                          "hour on two cores for a randomized preset)")
    data = read_yaml(path, "tuned gains")
    if not isinstance(data, dict) or data.get("format") != TUNED_FORMAT or not isinstance(data.get("gains"), dict):
        raise ConfigError(f"{path}: not a design1_tuned gains file (format {TUNED_FORMAT!r} with a gains block)")
    want = data.get("preset_sha256")
    if want is not None and want != preset_fingerprint(preset):
        opt = " --adaptive" if adaptive else ""
        raise ConfigError(f"{path}: these gains were tuned for another preset {data.get('preset')!r} (its plant or "
                          f"randomize blocks differ from {preset_path(preset)}); tune yours with "
                          f"`pneumatic-force tune --preset {preset}{opt}`")
    g = data["gains"]
    bad = set(g) - {"K", "kappa_rel", "h_min"}
    if bad:
        raise ConfigError(f"{path}: gains: unknown key(s) {sorted(bad)}; allowed K, kappa_rel, h_min")
    return data


def tuned_design1(preset: str | Path, nominal: Any, adaptive: bool = False) -> Design1:
    """Design 1 with ``preset``'s tuned gains on the nominal model ``nominal`` (a NominalModel).

    ``adaptive``: ``design1_adaptive``, its own gains file and ``Design1(adaptive=True)``.
    """
    g = dict(load_tuned(preset, adaptive)["gains"])
    if "K" in g:
        k = g["K"]
        if not (isinstance(k, list | tuple) and len(k) == 2):
            raise ConfigError(f"{tuned_path(preset, adaptive)}: gains.K must be [K_1, K_2]")
        g["K"] = (float(k[0]), float(k[1]))
    return nominal.design1(**g, adaptive=adaptive)


def write_tuned(data: dict[str, Any], path: Path) -> Path:
    """Write a tuned-gains file (atomic: a temporary file renamed into place)."""
    who = "design1_adaptive" if data.get("adaptive") else "design1_tuned"
    head = (f"# Design 1 gains tuned for preset {data['preset']!r} by `{' '.join(data['command'])}`\n"
            f"# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's {who}.\n")
    write_text(path, head + yaml.safe_dump(data, sort_keys=False, width=110))
    return path
