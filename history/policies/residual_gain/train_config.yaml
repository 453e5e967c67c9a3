# A learned model correction on Design 1: every 1 ms the policy sets the factor kg = 10 ** a on
# Design 1's linearizing command u = kg (v + alpha_n g) / (beta_n h), i.e. it replaces the
# model's beta_n by beta_n / kg (residual space `gain`, closed_loop.control_command). A zero
# action is the base controller exactly: Design 1 with design1_tuned's gains
# (configs/tuned/design1_wide_full.yaml). Table 2's full uncertainty (configs/wide_full.yaml: beta
# in [0.075, 1.33] against beta_n = 0.7023, so the exact correction kg = beta_n / beta lies in
# [0.53, 9.4]), a 16-frame observation history over 60 ms (the pressure response to the spool
# command identifies beta), no reference preview (with a 40 ms preview the student's estimate
# reacted to steps in the reference, docs/residual.md), 3 s episodes.
# The shipped policies/residual_gain is distilled from the beta teacher with this file:
#   pneumatic-force distill --config configs/train/residual_gain.yaml   (agents/distill.py, DAgger)
# `pneumatic-force train --config configs/train/residual_gain.yaml` trains the same env with PPO
# instead (3 M steps measured: about -10 % rms vs Design 1 on the validation plants, docs/residual.md).
algo: ppo
total_timesteps: 3000000
seed: 0
n_envs: 16
vec_env: native
torch_threads: 1
lr_schedule: linear         # 3e-4 -> 0 over the run
env:
  config: wide_full
  base: design1
  base_gains: {K: [3982.72, 74.9], kappa_rel: 0.5}   # design1_tuned's gains for wide_full
  residual_space: gain
  residual_scale: 10.0       # kg = 10 ** a in [0.1, 10]
  agent_period: 0.001        # s
  max_episode_steps: 3000    # 3 s episodes
  overrides: {preview_steps: 0}   # no reference preview: the gain estimate sees the plant's response only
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
