# DQN (Mnih et al. 2015) on CarRacing-v3 with the 5 discrete actions, seen through the pixel
# chain of configs/carracing_a3c.yaml, Nature CNN, Double DQN, 16 asynchronous workers each
# with its own transition replay of 50,000 steps (each 84x84 frame stored once: 16 x 50,000
# x ~7.1 kB = 5.7 GB at full replay, docs/BENCHMARKS.md). Not tuned.
algo: dqn
env:
  id: CarRacingDiscrete-v3
  pixels: true
  pixel_size: 84
  action_repeat: 4
  frame_stack: 4
  clip_reward: false
  reward_scale: 0.1
  noop_max: 0
model:
  torso: nature_cnn
  policy_gain: 1.0
dqn:
  target: double
  dueling: false
  n_step: 1
  gamma: 0.99
  loss: huber
  target_update: 10000
  replay_capacity: 50000
  replay_start: 5000
  batch_size: 32
  update_every: 4
  epsilon_start: 1.0
  epsilon_final: 0.1
  epsilon_steps: 250000
  # used only with dqn.prioritized=true (the results table's "prioritized" column)
  priority_beta_steps: 1000000
optim:
  lr: 1.0e-4
  lr_schedule: constant
  rms_eps: 1.0e-5
  clip_norm: 10
runtime:
  threads: 16
  max_seconds: 1800
  target_return: auto
checkpoint:
  every_seconds: 300
  include_replay: false
