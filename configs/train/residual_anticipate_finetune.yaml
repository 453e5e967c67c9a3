# PPO fine-tuning of the distilled residual_anticipate (`pneumatic-force train --init-from`,
# agents/finetune.py): the same env, network and history as configs/train/residual_anticipate.yaml;
# the actor starts as the shipped student (its weights, its frozen observation statistics, its
# gate), the reward is the residual's gain over the base's own error on the same plant and noise
# (reward.kind: vs_base, a shadow rollout of the base), with a small learning rate and
# exploration so that PPO refines the student instead of relearning it. The step-0 validation
# keeps the student itself when no checkpoint beats it.
#   pneumatic-force train --config configs/train/residual_anticipate_finetune.yaml
init_from: residual_anticipate
algo: ppo
total_timesteps: 262144      # 32 rollouts of 16 envs x 512 steps
seed: 0
n_envs: 16
vec_env: native
torch_threads: 1
lr_schedule: constant
env:
  config: wide_geometry       # wide_full on rigs of other sizes (the base model follows the datasheet)
  base: design1
  base_gains: {K: [497.84, 74.9], kappa_rel: 0.5, adaptive: true}   # design1_adaptive, wide_geometry gains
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
reward: {kind: vs_base, scale: 10.0, action_rate_penalty: 0.5}
policy: {net_arch: [128, 128], activation: tanh, log_std_init: -3.0, zero_init: false,
         history_frames: 4, history_stride: 1}    # x(t), x(t - 1 ms), ..., x(t - 3 ms)
algo_kwargs:
  learning_rate: 3.0e-5
  n_steps: 512
  batch_size: 512
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.0
  max_grad_norm: 0.5
validation:
  every_steps: 131072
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
checkpoint: {every_steps: 131072}
logging: {formats: [csv, tensorboard], progress_bar: true}
