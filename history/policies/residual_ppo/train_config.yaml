name: residual_v
algo: ppo
total_timesteps: 3000000
seed: 2
n_envs: 16
vec_env: native
torch_threads: 1
device: cpu
lr_schedule: linear
output_dir: null
env:
  config: wide_full
  base: design1
  base_gains: {}
  residual_space: v
  residual_scale: 5000.0
  agent_period: 0.001
  max_episode_steps: 3000
  overrides:
    preview_steps: 8
    preview_dt: 0.005
normalize:
  obs: true
  reward: true
  clip_obs: 10.0
  clip_reward: 10.0
reward:
  kind: abs
  scale: 10.0
  action_rate_penalty: 0.5
policy:
  net_arch:
  - 64
  - 64
  activation: tanh
  log_std_init: -2.0
  zero_init: true
  history_frames: 8
  history_stride: 2
algo_kwargs:
  learning_rate: 0.0003
  n_steps: 512
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
validation:
  every_steps: 500000
  n_plants: 12
  plant_seed: 777
  noise_seed0: 900000
  duration: 3.0
  t_start: 1.0
  selection: worst_row
  references:
  - kind: sine
    amplitude: 90
    frequency: 0.5
  - kind: sine
    amplitude: 90
    frequency: 1
  - kind: sine
    amplitude: 90
    frequency: 3
  - kind: sine
    amplitude: 60
    frequency: 5
  - kind: sine
    amplitude: 40
    frequency: 0.5
    offset: 80
  - kind: triangle
    amplitude: 90
    frequency: 1
  - kind: tooth
    amplitude: 90
    frequency: 1
checkpoint:
  every_steps: 1000000
logging:
  formats:
  - csv
  - tensorboard
  progress_bar: true
