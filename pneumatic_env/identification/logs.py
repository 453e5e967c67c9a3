"""Reading and checking a folder of excitation logs (``pneumatic-force hardware excite``).

:func:`load_logs` reads ``manifest.json`` and every segment CSV it lists, and refuses what
cannot give a right fit, with a :class:`LogError` that names the file and the problem:

* a segment listed in the manifest whose file is missing, or a manifest that is missing;
* a truncated file (fewer rows than the manifest says, or a checksum that does not match);
* a missing column, text, NaN or inf in a number (:func:`pneumatic_env.replay.read_commands`
  checks the time and command columns, this module the measured ones);
* time not strictly increasing or off the control-period grid;
* pressures that look like bar (or kPa) instead of Pa, or that lie outside any physical range;
* a saturated sensor: a run of samples stuck at the sensor's calibrated range limit.

What the logs do not *determine* (a segment kind absent, a log without excitation) is not an
error here: the fit reports it as an identifiability warning naming the parameter.
"""

from __future__ import annotations

import hashlib
import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from ..hardware.excite import MANIFEST
from ..params import PlantParams
from ..replay import ReplayInputError, ReplayWarning, read_commands

__all__ = ["LogError", "SegmentLog", "LogSet", "load_logs", "SATURATION_RUN"]

#: this many consecutive samples at a sensor's range limit make it "saturated"
SATURATION_RUN = 5
_MEASURED = ("p_left_measured_Pa", "p_right_measured_Pa", "x_measured_m")


class LogError(ConfigError):
    """An excitation log that cannot be used (the message names the file and the problem)."""


@dataclass
class SegmentLog:
    """One segment: its manifest entry and its arrays (SI units, one row per control period)."""

    name: str
    kind: str
    entry: dict[str, Any]
    t: np.ndarray      #: s, from 0
    u: np.ndarray      #: spool command written [m]
    pl: np.ndarray     #: measured left pressure [Pa absolute]
    pr: np.ndarray     #: measured right pressure [Pa absolute]
    x: np.ndarray      #: measured position [m]
    holdout: bool
    neutral_rows: int

    @property
    def n(self) -> int:
        """Number of rows."""
        return len(self.t)


@dataclass
class LogSet:
    """All segments of one excitation run, the manifest and where they came from."""

    folder: Path
    manifest: dict[str, Any]
    segments: list[SegmentLog]
    period: float

    def by_kind(self, *kinds: str) -> list[SegmentLog]:
        """The segments of the given kinds, in order."""
        return [s for s in self.segments if s.kind in kinds]


