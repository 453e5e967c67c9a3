"""Tests of the LMI pole-clustering synthesis (baselines/lmi/)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from baselines.lmi import (
    BETA_TILDE_RANGE,
    PAPER_K_DESIGN1,
    Design2Envelope,
    DRegion,
    LmiResult,
    closed_loop_poles,
    compare_design2,
    d_stability_margin,
    design2_envelope,
    max_uncertainty_ratio,
    plot_dregion,
    run_synthesize,
    synthesize_design2,
    synthesize_gains,
)
from baselines.lmi import input_gain_h as _input_gain_h
from pneumatic_env.exceptions import (
    ConfigError,
    InfeasibleRegionError,
    SolverError,
    SynthesisError,
)
from pneumatic_env.params import PlantParams, flow_constants

OBJECTIVES = ["feasibility", "fastest_decay", "min_gain"]


def _roots(k: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Roots of s^2 + b k_2 s + b k_1 by the quadratic formula, shape (n, 2)."""
    c, d = b * k[1], b * k[0]
    disc = np.sqrt((c * c / 4.0 - d).astype(complex))
    return np.stack([-c / 2.0 - disc, -c / 2.0 + disc], axis=-1)


def _inside(poles: np.ndarray, region: DRegion) -> np.ndarray:
    """Membership by the defining inequalities (independent of DRegion.distance)."""
    re, im = poles.real, np.abs(poles.imag)
    return (
        (re >= region.lambda_min)
        & (re <= region.lambda_max)
        & (im <= math.tan(region.theta) * (-re))
    )


@pytest.fixture(scope="module")
def paper_results() -> dict[str, LmiResult]:
    """Design 1 results on the paper region, one per objective."""
    region = DRegion.paper()
    return {obj: synthesize_gains(region, BETA_TILDE_RANGE, objective=obj) for obj in OBJECTIVES}


# ---------------------------------------------------------------------------------- D-region
def test_paper_region_values() -> None:
    """DRegion.paper() holds the paper's Sec. 6 values."""
    r = DRegion.paper()
    assert (r.lambda_min, r.lambda_max) == (-120.0, -2.0)
    assert r.theta == pytest.approx(math.acos(0.7))
    assert r.min_damping == pytest.approx(0.7)


@pytest.mark.parametrize(
    ("lmin", "lmax", "theta", "word"),
    [
        (-1.0, -2.0, 0.7, "lambda_min"),
        (-2.0, -2.0, 0.7, "lambda_min"),
        (-10.0, 1.0, 0.7, "lambda_max"),
        (-10.0, -1.0, 0.0, "theta"),
        (-10.0, -1.0, math.pi / 2, "theta"),
        (-10.0, -1.0, float("nan"), "theta"),
    ],
)
def test_ill_formed_region_refused(lmin: float, lmax: float, theta: float, word: str) -> None:
    """Empty strip, strip touching the axis, degenerate sector are refused."""
    with pytest.raises(InfeasibleRegionError, match=word):
        DRegion(lmin, lmax, theta)


def test_distance_known_answer() -> None:
    """Signed distances to the boundary against hand values."""
    r = DRegion.paper()
    s = math.sin(r.theta)
    # -8: nearest boundary is the sector ray at distance 8 sin(theta).
    # -50 + 10j: sector distance 50 sin - 10 cos; -130 is 10 left of lambda_min; -1 is 1 right.
    poles = np.array([-8.0, -50.0 + 10.0j, -130.0, -1.0])
    expected = [8.0 * s, 50.0 * s - 10.0 * math.cos(r.theta), -10.0, -1.0]
    np.testing.assert_allclose(r.distance(poles), expected, rtol=1e-12)
    assert r.contains([-8.0, -50.0 + 10.0j])
    assert not r.contains([-8.0, -130.0])
    assert r.contains([-121.0], tol=1.0 + 1e-9)


