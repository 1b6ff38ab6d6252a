# A3C on Acrobot-v1: 16 threads. Solved: mean of the last 100 episodes >= -100.
# t_max 20 and lr 1e-3, as for CartPole (see docs/BENCHMARKS.md).
algo: a3c
env:
  id: Acrobot-v1
model:
  torso: mlp
  hidden: [128]
  activation: relu
a3c:
  t_max: 20
  gamma: 0.99
  entropy_beta: 0.01
  value_coef: 0.5
optim:
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 300
  target_return: auto
