# ACER on LunarLander-v3 (discrete: noop, left, main, right engine), 16 threads, the
# paper's replay settings (k = 20, replay ratio 4, 50,000 steps per thread, c = 10, trust
# region delta = 1). Solved: mean of the last 100 episodes >= 200. Not tuned.
algo: acer
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: relu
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
  lr: 7.0e-4
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 1800
  target_return: auto
