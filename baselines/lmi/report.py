"""``pneumatic-force synthesize``'s report: both designs synthesised, printed, plotted, as JSON.

:func:`compare_design2` sets the paper's Design 2 gains beside a synthesised one on an
envelope; :func:`run_synthesize` synthesises Design 1 on Table 2's beta~ range and Design 2 on the
plant's envelope (falling back to :data:`DESIGN2_FALLBACK` when that is infeasible), prints
``K``, ``P``, the poles and margins beside the paper's gains, draws both D-region figures and
returns everything as a JSON-able dict.  The command line itself is
:mod:`baselines.synthesize_cli` (light, so that ``pneumatic-force --help`` does not import
cvxpy).
"""

from __future__ import annotations

import os
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from baselines.lmi.envelope import Design2Envelope, design2_envelope
from baselines.lmi.plot import plot_dregion
from baselines.lmi.region import (
    BETA_NOMINAL,
    BETA_TILDE_RANGE,
    PAPER_K_DESIGN1,
    PAPER_KI_DESIGN2,
    PAPER_KP_DESIGN2,
    DRegion,
    _poles_json,
    closed_loop_poles,
    d_stability_margin,
    dstable_interval,
)
from baselines.lmi.synthesis import (
    LmiResult,
    Objective,
    max_uncertainty_ratio,
    synthesize_design2,
    synthesize_gains,
)
from pneumatic_env.exceptions import InfeasibleRegionError
from pneumatic_env.jsonable import jsonable
from pneumatic_env.params import PlantParams

__all__ = ["DESIGN2_FALLBACK", "compare_design2", "run_synthesize"]


def _poles_at(K: ArrayLike, b_range: tuple[float, float]) -> dict[str, Any]:
    return {
        "K": np.asarray(K, float).tolist(),
        "poles_at_b_min": _poles_json(closed_loop_poles(K, b_range[0])),
        "poles_at_b_max": _poles_json(closed_loop_poles(K, b_range[1])),
    }


def compare_design2(
    envelope: Design2Envelope | None = None,
    result: LmiResult | None = None,
    region: DRegion | None = None,
    grid: int = 2001,
) -> dict[str, Any]:
    """Paper Design 2 gains vs a synthesised ``result`` on ``envelope`` (JSON-able dict).

    For each gain: ``K = [K_i, K_p]``, the closed-loop poles (rad/s) at ``b_min`` and ``b_max``,
    the D-stability margin (rad/s) over the envelope, and the interval of ``b`` (N/(s m)) over
    which it is D-stable (searched over ``[b_min/100, 100 b_max]``).  Two readings of the
    paper's gains are reported: "paper" as printed (``K_p = 11.17e-6`` m/N, ``K_i = 3.21e-6``
    m/(N s)) and "paper_swapped" (the two numbers exchanged, i.e. the printed pair read in the
    order ``K = [k_1, k_2]`` of Design 1).  As printed the slow pole never exceeds
    ``2 K_i / K_p = 0.575`` rad/s in magnitude, so it can never reach ``lambda_max = -2``.
    """
    env = design2_envelope() if envelope is None else envelope
    reg = DRegion.paper() if region is None else region
    b_range = env.gain_range
    gains: dict[str, np.ndarray] = {
        "paper": np.array([PAPER_KI_DESIGN2, PAPER_KP_DESIGN2]),
        "paper_swapped": np.array([PAPER_KP_DESIGN2, PAPER_KI_DESIGN2]),
    }
    if result is not None:
        gains["synthesised"] = result.K
    out: dict[str, Any] = {"envelope": env.to_dict(), "region": reg.to_dict()}
    for name, k in gains.items():
        entry = _poles_at(k, b_range)
        entry["margin"] = d_stability_margin(k, reg, b_range, grid)
        entry["slowest_pole_bound"] = float(2.0 * k[0] / k[1])
        interval = dstable_interval(k, reg, b_range[0] / 100.0, b_range[1] * 100.0)
        entry["dstable_b_interval"] = None if interval is None else list(interval)
        out[name] = entry
    return out


#: Narrower Design 2 envelope used when the Table 2 envelope is infeasible: beta known (nominal).
DESIGN2_FALLBACK: dict[str, Any] = {"beta_range": (BETA_NOMINAL, BETA_NOMINAL)}


def _dstable_text(interval: Any) -> str:
    """'D-stable for b in [lo, hi] N/(s m)' (4 digits), or 'D-stable for no b in the envelope'."""
    if interval is None:
        return "D-stable for no b in the envelope"
    lo, hi = interval
    return f"D-stable for b in [{lo:.4g}, {hi:.4g}] N/(s m)"


def _fmt_poles(poles: ArrayLike) -> str:
    return ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in np.asarray(poles, complex).reshape(-1))