@settings(max_examples=200, deadline=None)
@given(
    re=st.floats(-200.0, 10.0, allow_nan=False),
    im=st.floats(-200.0, 200.0, allow_nan=False),
)
def test_distance_sign_matches_membership(re: float, im: float) -> None:
    """The sign of distance() agrees with the defining inequalities."""
    r = DRegion.paper()
    d = float(r.distance(complex(re, im)))
    inside = bool(_inside(np.array([complex(re, im)]), r)[0])
    if abs(d) > 1e-9:
        assert (d > 0) == inside


# ------------------------------------------------------------------------- poles and margins
def test_closed_loop_poles_known_answer() -> None:
    """Poles of A - b B K against factored polynomials."""
    # s^2 + 20 s + 96 = (s + 8)(s + 12)
    np.testing.assert_allclose(closed_loop_poles([96.0, 20.0], 1.0), [-12.0, -8.0], atol=1e-10)
    # b = 2, K = [13, 3]: s^2 + 6 s + 26 -> -3 +- 4.3589j
    p = closed_loop_poles([13.0, 3.0], 2.0)
    np.testing.assert_allclose(p, [-3 - math.sqrt(17) * 1j, -3 + math.sqrt(17) * 1j], atol=1e-10)
    bs = np.linspace(0.1, 2.0, 7)
    assert closed_loop_poles([13.0, 3.0], bs).shape == (7, 2)
    with pytest.raises(ConfigError):
        closed_loop_poles([1.0, 2.0, 3.0], 1.0)


def test_margin_known_answer() -> None:
    """Margin of poles -8, -12 is 8 sin(theta) (nearest boundary is the sector)."""
    # poles -8 and -12 at b = 1: margin = 8 sin(theta) (sector ray, closer than lambda_max)
    r = DRegion.paper()
    assert d_stability_margin([96.0, 20.0], r, (1.0, 1.0), grid=3) == pytest.approx(
        8.0 * math.sin(r.theta)
    )


def test_paper_k_design1_not_d_stable() -> None:
    """Paper K = [177.8, 74.9]: fast pole ~ -139.4 at beta~_max, margin < 0."""
    k = np.array(PAPER_K_DESIGN1)
    b_lo, b_hi = BETA_TILDE_RANGE
    assert b_lo == pytest.approx(0.1068, abs=1e-4)
    assert b_hi == pytest.approx(1.8933, abs=1e-4)
    fast = closed_loop_poles(k, b_hi)[0]
    assert fast.imag == 0.0
    assert fast.real == pytest.approx(-139.4, abs=1.0)
    # s^2 + b 74.9 s + b 177.8 at b_max, by hand
    c, d = b_hi * 74.9, b_hi * 177.8
    assert fast.real == pytest.approx(-c / 2 - math.sqrt(c * c / 4 - d), rel=1e-9)
    margin = d_stability_margin(k, DRegion.paper(), BETA_TILDE_RANGE)
    assert margin < 0.0
    assert margin == pytest.approx(fast.real + 120.0, abs=1e-6)
    # ...while it is fine at the lower vertex.
    assert DRegion.paper().contains(closed_loop_poles(k, b_lo))


# ------------------------------------------------------------------------------- synthesis
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_synthesised_poles_inside_on_dense_grid(
    paper_results: dict[str, LmiResult], objective: str
) -> None:
    """Every pole on a 5001-point grid lies in D, for each objective."""
    res = paper_results[objective]
    region = DRegion.paper()
    bs = np.linspace(*BETA_TILDE_RANGE, 5001)
    poles = _roots(res.K, bs)
    assert np.all(_inside(poles, region)), objective
    assert res.margin > 0.0
    assert res.margin == pytest.approx(
        d_stability_margin(res.K, region, BETA_TILDE_RANGE, grid=res.grid)
    )
    np.testing.assert_allclose(np.sort_complex(res.poles_min), np.sort_complex(poles[0]), atol=1e-8)
    np.testing.assert_allclose(np.sort_complex(res.poles_max), np.sort_complex(poles[-1]), atol=1e-8)
    assert res.status in ("optimal", "optimal_inaccurate")
    assert res.objective == objective and res.design == "design1"


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_p_positive_definite_trace_one(paper_results: dict[str, LmiResult], objective: str) -> None:
    """P is symmetric positive definite with trace 1."""
    P = paper_results[objective].P
    np.testing.assert_allclose(P, P.T, atol=1e-12)
    assert np.min(np.linalg.eigvalsh(P)) > 0.0
    assert np.trace(P) == pytest.approx(1.0, abs=1e-7)


