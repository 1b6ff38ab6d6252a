# DQN on MountainCar-v0 (sparse reward: -1 per step until the car reaches the flag, 200-step
# limit). Solved: mean of the last 100 episodes >= -110 (Gymnasium's threshold).
# The CartPole DQN (Double + dueling + 3-step + prioritized replay, soft target) with
# the settings the sparse reward needs: a wider network, gamma 0.98, a small replay of
# recent experience, two updates per env step, and temporally extended epsilon-greedy
# (dqn.ez_greedy, Dabney et al. 2021): a random action is held for n ~ zeta(1.5) steps, so
# that exploration rocks the car far enough to reach the flag at all.
#
# Tried, 2026-12-25, 300k env steps (one thread, ~110 s on an idle core): epsilon 1 -> 0.07
# over 24k steps without ez-greedy, seeds 0-2: no episode ever reached the flag (every return
# -200); the same with ez-greedy mu 2: seed 0 reached mean100 ~-150, seed 1 never the flag;
# mu 1.5, epsilon -> 0.01 over 100k: seed 0 solved at 283k, seeds 1 and 2 best -114 / -118
# (with holds of mean ~15 steps, epsilon 0.01 still makes ~13% of the steps random); mu 1.5,
# epsilon -> 0.001 over 100k (this file): solved at 133k / 125k / 213k env steps on seeds
# 0 / 1 / 2. The table's figures are in docs/RESULTS.md.
algo: dqn
env:
  id: MountainCar-v0
model:
  torso: mlp
  hidden: [256, 256]
  activation: relu
  policy_gain: 1.0
dqn:
  target: double
  dueling: true
  n_step: 3
  gamma: 0.98
  loss: huber
  huber_delta: 1.0
  tau: 0.01
  replay_capacity: 10000
  replay_start: 1000
  batch_size: 128
  update_every: 2
  prioritized: true
  priority_alpha: 0.6
  priority_beta: 0.4
  priority_beta_steps: 120000
  epsilon_start: 1.0
  epsilon_final: 0.001
  epsilon_steps: 100000
  ez_greedy: true
  ez_mu: 1.5
optim:
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 1.0e-5
  clip_norm: 10
runtime:
  threads: 1
  max_steps: 300000
  target_return: auto
