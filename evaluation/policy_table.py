"""The paper suite for a residual policy beside its base controller alone, on identical noise.

:func:`suite_table` draws ``n_plants`` plants from a randomization preset (by default
``configs/wide.yaml``) with the held-out seed, runs the base controller (Design 1) alone and
Design 1 + the residual policy on every (reference, plant) pair of
:data:`evaluation.scenarios.PAPER_SUITE` and tabulates the mean peak and rms force errors [N]
(measured force, window ``t >= t_start``, as the benchmark) in a :class:`SuiteTable`.

Seeds: plants come from ``numpy.random.default_rng(plant_seed)`` (one stream, plant i the
i-th draw of :func:`pneumatic_env.env.draw_plants`); the sensor noise of plant i is
``noise_seed0 + i`` for every reference (:mod:`pneumatic_env.seeds`: the test streams).
Training uses other streams (its env seeds), see ``docs/residual.md``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.evaluate import design1_logs, metrics_from_logs, policy_logs
from evaluation.scenarios import PAPER_SUITE
from pneumatic_env.controllers.nominal import nominal_model
from pneumatic_env.env import draw_plants, make_config
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.references import Reference
from pneumatic_env.seeds import SUITE_NOISE_SEED0, TEST_SEED

__all__ = ["SuiteTableRow", "SuiteTable", "suite_table"]


@dataclass(frozen=True)
class SuiteTableRow:
    """One reference of the suite: means over the plants [N] (and the spread of the rms)."""

    table: str
    label: str
    d1_peak: float
    d1_rms: float
    pol_peak: float
    pol_rms: float
    pol_rms_std: float
    d1_rms_std: float

    @property
    def rms_change(self) -> float:
        """Relative change of the mean rms error, policy vs Design 1 (-0.25 = 25% lower)."""
        return self.pol_rms / self.d1_rms - 1.0


@dataclass(frozen=True)
class SuiteTable:
    """The suite table plus how it was made."""

    rows: tuple[SuiteTableRow, ...]
    n_plants: int
    plant_seed: int
    noise_seed0: int
    duration: float
    t_start: float
    config: str
    raw: dict[str, np.ndarray]  # "design1", "policy": (n_refs, n_plants, 2) (peak, rms) [N]

    @property
    def mean_rms(self) -> tuple[float, float]:
        """Mean over rows of the mean rms error [N]: (Design 1, policy)."""
        return (float(np.mean([r.d1_rms for r in self.rows])), float(np.mean([r.pol_rms for r in self.rows])))

    @property
    def rms_reduction(self) -> float:
        """1 - mean rms(policy) / mean rms(Design 1) (0.25 = 25 % less rms error)."""
        d1, pol = self.mean_rms
        return 1.0 - pol / d1

    @property
    def peak_not_worse(self) -> bool:
        """True if no row's mean peak error is worse than Design 1's."""
        return all(r.pol_peak <= r.d1_peak for r in self.rows)

    def to_markdown(self) -> str:
        """Render the table in markdown (N, means over plants; +- one standard deviation of the rms)."""
        lines = [
            "| table | reference | D1 peak | policy peak | D1 rms | policy rms | rms change |",
            "|---|---|---:|---:|---:|---:|---:|",
        ]
        for r in self.rows:
            lines.append(
                f"| {r.table} | {r.label} | {r.d1_peak:.2f} | {r.pol_peak:.2f} | "
                f"{r.d1_rms:.2f} +- {r.d1_rms_std:.2f} | {r.pol_rms:.2f} +- {r.pol_rms_std:.2f} | "
                f"{100 * r.rms_change:+.1f}% |"
            )
        d1, pol = self.mean_rms
        sines = [r for r in self.rows if r.label.startswith("sine")]
        s_d1 = float(np.mean([r.d1_rms for r in sines])) if sines else float("nan")
        s_pol = float(np.mean([r.pol_rms for r in sines])) if sines else float("nan")
        lines.append(f"| all | mean of the rows | {np.mean([r.d1_peak for r in self.rows]):.2f} | "
                     f"{np.mean([r.pol_peak for r in self.rows]):.2f} | {d1:.2f} | {pol:.2f} | "
                     f"{100 * (pol / d1 - 1):+.1f}% |")
        if sines:
            lines.append(f"| sines | mean of the sine rows | {np.mean([r.d1_peak for r in sines]):.2f} | "
                         f"{np.mean([r.pol_peak for r in sines]):.2f} | {s_d1:.2f} | {s_pol:.2f} | "
                         f"{100 * (s_pol / s_d1 - 1):+.1f}% |")
        lines.append("")
        lines.append(f"{self.n_plants} plants from `{self.config}` drawn with seed {self.plant_seed}, noise "
                     f"seeds {self.noise_seed0}+i, {self.duration:g} s runs, errors over t >= {self.t_start:g} s "
                     f"(measured force, 100 us samples). Mean rms reduction: {100 * self.rms_reduction:.1f}%; "
                     f"no row's peak worse than Design 1: {self.peak_not_worse}.")
        return "\n".join(lines)

    def __str__(self) -> str:
        """The markdown table (:meth:`to_markdown`), so that ``print(suite_table(...))`` shows it."""
        return self.to_markdown()

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON)."""
        return {
            "rows": [dataclasses.asdict(r) for r in self.rows], "n_plants": self.n_plants,
            "plant_seed": self.plant_seed, "noise_seed0": self.noise_seed0, "duration": self.duration,
            "t_start": self.t_start, "config": self.config, "mean_rms": self.mean_rms,
            "rms_reduction": self.rms_reduction, "peak_not_worse": self.peak_not_worse,
        }


