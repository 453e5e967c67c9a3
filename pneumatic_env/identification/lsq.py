"""The least-squares machinery of the fit: scaled problems, batched Jacobians, intervals."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import t as student_t

from .. import kernel as K

__all__ = ["Problem", "solve", "intervals", "cluster_covariance", "scale_of", "INDEX"]


class Problem:
    """Residuals of one stage as a function of the scaled parameters q (theta = c + s q)."""

    def __init__(self, names: list[str], base: np.ndarray, offset: float, c: np.ndarray, sc: np.ndarray,
                 run: Callable[[np.ndarray, np.ndarray], np.ndarray], bar: Any = None) -> None:
        self.names = names
        self.base = base
        self.offset0 = offset
        self.c = c
        self.sc = sc
        self.run = run
        self.bar = bar
        self.idx = [INDEX.get(n, -1) for n in names]
        self._cache: dict[bytes, np.ndarray] = {}
        self.nfev = 0

    def theta(self, q: np.ndarray) -> np.ndarray:
        """Parameters [SI] of scaled ``q``."""
        return self.c + self.sc * q

    def rows(self, qs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Packed parameter rows and null offsets of the points ``qs`` (one batch)."""
        P = np.repeat(self.base[None, :], len(qs), axis=0)
        off = np.full(len(qs), self.offset0)
        for r, q in enumerate(qs):
            th = self.theta(q)
            for i, k in enumerate(self.idx):
                if k < 0:
                    off[r] = th[i]
                else:
                    P[r, k] = th[i]
        return P, off

    def fun(self, q: np.ndarray) -> np.ndarray:
        """Weighted residuals at ``q`` (cached for the Jacobian at the same point)."""
        key = q.tobytes()
        if key not in self._cache:
            P, off = self.rows([q])
            self._cache = {key: self.run(P, off)[0]}
            self.nfev += 1
            if self.bar is not None:
                self.bar.update(1)
        return self._cache[key]

    def jac(self, q: np.ndarray, step: float = 1e-3) -> np.ndarray:
        """Forward-difference Jacobian: all perturbed points replayed in one batched call."""
        r0 = self.fun(q)
        qs = []
        for i in range(len(q)):
            qi = q.copy()
            qi[i] += step
            qs.append(qi)
        P, off = self.rows(qs)
        R = self.run(P, off)
        if self.bar is not None:
            self.bar.update(1)
        return ((R - r0[None, :]) / step).T


#: kernel parameter index of every fittable PlantParams field
INDEX = {n: i for n, i in K._I.items()}


def scale_of(name: str, value: float, umax: float, width: float = 0.0) -> float:
    """Scale of a parameter in the solver's units: 10 % of its start; 1 % of u_max for the null
    offset and the overlap; 0.1 % of the full orifice area W u_max for the leakage; 0.05 for the
    area fraction at half opening.
    """
    if name in ("valve_null_offset", "valve_overlap"):
        return 0.01 * umax
    if name == "valve_leakage_area":
        return 1e-3 * umax * (width if width > 0 else 1.0)
    if name == "valve_area_half":
        return 0.05
    return 0.1 * abs(value) if value != 0 else 1.0


def solve(prob: Problem, q0: np.ndarray, lo: np.ndarray, hi: np.ndarray, max_nfev: int) -> Any:
    """Bounded trust-region least squares (scipy) of ``prob`` from ``q0``."""
    return least_squares(prob.fun, q0, jac=prob.jac, bounds=(lo, hi), method="trf", x_scale="jac",
                         max_nfev=max_nfev, xtol=1e-10, ftol=1e-10, gtol=1e-10)


def _lag1(r: np.ndarray) -> float:
    if len(r) < 3:
        return 0.0
    a = r[:-1] - r[:-1].mean()
    b = r[1:] - r[1:].mean()
    den = math.sqrt(float(a @ a) * float(b @ b))
    return float(a @ b) / den if den > 0 else 0.0


