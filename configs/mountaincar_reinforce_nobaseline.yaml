# REINFORCE without a baseline on MountainCar-v0 (sparse reward: -1 per step until the car reaches the flag, 200-step
# limit). Solved: mean of the last 100 episodes >= -110 (Gymnasium's threshold).
# The env settings of configs/mountaincar_a3c.yaml (see there why): each action held for 4 env
# steps (env.vector_action_repeat), the observation rescaled onto [-1, 1] (env.rescale_obs),
# the reward x 0.01. Env steps and episode lengths count agent steps (4 env steps each);
# returns are the env's.
# The agent is configs/mountaincar_reinforce.yaml without the baseline, the returns not
# normalised, and the reward x 0.01.
#
# Tried, 2026-12-25, seed 0, 16 threads on 2 cores shared with two other runs, 30M agent steps
# (25 s) each: returns normalised per update (as the CartPole and Acrobot no-baseline configs):
# no episode reached the flag (every return -200: the standardised returns of equal episodes are
# 0, so nothing is learnt before a first success); not normalised, reward x 0.05: mean100 -128
# after 1s, then -184 (the unbaselined gradient's variance); the same at lr 2e-4: -135, then
# -200; reward x 0.01 (this file): interval mean -111 by 16M steps, -106 at 30M.
algo: reinforce
env:
  id: MountainCar-v0
  rescale_obs: true
  vector_action_repeat: 4
  reward_scale: 0.01
model:
  torso: mlp
  hidden: [128]
  activation: relu
reinforce:
  max_steps_per_update: 500
  gamma: 0.99
  baseline: none
  normalize: false
  entropy_beta: 0.01
optim:
  lr: 1.0e-3
  lr_schedule: linear
  lr_anneal_steps: 30000000
  rms_decay: 0.99
  rms_eps: 1.0e-5
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 30000000
  max_seconds: 600
  target_return: auto
