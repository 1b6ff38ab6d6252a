# A3C on LunarLander-v3 (discrete: noop, left, main, right engine), 16 threads.
# Solved: mean of the last 100 episodes >= 200.
algo: a3c
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: relu
a3c:
  t_max: 20
  gamma: 0.99
  entropy_beta: 0.01
  value_coef: 0.5
optim:
  lr: 7.0e-4
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 900
  target_return: auto
