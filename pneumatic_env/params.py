"""The one parameter object of the plant: SI units, a unit and a source on every field.

`PlantParams` is a frozen dataclass.  Its defaults are the paper's Table 2 values and the
ASSUMPTIONS of ``docs/model.md`` (sec. 10) (values the paper does not give).  Every field carries its unit in
``dataclasses.field(metadata={"unit": ...})``; :func:`describe` prints them.  The numba kernel
does not see this object: :meth:`PlantParams.to_array` packs it into a float64 vector whose
layout is :data:`PARAM_FIELDS` (the kernel indexes it with the ``P_*`` constants below).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .exceptions import ConfigError
from .stability import check_stability

__all__ = [
    "PlantParams",
    "LOAD_MODES",
    "VALVE_CHARACTERISTICS",
    "PARAM_FIELDS",
    "describe",
    "flow_constants",
]

#: Load-motion cases, by name -> integer code used in the kernel.
LOAD_MODES: dict[str, int] = {"free": 0, "force": 1, "spring": 2, "contact": 3, "motion": 4}
#: Valve flow-gain characteristics, by name -> integer code used in the kernel (docs/model.md
#: sec. 2): ``linear`` the paper's orifice area W |u|; ``piecewise`` four metering edges, each
#: with an overlap (or underlap), a leakage area and a piecewise-linear area curve.
VALVE_CHARACTERISTICS: dict[str, int] = {"linear": 0, "piecewise": 1}
#: the string-valued fields and their name -> code maps
_CODED = {"load_mode": LOAD_MODES, "valve_characteristic": VALVE_CHARACTERISTICS}


def _f(default: Any, unit: str, doc: str, source: str = "paper Table 2") -> Any:
    return field(default=default, metadata={"unit": unit, "doc": doc, "source": source})


_A = "ASSUMPTION (docs/model.md sec. 10)"


@dataclass(frozen=True)
class PlantParams:
    """Physical parameters of the cylinder, valve, load, sensors and integrator.

    All values in SI units (the unit of each field is in its metadata and in the parameter
    table of ``docs/model.md``, kept equal to these fields by a test).  Construct with keyword
    arguments or from a YAML preset via :func:`pneumatic_env.config.load_config`;
    :meth:`validate` runs on construction and refuses physically impossible values with a
    :class:`~pneumatic_env.exceptions.ConfigError` that names the field.
    """

    # --- cylinder -------------------------------------------------------------------------
    stroke: float = _f(0.5, "m", "piston stroke L")
    area_left: float = _f(4.9e-4, "m^2", "piston area S_l facing the left chamber")
    area_right: float = _f(4.9e-4, "m^2", "piston area S_r facing the right chamber")
    dead_volume_left: float = _f(1.5e-5, "m^3", "dead volume of the left chamber (ports, tubing)", _A)
    dead_volume_right: float = _f(1.5e-5, "m^3", "dead volume of the right chamber", _A)
    # --- air ------------------------------------------------------------------------------
    supply_pressure: float = _f(608e3, "Pa", "absolute supply pressure P_s")
    exhaust_pressure: float = _f(101e3, "Pa", "absolute exhaust pressure P_e")
    ambient_temperature: float = _f(295.0, "K", "ambient temperature T_a")
    gas_constant: float = _f(287.0, "J/(kg K)", "specific gas constant of air R")
    zeta: float = _f(1.3997, "-", "ratio of specific heats")
    alpha: float = _f(1.1999, "-", "true polytropic (heat) coefficient alpha of the plant, in [1, zeta]")
    beta: float = _f(0.7023, "-", "true lumped flow coefficient beta = alpha C_d sqrt(tau)")
    alpha_variation: float = _f(0.0, "-", "amplitude of the sinusoidal time variation of alpha(t)", "project option")
    beta_variation: float = _f(0.0, "-", "amplitude of the sinusoidal time variation of beta(t)", "project option")
    variation_frequency: float = _f(0.2, "Hz", "frequency of the alpha(t), beta(t) variation", "project option")
    alpha_phase: float = _f(0.0, "rad", "phase of the alpha(t) variation", "project option")
    beta_phase: float = _f(0.0, "rad", "phase of the beta(t) variation", "project option")
    # --- valve ----------------------------------------------------------------------------
    spool_max: float = _f(0.002, "m", "spool stroke u_max (10 V <-> +u_max, 0 V <-> -u_max)")
    port_width: float = _f(0.005, "m", "spool port width W (orifice area = W |u|)")
    valve_order: int = _f(2, "-", "spool dynamics: 0 ideal, 1 first-order lag, 2 second-order lag", _A)
    valve_frequency: float = _f(100.0, "Hz", "spool natural (or corner) frequency", _A)
    valve_damping: float = _f(0.7, "-", "spool damping ratio (order 2)", _A)
    valve_characteristic: str = _f("linear", "-", "flow-gain characteristic: linear (area W |u|) | piecewise "
                                   "(the four valve_* fields below)", "project option")
    valve_overlap: float = _f(0.0, "m", "spool overlap of each metering edge (> 0: closed centre dead band; "
                              "< 0: underlap); piecewise only", "project option")
    valve_leakage_area: float = _f(0.0, "m^2", "orifice area of a closed metering edge (centre leakage); "
                                   "piecewise only", "project option")
    valve_area_half: float = _f(0.5, "-", "edge area at half its opening stroke / full area W u_max (0.5: "
                                "linear; > 0.5: the gain falls as it opens); piecewise only", "project option")
    # --- mechanics ------------------------------------------------------------------------
    mass: float = _f(0.326, "kg", "moving mass m (piston + carriage + load)")
    static_friction: float = _f(60.0, "N", "static (stiction) friction f_s")
    coulomb_friction: float = _f(40.0, "N", "Coulomb friction f_c")
    viscous_friction: float = _f(150.0, "N s/m", "viscous coefficient sigma_2")
    lugre_stiffness: float = _f(1e5, "N/m", "LuGre bristle stiffness sigma_0", _A)
    lugre_damping: float = _f(300.0, "N s/m", "LuGre bristle damping sigma_1", _A)
    stribeck_velocity: float = _f(0.02, "m/s", "Stribeck velocity v_s", _A)
    stop_stiffness: float = _f(1e6, "N/m", "end-stop stiffness at x = 0 and x = L", _A)
    stop_damping: float = _f(2e3, "N s/m", "end-stop damping (only while in contact)", _A)
    # --- load motion (an a-priori unbounded input of the force loop) ---------------------
    load_mode: str = _f("free", "-", "free | force | spring | contact | motion", "project option")
    load_force_offset: float = _f(0.0, "N", "external load force: constant part (mode 'force')", "project option")
    load_force_amplitude: float = _f(0.0, "N", "external load force: sine amplitude (mode 'force')", "project option")
    load_force_frequency: float = _f(1.0, "Hz", "external load force: sine frequency (mode 'force')", "project option")
    spring_stiffness: float = _f(2000.0, "N/m", "spring/contact stiffness (modes 'spring', 'contact')", "project option")
    spring_damping: float = _f(0.0, "N s/m", "spring/contact damping (modes 'spring', 'contact')", "project option")
    spring_position: float = _f(0.25, "m", "spring rest position / contact wall position", "project option")
    motion_center: float = _f(0.25, "m", "imposed motion: centre (mode 'motion')", "project option")
    motion_amplitude: float = _f(0.05, "m", "imposed motion: sine amplitude (mode 'motion')", "project option")
    motion_frequency: float = _f(0.5, "Hz", "imposed motion: sine frequency (mode 'motion')", "project option")
    # --- initial state --------------------------------------------------------------------
    initial_position: float = _f(0.25, "m", "piston position at reset", "project option")
    initial_pressure_left: float = _f(354.5e3, "Pa", "left chamber absolute pressure at reset", "project option")
    initial_pressure_right: float = _f(354.5e3, "Pa", "right chamber absolute pressure at reset", "project option")
    # --- sensors --------------------------------------------------------------------------
    pressure_noise: float = _f(1e3, "Pa", "pressure sensor noise, 1 sigma", _A)
    position_noise: float = _f(2e-5, "m", "position sensor noise, 1 sigma", _A)
    pressure_quantum: float = _f(30.5, "Pa", "DAQ quantization of pressure (16 bit, +-10 V, 1 bar/V); 0 = none", "project assumption")
    position_quantum: float = _f(1.53e-5, "m", "DAQ quantization of position (16 bit, +-10 V, 0.05 m/V); 0 = none", "project assumption")
    velocity_filter_frequency: float = _f(50.0, "Hz", "corner of the 1st-order filter on the differentiated position", _A)
    # --- integration ----------------------------------------------------------------------
    control_period: float = _f(1e-4, "s", "control (sampling) period", "paper Sec. 6")
    substeps: int = _f(2, "-", "RK4 substeps per control period (50 us each by default)", "tests/test_physics.py::test_step_size")

    def __post_init__(self) -> None:
        self.validate()

    # ------------------------------------------------------------------------------------
    def validate(self) -> None:
        """Refuse physically impossible values; the error names the field and the rule."""
        for f in dataclasses.fields(self):
            val = getattr(self, f.name)
            if f.name in _CODED:
                if not isinstance(val, str) or val not in _CODED[f.name]:
                    raise ConfigError(f"{f.name}={val!r}: must be one of {sorted(_CODED[f.name])}")
                continue
            if f.name in ("valve_order", "substeps"):
                if isinstance(val, bool) or not isinstance(val, int | np.integer):
                    raise ConfigError(f"{f.name}={val!r}: must be an integer")
                continue
            if isinstance(val, bool) or not isinstance(val, int | float | np.floating | np.integer):
                raise ConfigError(f"{f.name}={val!r}: must be a number ({f.metadata['unit']})")
            if not math.isfinite(float(val)):
                raise ConfigError(f"{f.name}={val!r}: must be finite")
        positive = [
            "stroke", "area_left", "area_right", "supply_pressure", "exhaust_pressure",
            "ambient_temperature", "gas_constant", "beta", "spool_max", "port_width", "mass",
            "control_period", "valve_frequency", "stribeck_velocity", "coulomb_friction",
            "velocity_filter_frequency",
        ]
        for name in positive:
            if getattr(self, name) <= 0:
                raise ConfigError(f"{name}={getattr(self, name)!r}: must be > 0 ({self.unit(name)})")
        nonneg = [
            "dead_volume_left", "dead_volume_right", "static_friction", "viscous_friction",
            "lugre_stiffness", "lugre_damping", "stop_stiffness", "stop_damping", "valve_damping",
            "alpha_variation", "beta_variation", "variation_frequency", "spring_stiffness",
            "spring_damping", "pressure_noise", "position_noise", "pressure_quantum",
            "position_quantum", "load_force_frequency", "motion_frequency",
        ]
        for name in nonneg:
            if getattr(self, name) < 0:
                raise ConfigError(f"{name}={getattr(self, name)!r}: must be >= 0 ({self.unit(name)})")
        if self.dead_volume_left <= 0 or self.dead_volume_right <= 0:
            raise ConfigError("dead volumes must be > 0 m^3 (a chamber of zero volume has no pressure)")
        if self.supply_pressure <= self.exhaust_pressure:
            raise ConfigError(
                f"supply_pressure={self.supply_pressure} Pa must exceed exhaust_pressure="
                f"{self.exhaust_pressure} Pa"
            )
        if not 1.0 < self.zeta <= 1.7:
            raise ConfigError(f"zeta={self.zeta}: ratio of specific heats must be in (1, 1.7]")
        if not 1.0 <= self.alpha <= self.zeta:
            raise ConfigError(f"alpha={self.alpha}: must lie in [1, zeta={self.zeta}]")
        if self.static_friction < self.coulomb_friction:
            raise ConfigError(
                f"static_friction={self.static_friction} N must be >= coulomb_friction="
                f"{self.coulomb_friction} N (Stribeck curve falls from f_s to f_c)"
            )
        if self.valve_order not in (0, 1, 2):
            raise ConfigError(f"valve_order={self.valve_order}: must be 0, 1 or 2")
        self._validate_characteristic()
        if self.substeps < 1:
            raise ConfigError(f"substeps={self.substeps}: must be >= 1")
        if not 0.0 <= self.initial_position <= self.stroke:
            raise ConfigError(f"initial_position={self.initial_position} m outside the stroke [0, {self.stroke}]")
        for name in ("initial_pressure_left", "initial_pressure_right"):
            p = getattr(self, name)
            if not self.exhaust_pressure <= p <= self.supply_pressure:
                raise ConfigError(
                    f"{name}={p} Pa outside [exhaust_pressure, supply_pressure] = "
                    f"[{self.exhaust_pressure}, {self.supply_pressure}] Pa"
                )
        if self.load_mode == "motion":
            lo = self.motion_center - self.motion_amplitude
            hi = self.motion_center + self.motion_amplitude
            if lo < 0 or hi > self.stroke:
                raise ConfigError(
                    f"imposed motion [{lo}, {hi}] m leaves the stroke [0, {self.stroke}] m"
                )
        reason = check_stability(self.to_dict())  # the RK4 step must be stable on every stiff mode
        if reason is not None:
            raise ConfigError(reason)

    def _validate_characteristic(self) -> None:
        """Physical ranges of the piecewise valve characteristic (docs/model.md sec. 2)."""
        full = self.port_width * self.spool_max
        if not -0.5 * self.spool_max <= self.valve_overlap <= 0.5 * self.spool_max:
            raise ConfigError(
                f"valve_overlap={self.valve_overlap!r} m: must lie within +-spool_max/2 = +-{0.5 * self.spool_max:g} m "
                "(a spool that overlaps half its stroke is not a proportional valve)"
            )
        if not 0.0 <= self.valve_leakage_area <= 0.1 * full:
            raise ConfigError(
                f"valve_leakage_area={self.valve_leakage_area!r} m^2: must lie in [0, 10 % of the full orifice "
                f"area port_width * spool_max = {full:g} m^2]"
            )
        lo = self.valve_leakage_area / full
        if not lo < self.valve_area_half < 1.0:
            raise ConfigError(
                f"valve_area_half={self.valve_area_half!r}: the edge area at half opening over the full area must "
                f"lie in (leakage/full = {lo:.3g}, 1) (the area grows as the edge opens)"
            )

    # ------------------------------------------------------------------------------------
    @classmethod
    def unit(cls, name: str) -> str:
        """Unit of field ``name``."""
        return str(_FIELD_BY_NAME[name].metadata["unit"])

    def replace(self, **changes: Any) -> PlantParams:
        """A copy with ``changes`` applied (validated); unknown names are refused."""
        unknown = set(changes) - set(_FIELD_BY_NAME)
        if unknown:
            raise ConfigError(f"unknown plant parameter(s): {sorted(unknown)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of all fields (for JSON/YAML and ``info``)."""
        return dataclasses.asdict(self)

    def to_array(self) -> np.ndarray:
        """Pack into the float64 vector the kernel reads (layout :data:`PARAM_FIELDS`)."""
        out = np.empty(N_PARAMS, dtype=np.float64)
        self.fill_array(out)
        return out

    def fill_array(self, out: np.ndarray) -> None:
        """Write the packed parameters into ``out`` (a row of a batch, say)."""
        for i, name in enumerate(PARAM_FIELDS):
            val = getattr(self, name)
            out[i] = _CODED[name][val] if name in _CODED else float(val)
        c1, c2, pcr = flow_constants(self.zeta)
        out[P_C1], out[P_C2], out[P_PCR] = c1, c2, pcr
        out[P_SQRT_RT] = math.sqrt(self.gas_constant * self.ambient_temperature)


