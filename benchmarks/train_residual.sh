#!/usr/bin/env bash
# The exact long training of the shipped residual policy (policies/residual_ppo/), two phases.
# Usage: benchmarks/train_residual.sh [RUN_DIR]   (default runs/residual_ppo; outside the repo)
# Then:  benchmarks/ship_residual.py RUN_DIR_stops DEST  (evaluation table, see docs/residual.md)
set -euo pipefail
cd "$(dirname "$0")/.."
RUN_DIR="${1:-runs/residual_ppo}"
export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
# phase 1: 6 M agent steps on configs/wide.yaml
python -m pneumatic_env.cli train --config configs/train/residual_ppo.yaml --output "$RUN_DIR"
# phase 2: 2 M more on configs/wide_stops.yaml (end stops visited), resumed from phase 1
exec python -m pneumatic_env.cli train --config configs/train/residual_ppo_stops.yaml \
    --output "${RUN_DIR}_stops" --resume "$RUN_DIR/checkpoints/rl_model_6000000_steps.zip"
