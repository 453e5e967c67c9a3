#!/usr/bin/env bash
# The exact training of the PPO policy now kept for the record in history/policies/residual_ppo/: the recipe
# configs/train/residual_v.yaml with three seeds, one after the other (or give one seed).
# Usage: docs/experiments/train_residual.sh [RUN_PREFIX] [SEED ...]
#        (default RUN_PREFIX runs/residual_v, seeds 0 1 2; run folders RUN_PREFIX_seedN)
# Then:  python docs/experiments/residual_seeds.py RUN_PREFIX_seed0 RUN_PREFIX_seed1 RUN_PREFIX_seed2
#        (held-out comparison of the seeds, see docs/residual.md)
set -euo pipefail
cd "$(dirname "$0")/../.."
PREFIX="${1:-runs/residual_v}"
shift || true
SEEDS=("$@")
if [ ${#SEEDS[@]} -eq 0 ]; then SEEDS=(0 1 2); fi
export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
for s in "${SEEDS[@]}"; do
    python -m pneumatic_env.cli train --config configs/train/residual_v.yaml --output "${PREFIX}_seed${s}" --seed "$s"
done
