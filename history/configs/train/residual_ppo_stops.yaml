# The shipped residual policy: PPO on Design 1, wide randomization, 40 ms reference preview.
algo: ppo
total_timesteps: 8000000
seed: 0
n_envs: 16
vec_env: native
torch_threads: 1
lr_schedule: linear         # 3e-4 -> 0 over the run
env:
  config: wide_stops
  base: design1
  residual_scale: 1.0        # the residual may move the spool over its full stroke
  agent_period: 0.001        # s
  max_episode_steps: 2000    # 2 s episodes
  overrides: {preview_steps: 8, preview_dt: 0.005}   # F_d at t + 5, 10, ..., 40 ms
normalize: {obs: true, reward: true, clip_obs: 10.0, clip_reward: 10.0}
# robust training reward: -|e|/10 N - 0.5 (a - a_prev)^2 (the tooth's 180 N drops must not drown
# the ~1 N errors on smooth references; the squared error made the policy trade the sines away)
reward: {kind: abs, scale: 10.0, action_rate_penalty: 0.5}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -2.0, zero_init: true}
algo_kwargs:
  learning_rate: 3.0e-4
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
  n_plants: 20
  plant_seed: 777
  noise_seed0: 900000
  duration: 3.0
  t_start: 1.0
  references:
    - {kind: sine, amplitude: 90, frequency: 0.5}
    - {kind: sine, amplitude: 90, frequency: 1}
    - {kind: sine, amplitude: 90, frequency: 3}
    - {kind: triangle, amplitude: 90, frequency: 1}
    - {kind: tooth, amplitude: 90, frequency: 1}
checkpoint: {every_steps: 1000000}
logging: {formats: [csv, tensorboard], progress_bar: true}
