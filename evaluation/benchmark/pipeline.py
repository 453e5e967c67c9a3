"""One benchmark run, start to end: plan -> rollouts -> rows -> checks -> verdict -> files.

:func:`run` draws the plants and noise seeds (:mod:`~evaluation.benchmark.suite`), builds the
controllers and runs every row (:mod:`~evaluation.benchmark.run`, or the Ray engine
:mod:`~evaluation.benchmark.distributed`), reduces the rows (:func:`~evaluation.benchmark.schema.build_rows`),
computes the calibration checks (:mod:`~evaluation.benchmark.checks`) and, with a policy, the
verdict (:mod:`evaluation.verdict`), then writes the figures
(:mod:`~evaluation.benchmark.figures`), results.json and results.csv
(:mod:`~evaluation.benchmark.schema`) and report.md (:mod:`~evaluation.benchmark.report`).
"""

from __future__ import annotations

from typing import Any

from evaluation.benchmark.checks import calibration_checks
from evaluation.benchmark.distributed import run_suite_ray
from evaluation.benchmark.figures import write_figures
from evaluation.benchmark.plan import BenchmarkPlan
from evaluation.benchmark.report import report_markdown
from evaluation.benchmark.run import SuiteResult, make_controllers, run_classical, run_policy
from evaluation.benchmark.schema import build_rows, results_dict, write_results
from evaluation.benchmark.suite import POLICY_ID, noise_seeds
from evaluation.strongest import BASE_ID, candidate_rows, default_rows, strongest_row
from evaluation.verdict import Rules, policy_verdict
from pneumatic_env.controllers.factory import TUNED_IDS
from pneumatic_env.controllers.nominal import nominal_model, policy_on_nominal, preset_base
from pneumatic_env.controllers.tuned import tuned_path
from pneumatic_env.env import draw_plants
from pneumatic_env.outdir import write_text

__all__ = ["run"]


def run(plan: BenchmarkPlan) -> dict[str, Any]:
    """Run the plan, write every output into ``plan.out`` and return the results dict."""
    cfg = plan.config
    plants = draw_plants(cfg, plan.n_plants, plan.seed)
    seeds = noise_seeds(plan.seed, plan.n_plants)
    traced = [s.id for s in plan.scenarios if s.figure] if plan.figures else []
    if plan.nominal is None:
        plan.nominal = nominal_model(plan.preset_path)
    ctrls = make_controllers(plan.controller_ids, plan.nominal, str(plan.preset_path))
    res: SuiteResult | None = None
    engine: dict[str, Any] = {"name": "local"}
    if plan.engine == "ray":
        res, engine = run_suite_ray(plan, plants, seeds, traced, plan.address, plan.cpus_per_task,
                                    plan.chunk_plants)
        if plan.policy is not None:
            ctrls[POLICY_ID] = plan.policy
    elif ctrls:
        res = run_classical(ctrls, plan.scenarios, plants, seeds, plan.duration, plan.window_start,
                            traced, plan.progress, cfg.nominal_follows)
    if plan.policy is not None and plan.engine != "ray":
        # the policy's base controller runs on the preset's nominal model, with its own gains or,
        # when its file says its base follows the preset, the preset's tuned ones
        pres = run_policy(policy_on_nominal(plan.policy, plan.nominal, plan.preset_path), plan.scenarios, plants, seeds,
                          plan.duration, plan.window_start,
                          traced, plan.progress, follow=cfg.nominal_follows)
        res = pres if res is None else res.merge(pres)
        ctrls[POLICY_ID] = plan.policy
    if plan.policy is not None:
        # the policy's own base controller (residual zero) as a classical row, on the same model
        base = preset_base(plan.policy, plan.preset_path, plan.nominal)[0]
        bres = run_classical({BASE_ID: base}, plan.scenarios, plants, seeds, plan.duration, plan.window_start,
                             traced, plan.progress, cfg.nominal_follows)
        res = bres if res is None else res.merge(bres)
        ctrls[BASE_ID] = base
    assert res is not None
    rows = build_rows(res)
    checks = calibration_checks(rows)
    verdict = None
    if plan.policy is not None:
        rules = Rules() if cfg.randomize else Rules.for_rig()
        candidates = candidate_rows(bool(plan.policy_preview))
        strongest = strongest_row(rows, candidates)
        # the candidates this preset can build that the run left out: the strongest row is
        # measured among the rows run, so a run without them is not judged against them
        have = [c for c, a in TUNED_IDS.items() if tuned_path(plan.preset_path, a).exists()]
        missing = [c for c in default_rows(bool(plan.policy_preview), have)
                   if c in candidates and c not in plan.controller_ids]
        verdict = policy_verdict(rows, rules, strongest=strongest, base=BASE_ID, missing=missing)
        verdict["information"] = {"preview": bool(plan.policy_preview), "candidates": list(candidates),
                                  "strongest": strongest, "missing": missing}
        verdict["rule_set"] = ("held-out plants (randomized preset): rules 1-7 (docs/benchmark.md)" if cfg.randomize else
                               "one rig (no randomize block): no row worse than design1, 10 % below the strongest "
                               "classical row, never worse than its base; reduction reported")
    plan.out.mkdir(parents=True, exist_ok=True)
    figures = write_figures(plan, res, rows) if plan.figures else []
    results = results_dict(plan, plants, seeds, ctrls, rows, checks, figures, verdict, engine)
    write_results(plan.out, results)
    write_text(plan.out / "report.md", report_markdown(plan, results, checks, figures))
    return results
