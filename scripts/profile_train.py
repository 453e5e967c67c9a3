"""Where an agent step of ``pneumatic-force train`` spends its time, by stage (CPU and wall).

Runs :func:`agents.train.train` on a training config (``--total-timesteps`` shortened) with
timers around the stages of stable-baselines3's PPO loop, each counted *exclusively* (a
stage's time without the stages it calls):

* **env stepping**: the native residual vector env's ``step`` (the jitted kernel: plants,
  Design 1, sensors, references, rewards, autoreset) and its reset;
* **SB3 adapter**: :class:`agents.sb3_vec.SB3VecEnvAdapter` and ``VecMonitor`` (info dicts,
  done flags, episode statistics);
* **feature map, reward, history**: :class:`agents.train._TrainingWrapper` (the policy's
  feature map, the training reward, the observation history);
* **normalisation**: ``VecNormalize`` (running statistics, observation and reward scaling);
* **policy inference**: the policy's forward pass while collecting the rollout;
* **rollout loop**: the rest of ``collect_rollouts`` (tensor conversion, rollout buffer,
  callbacks' per-step calls, action clipping);
* **gradient updates**: ``PPO.train`` (advantages are computed in the rollout loop);
* **validation**: the validation callback (first Design 1 run and the evaluations).

CPU time is the process's (all threads), wall time the clock's; on a loaded machine the CPU
shares are the honest figures.  Run:

    PYTHONPATH=. python scripts/profile_train.py --config configs/train/residual_v.yaml --total-timesteps 65536
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pneumatic_env.threads import omp_passive_default  # noqa: E402

omp_passive_default()

STAGES = ["env stepping", "SB3 adapter", "feature map, reward, history", "normalisation",
          "policy inference", "rollout loop", "gradient updates", "validation"]


class Timers:
    """Exclusive CPU and wall time per stage (a stack: a stage's callees are subtracted)."""

    def __init__(self, stages: list[str] = STAGES) -> None:
        self.cpu = dict.fromkeys(stages, 0.0)
        self.wall = dict.fromkeys(stages, 0.0)
        self.calls = dict.fromkeys(stages, 0)
        self.stack: list[list] = []

    def wrap(self, owner: object, name: str, stage: str) -> None:
        """Time ``owner.name`` (a class's method or a module's function) as ``stage``."""
        fn = getattr(owner, name)

        @functools.wraps(fn)
        def timed(*args, **kwargs):
            c0, w0 = time.process_time(), time.perf_counter()
            self.stack.append([0.0, 0.0])
            try:
                return fn(*args, **kwargs)
            finally:
                inner_c, inner_w = self.stack.pop()
                dc, dw = time.process_time() - c0, time.perf_counter() - w0
                self.cpu[stage] += dc - inner_c
                self.wall[stage] += dw - inner_w
                self.calls[stage] += 1
                if self.stack:
                    self.stack[-1][0] += dc
                    self.stack[-1][1] += dw

        setattr(owner, name, timed)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "train" / "residual_v.yaml"))
    ap.add_argument("--total-timesteps", type=int, default=65536)
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                    help="config overrides, e.g. n_envs=64 algo_kwargs.batch_size=2048 (YAML values)")
    args = ap.parse_args(argv)

    import yaml
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    from stable_baselines3.ppo import PPO

    import agents.train as T
    from agents.callbacks import ValidationCallback
    from agents.config import config_from_mapping
    from agents.sb3_vec import SB3VecEnvAdapter
    from pneumatic_env.residual import ResidualForceVectorEnv

    raw = yaml.safe_load(Path(args.config).read_text())
    name = raw.pop("name", Path(args.config).stem)
    for item in args.set:
        key, _, value = item.partition("=")
        node = raw
        *path, last = key.split(".")
        for k in path:
            node = node.setdefault(k, {})
        node[last] = yaml.safe_load(value)
    raw["total_timesteps"] = args.total_timesteps
    raw.setdefault("logging", {})["progress_bar"] = False
    cfg = config_from_mapping(raw, name=name)

    t = Timers()
    t.wrap(ResidualForceVectorEnv, "step", "env stepping")
    t.wrap(ResidualForceVectorEnv, "reset", "env stepping")
    t.wrap(SB3VecEnvAdapter, "step_wait", "SB3 adapter")
    t.wrap(SB3VecEnvAdapter, "reset", "SB3 adapter")
    t.wrap(VecMonitor, "step_wait", "SB3 adapter")
    t.wrap(T._TrainingWrapper, "step_wait", "feature map, reward, history")
    t.wrap(T._TrainingWrapper, "step_async", "feature map, reward, history")
    t.wrap(T._TrainingWrapper, "reset", "feature map, reward, history")
    t.wrap(VecNormalize, "step_wait", "normalisation")
    t.wrap(VecNormalize, "reset", "normalisation")
    t.wrap(ActorCriticPolicy, "forward", "policy inference")
    t.wrap(OnPolicyAlgorithm, "collect_rollouts", "rollout loop")
    t.wrap(PPO, "train", "gradient updates")
    t.wrap(ValidationCallback, "evaluate", "validation")
    t.wrap(ValidationCallback, "_init_callback", "validation")

    c0, w0 = time.process_time(), time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="pf_profile_") as tmp:
        summary = T.train(cfg, Path(tmp) / "run", progress_bar=False, verbose=0)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    steps = summary["timesteps"]
    staged_c = sum(t.cpu.values())
    import numba

    print(f"config {args.config} {' '.join(args.set)}: {steps} agent steps, n_envs {cfg.n_envs}, "
          f"torch threads {cfg.torch_threads}, numba threading layer {numba.threading_layer()}; "
          f"load average {os.getloadavg()[0]:.1f}")
    print(f"train(): wall {wall:.1f} s, CPU {cpu:.1f} s; summary steps/s {summary['steps_per_s']:.0f} "
          f"(learn() only, wall)\n")
    print("| stage | CPU us per agent step | share of CPU | wall us per agent step | calls |")
    print("|---|---:|---:|---:|---:|")
    for s in STAGES:
        print(f"| {s} | {1e6 * t.cpu[s] / steps:.1f} | {100 * t.cpu[s] / cpu:.1f} % | "
              f"{1e6 * t.wall[s] / steps:.1f} | {t.calls[s]} |")
    rest = cpu - staged_c
    print(f"| other (setup, export, files, plot) | {1e6 * rest / steps:.1f} | {100 * rest / cpu:.1f} % | | |")
    learn_c = sum(t.cpu[s] for s in STAGES if s != "validation")
    print(f"\nthe training loop alone (all stages but validation): {1e6 * learn_c / steps:.1f} CPU us per agent "
          f"step = {steps / learn_c:.0f} agent steps per CPU second")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
