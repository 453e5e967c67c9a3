"""The controllers' nominal model of a rig, and base controllers built on it.

Design 1 compensates the plant with a *model*: the geometry, supply and valve it believes the
rig has (areas, stroke, dead volumes, pressures, port width, u_max: a packed
:class:`~pneumatic_env.params.PlantParams`) and the nominal coefficients alpha_n and beta_n
of eq. 11.  The true plant differs from it (the paper's Table 2 uncertainty).  A preset says
what its engineer believes in an optional top-level ``nominal:`` block of its YAML file, beside
``default:``::

    nominal:                      # PlantParams fields of the controllers' model (SI units)
      beta: 0.80                  # -> Design 1's beta_n
      dead_volume_left: 2.5e-5

The block is part of the loaded config (:attr:`pneumatic_env.config.EnvConfig.nominal`,
validated by :func:`pneumatic_env.config.load_config`), so every place that builds a base
controller from a config (the envs, the residual and vector envs, training and its
validation, the benchmark, the hardware loop, the position env) sees the same model.

Rule (:func:`nominal_model`): the nominal plant is the preset's ``default.plant`` with
``alpha`` and ``beta`` set to Table 2's nominal values (alpha_n = 1.1999, beta_n = 0.7023; the
plant block's alpha and beta are the *true* plant's), then the ``nominal:`` block's fields.
Without a block this is the plant with Table 2's alpha_n, beta_n (e.g. ``paper_rig``: true
beta 1.15, nominal 0.7023).

:func:`base_on_nominal` is the one place that builds a learned policy's base controller for a
preset: the policy keeps its base controller's *gains*, the nominal model is always the
preset's, never the training rig's that the policy file carries.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pneumatic_env.config import EnvConfig, load_config, preset_path
from pneumatic_env.controllers.design1 import Design1
from pneumatic_env.controllers.design2 import Design2
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.params import PlantParams

__all__ = ["TABLE2_ALPHA_N", "TABLE2_BETA_N", "COMPENSATOR_FIELDS", "NominalModel", "nominal_model", "nominal_from_config",
           "base_on_nominal", "policy_on_nominal", "policy_base_follows_preset", "preset_base", "split_spec"]

#: Table 2's nominal alpha_n and beta_n [-] (the Design1 defaults).
TABLE2_ALPHA_N = 1.1999
TABLE2_BETA_N = 0.7023
_NAMES = {f.name for f in dataclasses.fields(PlantParams)}
#: The PlantParams fields Design 1's compensator reads (eq. 11: g, h, the force, saturation).
COMPENSATOR_FIELDS: tuple[str, ...] = (
    "alpha", "beta", "area_left", "area_right", "stroke", "dead_volume_left", "dead_volume_right",
    "supply_pressure", "exhaust_pressure", "ambient_temperature", "gas_constant", "zeta", "port_width",
    "spool_max", "control_period",
)


@dataclass(frozen=True)
class NominalModel:
    """The controllers' model: ``plant`` (its ``alpha``/``beta`` are alpha_n/beta_n) and where
    it came from (``source``, a sentence for reports).
    """

    plant: PlantParams
    source: str

    @property
    def alpha_n(self) -> float:
        """Nominal polytropic coefficient alpha_n [-]."""
        return float(self.plant.alpha)

    @property
    def beta_n(self) -> float:
        """Nominal lumped flow coefficient beta_n [-]."""
        return float(self.plant.beta)

    def design1(self, **gains: Any) -> Design1:
        """Design 1 on this model; ``gains``: other Design1 fields (K, kappa_rel, h_min ...)."""
        return Design1(nominal=self.plant, alpha_n=self.alpha_n, beta_n=self.beta_n, **gains)

    def design2(self, **gains: Any) -> Design2:
        """Design 2 on this model (it uses the areas and u_max)."""
        return Design2(nominal=self.plant, **gains)

    def differences(self, other: PlantParams, compensator_only: bool = True) -> dict[str, tuple[Any, Any]]:
        """Fields where ``other`` differs from this model: name -> (nominal, other).

        ``compensator_only``: only the fields Design 1's compensator reads
        (:data:`COMPENSATOR_FIELDS`; ``alpha``/``beta`` stand for alpha_n/beta_n).
        """
        names = COMPENSATOR_FIELDS if compensator_only else tuple(sorted(_NAMES))
        return {f: (getattr(self.plant, f), getattr(other, f)) for f in names
                if getattr(self.plant, f) != getattr(other, f)}

    def summary(self) -> str:
        """One line: source and the values Design 1's compensator uses."""
        p = self.plant
        return (f"{self.source}: alpha_n {self.alpha_n:g}, beta_n {self.beta_n:g}, S_l {p.area_left:.4g} m^2, "
                f"S_r {p.area_right:.4g} m^2, L {p.stroke:g} m, P_s {p.supply_pressure / 1e3:g} kPa, "
                f"V_d {p.dead_volume_left:.3g}/{p.dead_volume_right:.3g} m^3, W {p.port_width:g} m, "
                f"u_max {p.spool_max:g} m")

    def to_json(self, true_plant: PlantParams | None = None) -> dict[str, Any]:
        """JSON-able description; with ``true_plant``, the fields where the plant differs."""
        out: dict[str, Any] = {"source": self.source, "alpha_n": self.alpha_n, "beta_n": self.beta_n,
                               "plant": self.plant.to_dict()}
        if true_plant is not None:
            out["true_plant_differs"] = {k: {"nominal": a, "plant": b}
                                         for k, (a, b) in self.differences(true_plant, False).items()}
        return out


