#!/usr/bin/env bash
# CI step: a non-editable `pip install .` into a fresh venv, used from another directory.
#
# Proves that the wheel carries the presets (configs/**, mapped into pneumatic_env/_data by
# setup.py) and the shipped policy, found through importlib.resources: gymnasium.make,
# the paper benchmark with its figures, the benchmark with the shipped policy, and a training
# config given by name.  The source tree is copied first, so the build writes nothing into it.
# Usage: .ci/check_install.sh   (from anywhere; about 3 min on 2 cores)
set -euo pipefail
REPO="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
mkdir -p "$TMP/src" "$TMP/elsewhere"
(cd "$REPO" && git ls-files -z --cached --others --exclude-standard | tar --null -T - -cf -) | tar -xf - -C "$TMP/src"
python3 -m venv "$TMP/venv"
# shellcheck disable=SC1091
. "$TMP/venv/bin/activate"
quiet() { "$@" >"$TMP/pip.log" 2>&1 || { tail -40 "$TMP/pip.log"; exit 1; }; }
quiet python -m pip install --upgrade pip
quiet pip install torch==2.13.0
quiet pip install "$TMP/src"               # not editable
cd "$TMP/elsewhere"                         # no configs/ or policies/ here
export NUMBA_CACHE_DIR="$TMP/numba-cache"
python - <<'PY'
import gymnasium as gym
import numpy as np
import pneumatic_env
from pneumatic_env.resources import config_dir, policies_dir, shipped_policies

site = pneumatic_env.__file__
assert "site-packages" in site, f"pneumatic_env imported from {site}, not the installed wheel"
assert "site-packages" in str(config_dir()), config_dir()
print("presets:", sorted(p.stem for p in config_dir().glob("*.yaml")), "shipped policies:", shipped_policies())
env = gym.make("PneumaticForce-v0")
obs, info = env.reset(seed=0)
obs, r, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
assert np.all(np.isfinite(obs)), obs
env = gym.make("PneumaticForceResidual-v0", config="wide")
env.reset(seed=1)
print("gymnasium.make: ok")
PY
pneumatic-force --version
pneumatic-force benchmark --output results --no-progress | tail -3
test -f results/results.json && ls results/figures/*.png >/dev/null
pneumatic-force benchmark --policy residual_anticipate --plants 1 --output results_policy --no-progress | tail -2
pneumatic-force train --config tiny --total-timesteps 128 --output run_tiny --no-progress | tail -1
test -f run_tiny/policy/policy.json
echo "check_install: the non-editable install works from another directory"
