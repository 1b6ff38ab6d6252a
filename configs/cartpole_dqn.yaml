# DQN on CartPole-v1: one thread with a transition replay (Mnih et al. 2015), Double DQN
# (van Hasselt et al. 2016), a dueling head (Wang et al. 2016), 3-step returns and
# proportional prioritized replay (Schaul et al. 2016). Solved: mean of the last 100
# episodes >= 475. Figures and the measurements behind each choice: docs/BENCHMARKS.md.
#
# Deviations from the Atari settings, measured on CartPole (3 seeds each, median env steps
# to solve with everything else as below):
#   soft target, tau 0.01 (hard copy every 500 steps: 77.7k; every 250: 67.7k) ........ 58.2k
#   RMSProp eps 1e-5 inside the sqrt (0.01, the DQN paper's: 92.1k; 0.1, A3C's: 2/3 solve)
#   lr 5e-4 falling linearly to 0 at 150k steps (constant: 66.2k; 1e-3: no seed solves)
#   Huber loss (MSE: 80.3k); Double + dueling + 3-step (plain one-step DQN: 1/3 solve)
#   small replay (50k), replay start 1,000, epsilon 1 -> 0.01 over 10,000 steps,
#   one update per env step (update_every 1) with the DQN paper's batch of 32.
algo: dqn
env:
  id: CartPole-v1
model:
  torso: mlp
  hidden: [128, 128]
  activation: relu
  policy_gain: 1.0
dqn:
  target: double
  dueling: true
  n_step: 3
  gamma: 0.99
  loss: huber
  huber_delta: 1.0
  tau: 0.01
  replay_capacity: 50000
  replay_start: 1000
  batch_size: 32
  update_every: 1
  prioritized: true
  priority_alpha: 0.6
  priority_beta: 0.4
  priority_beta_steps: 150000
  epsilon_start: 1.0
  epsilon_final: 0.01
  epsilon_steps: 10000
optim:
  lr: 5.0e-4
  lr_schedule: linear
  lr_anneal_steps: 150000
  rms_decay: 0.99
  rms_eps: 1.0e-5
  clip_norm: 10
runtime:
  threads: 1
  max_steps: 200000
  target_return: auto
