#!/usr/bin/env python
"""The shipped jump-anticipation policy on the emulated rig, beside its base (a zero residual).

    python scripts/anticipation_hardware.py [--policy policies/residual_anticipate]

``PneumaticForceHardware-v0`` with ``config="emulated"`` in lock-step mode (the model in a
separate process, stepped once per 1 ms loop period), the policy's own hardware settings
(``LoadedPolicy.hardware_env_kwargs("emulated")``), the same noise seed for both runs of each
reference.  Prints rms and peak of the measured force error [N] over t >= 1 s of 3 s, the rms
action and the loop's overrun count.  Quoted in ``policies/residual_anticipate/README.md``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import pneumatic_env  # noqa: E402, F401  (registers the envs)
from agents.policy import load_policy  # noqa: E402
from pneumatic_env.references import Reference  # noqa: E402

REFS = {
    "sine_90N_1Hz": Reference("sine", 90.0, 1.0),
    "square_60N_2Hz": Reference("square", 60.0, 2.0),
    "step_-30to+30N_1.5s": Reference("step", 60.0, offset=-30.0, t_step=1.5),
    "tooth_90N_1Hz": Reference("tooth", 90.0, 1.0),
    "square_10N_1Hz": Reference("square", 10.0, 1.0),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", default=str(ROOT / "policies" / "residual_anticipate"))
    args = ap.parse_args()
    pol = load_policy(args.policy)
    env = gym.make("PneumaticForceHardware-v0", config="emulated", emulator={"mode": "lockstep"},
                   **pol.hardware_env_kwargs("emulated"))
    try:
        for name, ref in REFS.items():
            for mode in ("policy", "zero"):
                pol.reset()
                obs, info = env.reset(seed=0, options={"reference": ref, "noise_seed": 123})
                err, act, t = [], [], []
                for _ in range(3000):
                    a = pol.predict(obs[None, :])[0] if mode == "policy" else np.zeros(1)
                    obs, _, term, _, info = env.step(np.asarray(a, dtype=np.float32))
                    err.append(info["force_measured"] - info["force_ref"])
                    act.append(float(np.asarray(a).ravel()[0]))
                    t.append(info["time"])
                    if term:
                        print(f"{name} {mode}: terminated ({info.get('fault')})")
                        break
                e, a_, w = np.array(err), np.array(act), np.array(t) >= 1.0
                print(f"{name:22s} {mode:6s} rms {np.sqrt(np.mean(e[w] ** 2)):7.2f}  peak {np.max(np.abs(e[w])):7.2f}"
                      f"  a_rms {np.sqrt(np.mean(a_[w] ** 2)):.3f}  overruns {int(info.get('overruns', -1))}", flush=True)
    finally:
        env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
