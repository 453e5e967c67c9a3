"""The staged fit: valve and thermodynamics first, friction second, then intervals and checks.

Stage 1 fits the valve and thermodynamic parameters (``beta``, ``alpha``, the dead volumes, the
valve's frequency, damping and null offset) to the measured pressures, replayed with the
measured piston motion imposed (:func:`.replays.pressure_replay`), so the still unknown friction
does not enter.  Stage 2 fits the friction (``static_friction``, ``coulomb_friction``,
``viscous_friction``, ``stribeck_velocity``; ``mass`` when asked) to the measured position and
pressures, replayed through the whole kernel over short windows started from the measured state
(:func:`.replays.window_replay`).  Each stage is a bounded nonlinear least squares
(``scipy.optimize.least_squares``, trust-region reflective) on residuals weighted by the sensor
noise; every Jacobian is one batched call (the point and its finite-difference perturbations,
rows in parallel).

The sensor noise comes from the ``hold`` segments (valve centred, piston at rest): the standard
deviation of the pressures and the position about a straight line, less the DAQ quantization's
share (q^2 / 12).

Intervals (95 %): from the Jacobian, the wider of ``1.96 sqrt(diag(s^2 (J^T J)^-1))`` inflated
for the residuals' lag-1 correlation rho by (1 + rho) / (1 - rho) and the cluster-robust
(sandwich) interval over the segments with Student's t quantile for their number (in stage 1
each segment is one replay from one initial state; in stage 2 the windows of one segment share
its speed, position and friction level: residuals correlated in any way inside a segment);
and by bootstrap over segments (segments drawn with replacement, one Gauss-Newton step from
the fit on each draw).  The reported interval is the union of the two, clipped to the fit's
physical bounds (alpha in [1, zeta], frictions and areas >= 0, ...; a clip, not a transform: the estimate
itself never leaves them).  A parameter whose interval is wider than its value,
or whose column of the Jacobian is zero (the logs do not move the residuals when it changes),
is named in a warning; so are pairs correlated beyond ``CORRELATION_WARN``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..exceptions import ConfigError
from ..params import PlantParams
from .data import WINDOW, estimate_noise, prepare, validate
from .logs import LogSet
from .lsq import INDEX, Problem, intervals, scale_of, solve
from .replays import pressure_replay, window_replay

__all__ = [
    "STAGE1",
    "STAGE2",
    "NOISE",
    "DEFAULT_FIT",
    "FitSpec",
    "ParamResult",
    "FitResult",
    "identify_logs",
    "estimate_noise",
    "CORRELATION_WARN",
    "CHARACTERISTIC",
]

#: stage 1: valve and thermodynamics (``valve_null_offset`` [m] is the spool position at a
#: centred command; not a PlantParams field: a correction of the valve calibration's neutral)
STAGE1: tuple[str, ...] = ("beta", "alpha", "dead_volume_left", "dead_volume_right", "valve_frequency",
                           "valve_damping", "valve_null_offset", "valve_overlap", "valve_leakage_area",
                           "valve_area_half")
#: the optional valve characteristic (docs/model.md sec. 2): fitted only when named in the
#: spec, which then makes the plant's ``valve_characteristic`` ``piecewise``
CHARACTERISTIC: tuple[str, ...] = ("valve_overlap", "valve_leakage_area", "valve_area_half")
#: stage 2: friction and, when asked, the moving mass
STAGE2: tuple[str, ...] = ("static_friction", "coulomb_friction", "viscous_friction", "stribeck_velocity",
                           "lugre_stiffness", "lugre_damping", "mass")
#: from the hold segments, not by least squares
NOISE: tuple[str, ...] = ("pressure_noise", "position_noise")
DEFAULT_FIT: tuple[str, ...] = ("beta", "alpha", "dead_volume_left", "dead_volume_right", "valve_frequency",
                                "valve_damping", "valve_null_offset", "static_friction", "coulomb_friction",
                                "viscous_friction", "stribeck_velocity", "pressure_noise", "position_noise")
CORRELATION_WARN = 0.98
#: relative 95 % half-width above which a parameter counts as not determined by the logs
UNDETERMINED = 0.5
#: RK4 step of the fit's replays [s] (against a 25 us reference: under 1 Pa and 0.1 um)
FIT_STEP = 2e-4

# (lower, upper, scale) of each fittable parameter; None: from the plant
_BOUNDS: dict[str, tuple[float, float]] = {
    "beta": (0.02, 3.0), "alpha": (1.0, 1.3997), "dead_volume_left": (2e-7, 5e-4),
    "dead_volume_right": (2e-7, 5e-4), "valve_frequency": (5.0, 1000.0), "valve_damping": (0.05, 3.0),
    "valve_null_offset": (-1.0, 1.0), "static_friction": (0.0, 1000.0), "coulomb_friction": (0.1, 1000.0),
    "viscous_friction": (0.0, 1e4), "stribeck_velocity": (1e-4, 1.0), "lugre_stiffness": (1e3, 1e8),
    "lugre_damping": (0.0, 1e5), "mass": (0.01, 100.0),
    # the characteristic's bounds are those PlantParams accepts: overlap in +-u_max / 2 (as a
    # fraction of u_max here), leakage in [0, 10 %] of W u_max (fraction), area at half opening
    "valve_overlap": (-0.5, 0.5), "valve_leakage_area": (0.0, 0.1), "valve_area_half": (0.15, 0.95),
}
#: bounds given as fractions of u_max (``valve_*`` offsets) or of the full area W u_max
_REL_UMAX = ("valve_null_offset", "valve_overlap")
_REL_AREA = ("valve_leakage_area",)
_UNITS = {"valve_null_offset": "m"}


@dataclass(frozen=True)
class FitSpec:
    """What is fitted (``fit``: names from :data:`STAGE1`, :data:`STAGE2`, :data:`NOISE`) and
    what is fixed (``fixed``: PlantParams overrides applied before the fit, e.g. a measured
    mass).  Everything else comes from the rig's preset (geometry and supply: the datasheet).
    """

    fit: tuple[str, ...] = DEFAULT_FIT
    fixed: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        allowed = set(STAGE1) | set(STAGE2) | set(NOISE)
        fit = tuple(self.fit)
        bad = [n for n in fit if n not in allowed]
        if bad:
            raise ConfigError(f"identification fit: {bad} cannot be fitted; allowed {sorted(allowed)}")
        if len(set(fit)) != len(fit):
            raise ConfigError(f"identification fit: a name is repeated in {list(fit)}")
        both = sorted(set(fit) & set(self.fixed))
        if both:
            raise ConfigError(f"identification: {both} both fitted and fixed")
        object.__setattr__(self, "fit", fit)

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> FitSpec:
        """From a YAML block ``{fit: [names], fixed: {name: value}}``."""
        d = dict(d or {})
        bad = set(d) - {"fit", "fixed"}
        if bad:
            raise ConfigError(f"identification spec: unknown key(s) {sorted(bad)}; allowed fit, fixed")
        fit = d.get("fit", list(DEFAULT_FIT))
        fixed = d.get("fixed") or {}
        if not isinstance(fit, list) or not all(isinstance(n, str) for n in fit):
            raise ConfigError("identification spec: fit must be a list of parameter names")
        if not isinstance(fixed, dict):
            raise ConfigError("identification spec: fixed must be a mapping of PlantParams fields to values")
        return cls(fit=tuple(fit), fixed=dict(fixed))


@dataclass
class ParamResult:
    """One parameter's estimate (SI units) with its 95 % intervals."""

    name: str
    value: float
    initial: float
    stage: str
    ci_jacobian: tuple[float, float] = (math.nan, math.nan)
    ci_bootstrap: tuple[float, float] = (math.nan, math.nan)
    determined: bool = True
    note: str = ""

    @property
    def ci(self) -> tuple[float, float]:
        """The reported 95 % interval: the union of the Jacobian's and the bootstrap's."""
        lo = [v for v in (self.ci_jacobian[0], self.ci_bootstrap[0]) if math.isfinite(v)]
        hi = [v for v in (self.ci_jacobian[1], self.ci_bootstrap[1]) if math.isfinite(v)]
        return (min(lo) if lo else math.nan, max(hi) if hi else math.nan)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        unit = _UNITS.get(self.name) or PlantParams.unit(self.name)
        return {"value": self.value, "unit": unit, "initial": self.initial, "stage": self.stage,
                "ci95": list(self.ci), "ci95_jacobian": list(self.ci_jacobian),
                "ci95_bootstrap": list(self.ci_bootstrap), "determined": self.determined, "note": self.note}


