"""What ``pneumatic-force identify`` writes: the identified preset, the JSON record, the report.

* ``identified.yaml``: a simulation preset (``configs/*.yaml`` format).  ``default.plant`` is
  the fitted plant (the rig preset's geometry and supply, the fitted values, the simulation's
  own integration grid); ``default.randomize`` draws each determined fitted parameter over its
  95 % interval (asymmetric where the interval is); the top-level ``nominal:`` block is what Design 1 should use
  (the fitted beta, alpha and dead volumes); the ``identification:`` block names what was fitted
  and what was fixed, and where the values came from.
* ``identification.json``: values, intervals, correlations, residuals, warnings, the command.
* ``report.md`` and ``validation.png`` (measured vs replayed pressures, position and force of
  the held-out segments).

Everything is first written into a hidden staging folder inside the output folder, then moved
into place file by file, ``identification.json`` last: an interrupted run leaves no file that
looks finished.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..params import PlantParams
from .fit import FitResult, FitSpec

__all__ = ["OUTPUTS", "preset_block", "write_outputs"]

OUTPUTS = ("identified.yaml", "identification.json", "report.md", "validation.png")
#: fitted parameters that go into Design 1's nominal model
NOMINAL_FIELDS = ("beta", "alpha", "dead_volume_left", "dead_volume_right")
_GRID_FIELDS = ("control_period", "substeps")


def _clean(v: Any) -> Any:
    if isinstance(v, float | np.floating):
        return float(v) if math.isfinite(float(v)) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_clean(x) for x in v]
    if isinstance(v, np.ndarray):
        return _clean(v.tolist())
    if isinstance(v, np.integer):
        return int(v)
    return v


def _randomize(res: FitResult) -> dict[str, list[float]]:
    """Each determined parameter drawn over its 95 % interval as reported (asymmetric where the
    interval is: a clipped side, a bootstrap's skew), kept to plants PlantParams accepts.
    """
    p = res.plant
    out: dict[str, list[float]] = {}
    for n, pr in res.params.items():
        if n == "valve_null_offset" or not pr.determined:
            continue
        lo, hi = pr.ci
        if not (math.isfinite(lo) and math.isfinite(hi)):
            continue
        a, b = min(lo, pr.value), max(hi, pr.value)
        if b - a <= 1e-12 * abs(pr.value):
            b = a + 1e-12 * abs(pr.value)
        if n == "alpha":
            a, b = max(a, 1.0), min(b, p.zeta)
        if n in ("pressure_noise", "position_noise", "viscous_friction", "static_friction", "valve_damping",
                 "valve_leakage_area"):
            a = max(a, 0.0)
        if n in ("beta", "dead_volume_left", "dead_volume_right", "coulomb_friction", "stribeck_velocity",
                 "valve_frequency", "mass"):
            a = max(a, 1e-3 * pr.value)
        if n == "valve_overlap":
            a, b = max(a, -0.5 * p.spool_max), min(b, 0.5 * p.spool_max)
        if n == "valve_leakage_area":
            b = min(b, 0.1 * p.port_width * p.spool_max)
        if n == "valve_area_half":
            a, b = max(a, p.valve_leakage_area / (p.port_width * p.spool_max) + 1e-6), min(b, 1.0 - 1e-6)
        out[n] = [float(a), float(b)]
    if "valve_area_half" in out and "valve_leakage_area" in out:  # every corner: the area grows as it opens
        top = out["valve_leakage_area"][1] / (p.port_width * p.spool_max) + 1e-6
        out["valve_area_half"][0] = max(out["valve_area_half"][0], top)
        out["valve_area_half"][1] = max(out["valve_area_half"][1], out["valve_area_half"][0])
    if "static_friction" in out and "coulomb_friction" in out:
        # every draw must keep f_s >= f_c: the static range starts at the Coulomb range's top
        fc_hi = out["coulomb_friction"][1]
        out["static_friction"][0] = max(out["static_friction"][0], fc_hi)
        if out["static_friction"][1] < out["static_friction"][0]:
            out["static_friction"][1] = out["static_friction"][0]
    return out


def preset_block(res: FitResult, rig: PlantParams, reference: dict[str, Any] | None,
                 env: dict[str, Any] | None, spec: FitSpec, source: str) -> dict[str, Any]:
    """The identified preset as a dict (module docstring)."""
    defaults = PlantParams()
    plant: dict[str, Any] = {}
    fitted = res.plant
    for f in dataclasses.fields(PlantParams):
        if f.name in _GRID_FIELDS:
            continue
        v = getattr(fitted, f.name)
        if f.name in res.params or v != getattr(defaults, f.name):
            plant[f.name] = v
    block: dict[str, Any] = {"plant": plant, "randomize": _randomize(res)}
    if reference:
        block["reference"] = reference
    if env:
        block["env"] = env
    nominal = {n: float(getattr(fitted, n)) for n in NOMINAL_FIELDS}
    fitted_names = [n for n in spec.fit]
    fixed_names = [f.name for f in dataclasses.fields(PlantParams) if f.name not in res.params]
    return {
        "default": _clean(block),
        "nominal": _clean(nominal),
        "identification": _clean({
            "source": source,
            "fitted": fitted_names,
            "fixed_from_preset": fixed_names,
            "fixed_by_spec": dict(spec.fixed),
            "valve_null_offset_m": res.offset,
            "not_determined": [n for n, p in res.params.items() if not p.determined],
        }),
    }


def _header(source: str) -> str:
    return ("# Identified by `pneumatic-force identify` from the excitation logs of " + source + ".\n"
            "# default: the fitted plant; randomize: each fitted parameter over its 95 % interval;\n"
            "# nominal: Design 1's model (the fit); identification: what was fitted and fixed.\n"
            "# identification.json beside this file has the intervals, residuals and warnings.\n")


def _figure(path: Path, res: FitResult) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    held = res.traces["held"]
    n = max(len(held), 1)
    fig, axes = plt.subplots(4, n, figsize=(4.2 * n, 9.0), squeeze=False, sharex="col")
    for j, tr in enumerate(held):
        t = tr["t"]
        ax = axes[0, j]
        ax.plot(t, tr["pl"] / 1e3, color="0.6", lw=0.8, label="P_l measured")
        ax.plot(t, tr["pl_rep"] / 1e3, color="C0", lw=1.0, label="P_l replayed")
        ax.set_title(tr["segment"])
        ax.set_ylabel("P_l [kPa]")
        ax.legend(fontsize=7)
        ax = axes[1, j]
        ax.plot(t, tr["pr"] / 1e3, color="0.6", lw=0.8, label="P_r measured")
        ax.plot(t, tr["pr_rep"] / 1e3, color="C1", lw=1.0, label="P_r replayed")
        ax.set_ylabel("P_r [kPa]")
        ax.legend(fontsize=7)
        ax = axes[2, j]
        ax.plot(t, tr["x"] * 1e3, color="0.6", lw=0.8, label="x measured")
        ax.plot(t, tr["x_win"] * 1e3, color="C2", lw=1.0, label="x replayed (0.2 s windows)")
        ax.set_ylabel("x [mm]")
        ax.legend(fontsize=7)
        ax = axes[3, j]
        fm = tr["area_left"] * tr["pl"] - tr["area_right"] * tr["pr"]
        fr = tr["area_left"] * tr["pl_rep"] - tr["area_right"] * tr["pr_rep"]
        ax.plot(t, fm, color="0.6", lw=0.8, label="F measured")
        ax.plot(t, fr, color="C3", lw=1.0, label="F replayed")
        ax.set_ylabel("F [N]")
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=7)
    fig.suptitle("Held-out segments: measured vs replayed with the identified plant")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _report(res: FitResult, record: dict[str, Any]) -> str:
    lines = ["# Identification report", "", f"Command: `{record['command']}`", "",
             f"Logs: `{record['logs']}` ({record['n_segments']} segments, {record['seconds']:.1f} s); "
             f"held out for validation: {', '.join(record['heldout']) or 'none'}.", "",
             "## Parameters (95 % intervals: union of the Jacobian's and the bootstrap over segments)", "",
             "| parameter | value | unit | 95 % interval | initial | stage | determined |",
             "|---|---|---|---|---|---|---|"]
    for n, p in record["parameters"].items():
        lo, hi = p["ci95"]
        ci = f"{lo:.5g} .. {hi:.5g}" if lo is not None and hi is not None else "-"
        lines.append(f"| `{n}` | {p['value']:.5g} | {p['unit']} | {ci} | {p['initial']:.5g} | {p['stage']} | "
                     f"{'yes' if p['determined'] else 'NO: ' + p['note']} |")
    lines += ["", "## Warnings", ""]
    lines += [f"- {w}" for w in res.warnings] or ["- none"]
    lines += ["", "## Validation on the held-out segments", "",
              "Pressure replay with the measured motion imposed; position replayed by the whole kernel over "
              "0.2 s windows from the measured state. Ratio = rms residual / sensor noise (1.0 = noise only).", "",
              "| segment | pressure rms [Pa] | pressure ratio | windowed pressure ratio | windowed position rms [mm] |",
              "|---|---|---|---|---|"]
    for r in res.validation["segments"]:
        lines.append(f"| {r['segment']} | {r['pressure_rms_Pa']:.0f} | {r['pressure_ratio']:.3f} | "
                     f"{r['window_pressure_ratio']:.3f} | {r['window_position_rms_m'] * 1e3:.3f} |")
    lines += ["", "![measured vs replayed](validation.png)", "",
              f"Fit: stage 1 {res.stages.get('stage1', {}).get('nfev', 0)} evaluations, stage 2 "
              f"{res.stages.get('stage2', {}).get('nfev', 0)}; wall time {record['wall_s']:.1f} s.", ""]
    return "\n".join(lines)


def write_outputs(out: Path, res: FitResult, record: dict[str, Any], preset: dict[str, Any],
                  figures: bool = True) -> None:
    """Write the outputs into ``out`` (staged, then moved; ``identification.json`` last)."""
    stage = Path(tempfile.mkdtemp(dir=out, prefix=".identify-staging-"))
    try:
        (stage / "identified.yaml").write_text(
            _header(record["logs"]) + yaml.safe_dump(preset, sort_keys=False, default_flow_style=None))
        (stage / "report.md").write_text(_report(res, record))
        if figures:
            _figure(stage / "validation.png", res)
        (stage / "identification.json").write_text(json.dumps(_clean(record), indent=2, allow_nan=False) + "\n")
        for name in OUTPUTS:
            src = stage / name
            if src.exists():
                with open(src, "rb") as fh:
                    os.fsync(fh.fileno())
                os.replace(src, out / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
