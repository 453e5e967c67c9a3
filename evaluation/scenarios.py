"""The benchmark's scenarios: the paper suite and the robustness suite.

A :class:`Scenario` is a force reference plus optional plant overrides (a load case, a start
position) that the benchmark applies *on top of each plant* it runs: the preset's plant, or
each plant drawn with ``--plants N``.  Fields the scenario does not override keep the plant's
value (for a randomized preset: the drawn load case, friction, noise ...).

* :data:`PAPER_SCENARIOS` (group ``paper``): Tables 3 and 4 and the triangle and tooth of
  Figs. 7-8, references only (the plant's own load case).  This is the one definition of the
  paper suite: :data:`PAPER_SUITE` is the same rows as (table, label, reference) triples, the
  form :mod:`agents.evaluate` tabulates.
* :data:`ROBUSTNESS_SCENARIOS` (group ``robustness``): references and loads beyond the
  paper's rows, each with a stable id documented in ``docs/benchmark.md``: faster sines
  (4-5 Hz), small and large amplitudes (20-150 N), a chirp, steps, smooth random references,
  offset sines that pin a free piston at an end stop, starts next to a stop, constant and
  sinusoidal external loads, springs, contacts and an imposed motion.

Positions are given as fractions of each plant's stroke (``plant_frac``), so every scenario
fits any rig (``second_rig`` has a 0.4 m stroke, the paper's rig 0.5 m).  An id never
changes meaning: a changed scenario gets a new id.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pneumatic_env.params import PlantParams
from pneumatic_env.references import Reference

__all__ = [
    "PAPER_TABLE3",
    "PAPER_TABLE4",
    "PaperRow",
    "Scenario",
    "PAPER_SCENARIOS",
    "PAPER_SUITE",
    "ROBUSTNESS_SCENARIOS",
    "ALL_SCENARIOS",
]


# ---- the paper's numbers (docs/model.md sec. 12; paper Tables 3 and 4) ----------------------------
@dataclass(frozen=True)
class PaperRow:
    """One row of Table 3 or 4, in the paper's column order [N]."""

    design1_peak: float
    design2_peak: float
    design1_rms: float
    design2_rms: float

    def get(self, controller: str) -> tuple[float, float] | None:
        """(peak, rms) [N] of ``controller`` ("design1"/"design2"), None for the others."""
        if controller == "design1":
            return self.design1_peak, self.design1_rms
        if controller == "design2":
            return self.design2_peak, self.design2_rms
        return None


#: Table 3: sine at 1.0 Hz, amplitude [N] -> errors [N].
PAPER_TABLE3: dict[float, PaperRow] = {
    75.0: PaperRow(9.04, 22.28, 4.21, 16.83),
    80.0: PaperRow(10.74, 22.77, 5.25, 17.24),
    85.0: PaperRow(9.63, 23.26, 3.94, 17.66),
    90.0: PaperRow(10.35, 23.85, 4.21, 18.25),
    95.0: PaperRow(9.53, 26.11, 3.82, 19.15),
    100.0: PaperRow(9.91, 26.71, 3.93, 20.29),
}
#: Table 4: sine of 90 N, frequency [Hz] -> errors [N].
PAPER_TABLE4: dict[float, PaperRow] = {
    0.5: PaperRow(9.54, 19.70, 4.33, 14.50),
    1.0: PaperRow(10.35, 23.85, 4.21, 18.25),
    1.5: PaperRow(9.35, 28.50, 3.46, 20.23),
    2.0: PaperRow(9.74, 32.99, 3.35, 23.07),
    2.5: PaperRow(10.42, 37.63, 4.23, 25.32),
    3.0: PaperRow(10.50, 42.47, 4.84, 28.30),
}
_T3_FREQ = 1.0  # Hz
_T4_AMP = 90.0  # N