def nominal_from_config(cfg: EnvConfig, source: str | None = None) -> NominalModel:
    """The nominal model of ``cfg``: its plant, Table 2's alpha_n, beta_n, then ``cfg.nominal``.

    ``source``: the sentence reports show (default: what the config says).
    """
    kw: dict[str, Any] = {"alpha": TABLE2_ALPHA_N, "beta": TABLE2_BETA_N, **cfg.nominal}
    if source is None:
        source = ("the config's nominal block" if cfg.nominal else
                  "the preset's plant with Table 2's alpha_n, beta_n")
    try:
        plant = cfg.plant.replace(**kw)
    except ConfigError as exc:
        raise ConfigError(f"nominal: {exc}") from exc
    return NominalModel(plant, source)


def nominal_model(preset: str | Path | EnvConfig) -> NominalModel:
    """The nominal model of a preset (name or YAML path) or of a loaded config."""
    if isinstance(preset, EnvConfig):
        return nominal_from_config(preset)
    path = preset_path(preset)
    cfg = load_config(path)
    return nominal_from_config(cfg, f"{path.name}: its nominal block" if cfg.nominal else
                               f"{path.name}: its plant with Table 2's alpha_n, beta_n (no nominal block)")


def split_spec(base: Mapping[str, Any], strict: bool) -> tuple[str, dict[str, Any]]:
    """``{"kind": "design1", <gains>}`` -> (kind, Design1/Design2 keyword arguments).

    How a policy file stores a retuned base controller in JSON: ``K`` and ``P`` as lists are
    made tuples.  ``strict``: refuse a kind other than design1/design2 and the model fields
    (``nominal``, ``alpha_n``, ``beta_n``: the nominal model is not the mapping's to give);
    otherwise the model fields are dropped (they are about to be replaced).
    """
    kw = dict(base)
    kind = kw.pop("kind", "design1")
    model = sorted(set(kw) & {"nominal", "alpha_n", "beta_n"})
    if strict and (model or kind not in ("design1", "design2")):
        raise ConfigError(f"base controller {dict(base)!r}: kind must be 'design1' or 'design2' and the "
                          f"mapping holds gains only (not {model})")
    for k in model:
        kw.pop(k)
    if "K" in kw:
        kw["K"] = tuple(kw["K"])
    if kw.get("P") is not None:
        kw["P"] = tuple(tuple(r) for r in kw["P"])
    return kind, kw


def base_on_nominal(base: Any, nominal: NominalModel) -> Design1 | Design2:
    """A policy's base controller rebuilt on ``nominal``: same gains, the preset's model.

    ``base``: "design1" / "design2" (the paper's gains), a Design1/Design2 instance, or a
    mapping ``{"kind": "design1", <Design1 fields>}``.  Only the nominal plant, alpha_n and
    beta_n change; K, P, kappa, h_min, anti-windup (or K_p, K_i) are kept.  The controller
    factory :func:`pneumatic_env.controllers.factory.make_controller` calls this for a NominalModel.
    """
    if isinstance(base, Design1):
        return base.replace(nominal=nominal.plant, alpha_n=nominal.alpha_n, beta_n=nominal.beta_n)
    if isinstance(base, Design2):
        return base.replace(nominal=nominal.plant)
    if base == "design1":
        return nominal.design1()
    if base == "design2":
        return nominal.design2()
    if isinstance(base, Mapping):
        kind, kw = split_spec(base, strict=False)
        try:
            return nominal.design1(**kw) if kind == "design1" else nominal.design2(**kw)
        except TypeError as exc:
            raise ConfigError(f"base controller {base!r}: {exc}") from exc
    raise ConfigError(f"base controller {base!r}: must be 'design1', 'design2', a mapping or an instance")