def test_p_is_a_lyapunov_matrix_at_both_vertices(paper_results: dict[str, LmiResult]) -> None:
    """A_cl P + P A_cl^T < 0 at both vertices."""
    res = paper_results["feasibility"]
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    for b in BETA_TILDE_RANGE:
        acl = A - b * B @ res.K.reshape(1, 2)
        q = acl @ res.P + res.P @ acl.T
        assert np.max(np.linalg.eigvalsh(q)) < 0.0


def test_objectives_do_what_they_say(paper_results: dict[str, LmiResult]) -> None:
    """Objective fastest_decay decays faster, min_gain has the smaller gain."""
    feas, fast, small = (paper_results[o] for o in OBJECTIVES)
    assert fast.decay_rate > feas.decay_rate + 0.5
    assert fast.decay_rate >= fast.objective_value - 1e-6
    assert np.linalg.norm(small.K) < 0.6 * np.linalg.norm(feas.K)
    assert np.linalg.norm(small.K) <= small.objective_value + 1e-9


def test_no_uncertainty_known_answer() -> None:
    """With beta~ = 1 exactly, the poles are the roots of s^2 + k_2 s + k_1."""
    region = DRegion.paper()
    res = synthesize_gains(region, (1.0, 1.0))
    k1, k2 = res.K
    # b = 1: s^2 + k2 s + k1, roots by hand
    disc = complex(k2 * k2 / 4.0 - k1) ** 0.5
    hand = np.sort_complex(np.array([-k2 / 2 - disc, -k2 / 2 + disc]))
    np.testing.assert_allclose(np.sort_complex(res.poles_min), hand, atol=1e-9)
    np.testing.assert_allclose(res.poles_min, res.poles_max)
    assert np.all(_inside(hand, region))
    assert res.margin == pytest.approx(float(np.min(region.distance(hand))))


def test_result_is_frozen(paper_results: dict[str, LmiResult]) -> None:
    """LmiResult is frozen, its arrays read-only, and it serialises to JSON."""
    res = paper_results["feasibility"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.margin = 1.0  # type: ignore[misc]
    for arr in (res.K, res.P, res.poles_min, res.poles_max):
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0] = 0.0
    json.dumps(res.to_dict())


# ---------------------------------------------------------------------------- infeasibility
def test_sector_too_narrow_refused() -> None:
    """A tiny sector cannot hold the poles over the uncertainty range."""
    with pytest.raises(InfeasibleRegionError, match="sector too narrow"):
        synthesize_gains(DRegion(-120.0, -2.0, 1e-3), BETA_TILDE_RANGE)


def test_strip_too_thin_refused() -> None:
    """A strip [-10, -9] cannot hold the poles over a ratio of 17.7."""
    with pytest.raises(InfeasibleRegionError, match="ratio"):
        synthesize_gains(DRegion(-10.0, -9.0, math.acos(0.7)), BETA_TILDE_RANGE)


def test_ratio_between_lmi_limit_and_strip_bound_refused_by_the_lmi() -> None:
    """The LMI itself (not the pre-check) detects infeasibility."""
    # 40 passes the necessary strip test (<= 60) but not the common-P LMIs (~30.5).
    with pytest.raises(InfeasibleRegionError, match="slack"):
        synthesize_gains(DRegion.paper(), (1.0, 40.0))


def test_max_uncertainty_ratio_brackets() -> None:
    """The LMI ratio limit lies between the Table 2 ratio and the strip bound."""
    r = max_uncertainty_ratio(DRegion.paper(), rtol=1e-2)
    assert 17.73 < r < 60.0
    synthesize_gains(DRegion.paper(), (1.0, 0.98 * r))