def flow_constants(zeta: float) -> tuple[float, float, float]:
    """C1, C2 and p_cr of the dimensionless flow function (docs/model.md sec. 10, corrected)."""
    c1 = math.sqrt(zeta * (2.0 / (zeta + 1.0)) ** ((zeta + 1.0) / (zeta - 1.0)))
    c2 = math.sqrt(2.0 * zeta / (zeta - 1.0))
    pcr = (2.0 / (zeta + 1.0)) ** (zeta / (zeta - 1.0))
    return c1, c2, pcr


_FIELD_BY_NAME = {f.name: f for f in dataclasses.fields(PlantParams)}
#: Order of the packed parameter vector (the dataclass field order).
PARAM_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(PlantParams))
# Derived constants appended after the fields.
P_C1 = len(PARAM_FIELDS)
P_C2 = P_C1 + 1
P_PCR = P_C1 + 2
P_SQRT_RT = P_C1 + 3
N_PARAMS = P_C1 + 4


def describe() -> str:
    """A markdown table of every parameter: name, default, unit, meaning, source."""
    rows = ["| name | default | unit | meaning | source |", "|---|---|---|---|---|"]
    for f in dataclasses.fields(PlantParams):
        rows.append(
            f"| `{f.name}` | {f.default!r} | {f.metadata['unit']} | {f.metadata['doc']} | "
            f"{f.metadata['source']} |"
        )
    return "\n".join(rows)
