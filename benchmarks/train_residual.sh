#!/usr/bin/env bash
# The exact long training run of the shipped residual policy (policies/residual_ppo/).
# Usage: benchmarks/train_residual.sh [RUN_DIR]   (default /work/runs/residual_ppo; outside the repo)
# Then:  benchmarks/ship_residual.py RUN_DIR policies/residual_ppo  (evaluation table, see docs/residual.md)
set -euo pipefail
cd "$(dirname "$0")/.."
RUN_DIR="${1:-/work/runs/residual_ppo}"
export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
exec python -m pneumatic_env.cli train --config configs/train/residual_ppo.yaml --output "$RUN_DIR"