def cluster_covariance(J: np.ndarray, r: np.ndarray, clusters: np.ndarray, JTJ_inv: np.ndarray) -> np.ndarray:
    """Cluster-robust (sandwich) covariance of the least-squares estimate [theta units^2].

    ``(J^T J)^-1 (sum_c J_c^T r_c r_c^T J_c) (J^T J)^-1`` with the CR1 small-sample factor
    ``G / (G - 1) (n - 1) / (n - p)``: residuals may be correlated in any way inside a cluster
    (a replay window, a 0.2 s block of a segment) and are independent across clusters.  Unlike
    ``s^2 (J^T J)^-1`` it does not assume white residuals, and unlike an AR(1) inflation it does
    not assume their correlation's shape.
    """
    n, p = J.shape
    uniq, inv = np.unique(clusters, return_inverse=True)
    g = len(uniq)
    scores = np.zeros((g, p))
    np.add.at(scores, inv, J * r[:, None])
    meat = scores.T @ scores
    factor = g / max(g - 1, 1) * (n - 1) / max(n - p, 1)
    return factor * (JTJ_inv @ meat @ JTJ_inv)


def intervals(J: np.ndarray, r: np.ndarray, groups: np.ndarray, theta: np.ndarray, n_boot: int,
              rng: np.random.Generator, clusters: np.ndarray | None = None, scale: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(Jacobian CI (p, 2), bootstrap CI (p, 2), correlation (p, p), scaled column norms (p,)).

    Intervals in theta units; ``scale`` (p,): each parameter's typical size (the solver's
    scale), so that the column norms (the residuals' change for a change of that size) compare
    across units; a column zero on that scale marks a parameter the logs do not depend on.

    Jacobian CI: the wider of two half-widths, each for a different shape of the residuals'
    correlation (a windowed replay's residuals drift like a random walk inside a window and
    share the segment's conditions across windows; neither model fits exactly): ``1.96 sd``
    with the white-residual ``s^2 (J^T J)^-1`` inflated for the lag-1 correlation rho by
    (1 + rho) / (1 - rho) (an AR(1) process), and ``t sd`` with the cluster-robust
    :func:`cluster_covariance` over ``clusters`` (any correlation inside a cluster), t the
    97.5 % quantile of Student's t with G - 1 degrees of freedom (G clusters).  Bootstrap CI:
    segments (``groups``) drawn with replacement, one Gauss-Newton step from the fit on each
    draw, the 2.5 and 97.5 percentiles.
    """
    n, p = J.shape
    colnorm = np.linalg.norm(J, axis=0)
    s2 = float(r @ r) / max(n - p, 1)
    # (J^T J)^-1 on column-equilibrated J: the parameters' units differ by many orders (m^3,
    # Hz, N), and a pseudo-inverse's cut-off in those units drops well-determined directions,
    # which would make their variance vanish instead of grow
    dn = np.where(colnorm > 0, colnorm, 1.0)
    try:
        inv = np.linalg.pinv((J / dn).T @ (J / dn), rcond=1e-13) / np.outer(dn, dn)
    except np.linalg.LinAlgError:
        inv = np.full((p, p), np.nan)
    rho = min(max(_lag1(r), 0.0), 0.99)
    cov = inv * s2 * (1 + rho) / (1 - rho)
    half = 1.96 * np.sqrt(np.maximum(np.diag(cov), 0.0))
    if clusters is not None and len(np.unique(clusters)) >= 2:
        cov_c = cluster_covariance(J, r, clusters, inv)
        # few clusters: Student's t with G - 1 degrees of freedom, the usual small-G correction
        z = float(student_t.ppf(0.975, len(np.unique(clusters)) - 1))
        half_c = z * np.sqrt(np.maximum(np.diag(cov_c), 0.0))
        half = np.maximum(half, half_c)
        cov = cov_c  # the correlations: from the model-free one
    sn = colnorm * (np.ones(p) if scale is None else np.abs(scale))
    half[sn <= 1e-12 * max(sn.max(), 1e-300)] = np.inf
    ci_j = np.stack([theta - half, theta + half], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        dsd = np.sqrt(np.maximum(np.diag(cov), 0.0))
        corr = cov / np.outer(dsd, dsd)
    uniq = np.unique(groups)
    if len(uniq) >= 2 and n_boot > 0:
        blocks = {g: np.flatnonzero(groups == g) for g in uniq}
        draws = []
        for _ in range(n_boot):
            pick = rng.choice(uniq, size=len(uniq), replace=True)
            idx = np.concatenate([blocks[g] for g in pick])
            Jb, rb = J[idx], r[idx]
            step, *_ = np.linalg.lstsq(Jb / dn, -rb, rcond=1e-12)  # equilibrated, as above
            draws.append(theta + step / dn)
        d = np.array(draws)
        ci_b = np.stack([np.percentile(d, 2.5, axis=0), np.percentile(d, 97.5, axis=0)], axis=1)
    else:
        ci_b = np.full((p, 2), np.nan)
    return ci_j, ci_b, corr, sn

