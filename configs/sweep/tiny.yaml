# A two-trial grid on the tiny training config (seconds per trial): the sweep's smoke test.
train_config: ../train/tiny.yaml
method: grid
metric: worst_rms_ratio
output: runs/sweep_tiny
parameters:
  algo_kwargs.learning_rate: {values: [1.0e-3, 3.0e-4]}