def run_synthesize(
    plant: PlantParams | None = None,
    out_dir: str = ".",
    region: DRegion | None = None,
    objective: Objective = "feasibility",
) -> dict[str, Any]:
    """Synthesise and report Design 1 and Design 2 gains; write two PNGs; return a JSON dict.

    Prints ``K``, ``P``, the poles at both vertices and the margin (rad/s) of the synthesised
    Design 1 gain and of the paper's (whose margin is negative), then the Design 2 envelope and
    synthesis against the paper's ``K_p``, ``K_i``.  If the Table 2 envelope is infeasible, the
    error is reported and Design 2 is synthesised on :data:`DESIGN2_FALLBACK` (beta known) as
    well.  Writes ``dregion_design1.png`` and ``dregion_design2.png`` into ``out_dir``.
    """
    plant = PlantParams() if plant is None else plant
    reg = DRegion.paper() if region is None else region
    os.makedirs(out_dir, exist_ok=True)
    report: dict[str, Any] = {"region": reg.to_dict(), "objective": objective}

    # ---- Design 1
    d1 = synthesize_gains(reg, BETA_TILDE_RANGE, objective=objective)
    paper_k = np.array(PAPER_K_DESIGN1)
    paper_margin = d_stability_margin(paper_k, reg, BETA_TILDE_RANGE)
    print(f"D-region: lambda in [{reg.lambda_min:g}, {reg.lambda_max:g}] rad/s, "
          f"theta = {reg.theta:.4f} rad (zeta >= {reg.min_damping:.3f})")
    print(f"Design 1, beta~ in [{BETA_TILDE_RANGE[0]:.4f}, {BETA_TILDE_RANGE[1]:.4f}], "
          f"objective {objective!r}: status {d1.status}")
    print(f"  K = [{d1.K[0]:.4f}, {d1.K[1]:.4f}]  (1/s^2, 1/s)")
    print(f"  P (trace 1) = {np.array2string(d1.P, precision=5)}")
    print(f"  poles at beta~_min: {_fmt_poles(d1.poles_min)}")
    print(f"  poles at beta~_max: {_fmt_poles(d1.poles_max)}")
    print(f"  margin = {d1.margin:.4g} rad/s, decay rate = {d1.decay_rate:.4g} rad/s")
    print(f"Paper K = [{paper_k[0]}, {paper_k[1]}]: poles at beta~_min: "
          f"{_fmt_poles(closed_loop_poles(paper_k, BETA_TILDE_RANGE[0]))}; at beta~_max: "
          f"{_fmt_poles(closed_loop_poles(paper_k, BETA_TILDE_RANGE[1]))}; "
          f"margin = {paper_margin:.4g} rad/s ({'inside' if paper_margin > 0 else 'OUTSIDE'} D)")
    report["design1"] = {
        "synthesised": d1.to_dict(),
        "paper": {**_poles_at(paper_k, BETA_TILDE_RANGE), "margin": paper_margin},
    }
    path1 = plot_dregion(
        {"synthesised": d1, "paper K": paper_k}, reg, BETA_TILDE_RANGE,
        os.path.join(out_dir, "dregion_design1.png"), title="Design 1: poles over beta~ range",
    )

    # ---- Design 2
    env = design2_envelope(plant)
    ratio_limit = max_uncertainty_ratio(reg)
    print(f"Design 2 envelope: h in [{env.h_min:.4g}, {env.h_max:.4g}] N/(s m), "
          f"b in [{env.b_min:.4g}, {env.b_max:.4g}] N/(s m), ratio {env.ratio:.4g} "
          f"(LMI limit for this region ~ {ratio_limit:.4g})")
    d2_report: dict[str, Any] = {"envelope": env.to_dict(), "lmi_ratio_limit": ratio_limit}
    d2: LmiResult | None = None
    d2_title = "the Table 2 envelope"
    try:
        d2 = synthesize_design2(reg, env, objective)
    except InfeasibleRegionError as exc:
        print(f"  full envelope: INFEASIBLE: {exc}")
        d2_report["full_envelope_error"] = str(exc)
        env = design2_envelope(plant, **DESIGN2_FALLBACK)
        print(f"  fallback envelope {DESIGN2_FALLBACK}: b in [{env.b_min:.4g}, "
              f"{env.b_max:.4g}] N/(s m), ratio {env.ratio:.4g}")
        d2_title = f"the fallback envelope {DESIGN2_FALLBACK} (Table 2 envelope infeasible)"
        d2_report["fallback"] = {"arguments": {k: list(v) for k, v in DESIGN2_FALLBACK.items()},
                                 "envelope": env.to_dict()}
        try:
            d2 = synthesize_design2(reg, env, objective)
        except InfeasibleRegionError as exc2:
            print(f"  fallback envelope: INFEASIBLE: {exc2}")
            d2_report["fallback_error"] = str(exc2)
    if d2 is not None:
        print(f"  synthesised K_i = {d2.K[0]:.4g} m/(N s), K_p = {d2.K[1]:.4g} m/N; "
              f"poles at b_min: {_fmt_poles(d2.poles_min)}; at b_max: {_fmt_poles(d2.poles_max)};"
              f" margin {d2.margin:.4g} rad/s")
        d2_report["synthesised"] = d2.to_dict()
    cmp = compare_design2(env, d2, reg)
    for name in ("paper", "paper_swapped"):
        e = cmp[name]
        print(f"  {name}: K_i = {e['K'][0]:.4g}, K_p = {e['K'][1]:.4g}; poles at b_min "
              f"{_fmt_poles([complex(*q) for q in e['poles_at_b_min']])}; at b_max "
              f"{_fmt_poles([complex(*q) for q in e['poles_at_b_max']])}; margin "
              f"{e['margin']:.4g} rad/s; {_dstable_text(e['dstable_b_interval'])}")
    d2_report["comparison"] = cmp
    gains2: dict[str, LmiResult | ArrayLike] = {
        "paper (K_p=11.17e-6, K_i=3.21e-6)": cmp["paper"]["K"],
        "paper swapped": cmp["paper_swapped"]["K"],
    }
    if d2 is not None:
        gains2 = {"synthesised": d2, **gains2}
    path2 = plot_dregion(
        gains2, reg, env.gain_range, os.path.join(out_dir, "dregion_design2.png"),
        title=f"Design 2: poles over b = beta h in {d2_title}",
    )
    report["design2"] = d2_report
    report["figures"] = [path1, path2]
    return cast(dict[str, Any], jsonable(report))
