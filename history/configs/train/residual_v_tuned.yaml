# The acceptance work, second attempt: the shipped recipe (configs/train/residual_v.yaml) with the base on
# Design 1's TUNED gains for wide_full (configs/tuned/design1_wide_full.yaml: K, kappa_rel, h_min as
# that file defines them, the benchmark's design1_tuned), a halved residual authority (the tuned base
# already has the extra gain) and a shorter run (1.5 M agent steps, validation every 250 k).
# Validation and the worst-row checkpoint selection compare against the base controller, i.e. the
# tuned Design 1. Outcome: docs/residual.md ("what was tried").
algo: ppo
total_timesteps: 1500000
seed: 0
n_envs: 16
vec_env: native
torch_threads: 1
lr_schedule: linear         # 3e-4 -> 0 over the run
env:
  config: wide_full
  base: design1
  base_gains: {K: [3982.72, 74.9], kappa_rel: 0.5, h_min: 1000.0}   # configs/tuned/design1_wide_full.yaml
  residual_space: v
  residual_scale: 2500.0     # N/s: a = 1 adds 2.5 kN/s to dF/dt (half the paper-gain recipe's)
  agent_period: 0.001        # s
  max_episode_steps: 3000    # 3 s episodes
  overrides: {preview_steps: 8, preview_dt: 0.005}   # F_d at t + 5, 10, ..., 40 ms
normalize: {obs: true, reward: true, clip_obs: 10.0, clip_reward: 10.0}
# robust training reward: -|e|/10 N - 0.5 (a - a_prev)^2
reward: {kind: abs, scale: 10.0, action_rate_penalty: 0.5}
policy: {net_arch: [64, 64], activation: tanh, log_std_init: -2.0, zero_init: true,
         history_frames: 8, history_stride: 2}    # x(t), x(t - 2 ms), ..., x(t - 14 ms)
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
  every_steps: 250000
  n_plants: 12
  plant_seed: 777             # validation plants: neither training (env seeds) nor test plants
  noise_seed0: 900000
  duration: 3.0
  t_start: 1.0
  selection: worst_row
  references:
    - {kind: sine, amplitude: 90, frequency: 0.5}
    - {kind: sine, amplitude: 90, frequency: 1}
    - {kind: sine, amplitude: 90, frequency: 3}
    - {kind: sine, amplitude: 60, frequency: 5}
    - {kind: sine, amplitude: 40, frequency: 0.5, offset: 80}
    - {kind: triangle, amplitude: 90, frequency: 1}
    - {kind: tooth, amplitude: 90, frequency: 1}
checkpoint: {every_steps: 500000}
logging: {formats: [csv, tensorboard], progress_bar: true}