@dataclass(frozen=True)
class Scenario:
    """One row of a suite: a reference and the plant overrides applied on top of each plant.

    Reference: ``kind``, ``amplitude`` [N], ``frequency`` [Hz], ``offset`` [N], ``f1`` [Hz] and
    ``chirp_duration`` [s] (chirp), ``t_step`` [s] (step), ``components`` ((a [N], f [Hz],
    phase [rad]) per sine, kind ``random``); zero phase, so a sine starts at ``offset`` rising.
    ``plant``: (PlantParams field, value) overrides in SI units; ``plant_frac``: (field,
    fraction) overrides of position fields as fractions of each plant's stroke [-].
    ``tables``/``figure``: where the paper has it; ``suite``: "paper" or "robustness";
    ``description``: one line for the docs and the report.
    """

    id: str
    kind: str
    amplitude: float
    frequency: float
    tables: tuple[str, ...] = ()
    figure: str | None = None
    offset: float = 0.0
    f1: float = 3.0
    chirp_duration: float = 3.0
    t_step: float = 0.1
    components: tuple[tuple[float, float, float], ...] = ()
    plant: tuple[tuple[str, Any], ...] = ()
    plant_frac: tuple[tuple[str, float], ...] = ()
    suite: str = "paper"
    description: str = ""

    def reference(self) -> Reference:
        """Return the force reference (zero phase: starts at ``offset`` rising)."""
        return Reference(kind=self.kind, amplitude=self.amplitude, frequency=self.frequency,
                         offset=self.offset, f1=self.f1, duration=self.chirp_duration, t_step=self.t_step,
                         components=self.components)

    def plant_for(self, plant: PlantParams) -> PlantParams:
        """``plant`` with this scenario's overrides (positions scaled by its stroke), validated."""
        if not self.plant and not self.plant_frac:
            return plant
        kw: dict[str, Any] = dict(self.plant)
        kw.update({k: float(f) * plant.stroke for k, f in self.plant_frac})
        return plant.replace(**kw)

    def paper(self) -> PaperRow | None:
        """Return the paper's row for this scenario (the same in both tables for 90 N, 1 Hz)."""
        if self.kind != "sine":
            return None
        if "3" in self.tables:
            return PAPER_TABLE3[self.amplitude]
        if "4" in self.tables:
            return PAPER_TABLE4[self.frequency]
        return None

    def describe(self) -> str:
        """Human label, e.g. ``sine 90 N 0.5 Hz``."""
        if self.description:
            return self.description
        return f"{self.kind} {self.amplitude:g} N {self.frequency:g} Hz"

    def overrides(self) -> dict[str, Any]:
        """The plant overrides as a dict (fractions marked ``"<f> x stroke"``), for reports."""
        out: dict[str, Any] = dict(self.plant)
        out.update({k: f"{f:g} x stroke" for k, f in self.plant_frac})
        return out


def _sid(kind: str, amp: float, freq: float) -> str:
    return f"{kind}_{amp:g}N_{freq:g}Hz"


def _build_paper() -> tuple[Scenario, ...]:
    out: list[Scenario] = []
    fig = {(75.0, 1.0): "5", (90.0, 0.5): "6"}
    for a in PAPER_TABLE3:
        tables = ("3", "4") if a == _T4_AMP else ("3",)
        out.append(Scenario(_sid("sine", a, _T3_FREQ), "sine", a, _T3_FREQ, tables, fig.get((a, _T3_FREQ))))
    for f in PAPER_TABLE4:
        if f == _T3_FREQ:
            continue  # Table 3's 90 N row
        out.append(Scenario(_sid("sine", _T4_AMP, f), "sine", _T4_AMP, f, ("4",), fig.get((_T4_AMP, f))))
    # Figs. 7 and 8: amplitude and period chosen here (the paper gives neither).
    # 90 N (Table 4's amplitude), 1 Hz (Table 3's frequency).  The tooth drops at t = 0.5,
    # 1.5, 2.5 s: two drops inside the default window [1, 3] s, none at its edges.
    out.append(Scenario(_sid("triangle", 90.0, 1.0), "triangle", 90.0, 1.0, (), "7"))
    out.append(Scenario(_sid("tooth", 90.0, 1.0), "tooth", 90.0, 1.0, (), "8"))
    return tuple(out)


#: Every scenario of the paper suite, in report order.
PAPER_SCENARIOS: tuple[Scenario, ...] = _build_paper()


def _paper_table(s: Scenario) -> str:
    if "3" in s.tables:
        return "Table 3"
    if "4" in s.tables:
        return "Table 4"
    return f"Fig. {s.figure}"


#: The paper suite as (table, label, reference) rows, in :data:`PAPER_SCENARIOS`' order:
#: ("Table 3", "sine 75 N 1 Hz", Reference(...)), ..., ("Fig. 8", "tooth 90 N 1 Hz", ...).
#: The 90 N 1 Hz sine of both tables is one row, labelled "Table 3".
PAPER_SUITE: tuple[tuple[str, str, Reference], ...] = tuple(
    (_paper_table(s), s.describe(), s.reference()) for s in PAPER_SCENARIOS)

