# ACER on CartPole-v1 (Wang et al. 2017, discrete ACER): 16 threads, each with its own
# replay; after every on-policy trajectory of k = 20 steps, Poisson(4) replayed ones.
# Retrace targets, truncated importance sampling with bias correction (c = 10) and the
# efficient trust region (delta = 1, average network alpha = 0.99), as in the paper.
# Solved: mean of the last 100 episodes >= 475. Tuning and figures: docs/BENCHMARKS.md.
algo: acer
env:
  id: CartPole-v1
model:
  torso: mlp
  hidden: [128]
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
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 600
  target_return: auto
