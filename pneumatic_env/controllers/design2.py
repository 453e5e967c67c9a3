"""Design 2: the pure linear PI of the paper's comparison (Sec. 6, ref. [33]).

    u = -K_p F~ - K_i int F~ dt,   K_p = 11.17e-6 m/N,  K_i = 3.21e-6 m/(N s)

Same interface, saturation and anti-windup as :class:`~pneumatic_env.controllers.design1.Design1`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from pneumatic_env import closed_loop as CL
from pneumatic_env.controllers.design1 import ControllerState
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams

__all__ = ["Design2", "PAPER_KP", "PAPER_KI"]

PAPER_KP = 11.17e-6  # m/N
PAPER_KI = 3.21e-6  # m/(N s)


@dataclass(frozen=True)
class Design2:
    """Linear PI gains ``kp`` [m/N], ``ki`` [m/(N s)]; ``nominal`` gives u_max and areas."""

    kp: float = PAPER_KP
    ki: float = PAPER_KI
    anti_windup: bool = True
    nominal: PlantParams = field(default_factory=PlantParams)

    kind = 2

    def __post_init__(self) -> None:
        for name in ("kp", "ki"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, int | float | np.floating | np.integer) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"Design2.{name}={v!r}: a finite gain >= 0")

    def replace(self, **kw: object) -> Design2:
        """A modified copy."""
        return dataclasses.replace(self, **kw)  # type: ignore[arg-type]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(nominal plant vector, controller vector) for the jitted loop."""
        c = np.zeros(CL.N_CTRL)
        c[CL.C_KP] = self.kp
        c[CL.C_KI] = self.ki
        c[CL.C_AW] = 1.0 if self.anti_windup else 0.0
        c[CL.C_UMAX] = self.nominal.spool_max
        return self.nominal.to_array(), c

    def controller(self) -> ControllerState:
        """A stateful controller for step-by-step use."""
        return ControllerState(self)
