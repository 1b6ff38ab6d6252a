# REINFORCE with a learned value baseline (Williams 1992; Sutton & Barto 2018, 13.4) on
# LunarLander-v3: every worker plays one whole episode (up to 1,000 steps), then applies one
# update from its Monte Carlo returns, G_t - V(s_t) weighting log pi(a_t|s_t), standardised
# over the update (reinforce.normalize); the value head learns G_t. Solved: mean100 >= 200.
#
# The network of configs/lunarlander_a3c.yaml ([128, 128] tanh), gamma 0.99, 16 workers so
# that 16 episodes are in flight at once. The rewards are scaled by 0.01 for training
# (env.reward_scale; returns are logged unscaled): at LunarLander's scale (returns of -500 to
# +300) the value loss of the shared torso dominates the clipped gradient and the policy did
# not learn. Tried, seed 0, 60-90 s (2026-12-25, 2 cores shared with a MinAtar run):
# lr 1e-3 without scaling: mean100 -170 to -440 after 6.2M steps; with normalize: -116 at
# 4.6M; lr 3e-4: -195; reward_scale 0.01: 104 at 3.8M; reward_scale 0.01 with normalize
# (this file): 135 at 3.8M and rising. The lr is annealed linearly to 0 at max_steps, as
# REINFORCE without a baseline swung between 139 and -96 with a constant one. The table's
# figures are in docs/RESULTS.md.
algo: reinforce
env:
  id: LunarLander-v3
  reward_scale: 0.01
model:
  torso: mlp
  hidden: [128, 128]
  activation: tanh
reinforce:
  max_steps_per_update: 1000
  gamma: 0.99
  baseline: value
  normalize: true
  entropy_beta: 0.001
  value_coef: 0.5
optim:
  lr: 1.0e-3
  lr_schedule: linear   # to 0 at runtime.max_steps
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 25000000
  target_return: auto
