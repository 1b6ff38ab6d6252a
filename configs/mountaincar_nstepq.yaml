# Asynchronous n-step Q-learning (and, in the results table, one-step Q and one-step Sarsa) on MountainCar-v0 (sparse reward: -1 per step until the car reaches the flag, 200-step
# limit). Solved: mean of the last 100 episodes >= -110 (Gymnasium's threshold).
# The env settings of configs/mountaincar_a3c.yaml (see there why): each action held for 4 env
# steps (env.vector_action_repeat), the observation rescaled onto [-1, 1] (env.rescale_obs),
# the reward x 0.05. Env steps and episode lengths count agent steps (4 env steps each);
# returns are the env's.
# The agent is the Acrobot n-step Q (configs/acrobot_nstepq.yaml) with epsilon 1 -> 0.001 over
# 2M global steps, RMSProp's epsilon 1e-5 and a linearly annealed learning rate.
#
# Tried, 2026-12-25, seed 0, 16 threads on 2 cores shared with two other runs, 40 s (~21M agent
# steps) each: epsilon -> 0.01 over 1M: mean100 -122 (interval mean -122, median -120);
# -> 0.001 over 2M (this file): -123 (interval mean -126, median -141: some starts are
# solved in ~100 steps, others take ~140); the same with target copies every 20,000 steps,
# or 10-step returns: -125 / -128; a [256, 256] network: 20x slower, never reached the flag in
# 1.3M steps. One-step Q: -162 (interval means -157 to -191); one-step Sarsa: -129 and rising
# at the end. Not tuned further: the results table says where each column gets.
algo: async_q
env:
  id: MountainCar-v0
  rescale_obs: true
  vector_action_repeat: 4
  reward_scale: 0.05
model:
  torso: mlp
  hidden: [128]
  activation: relu
  policy_gain: 1.0
dqn:
  target: max
  n_step: 5
  t_max: 5
  gamma: 0.99
  loss: huber
  target_update: 2000
  epsilon_start: 1.0
  epsilon_final: 0.001
  epsilon_steps: 2000000
  epsilon_draw: false
optim:
  lr: 1.0e-3
  lr_schedule: linear
  lr_anneal_steps: 60000000
  rms_decay: 0.99
  rms_eps: 1.0e-5
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 60000000
  max_seconds: 600
  target_return: auto