def test_bad_arguments() -> None:
    """Unknown objective, bad ranges and unknown solvers raise typed errors."""
    with pytest.raises(ConfigError):
        synthesize_gains(DRegion.paper(), objective="fast")  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        synthesize_gains(DRegion.paper(), (1.0, 0.5))
    with pytest.raises(ConfigError):
        synthesize_gains(DRegion.paper(), (-1.0, 1.0))
    with pytest.raises(SolverError):
        synthesize_gains(DRegion.paper(), solver="NO_SUCH_SOLVER")


def test_error_hierarchy() -> None:
    """Both synthesis errors are SynthesisErrors."""
    assert issubclass(InfeasibleRegionError, SynthesisError)
    assert issubclass(SolverError, SynthesisError)


# ------------------------------------------------------------------------------ Design 2
def test_input_gain_h_known_answer() -> None:
    """Input gain h at a mid-stroke point by hand, mirror symmetry, positivity."""
    p = PlantParams()
    c1, c2, pcr = flow_constants(p.zeta)
    pl = pr = 354.5e3
    x = 0.25
    v = p.dead_volume_left + p.area_left * x
    r_in = pl / p.supply_pressure  # 0.583 > p_cr: subsonic inflow from supply
    assert r_in > pcr and p.exhaust_pressure / pr < pcr  # choked outflow to exhaust
    f_l = p.supply_pressure * c2 * r_in ** (1 / p.zeta) * math.sqrt(1 - r_in ** ((p.zeta - 1) / p.zeta))
    f_r = -pr * c1
    hand = math.sqrt(p.gas_constant * p.ambient_temperature) * p.port_width * p.area_left * (f_l - f_r) / v
    assert float(_input_gain_h(pl, pr, x, 1.0, p)) == pytest.approx(hand, rel=1e-12)
    # Mirror symmetry: (P_l, P_r, x, +) <-> (P_r, P_l, L - x, -)
    a = _input_gain_h(400e3, 250e3, 0.1, 1.0, p)
    b = _input_gain_h(250e3, 400e3, p.stroke - 0.1, -1.0, p)
    assert float(a) == pytest.approx(float(b), rel=1e-12)
    hs = _input_gain_h(np.full(5, 300e3), np.linspace(150e3, 450e3, 5), np.linspace(0, 0.5, 5),
                       np.array([1, -1, 1, -1, 1.0]), p)
    assert np.all(hs > 0.0)


@pytest.fixture(scope="module")
def envelope() -> Design2Envelope:
    """Table 2 Design 2 envelope (coarse grid for speed)."""
    return design2_envelope(samples=31)


def test_design2_envelope(envelope: Design2Envelope) -> None:
    """b_min < b_max, both positive, extremes consistent with beta and h."""
    assert 0.0 < envelope.b_min < envelope.b_max
    assert 0.0 < envelope.h_min < envelope.h_max
    assert envelope.b_min == pytest.approx(0.075 * envelope.h_min)
    assert envelope.b_max == pytest.approx(1.3297 * envelope.h_max)
    assert envelope.ratio > 60.0  # beyond any PI gain on the paper region
    pl, pr, x, _ = envelope.argmin
    assert abs(4.9e-4 * (pl - pr)) <= 110.0 + 1e-9 and 0.0 <= x <= 0.5
    narrow = design2_envelope(samples=31, beta_range=(0.7023, 0.7023), position_range=(0.2, 0.3))
    assert envelope.b_min < narrow.b_min < narrow.b_max < envelope.b_max
    with pytest.raises(ConfigError):
        design2_envelope(pressure_margin=300e3)


def test_design2_full_envelope_infeasible(envelope: Design2Envelope) -> None:
    """The Table 2 envelope (ratio ~ 200) is refused with a hint."""
    with pytest.raises(InfeasibleRegionError, match="Narrow the envelope"):
        synthesize_design2(DRegion.paper(), envelope)