# Smooth random references: six sines each, drawn once with
# pneumatic_env.references.random_reference(numpy.random.default_rng(seed), amplitude, f_max)
# (seed 1: 80 N, 3 Hz; seed 2: 120 N, 5 Hz) and written here as literals, so that the ids keep
# their meaning whatever a future numpy draws.  (amplitude [N], frequency [Hz], phase [rad]).
_RANDOM_A = ((12.723, 2.5, -1.07), (20.048, 1.287, 1.812), (6.583, 1.694, -1.237), (20.018, 0.18, -0.292),
             (9.383, 2.285, -2.299), (11.245, 1.661, -0.609))
_RANDOM_B = ((14.294, 1.021, -0.423), (15.325, 0.37, 1.064), (29.735, 1.447, -0.485), (9.553, 3.321, 0.837),
             (23.752, 2.855, 2.937), (27.341, 0.835, 1.15))
_FREE = (("load_mode", "free"),)


def _rob(id_: str, kind: str, amp: float, freq: float, description: str, **kw: Any) -> Scenario:
    return Scenario(id_, kind, amp, freq, suite="robustness", description=description, **kw)


def _build_robustness() -> tuple[Scenario, ...]:
    s = []
    # -- references beyond the paper's (the plant's own load case) --
    s.append(_rob("sine_90N_4Hz", "sine", 90.0, 4.0, "sine 90 N 4 Hz (above Table 4)"))
    s.append(_rob("sine_90N_5Hz", "sine", 90.0, 5.0, "sine 90 N 5 Hz (above Table 4)"))
    s.append(_rob("sine_20N_1Hz", "sine", 20.0, 1.0, "sine 20 N 1 Hz (small amplitude)"))
    s.append(_rob("sine_50N_2Hz", "sine", 50.0, 2.0, "sine 50 N 2 Hz"))
    s.append(_rob("sine_150N_1Hz", "sine", 150.0, 1.0, "sine 150 N 1 Hz (large amplitude)"))
    s.append(_rob("chirp_90N_0.5to5Hz", "chirp", 90.0, 0.5, "chirp 90 N, 0.5 -> 5 Hz linear over 3 s",
                  f1=5.0, chirp_duration=3.0))
    s.append(_rob("step_up_60N_1.5s", "step", 60.0, 0.0, "step -30 N -> +30 N at t = 1.5 s",
                  offset=-30.0, t_step=1.5))
    s.append(_rob("step_down_60N_1.5s", "step", -60.0, 0.0, "step +30 N -> -30 N at t = 1.5 s",
                  offset=30.0, t_step=1.5))
    s.append(_rob("random_80N_3Hz", "random", 80.0, 3.0, "smooth random, 6 sines in 0.1-3 Hz, |F_d| <= 80 N",
                  components=_RANDOM_A))
    s.append(_rob("random_120N_5Hz", "random", 120.0, 5.0, "smooth random, 6 sines in 0.1-5 Hz, |F_d| <= 120 N",
                  components=_RANDOM_B))
    # -- a free piston pinned at an end stop, or starting next to one --
    s.append(_rob("stop_right_sine_40N_off60N_1Hz", "sine", 40.0, 1.0,
                  "free piston, sine 40 N 1 Hz on +60 N: pushed onto the right stop and held there",
                  offset=60.0, plant=_FREE))
    s.append(_rob("stop_left_sine_40N_off-60N_1Hz", "sine", 40.0, 1.0,
                  "free piston, sine 40 N 1 Hz on -60 N: pushed onto the left stop and held there",
                  offset=-60.0, plant=_FREE))
    s.append(_rob("stop_right_sine_90N_off30N_2Hz", "sine", 90.0, 2.0,
                  "free piston, sine 90 N 2 Hz on +30 N: drifts onto the right stop and leaves it each period",
                  offset=30.0, plant=_FREE))
    s.append(_rob("start_left_sine_90N_1Hz", "sine", 90.0, 1.0,
                  "free piston starting 2 % of the stroke from the left stop, sine 90 N 1 Hz",
                  plant=_FREE, plant_frac=(("initial_position", 0.02),)))
    s.append(_rob("start_right_sine_90N_0.5Hz", "sine", 90.0, 0.5,
                  "free piston starting 2 % of the stroke from the right stop, sine 90 N 0.5 Hz",
                  plant=_FREE, plant_frac=(("initial_position", 0.98),)))
    # -- external loads --
    s.append(_rob("load_const_40N_sine_90N_1Hz", "sine", 90.0, 1.0,
                  "constant external load +40 N (pushing left), sine 90 N 1 Hz",
                  plant=(("load_mode", "force"), ("load_force_offset", 40.0), ("load_force_amplitude", 0.0))))
    s.append(_rob("load_const_-40N_sine_90N_1Hz", "sine", 90.0, 1.0,
                  "constant external load -40 N (pushing right), sine 90 N 1 Hz",
                  plant=(("load_mode", "force"), ("load_force_offset", -40.0), ("load_force_amplitude", 0.0))))
    s.append(_rob("load_sine_30N_2Hz_sine_90N_1Hz", "sine", 90.0, 1.0,
                  "sinusoidal external load 30 N 2 Hz, sine 90 N 1 Hz",
                  plant=(("load_mode", "force"), ("load_force_offset", 0.0), ("load_force_amplitude", 30.0),
                         ("load_force_frequency", 2.0))))
    # -- springs, contacts, imposed motion --
    s.append(_rob("spring_2kNpm_sine_90N_1Hz", "sine", 90.0, 1.0,
                  "spring 2 kN/m centred at mid-stroke, sine 90 N 1 Hz",
                  plant=(("load_mode", "spring"), ("spring_stiffness", 2000.0), ("spring_damping", 0.0)),
                  plant_frac=(("spring_position", 0.5), ("initial_position", 0.5))))
    s.append(_rob("spring_10kNpm_sine_90N_2Hz", "sine", 90.0, 2.0,
                  "stiff spring 10 kN/m centred at mid-stroke, sine 90 N 2 Hz",
                  plant=(("load_mode", "spring"), ("spring_stiffness", 10000.0), ("spring_damping", 0.0)),
                  plant_frac=(("spring_position", 0.5), ("initial_position", 0.5))))
    s.append(_rob("contact_20kNpm_sine_40N_off60N_1Hz", "sine", 40.0, 1.0,
                  "wall of 20 kN/m at 55 % of the stroke, piston pushed onto it: sine 40 N 1 Hz on +60 N",
                  offset=60.0, plant=(("load_mode", "contact"), ("spring_stiffness", 20000.0), ("spring_damping", 0.0)),
                  plant_frac=(("spring_position", 0.55), ("initial_position", 0.5))))
    s.append(_rob("contact_200kNpm_sine_40N_off60N_2Hz", "sine", 40.0, 2.0,
                  "stiff wall of 200 kN/m at 55 % of the stroke: sine 40 N 2 Hz on +60 N",
                  offset=60.0, plant=(("load_mode", "contact"), ("spring_stiffness", 200000.0), ("spring_damping", 0.0)),
                  plant_frac=(("spring_position", 0.55), ("initial_position", 0.5))))
    s.append(_rob("motion_50mm_0.5Hz_sine_90N_1Hz", "sine", 90.0, 1.0,
                  "imposed motion +-50 mm 0.5 Hz about mid-stroke, sine 90 N 1 Hz",
                  plant=(("load_mode", "motion"), ("motion_amplitude", 0.05), ("motion_frequency", 0.5)),
                  plant_frac=(("motion_center", 0.5), ("initial_position", 0.5))))
    s.append(_rob("motion_20mm_2Hz_sine_90N_1Hz", "sine", 90.0, 1.0,
                  "imposed motion +-20 mm 2 Hz about mid-stroke, sine 90 N 1 Hz",
                  plant=(("load_mode", "motion"), ("motion_amplitude", 0.02), ("motion_frequency", 2.0)),
                  plant_frac=(("motion_center", 0.5), ("initial_position", 0.5))))
    return tuple(s)


#: The robustness suite, in report order.
ROBUSTNESS_SCENARIOS: tuple[Scenario, ...] = _build_robustness()
#: Paper suite then robustness suite.
ALL_SCENARIOS: tuple[Scenario, ...] = PAPER_SCENARIOS + ROBUSTNESS_SCENARIOS
if len({s.id for s in ALL_SCENARIOS}) != len(ALL_SCENARIOS):  # pragma: no cover (a coding error)
    raise RuntimeError("duplicate scenario ids")