@dataclass
class FitResult:
    """Everything :func:`identify_logs` found."""

    plant: PlantParams                  #: the fitted plant (control period of the logs)
    params: dict[str, ParamResult]
    offset: float                       #: valve null offset [m]
    correlations: dict[str, Any]
    warnings: list[str]
    residuals: dict[str, Any]
    stages: dict[str, Any]
    validation: dict[str, Any]
    traces: dict[str, Any]              #: held-out segments: measured and replayed arrays


# ---------------------------------------------------------------------------------------
# the whole fit


def identify_logs(logs: LogSet, plant: PlantParams, spec: FitSpec | None = None, n_boot: int = 200,
                  max_nfev: int = 40, progress: bool = True, seed: int = 0) -> FitResult:
    """Fit ``spec`` to ``logs``, starting from the rig's nominal ``plant`` (module docstring)."""
    spec = spec or FitSpec()
    plant = plant.replace(**spec.fixed) if spec.fixed else plant
    if any(n in spec.fit for n in CHARACTERISTIC) and plant.valve_characteristic != "piecewise":
        plant = plant.replace(valve_characteristic="piecewise")
    period = logs.period
    plant = _fit_grid(plant, period)
    umax = plant.spool_max
    warns: list[str] = []
    rng = np.random.default_rng(seed)
    absent = logs.manifest.get("absent") or []
    if absent:
        warns.append(f"segments planned but absent from the logs: {absent} (the run was cut short)")
    edited = logs.manifest.get("edited") or []
    if edited:
        warns.append(f"{edited}: changed since the excitation run (checksum differs from the manifest's); "
                     "they passed every check, but make sure the edit was meant")

    # --- sensor noise ------------------------------------------------------------------
    noise = estimate_noise(logs, plant)
    sig_p = noise["pressure_noise"] if noise["pressure_noise"] else plant.pressure_noise
    sig_x = noise["position_noise"] if noise["position_noise"] else plant.position_noise
    if noise["pressure_noise"] is None:
        warns.append("pressure_noise, position_noise: no hold segment (valve centred, piston at rest) in the "
                     "logs; the noise is not determined (the preset's values are used as the fit's weights)")
    sig_p = max(sig_p, 1.0)
    sig_x = max(sig_x, 1e-7)

    fit_segs = [s for s in logs.segments if not s.holdout]
    held = [s for s in logs.segments if s.holdout]
    if not fit_segs:
        raise ConfigError("identify: every segment is held out; nothing left to fit")
    if not held:
        warns.append("no held-out segment: the validation uses the fitted segments themselves")
        held = fit_segs
    prep = prepare(fit_segs, period, with_windows=True)
    params: dict[str, ParamResult] = {}
    stages: dict[str, Any] = {}
    cur = plant
    offset = 0.0
    base = cur.to_array()
    correlations: dict[str, Any] = {}
    resid_info: dict[str, Any] = {}

    def make_bar(desc: str, total: int) -> Any:
        if not progress:
            return None
        from tqdm.auto import tqdm

        return tqdm(total=total, desc=desc, unit="eval", leave=True)

    # --- stage 1: valve and thermodynamics on the pressures, motion imposed --------------
    names1 = [n for n in STAGE1 if n in spec.fit]
    N = len(prep.u)
    seg_of_row = np.repeat(np.arange(len(prep.starts) - 1), np.diff(prep.starts))
    if names1:
        meas = np.stack([prep.pl, prep.pr], axis=1)

        def run1(P: np.ndarray, off: np.ndarray) -> np.ndarray:
            out = np.empty((P.shape[0], N, 2))
            pressure_replay(P, off, prep.u, prep.xs, prep.starts, prep.pl0, prep.pr0, out)
            return ((out - meas[None]) / sig_p).reshape(P.shape[0], -1)

        theta0 = np.array([offset if n == "valve_null_offset" else float(getattr(cur, n)) for n in names1])
        if "valve_leakage_area" in names1 and theta0[names1.index("valve_leakage_area")] <= 0.0:
            # off its lower bound, where the solver's first step could not tell a leak from none
            theta0[names1.index("valve_leakage_area")] = 1e-4 * plant.port_width * umax
        lo = np.array([_BOUNDS[n][0] * _bound_unit(n, plant) for n in names1])
        hi = np.array([_BOUNDS[n][1] * _bound_unit(n, plant) for n in names1])
        if "alpha" in names1:
            hi[names1.index("alpha")] = plant.zeta
        sc = np.array([scale_of(n, v, umax, plant.port_width) for n, v in zip(names1, theta0, strict=True)])
        bar = make_bar("identify stage 1 (valve, thermodynamics)", max_nfev * 2)
        prob = Problem(names1, base, offset, theta0, sc, run1, bar)
        sol = solve(prob, np.zeros(len(names1)), (lo - theta0) / sc, (hi - theta0) / sc, max_nfev)
        if bar is not None:
            bar.close()
        th = prob.theta(sol.x)
        r = prob.fun(sol.x)
        J = prob.jac(sol.x) / sc[None, :]
        groups = np.repeat(seg_of_row, 2)
        # clusters of the robust covariance: the segments (each is one replay from one initial
        # state, so an error of that state or of the model runs through all its residuals)
        ci_j, ci_b, corr, coln = intervals(J, r, groups, th, n_boot, rng, clusters=groups, scale=sc)
        for i, n in enumerate(names1):
            params[n] = ParamResult(n, float(th[i]), float(theta0[i]), "valve/thermodynamics",
                                    (float(ci_j[i, 0]), float(ci_j[i, 1])), (float(ci_b[i, 0]), float(ci_b[i, 1])))
        correlations["stage1"] = {"names": names1, "matrix": np.nan_to_num(corr).round(4).tolist()}
        stages["stage1"] = {"names": names1, "nfev": prob.nfev, "cost": float(sol.cost), "status": int(sol.status),
                            "message": str(sol.message), "rms_weighted": float(np.sqrt(np.mean(r * r)))}
        for i, n in enumerate(names1):
            if n == "valve_null_offset":
                offset = float(th[i])
            else:
                base[INDEX[n]] = th[i]
        _flag(params, names1, coln, corr, warns)  # on the unclipped intervals: a clip hides no ignorance
        _clip_params(params, names1, lo, hi)
        resid_info["stage1_pressure_rms_Pa"] = float(np.sqrt(np.mean(r * r))) * sig_p

    # --- stage 2: friction on position and pressures, whole kernel over windows ----------
    names2 = [n for n in STAGE2 if n in spec.fit]
    if names2 and len(prep.windows) == 0:
        warns.append(f"{', '.join(names2)}: no segment with motion in the logs; not determined "
                     "(kept at the preset's values)")
        for n in names2:
            v = float(getattr(cur, n))
            params[n] = ParamResult(n, v, v, "friction", determined=False, note="no motion segment")
        names2 = []
    if names2:
        moving = [s for s in fit_segs if s.kind in ("move", "ramp", "free")]
        if not moving:
            warns.append("no move or ramp segment in the logs: the friction is fitted from the small motions of "
                         "the valve segments only")
        win = prep.windows
        x0 = prep.xs[win[:, 0]]
        v0 = prep.vs[win[:, 0]]
        pl0 = prep.plsm[win[:, 0]]
        pr0 = prep.prsm[win[:, 0]]
        rows = np.concatenate([np.arange(a, b) for a, b in win])
        meas2 = np.stack([prep.pl[rows] / sig_p, prep.pr[rows] / sig_p, prep.x[rows] / sig_x], axis=1)
        wscale = np.array([1.0 / sig_p, 1.0 / sig_p, 1.0 / sig_x])

        def run2(P: np.ndarray, off: np.ndarray) -> np.ndarray:
            out = np.zeros((P.shape[0], N, 3))
            window_replay(P, off, prep.u, win, x0, v0, pl0, pr0, out)
            return (out[:, rows, :] * wscale[None, None, :] - meas2[None]).reshape(P.shape[0], -1)

        theta0 = np.array([float(getattr(cur, n)) for n in names2])
        lo = np.array([_BOUNDS[n][0] for n in names2])
        hi = np.array([_BOUNDS[n][1] for n in names2])
        sc = np.array([scale_of(n, v, umax) for n, v in zip(names2, theta0, strict=True)])
        bar = make_bar("identify stage 2 (friction)", max_nfev * 2)
        prob = Problem(names2, base, offset, theta0, sc, run2, bar)
        sol = solve(prob, np.zeros(len(names2)), (lo - theta0) / sc, (hi - theta0) / sc, max_nfev)
        if bar is not None:
            bar.close()
        th = prob.theta(sol.x)
        r = prob.fun(sol.x)
        J = prob.jac(sol.x) / sc[None, :]
        wrow = np.repeat(np.arange(len(win)), np.diff(win, axis=1).ravel())
        groups = np.repeat(prep.win_seg[wrow], 3)
        # clusters: the segments, as in stage 1 (the windows of one ramp share its speed, position
        # and friction level: their residuals are not independent of each other)
        ci_j, ci_b, corr, coln = intervals(J, r, groups, th, n_boot, rng, clusters=groups, scale=sc)
        for i, n in enumerate(names2):
            params[n] = ParamResult(n, float(th[i]), float(theta0[i]), "friction",
                                    (float(ci_j[i, 0]), float(ci_j[i, 1])), (float(ci_b[i, 0]), float(ci_b[i, 1])))
            base[INDEX[n]] = th[i]
        correlations["stage2"] = {"names": names2, "matrix": np.nan_to_num(corr).round(4).tolist()}
        stages["stage2"] = {"names": names2, "nfev": prob.nfev, "cost": float(sol.cost), "status": int(sol.status),
                            "message": str(sol.message), "rms_weighted": float(np.sqrt(np.mean(r * r))),
                            "windows": int(len(win)), "window_s": WINDOW}
        _flag(params, names2, coln, corr, warns)
        _clip_params(params, names2, lo, hi)

    # --- noise ---------------------------------------------------------------------------
    for n in NOISE:
        if n in spec.fit:
            val = noise[n]
            if val is None:
                v = float(getattr(cur, n))
                params[n] = ParamResult(n, v, v, "noise", determined=False, note="no hold segment")
            else:
                ci = noise[n + "_ci"]
                params[n] = ParamResult(n, float(val), float(getattr(cur, n)), "noise", ci, ci)

    # --- the fitted plant ------------------------------------------------------------------
    changes: dict[str, Any] = {}
    for n, pr in params.items():
        if n == "valve_null_offset":
            continue
        changes[n] = pr.value
    if "static_friction" in changes or "coulomb_friction" in changes:
        fs = changes.get("static_friction", cur.static_friction)
        fc = changes.get("coulomb_friction", cur.coulomb_friction)
        if fs < fc:
            warns.append(f"static_friction {fs:.3g} N fitted below coulomb_friction {fc:.3g} N: set equal "
                         "(no Stribeck peak seen in the logs)")
            changes["static_friction"] = fc
            if "static_friction" in params:
                params["static_friction"].value = fc
    fitted = cur.replace(**changes)

    # --- validation on held-out segments ----------------------------------------------------
    validation, traces = validate(held, fitted, offset, period, sig_p, sig_x)
    resid_info.update(validation["summary"])
    return FitResult(plant=fitted, params=params, offset=offset, correlations=correlations, warnings=warns,
                     residuals=resid_info, stages=stages, validation=validation,
                     traces={"noise": noise, "held": traces})


