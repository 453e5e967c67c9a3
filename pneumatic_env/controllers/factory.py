"""The one controller factory: a controller id, spec or instance -> a classical controller.

Every place that needs a classical controller builds it here: the residual envs (their base
controller), the benchmark and the rollouts (the rows ``design1``, ``design2``,
``design1_tuned``, ``none``), the step response, the policy evaluation and the hardware loop.
The old names (``pneumatic_env.residual.make_base_controller``,
``pneumatic_env.hardware.loop.make_base_controller``, ``evaluation.benchmark.make_controllers``)
are thin aliases of :func:`make_controller`.

``spec`` is one of

* ``"design1"`` / ``"design2"``: the paper's gains (:data:`pneumatic_env.controllers.design1.PAPER_K`,
  :data:`pneumatic_env.controllers.design2.PAPER_KP`, :data:`~pneumatic_env.controllers.design2.PAPER_KI`);
* ``"design1_tuned"``: Design 1 with the gains tuned for ``preset``
  (``configs/tuned/design1_<preset>.yaml``, :mod:`pneumatic_env.controllers.tuned`);
* ``"design1_adaptive"``: Design 1 with ``adaptive=True`` (its model's beta_n corrected online
  by the loop's least-squares estimate of beta / beta_n,
  :func:`pneumatic_env.laws.beta_ratio_update`: a classical adaptive controller) and its own
  gains tuned for ``preset`` with the adaptation on (``configs/tuned/design1_adaptive_<preset>.yaml``,
  ``pneumatic-force tune --adaptive``);
* ``"design1_preview"``: ``design1_adaptive`` (the same tuned gains file: a preset without one
  has no preview row either) plus the closed-form jump rule on the model's rates, pushing
  toward a jump of the reference seen ahead (:func:`pneumatic_env.preview.push_toward_jump`);
  the classical controller with a jump preview (docs/controllers.md, "Preview controllers");
* ``"design1_preview_ff"``: ``design1_preview`` plus the ZPETC feedforward on the reference's
  rate (:func:`pneumatic_env.preview.zpetc_taps`), for smooth references;
* ``"none"``: :class:`ZeroController` (valve centred, for sanity rows);
* a :class:`~pneumatic_env.controllers.design1.Design1` / :class:`~pneumatic_env.controllers.design2.Design2` instance;
* a mapping ``{"kind": "design1", "K": [K_1, K_2], ...}`` of gains (how a policy file stores a
  retuned base controller in JSON; :func:`pneumatic_env.controllers.nominal.split_spec`).

The controller's *model* comes from ``nominal``, by one rule:

* a :class:`pneumatic_env.controllers.nominal.NominalModel` (the benchmark, the hardware loop): everything is
  built on it, instances and mappings included (their gains are kept and their model is
  replaced: :func:`pneumatic_env.controllers.nominal.base_on_nominal`), with its alpha_n and beta_n;
* a :class:`~pneumatic_env.params.PlantParams` or ``None`` (the residual env, the step
  response): ids and mappings are built with ``nominal=`` that plant (``None``: the default
  PlantParams) and Design 1's defaults alpha_n, beta_n (Table 2); an instance is returned as
  it is (it carries its own model); a mapping may not name the model (``nominal``,
  ``alpha_n``, ``beta_n``).

Framework free (no gymnasium, torch or stable-baselines3): the hardware package may import it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pneumatic_env import closed_loop as CL
from pneumatic_env.config import EnvConfig
from pneumatic_env.controllers.design1 import ControllerState, Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.controllers.nominal import (
    NominalModel,
    base_on_nominal,
    nominal_from_config,
    split_spec,
)
from pneumatic_env.controllers.tuned import tuned_design1
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams

__all__ = ["CONTROLLER_IDS", "PREVIEW_IDS", "TUNED_IDS", "ZeroController", "make_controller", "make_controllers", "controller_state",
           "as_nominal_model"]

#: The controller ids :func:`make_controller` knows (the benchmark's ``--controllers``).
CONTROLLER_IDS: tuple[str, ...] = ("design1", "design2", "design1_tuned", "design1_adaptive", "design1_preview",
                                   "design1_preview_ff", "none")
#: The ids built on ``design1_adaptive``'s tuned gains, with the preview terms they add (Design1 fields).
PREVIEW_IDS: dict[str, dict[str, bool]] = {
    "design1_preview": {"jump_rule": True},
    "design1_preview_ff": {"jump_rule": True, "feedforward": True},
}
#: The ids that need the preset's tuned gains file, and whether it is the adaptive one.
TUNED_IDS: dict[str, bool] = {"design1_tuned": False, "design1_adaptive": True,
                              **{k: True for k in PREVIEW_IDS}}


class ZeroController:
    """A controller that does nothing: the valve stays centred (for sanity rows)."""

    kind = 0

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Dummy arrays (the jitted loop ignores them for kind 0)."""
        return PlantParams().to_array(), np.zeros(CL.N_CTRL)


