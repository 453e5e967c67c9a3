# A residual that anticipates the reference's jumps: the v residual (N/s, added to Design 1's
# virtual input) on top of the classical design1_adaptive (Design 1 whose beta_n the online
# estimate corrects) with its gains tuned for the training preset
# (configs/tuned/design1_adaptive_wide_geometry.yaml, `pneumatic-force tune --preset wide_geometry --adaptive`),
# distilled from the anticipation teacher (agents/distill.py): with a jump J of the reference
# within 40 ms ahead, push the force toward the new level at the full spool stroke from
# lag + |J| / (2 R) before it (R: the true plant's force rate at full stroke), so that the
# error is split around the jump. Everywhere else a = 0 and the policy is design1_adaptive.
#   pneumatic-force distill --config configs/train/residual_anticipate.yaml --teacher anticipate --noise 0.03
algo: ppo
total_timesteps: 3000000
seed: 0
n_envs: 16
vec_env: native
torch_threads: 1
lr_schedule: linear
env:
  config: wide_geometry       # wide_full on rigs of other sizes (the base model follows the datasheet)
  base: design1
  base_gains: {K: [497.84, 74.9], kappa_rel: 0.5, adaptive: true}   # design1_adaptive, wide_geometry gains
  base_follows_preset: true   # on another preset it runs on that preset's own tuned design1_adaptive gains
  residual_space: v
  residual_scale: 30000.0     # N/s: a = +-1 saturates the spool against Design 1's PI at a 90 N error
  agent_period: 0.001         # s
  max_episode_steps: 3000     # 3 s episodes
  overrides:
    preview_steps: 0          # no raw preview samples: the next jump instead (below)
    jump_preview: 0.04        # s: the reference's next jump within 40 ms, its size and time to go
    jump_min: 40.0            # N: smaller jumps are left to the base (below about 2 R lag, 34-42 N on the
                              # rigs, the half-way move is over before the valve has opened)
    base_obs: model_rate
    beta_estimate: true
    rate_limits: true         # the corrected model's full-stroke force rates up and down [N/s]
    reference:                # wide_geometry's draws with square waves added and more teeth:
      kinds: [sine, triangle, tooth, tooth, square, square, random, chirp, step]   # jumps both ways
      amplitude: [10.0, 150.0]          # N
      frequency: [0.2, 5.0]             # Hz
      offset: [-60.0, 60.0]             # N
      random_phase: true
normalize: {obs: true, reward: true, clip_obs: 10.0, clip_reward: 10.0}
reward: {kind: abs, scale: 10.0, action_rate_penalty: 0.5}
policy: {net_arch: [128, 128], activation: tanh, log_std_init: -2.0, zero_init: true,
         history_frames: 4, history_stride: 1}    # x(t), x(t - 1 ms), ..., x(t - 3 ms)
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
  plant_seed: 777
  noise_seed0: 900000
  duration: 3.0
  t_start: 1.0
  selection: worst_row
  references:
    - {kind: sine, amplitude: 90, frequency: 1}
    - {kind: sine, amplitude: 60, frequency: 5}
    - {kind: tooth, amplitude: 90, frequency: 1}
    - {kind: square, amplitude: 60, frequency: 2}
checkpoint: {every_steps: 500000}
logging: {formats: [csv, tensorboard], progress_bar: true}