def suite_table(policy: Any, n_plants: int = 20, config: Any = "wide",
                plant_seed: int = TEST_SEED, noise_seed0: int = SUITE_NOISE_SEED0,
                duration: float = 3.0, t_start: float = 1.0,
                suite: Sequence[tuple[str, str, Reference]] = PAPER_SUITE) -> SuiteTable:
    """Tabulate the paper suite for ``policy`` beside its base controller (Design 1) alone.

    Every (reference, plant) pair runs both ways on the same plant, reference and noise.
    ``config`` names the randomization preset the plants are drawn from; the base
    controller's nominal model is that config's fixed plant, for Design 1 alone and under the
    policy alike (as in the residual env).
    """
    if n_plants < 1:
        raise ConfigError(f"n_plants={n_plants}: must be >= 1")
    cfg = make_config(config)
    plants = draw_plants(cfg, n_plants, plant_seed)
    P, R, S = [], [], []
    for _, _, ref in suite:
        for i, pl in enumerate(plants):
            P.append(pl)
            R.append(ref)
            S.append(noise_seed0 + i)
    base = policy.env_kwargs.get("base", "design1")
    nominal = nominal_model(cfg)  # the preset's model (its nominal block too), for both rows
    m_d1 = metrics_from_logs(design1_logs(P, R, S, duration, base, nominal), t_start)
    m_pol = metrics_from_logs(policy_logs(policy, P, R, S, duration, nominal=nominal), t_start)
    shape = (len(suite), n_plants, 2)
    m_d1, m_pol = m_d1.reshape(shape), m_pol.reshape(shape)
    rows = tuple(
        SuiteTableRow(table=t, label=lab, d1_peak=float(m_d1[j, :, 0].mean()), d1_rms=float(m_d1[j, :, 1].mean()),
                 pol_peak=float(m_pol[j, :, 0].mean()), pol_rms=float(m_pol[j, :, 1].mean()),
                 pol_rms_std=float(m_pol[j, :, 1].std()), d1_rms_std=float(m_d1[j, :, 1].std()))
        for j, (t, lab, _) in enumerate(suite)
    )
    name = config if isinstance(config, str) else "custom config"
    return SuiteTable(rows, n_plants, plant_seed, noise_seed0, duration, t_start, str(name),
                       {"design1": m_d1, "policy": m_pol})