def as_nominal_model(nominal: NominalModel | PlantParams, source: str | None = None) -> NominalModel:
    """A NominalModel as is; a PlantParams with Table 2's alpha_n, beta_n (:func:`nominal_from_config`)."""
    if isinstance(nominal, NominalModel):
        return nominal
    if isinstance(nominal, PlantParams):
        cfg = EnvConfig(plant=nominal)
        return nominal_from_config(cfg) if source is None else nominal_from_config(cfg, source=source)
    raise ConfigError(f"nominal model {nominal!r}: must be a NominalModel or a PlantParams")


def make_controller(spec: Any, nominal: NominalModel | PlantParams | None = None, *,
                    preset: str | Path | None = None) -> Design1 | Design2 | ZeroController:
    """Build one controller from ``spec`` on ``nominal`` (see the module docstring for both).

    ``preset`` (a preset name or path) is needed only by ``"design1_tuned"``.  An unknown id
    or spec raises :class:`~pneumatic_env.exceptions.ConfigError` naming what is allowed.
    """
    if spec == "none":
        return ZeroController()
    if isinstance(spec, str) and spec in TUNED_IDS:
        if preset is None:
            raise ConfigError(f"controller {spec!r} needs the preset its gains were tuned for (preset=...)")
        model = nominal if isinstance(nominal, NominalModel) else as_nominal_model(nominal or PlantParams())
        design = tuned_design1(preset, model, adaptive=TUNED_IDS[spec])
        return design.replace(**PREVIEW_IDS[spec]) if spec in PREVIEW_IDS else design
    if isinstance(nominal, NominalModel):
        return base_on_nominal(spec, nominal)
    if nominal is not None and not isinstance(nominal, PlantParams):
        raise ConfigError(f"nominal model {nominal!r}: must be a NominalModel, a PlantParams or None")
    if isinstance(spec, Design1 | Design2):
        return spec
    kw: dict[str, Any] = {} if nominal is None else {"nominal": nominal}
    if isinstance(spec, str) and spec in ("design1", "design2"):
        return (Design1 if spec == "design1" else Design2)(**kw)
    if isinstance(spec, Mapping):
        kind, gains = split_spec(spec, strict=True)
        try:
            return (Design1 if kind == "design1" else Design2)(**kw, **gains)
        except TypeError as exc:
            raise ConfigError(f"base controller {spec!r}: {exc}") from exc
    raise ConfigError(f"controller {spec!r}: must be one of {list(CONTROLLER_IDS)}, a mapping of gains "
                      "or a Design1/Design2 instance")


def make_controllers(ids: Sequence[str], nominal: NominalModel | PlantParams,
                     preset: str | Path | None = None) -> dict[str, Any]:
    """Controllers by id on the nominal model ``nominal`` (a PlantParams is taken with Table
    2's alpha_n, beta_n): ``{id: make_controller(id, ...)}``, in the order of ``ids``.
    """
    model = as_nominal_model(nominal)
    return {i: make_controller(i, model, preset=preset) for i in ids}


def controller_state(spec: Any, plant: PlantParams, source: str = "the hardware config's plant",
                     nominal: Mapping[str, Any] | None = None) -> ControllerState | None:
    """The stateful face (:class:`~pneumatic_env.controllers.design1.ControllerState`) of ``spec`` on a rig's ``plant``.

    ``spec`` ``None`` gives ``None`` (no base controller).  Whatever the spec, its nominal
    model is ``plant`` with Table 2's alpha_n, beta_n and the config's ``nominal`` block
    (:attr:`pneumatic_env.config.EnvConfig.nominal`), never the one an instance or a
    policy's training rig carried (gains kept, model swapped); its integrator runs on
    ``plant.control_period``.  What the hardware loop runs.
    """
    if spec is None:
        return None
    model = nominal_from_config(EnvConfig(plant=plant, nominal=dict(nominal or {})), source)
    design = make_controller(spec, model)
    if isinstance(design, ZeroController):
        raise ConfigError("base controller 'none': pass base=None for no base controller")
    return design.controller()
