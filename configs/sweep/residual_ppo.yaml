# A random search around the shipped recipe (configs/train/residual_ppo.yaml): 8 trials of
# 6 M agent steps each (about 20 min per trial on one core); meant for a Ray cluster.
train_config: ../train/residual_ppo.yaml
method: random
n_trials: 8
seed: 0
metric: worst_rms_ratio
output: runs/sweep_residual_ppo
parameters:
  algo_kwargs.learning_rate: {low: 1.0e-4, high: 1.0e-3, log: true}
  algo_kwargs.gamma: {values: [0.98, 0.99, 0.995]}
  policy.log_std_init: {low: -3.0, high: -1.5}
  reward.action_rate_penalty: {values: [0.1, 0.5, 1.0]}
