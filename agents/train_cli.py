"""The command line of ``pneumatic-force train`` (the trainer is :mod:`agents.train`).

A light module: ``pneumatic_env.cli`` imports it to build the ``train`` subcommand's
arguments, and it loads the trainer (torch, stable-baselines3) only when the command runs,
after setting ``OMP_WAIT_POLICY=PASSIVE`` (which OpenMP reads once, when torch loads it).
``--seeds`` / ``--engine ray`` hand over to :func:`agents.seeds.main_seeds`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from agents.checkpoints import RESUME_HELP
from pneumatic_env.engines import add_engine_arguments
from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import add_output_arguments
from pneumatic_env.threads import omp_passive_default

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pneumatic-force train``."""
    parser.add_argument("--config", required=True,
                        help="training config: a YAML path or a name in configs/train/ (residual_ppo)")
    add_output_arguments(parser, "run folder (default: output_dir of the config, else runs/<name>)", dest="output",
                         overwrite_help="replace the run in --output (removes only the files training writes); "
                                        "without it a folder holding a run is refused")
    parser.add_argument("--resume", default=None, metavar="CHECKPOINT", help=RESUME_HELP)
    parser.add_argument("--total-timesteps", type=int, default=None, help="override total_timesteps")
    parser.add_argument("--seed", type=int, default=None, help="override seed")
    parser.add_argument("--init-from", default=None, metavar="POLICY",
                        help="start PPO from a saved policy (a folder or a shipped name, e.g. residual_anticipate): "
                             "its actor weights and observation statistics (agents.finetune); overrides init_from")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--seeds", default=None, metavar="S0,S1,...",
                        help="train once per seed into <output>/seed_<S>/ and aggregate them (agents.seeds)")
    add_engine_arguments(parser, "seed (with --seeds)")


def main(args: argparse.Namespace) -> int:
    """Entry point of ``pneumatic-force train``."""
    omp_passive_default()  # before torch loads (agents.train imports it)
    from agents.config import load_train_config  # the library, loaded when the command runs

    cfg = load_train_config(args.config)
    changes: dict[str, Any] = {}
    if args.total_timesteps is not None:
        if args.total_timesteps <= 0:
            raise ConfigError(f"--total-timesteps={args.total_timesteps}: must be > 0")
        changes["total_timesteps"] = args.total_timesteps
    if args.seed is not None:
        changes["seed"] = args.seed
    if getattr(args, "init_from", None) is not None:
        changes["init_from"] = args.init_from
    if changes:
        cfg = dataclasses.replace(cfg, **changes)
    if getattr(args, "seeds", None) is not None or getattr(args, "engine", "local") != "local" \
            or getattr(args, "address", None) is not None:
        from agents.seeds import main_seeds

        return main_seeds(cfg, args)
    from agents.train import train

    summary = train(cfg, args.output, args.resume, progress_bar=False if args.no_progress else None,
                    overwrite=getattr(args, "overwrite", False))
    print(json.dumps({k: summary[k] for k in ("name", "timesteps", "wall_time_s", "output_dir")}, default=float))
    return 0
