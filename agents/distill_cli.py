"""``pneumatic-force distill``: a residual policy distilled from a privileged teacher (DAgger).

A light module (argument parsing only) so that ``pneumatic-force --help`` does not load numba,
torch or the envs; the work is :func:`agents.distill.distill` (procedure in its docstring and
``docs/residual.md``).
"""

from __future__ import annotations

import argparse
import json

from pneumatic_env.outdir import add_output_arguments

__all__ = ["add_arguments", "main", "DEFAULT_OUT"]

#: the default output folder
DEFAULT_OUT = "runs/residual_distill"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pneumatic-force distill``."""
    parser.add_argument("--config", default="residual_anticipate",
                        help="training config (name in configs/train/ or a YAML path) on design1, with "
                             "env.residual_space 'gain' (teachers beta, exact) or 'v' (teacher anticipate); its "
                             "policy block gives the network and the history (default residual_anticipate, the "
                             "shipped policy's recipe)")
    add_output_arguments(parser, "output folder of the policy (must be new or empty, or --overwrite; default "
                         "runs/residual_distill, or a fresh runs/residual_distill_2 ... when it holds results)",
                         default=DEFAULT_OUT)
    parser.add_argument("--rounds", type=int, default=4, help="DAgger rounds after the teacher's (default 4)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes per round (default 3)")
    parser.add_argument("--n-envs", type=int, default=64, help="plants simulated side by side (default 64)")
    parser.add_argument("--epochs", type=int, default=6, help="fit epochs per round (default 6)")
    parser.add_argument("--steps", type=int, default=None,
                        help="agent steps per episode (default: the config's env.max_episode_steps)")
    parser.add_argument("--noise", type=float, default=0.03,
                        help="std of the exploration noise on a [-] (default 0.03, the shipped recipe's)")
    parser.add_argument("--seed", type=int, default=0, help="first training plant seed (plants seed + i; default 0)")
    parser.add_argument("--teacher", choices=["beta", "exact", "anticipate", "mpc"], default="anticipate",
                        help="gain space: beta, the correction of beta(t) only; exact, of the plant's "
                             "whole flow gain beta h (dead volumes and the model's state included).  v space: "
                             "anticipate, push toward a jump of the reference seen in the preview so that the "
                             "error is split around it (default: the shipped recipe's); mpc, a privileged sampling "
                             "MPC over the next --mpc-horizon agent steps of the true plant (zero and the anticipate "
                             "rule among its candidates)")
    parser.add_argument("--gate-quantile", type=float, default=None,
                        help="the gate's dead zone: this quantile of the student's |a| where the teacher's a is 0 "
                             "(agents.gate; default 0.999); the box of the training features is always stored")
    parser.add_argument("--mpc-horizon", type=int, default=30, help="mpc teacher: horizon [agent steps] (default 30)")
    parser.add_argument("--mpc-every", type=int, default=5,
                        help="mpc teacher: agent steps between its plans when it drives (default 5)")
    parser.add_argument("--keep-every", type=int, default=2,
                        help="record every k-th agent step (default 2; the mpc teacher plans at each of them when "
                             "the student drives, so a larger k is cheaper)")
    parser.add_argument("--fit-passes", choices=["aggregate", "round"], default="aggregate",
                        help="samples each round's fit passes over --epochs times: 'aggregate', all the data so far "
                             "(default); 'round', as many as the newest round recorded, drawn from all of it (a third "
                             "of the fitting over 5 rounds, but a worse student: docs/research/performance.md)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    """Run the distillation and print its summary (JSON)."""
    from agents.distill import DistillSettings, distill

    settings = DistillSettings(rounds=args.rounds, episodes=args.episodes, n_envs=args.n_envs, epochs=args.epochs,
                               noise=args.noise, seed=args.seed, steps=args.steps, teacher=args.teacher,
                               mpc_horizon=args.mpc_horizon, mpc_every=args.mpc_every, keep_every=args.keep_every,
                               fit_passes=args.fit_passes,
                               **({} if args.gate_quantile is None else {"gate_quantile": args.gate_quantile}))
    summary = distill(args.config, args.out, settings, progress=not args.no_progress,
                      overwrite=getattr(args, "overwrite", False), auto_fresh=args.out == DEFAULT_OUT)
    print(format_summary(summary))
    return 0


def format_summary(summary: dict) -> str:
    """The rounds in order, then the totals (the last lines are the outcome)."""
    lines = [f"round {r['round']} ({r['driver']}): {r['samples']} samples, fit rms(a) {r['fit_rms_a']:.3f}, "
             f"behaviour rms error {r['behaviour_rms_error_N']:.2f} N" for r in summary["rounds"]]
    lines.append(f"policy written to {summary['output']}: {summary['agent_steps']} agent steps in "
                 f"{summary['wall_time_s']:.1f} s ({summary['agent_steps_per_s']:.0f} per s)")
    lines.append(json.dumps({k: summary[k] for k in ("output", "wall_time_s", "agent_steps", "agent_steps_per_s")}))
    return "\n".join(lines)
