# A tiny end-to-end run for the tests: a few hundred steps, a small network.
algo: ppo
total_timesteps: 256
seed: 3
n_envs: 2
vec_env: dummy
lr_schedule: linear
env:
  config: wide
  base: design1
  residual_scale: 0.5
  agent_period: 0.001
  max_episode_steps: 100
  overrides: {preview_steps: 2, preview_dt: 0.005}
reward: {kind: abs, scale: 10.0, action_rate_penalty: 0.1}
policy: {net_arch: [16], activation: tanh, log_std_init: -2.0, zero_init: true}
algo_kwargs: {n_steps: 64, batch_size: 32, n_epochs: 2, learning_rate: 1.0e-3}
validation:
  every_steps: 128
  n_plants: 2
  duration: 0.2
  t_start: 0.1
  references: [{kind: sine, amplitude: 90, frequency: 1}]
checkpoint: {every_steps: 128}
logging: {formats: [csv, tensorboard], progress_bar: false}
