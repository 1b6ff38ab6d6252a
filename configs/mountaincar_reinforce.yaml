# REINFORCE with a learned value baseline on MountainCar-v0 (sparse reward: -1 per step until the car reaches the flag, 200-step
# limit). Solved: mean of the last 100 episodes >= -110 (Gymnasium's threshold).
# The env settings of configs/mountaincar_a3c.yaml (see there why): each action held for 4 env
# steps (env.vector_action_repeat), the observation rescaled onto [-1, 1] (env.rescale_obs),
# the reward x 0.05. Env steps and episode lengths count agent steps (4 env steps each);
# returns are the env's.
# The agent is the Acrobot REINFORCE (configs/acrobot_reinforce.yaml) at 16 threads with
# RMSProp's epsilon 1e-5 and a linearly annealed learning rate of 1e-3.
#
# Tried, 2026-12-25, seed 0, 16 threads on 2 cores shared with two other runs: this file reached
# an interval mean of -100.5 by 8.3M agent steps and -99.4 by 30M (25 s).
algo: reinforce
env:
  id: MountainCar-v0
  rescale_obs: true
  vector_action_repeat: 4
  reward_scale: 0.05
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
