# ACER (Wang et al. 2016) on CarRacing-v3 with the 5 discrete actions, seen through the
# pixel chain of configs/carracing_a3c.yaml (the 96x96 state frame, grayscale 84x84, action
# repeat 4 with max-pooling, 4 stacked), a3c_cnn torso, 16 threads with the paper's replay:
# 50,000 steps per thread (each 84x84 frame stored once), k = 20, replay ratio 4,
# truncation c = 10, trust region delta = 1. Not tuned.
algo: acer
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
  torso: a3c_cnn
acer:
  t_max: 20
  gamma: 0.99
  replay_ratio: 4
  replay_capacity: 50000
  replay_start: 1000
  truncation_c: 10
  entropy_beta: 0.01
  q_coef: 0.5
  trust_region: true
  trust_region_delta: 1
  average_alpha: 0.99
optim:
  lr: 1.0e-4
  lr_schedule: constant
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 1800
  target_return: auto
checkpoint:
  every_seconds: 300
  include_replay: false
