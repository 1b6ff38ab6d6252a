# REINFORCE with a learned value baseline (Williams 1992; Sutton & Barto 2018, 13.4) on
# CartPole-v1: every worker plays one whole episode, then applies one update from its Monte
# Carlo returns, G_t - V(s_t) weighting log pi(a_t|s_t); the value head learns G_t. Episodes
# truncated at 500 steps bootstrap from V of the last state. Solved: mean100 >= 475.
#
# Tried on one thread, seed 0, 2026-12-17 (2-core machine shared with other work; env steps
# to solve): lr 1e-3 9.8M; 3e-3 1.47M (seeds 1, 2: 1.76M, 1.17M); 5e-3 1.67M; 1e-2 1.21M;
# 3e-3 with entropy 0 1.42M; 3e-3 with reinforce.normalize (psi standardised) not solved
# in 25 s (mean100 328), nor 1e-3 with it (329).
algo: reinforce
env:
  id: CartPole-v1
model:
  torso: mlp
  hidden: [128]
  activation: relu
reinforce:
  max_steps_per_update: 500
  gamma: 0.99
  baseline: value
  normalize: false
  entropy_beta: 0.01
  value_coef: 0.5
optim:
  lr: 3.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 2
  max_seconds: 120
  target_return: auto
