"""The ``pneumatic-force`` command line.

Subcommands (each lives in its own module, which provides ``add_arguments(parser)`` and
``main(args) -> int``).  Only the chosen subcommand's module is imported (``pneumatic-force
--help`` imports none), so the libraries behind them import at the top of their files and
the help stays fast:

* ``simulate``   replay a logged spool-command CSV open loop (:mod:`pneumatic_env.replay`)
* ``synthesize`` LMI gain synthesis, poles and D-region plots (:mod:`baselines.synthesize_cli`)
* ``benchmark``  the paper benchmark, tables and figures (:mod:`evaluation.benchmark`)
* ``tune``       retune Design 1's gains for a preset (:mod:`evaluation.tuning`)
* ``train``      train a residual policy with stable-baselines3 (:mod:`agents.train_cli`)
* ``distill``    a residual distilled from a privileged teacher (beta, exact, anticipate) (:mod:`agents.distill_cli`)
* ``sweep``      a resumable hyperparameter sweep of a training config (:mod:`agents.sweep`)
* ``hardware``   sensor read-out and a first safe run on a rig (:mod:`pneumatic_env.hardware.cli`)
* ``identify``   fit a rig's plant to the logs of ``hardware excite`` (:mod:`pneumatic_env.identification.cli`)
* ``freqresp``   Bode plot of the nonlinear plant, open or closed loop (:mod:`evaluation.freqresp`)
* ``step``       force step response metrics per controller (:mod:`evaluation.step_response`)
"""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "SUBCOMMANDS"]

#: the top-level help's description (plain text: argparse prints it as it is)
DESCRIPTION = ("pneumatic-force: force control of a pneumatic servo actuator (simulation, the paper's "
               "benchmark, gain synthesis, learned residual policies, a rig). "
               "'pneumatic-force COMMAND --help' lists a command's options.")

#: name -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "benchmark": ("evaluation.benchmark", "run the paper benchmark (Tables 3 and 4, Figs. 5-9)"),
    "simulate": ("pneumatic_env.replay", "replay a spool-command CSV open loop through the model"),
    "synthesize": ("baselines.synthesize_cli", "synthesise LMI gains, print K, P, poles, plot D-region"),
    "tune": ("evaluation.tuning", "retune Design 1's gains for a preset (the benchmark's design1_tuned)"),
    "train": ("agents.train_cli", "train a residual policy (stable-baselines3)"),
    "distill": ("agents.distill_cli", "distill a residual policy from a privileged teacher (DAgger)"),
    "sweep": ("agents.sweep", "hyperparameter sweep of a training config, resumable (local or Ray)"),
    "hardware": ("pneumatic_env.hardware.cli", "sensor read-out, a first safe run, the identification excitation on a rig (emulated or NI-DAQmx)"),
    "identify": ("pneumatic_env.identification.cli", "fit a rig's plant parameters to `hardware excite` logs; write a preset"),
    "freqresp": ("evaluation.freqresp", "frequency response (Bode) of the nonlinear plant, open or closed loop"),
    "step": ("evaluation.step_response", "force step response: rise time, overshoot, settling time per controller"),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser with every available subcommand.

    ``only``: import just that subcommand's module for its arguments (the others are listed
    with their help line); ``None`` imports them all (a full parser, e.g. for docs and tests).
    """
    from . import __version__

    parser = argparse.ArgumentParser(prog="pneumatic-force", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"pneumatic-force {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    subparsers: dict[str, argparse.ArgumentParser] = {}
    parser.subcommand_parsers = subparsers  # type: ignore[attr-defined]  (main: a subcommand's own usage)
    for name, (modname, help_) in SUBCOMMANDS.items():
        if only is not None and name != only:
            sub.add_parser(name, help=help_, description=help_)  # listed; arguments loaded when chosen
            continue
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name and modname.startswith(exc.name):
                continue  # subcommand not installed in this checkout
            raise
        sp = sub.add_parser(name, help=help_, description=help_)
        mod.add_arguments(sp)
        sp.set_defaults(_main=mod.main)
        subparsers[name] = sp
    return parser


def _chosen(argv: list[str]) -> str:
    """The subcommand named in ``argv`` ('' if none: ``--help``, ``--version`` or an error)."""
    return next((a for a in argv if not a.startswith("-")), "")


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``pneumatic-force``."""
    from .exceptions import PneumaticForceError
    from .outdir import commit_outputs, release_output_dirs, rollback_outputs
    from .threads import omp_passive_default

    omp_passive_default()  # before any subcommand loads torch or numba's OpenMP layer
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_chosen(argv))
    args, extra = parser.parse_known_args(argv)
    if extra:  # a mistyped option: the chosen subcommand's usage, not the top-level one
        sp = getattr(parser, "subcommand_parsers", {}).get(args.command, parser)
        sp.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        rc = int(args._main(args) or 0)
        commit_outputs()  # --overwrite's previous files are deleted once the command has ended
        return rc
    except PneumaticForceError as exc:
        rollback_outputs()  # --overwrite's previous files come back (those not written again)
        print(f"pneumatic-force {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BaseException:
        rollback_outputs()
        raise
    finally:
        release_output_dirs()


if __name__ == "__main__":
    sys.exit(main())
