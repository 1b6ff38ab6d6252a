# REINFORCE with a learned value baseline (Williams 1992; Sutton & Barto 2018, 13.4) on
# LunarLander-v3: every worker plays one whole episode (up to 1,000 steps), then applies one
# update from its Monte Carlo returns, G_t - V(s_t) weighting log pi(a_t|s_t); the value head
# learns G_t. Solved: mean100 >= 200.
#
# The network and discount of configs/lunarlander_a3c.yaml ([128, 128] tanh; gamma 0.99
# here, since a Monte Carlo return over 1,000 steps at 0.995 is too noisy), 16 workers so that
# 16 episodes are in flight at once (one update per episode is few updates per env step).
# What it reached is in docs/RESULTS.md.
algo: reinforce
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: tanh
reinforce:
  max_steps_per_update: 1000
  gamma: 0.99
  baseline: value
  normalize: false
  entropy_beta: 0.001
  value_coef: 0.5
optim:
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 25000000
  target_return: auto