def _read_measured(path: Path, n_expected: int) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        lines = [ln for ln in fh.read().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise LogError(f"{path}: empty file")
    header = [c.strip() for c in lines[0].split(",")]
    missing = [c for c in _MEASURED if c not in header]
    if missing:
        raise LogError(f"{path}: missing column(s) {missing} (the measured signals); found {header}")
    body = lines[1:]
    if len(body) != n_expected:
        raise LogError(f"{path}: {len(body)} data rows, the manifest says {n_expected}: the file is truncated "
                       "or was edited (re-run the excitation)")
    idx = [header.index(c) for c in _MEASURED]
    out = np.empty((len(body), 3))
    for i, ln in enumerate(body):
        row = ln.split(",")
        if len(row) != len(header):
            raise LogError(f"{path}, data row {i + 1}: {len(row)} fields, the header has {len(header)} (truncated line?)")
        for j, k in enumerate(idx):
            try:
                val = float(row[k])
            except ValueError:
                raise LogError(f"{path}, data row {i + 1}, column {_MEASURED[j]!r}: {row[k]!r} is not a number") from None
            if not math.isfinite(val):
                raise LogError(f"{path}, data row {i + 1}, column {_MEASURED[j]!r}: {row[k]!r} is not finite")
            out[i, j] = val
    return {c: out[:, j].copy() for j, c in enumerate(_MEASURED)}


def _check_units(path: Path, pl: np.ndarray, pr: np.ndarray, x: np.ndarray, plant: PlantParams) -> None:
    for name, p in (("p_left_measured_Pa", pl), ("p_right_measured_Pa", pr)):
        top = float(np.max(p))
        if top < 1e3:
            unit = "bar" if top < 50 else "kPa"
            raise LogError(f"{path}: column {name!r} peaks at {top:.4g}: these look like {unit}, not Pa absolute "
                           f"(supply {plant.supply_pressure:.0f} Pa); convert the log to Pa")
        if top < 0.3 * plant.exhaust_pressure or float(np.min(p)) < 0:
            raise LogError(f"{path}: column {name!r} ranges {float(np.min(p)):.4g}..{top:.4g} Pa: not an absolute "
                           f"pressure of this rig (exhaust {plant.exhaust_pressure:.0f} Pa)")
        if top > 2.0 * plant.supply_pressure:
            raise LogError(f"{path}: column {name!r} reaches {top:.4g} Pa, twice the supply "
                           f"({plant.supply_pressure:.0f} Pa): wrong unit or sensor calibration")
    if float(np.min(x)) < -0.1 * plant.stroke or float(np.max(x)) > 1.1 * plant.stroke:
        raise LogError(f"{path}: column 'x_measured_m' ranges {float(np.min(x)):.4g}..{float(np.max(x)):.4g} m, "
                       f"outside the stroke [0, {plant.stroke}] m (mm instead of m?)")


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    """(length, start) of the longest run of True in ``mask``."""
    best, start, cur, cur0 = 0, 0, 0, 0
    for i, m in enumerate(mask):
        if m:
            if cur == 0:
                cur0 = i
            cur += 1
            if cur > best:
                best, start = cur, cur0
        else:
            cur = 0
    return best, start


def _check_saturation(path: Path, name: str, vals: np.ndarray, cal: dict[str, Any] | None) -> None:
    """Refuse a run of samples stuck at the sensor's calibrated limit (or at the column's extreme)."""
    limits = []
    if cal:
        lo = cal["gain"] * cal["v_min"] + cal["offset"]
        hi = cal["gain"] * cal["v_max"] + cal["offset"]
        limits = [min(lo, hi), max(lo, hi)]
    for lim in limits:
        tol = 1e-9 * max(abs(lim), 1.0)
        run, start = _longest_run(np.abs(vals - lim) <= tol + 1e-12)
        if run >= SATURATION_RUN:
            raise LogError(f"{path}: sensor {name} saturated at its range limit {lim:.6g} for {run} samples "
                           f"(from data row {start + 1}): the true value is unknown there; re-run with a "
                           "smaller excitation or a wider sensor range")
    # a flat top on a noisy pressure signal: the same extreme value repeated (an amplifier or a
    # DAQ range saturating before the calibrated limit)
    if name == "x" or len(np.unique(vals)) < 0.1 * len(vals):
        return
    for ext in (float(np.max(vals)), float(np.min(vals))):
        run, start = _longest_run(vals == ext)
        spread = float(np.max(vals) - np.min(vals))
        if run >= 4 * SATURATION_RUN and spread > 0 and len(vals) > 100:
            raise LogError(f"{path}: sensor {name} stuck at {ext:.6g} for {run} samples (from data row "
                           f"{start + 1}), the extreme of the column: a saturated sensor")


def load_logs(folder: str | Path, plant: PlantParams) -> LogSet:
    """Read and check the logs in ``folder`` against the rig's nominal ``plant`` (module docstring)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise LogError(f"--logs {folder}: no such folder")
    mpath = folder / MANIFEST
    if not mpath.is_file():
        raise LogError(f"{folder}: no {MANIFEST} (not an excitation folder, or the run was interrupted "
                       "before its first segment ended)")
    try:
        man = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise LogError(f"{mpath}: not valid JSON: {exc}") from exc
    if not isinstance(man, dict) or not isinstance(man.get("segments"), list) or not man["segments"]:
        raise LogError(f"{mpath}: no segments listed")
    period = man.get("control_period_s")
    if not isinstance(period, int | float) or not period > 0:
        raise LogError(f"{mpath}: control_period_s={period!r}: must be a number > 0")
    if abs(period - plant.control_period) > 1e-12:
        plant = plant.replace(control_period=float(period))
    cal = man.get("calibration") or {}
    segs = []
    edited: list[str] = []
    for e in man["segments"]:
        f = folder / str(e.get("file", ""))
        if not f.is_file():
            raise LogError(f"{mpath}: segment {e.get('name')!r} lists {f.name}, which is missing from {folder}")
        with warnings.catch_warnings():
            warnings.simplefilter("error", ReplayWarning)
            try:
                log = read_commands(f, plant)
            except ReplayWarning as w:
                raise LogError(f"{f}: {w}") from None
            except ReplayInputError as exc:
                raise LogError(str(exc)) from None
        meas = _read_measured(f, int(e.get("rows", len(log.t))))
        if len(log.t) != len(meas[_MEASURED[0]]):
            raise LogError(f"{f}: {len(log.t)} command rows but {len(meas[_MEASURED[0]])} measured rows")
        if np.any(np.diff(log.periods) != 1):
            raise LogError(f"{f}: rows are not one control period apart (a gap in the log); the identifier "
                           "needs every period")
        pl, pr, x = (meas[c] for c in _MEASURED)
        _check_units(f, pl, pr, x, plant)
        for name, vals in (("p_left", pl), ("p_right", pr), ("x", x)):
            _check_saturation(f, name, vals, cal.get(name))
        sha = e.get("sha256")
        if sha and hashlib.sha256(f.read_bytes()).hexdigest() != sha:
            edited.append(f.name)
        segs.append(SegmentLog(name=str(e["name"]), kind=str(e.get("kind", "")), entry=e, t=log.t, u=log.u,
                               pl=pl, pr=pr, x=x, holdout=bool(e.get("holdout", False)),
                               neutral_rows=int(e.get("neutral_rows", 0))))
    planned = man.get("planned") or []
    absent = [n for n in planned if n not in {s.name for s in segs}]
    if absent:
        man = {**man, "absent": absent}
    if edited:
        man = {**man, "edited": edited}
    return LogSet(folder=folder, manifest=man, segments=segs, period=float(period))
