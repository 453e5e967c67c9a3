"""The paper benchmark: Tables 3 and 4 and Figs. 5-9 of the paper, in simulation.

``pneumatic-force benchmark`` runs every scenario of the paper's suite with every requested
controller on the same plants and the same sensor noise, measures the peak and rms force
error over a stated window, and prints the tables side by side with the paper's numbers.
Into ``--output`` it writes ``results.json`` (schema in ``docs/benchmark.md``), ``results.csv``,
PNG figures in the style of the paper's Figs. 5-9 and ``report.md``, which links them and
computes the calibration verdicts (Design 2 within +-35 % of the paper, Design 1 within a
factor of 2, the frequency trends) from the numbers.

The suite (:data:`SCENARIOS`):

* Table 3: sine, 1.0 Hz, amplitude 75, 80, 85, 90, 95, 100 N;
* Table 4: sine, 90 N, frequency 0.5, 1.0, 1.5, 2.0, 2.5, 3.0 Hz (90 N at 1.0 Hz is the same
  experiment as Table 3's 90 N row, simulated once and reported in both tables, as the paper
  prints the same figures in both);
* Fig. 7's triangle and Fig. 8's tooth (sawtooth): the paper gives neither amplitude nor
  period; this benchmark uses 90 N (the amplitude of Table 4) and 1 Hz (Table 3's
  frequency), the rows of :data:`evaluation.scenarios.PAPER_SUITE` too.  The tooth drops by
  2 x 90 N once a period, which no valve follows: its peak error is that jump (about 180 N
  by definition) and its rms is dominated by the recoveries after the drops.

Beyond the paper, ``--scenarios robustness`` (``all`` = paper + robustness) runs the
robustness suite of :mod:`evaluation.scenarios`: references and load cases (end stops,
external loads, springs, contacts, imposed motion) applied on top of each plant.

Metrics (docs/model.md sec. 12): with F from the *measured* pressures, peak = max |F - F_d| and
rms = sqrt(mean (F - F_d)^2) over the samples t_k = k dt with t_k >= ``window_start``
(default 1.0 s) up to the end of the run (default 3.0 s): a 2 s window holding a whole
number of periods of every paper reference (1 period at 0.5 Hz ... 6 at 3 Hz) after the
start-up transient.  The rule is :func:`pneumatic_env.rollout.force_metrics`'s.

Plants and noise: ``--plants N`` plants are drawn in order with
:func:`pneumatic_env.env.sample_plant` from ``numpy.random.default_rng(seed)`` out of the
preset's ``randomize`` block; the paper-rig preset has none, so every draw is its plant and
the N rows differ only in their sensor noise (plant 0 is always the preset's plant for
it).  Plant i's sensor noise is ``numpy.random.default_rng(seed + i)`` (:func:`noise_seeds`,
the convention of :mod:`agents.evaluate`), drawn exactly as :func:`pneumatic_env.rollout.simulate`
draws it, and is shared by every scenario and every controller:
``simulate(plant_i, reference, controller, duration, seed + i)`` reproduces a row's trace, so
the default run's plant 0 is ``simulate(..., seed=0)``.  Runs whose seeds differ by less than
N share noise streams: space the seeds by N or more to pool runs.  The controllers' nominal model is the preset's plant (what the
engineer believes the rig to be), also for the randomized draws.

Rollouts: every (controller, scenario, plant) row runs in parallel over cores inside one
jitted loop (:func:`pneumatic_env.closed_loop.step_row`, the same code as the envs) in
chunks of 0.1 s, accumulating the error statistics on the fly, so memory does not grow with
the number of rows; full traces are kept only for plant 0 of the figure scenarios.

The package, one job per module (data flow suite -> run -> schema rows -> checks ->
report/figures, driven by pipeline):

* :mod:`~evaluation.benchmark.suite`: scenario groups, controller ids, run length and window,
  plants and noise seeds (the scenarios and the paper's numbers: :mod:`evaluation.scenarios`);
* :mod:`~evaluation.benchmark.run`: the batch runner (classical rows in one jitted loop, policy
  rows through :func:`agents.evaluate.policy_logs`) and the controllers by id;
* :mod:`~evaluation.benchmark.schema`: the rows and the results.json layout, writing, reading;
* :mod:`~evaluation.benchmark.checks`: the calibration checks against the paper;
* :mod:`~evaluation.benchmark.report`: the printed tables and report.md;
* :mod:`~evaluation.benchmark.figures`: the PNG figures (matplotlib);
* :mod:`~evaluation.benchmark.distributed`: the Ray engine (``--engine ray``), the same runner
  on chunks of plants in Ray tasks;
* :mod:`~evaluation.benchmark.plan`: the arguments validated into a plan before any work;
* :mod:`~evaluation.benchmark.pipeline`: one run, plan to files;
* :mod:`~evaluation.benchmark.cli`: ``pneumatic-force benchmark``'s options and entry point.

Every public name is importable from ``evaluation.benchmark`` itself.
"""

from __future__ import annotations

from evaluation.benchmark.checks import (
    D1_FACTOR,
    D1_FLAT,
    D2_BAND,
    D2_RISE,
    D2_STEPS,
    Check,
    calibration_checks,
)
from evaluation.benchmark.cli import add_arguments, main
from evaluation.benchmark.pipeline import run
from evaluation.benchmark.plan import BENCHMARK_OUTPUTS, DEFAULT_OUT, BenchmarkPlan, prepare
from evaluation.benchmark.report import format_tables
from evaluation.benchmark.run import (
    POLICY_CHUNK,
    SuiteResult,
    load_policy_arg,
    make_controllers,
    policy_rows,
    run_classical,
    run_policy,
)
from evaluation.benchmark.schema import (
    RESULTS_SCHEMA_VERSION,
    build_rows,
    check_results_schema,
    load_config_block,
    read_results,
    results_dict,
    write_results,
)
from evaluation.benchmark.suite import (
    CONTROLLER_IDS,
    DEFAULT_DURATION,
    DEFAULT_WINDOW_START,
    POLICY_ID,
    SCENARIO_GROUPS,
    SCENARIOS,
    noise_seeds,
    paper_figures,
    resolve_controllers,
    resolve_scenarios,
)
from evaluation.scenarios import PAPER_TABLE3, PAPER_TABLE4, PaperRow, Scenario

#: The name ``load_policy_arg`` had when the benchmark was one module.
_load_policy = load_policy_arg

__all__ = [
    "PAPER_TABLE3",
    "PAPER_TABLE4",
    "PaperRow",
    "Scenario",
    "SCENARIOS",
    "SCENARIO_GROUPS",
    "CONTROLLER_IDS",
    "POLICY_ID",
    "DEFAULT_DURATION",
    "DEFAULT_WINDOW_START",
    "RESULTS_SCHEMA_VERSION",
    "DEFAULT_OUT",
    "BENCHMARK_OUTPUTS",
    "D2_BAND",
    "D1_FACTOR",
    "D2_RISE",
    "D2_STEPS",
    "D1_FLAT",
    "POLICY_CHUNK",
    "BenchmarkPlan",
    "SuiteResult",
    "Check",
    "paper_figures",
    "resolve_scenarios",
    "resolve_controllers",
    "noise_seeds",
    "make_controllers",
    "load_policy_arg",
    "run_classical",
    "run_policy",
    "policy_rows",
    "build_rows",
    "calibration_checks",
    "check_results_schema",
    "results_dict",
    "write_results",
    "read_results",
    "load_config_block",
    "format_tables",
    "prepare",
    "run",
    "add_arguments",
    "main",
]