def _clip(ci: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """An interval (p, 2) clipped to the fit's physical bounds (alpha in [1, zeta], a friction
    >= 0, ...): the estimate lies inside them, and so does the truth; a Gaussian interval's tail
    past a bound (an alpha above zeta, a negative f_s) is not a possible plant.  NaN stays NaN.
    """
    out = ci.copy()
    ok = np.isfinite(out)
    out[ok] = np.clip(out, lo[:, None], hi[:, None])[ok]
    return out


def _clip_params(params: dict[str, ParamResult], names: list[str], lo: np.ndarray, hi: np.ndarray) -> None:
    """Clip the stored intervals of ``names`` to the fit's bounds (:func:`_clip`)."""
    for i, n in enumerate(names):
        pr = params[n]
        cj = _clip(np.array([pr.ci_jacobian]), lo[i:i + 1], hi[i:i + 1])[0]
        cb = _clip(np.array([pr.ci_bootstrap]), lo[i:i + 1], hi[i:i + 1])[0]
        pr.ci_jacobian = (float(cj[0]), float(cj[1]))
        pr.ci_bootstrap = (float(cb[0]), float(cb[1]))


def _bound_unit(name: str, plant: PlantParams) -> float:
    """The unit of ``_BOUNDS[name]``: u_max, the full orifice area W u_max, or 1."""
    if name in _REL_UMAX:
        return plant.spool_max
    if name in _REL_AREA:
        return plant.spool_max * plant.port_width
    return 1.0


def _fit_grid(plant: PlantParams, period: float) -> PlantParams:
    """The plant on the logs' period with RK4 steps of about ``FIT_STEP`` (finer if the stability
    check asks for it): the replays' integration grid.
    """
    sub = max(1, math.ceil(period / FIT_STEP - 1e-9))
    for _ in range(8):
        try:
            return plant.replace(control_period=period, substeps=sub)
        except ConfigError:
            sub *= 2
    return plant.replace(control_period=period, substeps=sub)


def _flag(params: dict[str, ParamResult], names: list[str], coln: np.ndarray, corr: np.ndarray,
          warns: list[str]) -> None:
    """Mark and warn about parameters the logs do not determine, and strong correlations."""
    top = float(coln.max()) if len(coln) else 0.0
    for i, n in enumerate(names):
        pr = params[n]
        lo, hi = pr.ci
        signed = n in ("valve_null_offset", "valve_overlap")  # a shift about zero: no relative width
        scale = abs(pr.value) if not signed else 0.0
        if coln[i] <= 1e-9 * max(top, 1e-300):
            pr.determined = False
            pr.note = "the logs do not depend on it"
            warns.append(f"{n}: not determined by the logs (the replayed signals do not change with it); "
                         f"kept at {pr.value:.4g}")
        elif not signed and (not math.isfinite(hi - lo) or (hi - lo) / 2 > UNDETERMINED * scale):
            pr.determined = False
            pr.note = "95 % interval wider than half its value"
            warns.append(f"{n}: not determined by the logs (95 % interval {lo:.4g} .. {hi:.4g} around {pr.value:.4g})")
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            c = corr[i, j]
            if math.isfinite(c) and abs(c) > CORRELATION_WARN:
                warns.append(f"{names[i]} and {names[j]} are correlated ({c:+.3f}): the logs determine a "
                             "combination of them better than each")


def spec_names(spec: FitSpec, plant: PlantParams) -> tuple[list[str], list[str]]:
    """(fitted names, fixed PlantParams names) for the report: every other field is fixed."""
    fitted = list(spec.fit)
    fixed = [f.name for f in dataclasses.fields(PlantParams) if f.name not in fitted]
    return fitted, fixed
