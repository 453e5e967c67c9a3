"""Residual RL on the position task: a residual on the cascade's force objective.

``PneumaticPositionResidual-v0`` (:class:`pneumatic_env.position.PneumaticPositionEnv` with
``base="cascade_fc"``) runs the cascade (outer position law with the LuGre friction estimate,
Design 1 underneath) at every 100 us control period; the agent acts every 1 ms and adds
``residual_force * a`` [N] to the force objective F_d, the same way the force task's
residual env adds to the spool command.  This module trains such a residual with
stable-baselines3 PPO and exports it in the numpy policy format of :mod:`agents.policy`
(``env_kwargs["task"] = "position"``), which ``pneumatic-force benchmark --task position
--policy PATH`` evaluates::

    python -m agents.position_residual --total-timesteps 2000 --output runs/position_residual

The actor starts at a zero output (its last layer zeroed, a small log_std), so training
starts from the cascade's behaviour.  A useful residual needs far more steps than the
command above (it only shows the pipeline end to end); no trained position policy ships.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from pneumatic_env.exceptions import ConfigError
from pneumatic_env.outdir import write_json

__all__ = ["position_env_kwargs", "position_config_block", "train_position_residual", "main"]


def position_config_block(cfg: Any) -> dict[str, Any]:
    """A :class:`~pneumatic_env.position.PositionConfig` as a JSON-able ``default:`` block.

    The plant and the randomisation are written in full, so the block does not depend on a
    preset file that may change later; ``position_config_from_dict`` reads it back.
    """
    env = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg) if f.name not in ("base", "reference")}
    ref = {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(cfg.reference).items()}
    return {"preset": "paper_rig", "plant": cfg.base.plant.to_dict(),
            "randomize": {k: list(v) for k, v in cfg.base.randomize.items()}, "reference": ref, "env": env}


def position_env_kwargs(config: str = "position", base: str = "cascade_fc", residual_force: float = 20.0
                        ) -> dict[str, Any]:
    """``env_kwargs`` of a position residual policy (what :func:`agents.policy.make_residual_env` builds)."""
    from pneumatic_env.position import make_position_config

    cfg = make_position_config(config)
    return {"task": "position", "config": position_config_block(cfg), "base": base,
            "residual_force": float(residual_force)}


def train_position_residual(total_timesteps: int, output: str | Path, seed: int = 0, n_envs: int = 2,
                            env_kwargs: dict[str, Any] | None = None, max_episode_steps: int = 2000,
                            n_steps: int = 256, progress: bool = False) -> Path:
    """Train PPO on the position residual env and export the policy to ``output/policy``.

    Returns the policy folder.  ``total_timesteps`` agent steps (1 ms each); training env i
    is seeded ``seed + i``; observations and rewards normalised by ``VecNormalize``.
    """
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.export import export_sb3
    from agents.policy import make_residual_env, save_policy

    for name, v, lo in (("total_timesteps", total_timesteps, 1), ("n_envs", n_envs, 1),
                        ("max_episode_steps", max_episode_steps, 1), ("n_steps", n_steps, 2), ("seed", seed, 0)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ConfigError(f"{name}={v!r}: must be an integer >= {lo}")
    out = Path(output)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--output {str(out)!r}: exists and is not a directory")
    kw = env_kwargs or position_env_kwargs()
    make_residual_env(kw).close()  # refuse bad env_kwargs before any work

    def factory(i: int) -> Any:
        def make() -> gym.Env:
            env = make_residual_env(kw, max_episode_steps)
            env.reset(seed=seed + i)
            return env
        return make

    torch.set_num_threads(1)
    venv = VecNormalize(DummyVecEnv([factory(i) for i in range(n_envs)]), norm_obs=True, norm_reward=True,
                        clip_obs=10.0, clip_reward=10.0)
    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=min(64, n_steps * n_envs), seed=seed, verbose=0,
                policy_kwargs={"net_arch": [64, 64], "log_std_init": -2.0})
    with torch.no_grad():  # start from the cascade: zero residual
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
    model.learn(total_timesteps=total_timesteps, progress_bar=progress)
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    from agents.checkpoints import save_vecnormalize

    save_vecnormalize(venv, out / "vecnormalize.npz")  # plain arrays, no pickle (docs/reliability.md)
    meta = {"algo": "ppo", "task": "position", "env_id": "PneumaticPositionResidual-v0",
            "total_timesteps": total_timesteps, "seed": seed, "n_envs": n_envs}
    pol = export_sb3(model, venv, kw, meta)
    folder = save_policy(pol, out / "policy")
    write_json(out / "summary.json", meta, indent=1, default=None)
    return folder


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.position_residual``: a (short) PPO run and the exported policy."""
    ap = argparse.ArgumentParser(prog="python -m agents.position_residual", description=__doc__.splitlines()[0])
    ap.add_argument("--total-timesteps", type=int, default=20000, help="agent steps of 1 ms (default 20000)")
    ap.add_argument("--output", "-o", "--out", default="runs/position_residual", help="output folder")
    ap.add_argument("--preset", default="position", help="position preset (configs/position/<name>.yaml) or a path")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--residual-force", type=float, default=20.0, help="residual authority [N]")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        folder = train_position_residual(args.total_timesteps, args.output, args.seed,
                                         env_kwargs=position_env_kwargs(args.preset, residual_force=args.residual_force),
                                         progress=not args.no_progress)
    except ConfigError as exc:
        print(f"agents.position_residual: error: {exc}", file=sys.stderr)
        return 2
    print(f"Wrote {folder} (evaluate: pneumatic-force benchmark --task position --policy {folder})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
