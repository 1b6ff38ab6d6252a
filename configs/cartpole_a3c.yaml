# A3C on CartPole-v1 (Mnih et al. 2016, Algorithm S3): 16 threads, gamma 0.99,
# entropy 0.01, shared RMSProp (decay 0.99). Solved: mean of the last 100 episodes >= 475.
# Deviations from the Atari settings of the paper, measured on CartPole (docs/BENCHMARKS.md):
# t_max 20 instead of 5 (5 is unstable here: 2 of 5 seeds collapse to one action at
# lr 2e-3) and a constant lr of 2e-3 (the paper samples LogUniform(1e-4, 1e-2)).
algo: a3c
env:
  id: CartPole-v1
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
  lr: 2.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 120
  target_return: auto
