# Measured in the fourth round, not shipped (docs/residual.md, "Rigs of other sizes, and a memory of beta"):
# the shipped recipe (residual_gain.yaml) trained on rigs of other sizes. configs/wide_geometry.yaml draws the
# piston areas, supply, port width and valve bandwidth, and the base controller's model follows each draw
# (env.nominal_follows); the observation's base slot is Design 1's model force rate of the applied command
# (env.base_obs: model_rate), so that the student can read beta / beta_n whatever the rig's size.
#   pneumatic-force distill --config configs/train/residual_gain_geometry.yaml
algo: ppo
total_timesteps: 3000000
seed: 0
n_envs: 16
vec_env: native
torch_threads: 1
lr_schedule: linear         # 3e-4 -> 0 over the run
env:
  config: wide_geometry
  base: design1
  base_gains: {K: [3982.72, 74.9], kappa_rel: 0.5}   # design1_tuned's gains for wide_full
  residual_space: gain
  residual_scale: 10.0       # kg = 10 ** a in [0.1, 10]
  agent_period: 0.001        # s
  max_episode_steps: 3000    # 3 s episodes
  overrides: {preview_steps: 0, base_obs: model_rate}
normalize: {obs: true, reward: true, clip_obs: 10.0, clip_reward: 10.0}
# robust training reward: -|e|/10 N - 0.5 (a - a_prev)^2
reward: {kind: abs, scale: 10.0, action_rate_penalty: 0.5}
policy: {net_arch: [128, 128], activation: tanh, log_std_init: -2.0, zero_init: true,
         history_frames: 16, history_stride: 4}   # x(t), x(t - 4 ms), ..., x(t - 60 ms)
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