def policy_base_follows_preset(policy: Any) -> bool:
    """True when the policy file asks for the preset's own tuned base gains (``base.follows_preset``).

    A policy's ``meta["base"]`` records the base it was trained on (controller, gains, the
    tuned-gains file and preset they came from); ``follows_preset: true`` means it was trained
    across draws whose base gains are the tuned ones of the draw's preset, so on another preset
    it runs on that preset's tuned ``design1_adaptive`` (or ``design1_tuned``) gains.
    """
    rec = (getattr(policy, "meta", None) or {}).get("base")
    return isinstance(rec, Mapping) and bool(rec.get("follows_preset", False))


def base_controller_id(base: Any) -> str:
    """The benchmark id of a policy's stored base: ``design1_adaptive`` (Design 1 with gains and
    ``adaptive``), ``design1_tuned`` (Design 1 with other gains), else its kind (design1, design2).
    """
    if isinstance(base, Mapping):
        kind = base.get("kind", "design1")
        if kind == "design1" and set(base) - {"kind"}:
            return "design1_adaptive" if base.get("adaptive") else "design1_tuned"
        return str(kind)
    if isinstance(base, Design1):
        return "design1_adaptive" if base.adaptive else "design1_tuned"
    return "design2" if isinstance(base, Design2) else str(base)


def preset_base(policy: Any, preset: str | Path, nominal: NominalModel) -> tuple[Design1 | Design2, str | None]:
    """The base controller of ``policy`` on ``preset`` and the tuned-gains file it came from.

    With ``base.follows_preset`` (:func:`policy_base_follows_preset`) and a tuned-gains file of
    the preset for the recorded controller kind: that file's gains on ``nominal``; otherwise
    the policy's own gains on ``nominal`` (:func:`base_on_nominal`) and None.
    """
    from .tuned import (  # the tuned files read the nominal model: no cycle at import
        tuned_design1,
        tuned_path,
    )

    base = policy.env_kwargs.get("base", "design1")
    rec = (getattr(policy, "meta", None) or {}).get("base") or {}
    controller = rec.get("controller") or base_controller_id(base)
    if policy_base_follows_preset(policy) and controller in ("design1_adaptive", "design1_tuned"):
        adaptive = controller == "design1_adaptive"
        path = tuned_path(preset, adaptive)
        if path.exists():
            return tuned_design1(preset, nominal, adaptive=adaptive), path.name
    return base_on_nominal(base, nominal), None


def policy_on_nominal(policy: Any, nominal: NominalModel, preset: str | Path | None = None,
                      base: Design1 | Design2 | None = None) -> Any:
    """A copy of a loaded policy whose residual env's base controller uses ``nominal``.

    The policy's weights, observation layout and env settings are untouched; only
    ``env_kwargs["base"]`` becomes :func:`base_on_nominal` of the policy's own base (and a
    training preset's ``env.nominal_follows`` is dropped: the model is ``nominal``).
    ``preset``: the preset the policy runs on; a policy whose file says its base follows the
    preset (:func:`policy_base_follows_preset`) then gets that preset's tuned gains
    (:func:`preset_base`).  ``base``: the base controller already resolved (by a driver that
    ran :func:`preset_base`), used as given.
    """
    kw = dict(policy.env_kwargs)
    if base is not None:
        kw["base"] = base
    elif preset is not None:
        kw["base"] = preset_base(policy, preset, nominal)[0]
    else:
        kw["base"] = base_on_nominal(kw.get("base", "design1"), nominal)
    block = kw.get("config")
    if isinstance(block, Mapping) and isinstance(block.get("env"), Mapping) and block["env"].get("nominal_follows"):
        # a policy trained with the model following each draw (env.nominal_follows) runs on
        # ``nominal`` as given: the preset's model, not the true plant's geometry
        kw["config"] = {**block, "env": {k: v for k, v in block["env"].items() if k != "nominal_follows"}}
    return dataclasses.replace(policy, env_kwargs=kw)