def test_design2_narrow_envelope_synthesis() -> None:
    """With beta known the PI synthesis succeeds, poles in D; paper gains compared."""
    env = design2_envelope(samples=31, beta_range=(0.7023, 0.7023))
    res = synthesize_design2(DRegion.paper(), env)
    assert res.design == "design2"
    assert res.beta_tilde_range == env.gain_range
    assert res.K[0] > 0.0 and res.K[1] > 0.0
    assert 1e-7 < res.K[1] < 1e-4  # K_p in m/N: of the paper's order of magnitude
    poles = _roots(res.K, np.geomspace(env.b_min, env.b_max, 4001))
    assert np.all(_inside(poles, DRegion.paper()))
    cmp = compare_design2(env, res)
    json.dumps(cmp)
    assert cmp["synthesised"]["margin"] > 0.0
    # As printed, the paper's slow pole is bounded by 2 K_i / K_p = 0.575 rad/s < 2.
    assert cmp["paper"]["slowest_pole_bound"] == pytest.approx(2 * 3.21 / 11.17)
    assert cmp["paper"]["margin"] < 0.0 and cmp["paper"]["dstable_b_interval"] is None


# ---------------------------------------------------------------------------------- output
def test_plot_writes_png(tmp_path: Path, paper_results: dict[str, LmiResult]) -> None:
    """plot_dregion writes a PNG file."""
    path = tmp_path / "d.png"
    out = plot_dregion(
        {"synth": paper_results["feasibility"], "paper": np.array(PAPER_K_DESIGN1)},
        DRegion.paper(), BETA_TILDE_RANGE, path,
    )
    assert out == str(path)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_run_synthesize(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """run_synthesize writes both figures and returns a JSON-able report."""
    rep = run_synthesize(out_dir=str(tmp_path))
    json.dumps(rep)
    assert (tmp_path / "dregion_design1.png").stat().st_size > 0
    assert (tmp_path / "dregion_design2.png").stat().st_size > 0
    assert rep["design1"]["paper"]["margin"] < 0.0
    assert rep["design1"]["synthesised"]["margin"] > 0.0
    assert "full_envelope_error" in rep["design2"]
    assert rep["design2"]["synthesised"]["margin"] > 0.0
    out = capsys.readouterr().out
    assert "OUTSIDE" in out and "INFEASIBLE" in out


@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize(("pl", "pr"), [
    (150e3, 150e3),   # both far below supply: choked inflow, subsonic outflow to exhaust
    (500e3, 500e3),   # both near supply: subsonic inflow, choked outflow
    (300e3, 580e3),   # asymmetric
    (650e3, 120e3),   # left above supply: flow reversal into the supply for u > 0
])
@pytest.mark.parametrize("x", [0.0, 0.17, 0.5])
def test_envelope_gain_is_the_plants_own_pressure_dynamics(pl: float, pr: float, x: float,
                                                           direction: float) -> None:
    """beta h u from the envelope equals the kernel's dF/dt = S_l dP_l - S_r dP_r at v = 0.

    At rest (no volume variation, the case eq. 10 neglects) with an ideal valve the plant's own
    right-hand side (pneumatic_env.kernel._rhs: flow function, volumes, choked/subsonic, flow
    reversal) gives dF/dt = beta h(P_l, P_r, x, sgn u) u for both spool directions.
    """
    from pneumatic_env import kernel as K

    p = PlantParams().replace(valve_order=0)
    arr = p.to_array()
    u = direction * 0.4 * p.spool_max
    _, _, dpl, dpr, _, _, _ = K._rhs(x, 0.0, pl, pr, 0.0, 0.0, 0.0, 0.0, u, arr)
    dfdt = p.area_left * dpl - p.area_right * dpr
    h = float(_input_gain_h(pl, pr, x, direction, p))
    assert p.beta * h * u == pytest.approx(dfdt, rel=1e-12, abs=1e-9)


def test_input_gain_h_needs_a_spool_direction() -> None:
    """sgn u = 0 (or anything but +-1) is refused with a message naming it."""
    with pytest.raises(ConfigError, match="sgn_u"):
        _input_gain_h(300e3, 300e3, 0.25, 0.0, PlantParams())
