"""What the benchmark runs: its scenarios, controller ids, plants and noise seeds.

The scenarios themselves (the paper suite with the paper's Table 3/4 numbers, and the
robustness suite) are defined once, in :mod:`evaluation.scenarios`; this module names the
groups ``--scenarios`` accepts, the controller ids of ``--controllers``, the run length and
metric window, and how the plants and their sensor-noise seeds are drawn.
"""

from __future__ import annotations

from collections.abc import Sequence

from evaluation.scenarios import ALL_SCENARIOS, PAPER_SCENARIOS, ROBUSTNESS_SCENARIOS, Scenario
from pneumatic_env.controllers.factory import CONTROLLER_IDS as FACTORY_IDS
from pneumatic_env.exceptions import ConfigError

__all__ = [
    "DEFAULT_DURATION",
    "DEFAULT_WINDOW_START",
    "SCENARIOS",
    "SCENARIO_GROUPS",
    "CONTROLLER_IDS",
    "POLICY_ID",
    "paper_figures",
    "resolve_scenarios",
    "resolve_controllers",
    "noise_seeds",
]

#: Simulated time per scenario [s] and the start of the metric window [s].
DEFAULT_DURATION = 3.0
DEFAULT_WINDOW_START = 1.0

#: Every scenario of the paper suite, in report order.
SCENARIOS: tuple[Scenario, ...] = PAPER_SCENARIOS
_BY_ID = {s.id: s for s in ALL_SCENARIOS}
#: Named groups accepted by ``--scenarios`` besides the scenario ids.
SCENARIO_GROUPS: dict[str, tuple[str, ...]] = {
    "paper": tuple(s.id for s in SCENARIOS),
    "table3": tuple(s.id for s in SCENARIOS if "3" in s.tables),
    "table4": tuple(s.id for s in SCENARIOS if "4" in s.tables),
    "figures": tuple(s.id for s in SCENARIOS if s.figure),
    "robustness": tuple(s.id for s in ROBUSTNESS_SCENARIOS),
    "all": tuple(s.id for s in ALL_SCENARIOS),
}
#: Controller ids of ``--controllers``: the factory's (:data:`pneumatic_env.controllers.factory.CONTROLLER_IDS`;
#: "none" is the sanity row, valve held centred).  A learned policy enters with ``--policy PATH``
#: under the id "policy".
CONTROLLER_IDS: tuple[str, ...] = FACTORY_IDS
POLICY_ID = "policy"


def paper_figures() -> dict[str, Scenario]:
    """Figure number ("5".."8") -> its scenario."""
    return {s.figure: s for s in SCENARIOS if s.figure}


def _split_list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def resolve_scenarios(spec: str | Sequence[str]) -> list[Scenario]:
    """Scenarios from a comma list of ids and group names, in suite order, no duplicates."""
    names = _split_list(spec) if isinstance(spec, str) else list(spec)
    if not names:
        raise ConfigError("--scenarios: empty list")
    want: set[str] = set()
    for name in names:
        if name in SCENARIO_GROUPS:
            want.update(SCENARIO_GROUPS[name])
        elif name in _BY_ID:
            want.add(name)
        else:
            raise ConfigError(
                f"--scenarios: unknown scenario {name!r}; groups {sorted(SCENARIO_GROUPS)}, "
                f"ids {[s.id for s in ALL_SCENARIOS]}"
            )
    return [s for s in ALL_SCENARIOS if s.id in want]


def resolve_controllers(spec: str | Sequence[str]) -> list[str]:
    """Controller ids from a comma list (or a sequence), in the given order, no duplicates."""
    names = _split_list(spec) if isinstance(spec, str) else list(spec)
    out: list[str] = []
    for name in names:
        if name == POLICY_ID:
            raise ConfigError("--controllers: a learned policy is given with --policy PATH, not by id")
        if name not in CONTROLLER_IDS:
            raise ConfigError(f"--controllers: unknown controller {name!r}; choose from {list(CONTROLLER_IDS)}")
        if name not in out:
            out.append(name)
    return out


# ---- plants and noise ------------------------------------------------------------------------
def noise_seeds(seed: int, n: int) -> list[int]:
    """Sensor-noise seed of plant i: ``seed + i`` (``numpy.random.default_rng`` of it)."""
    return [seed + i for i in range(n)]

