# DQN on MinAtar/SpaceInvaders-v0 by 16 asynchronous workers: issue 20's "DQN, 16 workers" column, beside
# the paper's single agent (configs/minatar_spaceinvaders_dqn.yaml). The same DQN (minatar_cnn, batch 32,
# Huber loss, RMSProp lr 2.5e-4, gamma 0.99, epsilon 1.0 -> 0.1 over 100,000 steps, 5M frames),
# run by 16 workers that act and learn on one shared parameter vector, each with its own replay
# of 100,000 steps that it fills for 5,000 steps before it learns. Epsilon and the target
# copies count global env steps (all workers together). Two changes for 16 workers on 2 cores:
# - each worker submits one update every 4 of its env steps (Nature DQN's rate), not every
#   step: 16 workers at one update per step reach 5M frames only at the 30-minute limit here
#   (about 2,900 steps/s), at one per 4 steps in about 8 minutes, with a quarter of the updates;
# - the target network is copied every 4,000 env steps, so that it still sees 1,000 updates
#   between copies, as in the paper.
# Tried on Breakout, seed 0, 150 s each beside another run (2026-12-25): copies every 1,000 or
# 4,000 steps gave mean100 5.1 / 5.0 at 0.9M frames; one update every 2 steps (copies every
# 2,000) 4.8 at 0.53M, at half the steps/s. The single agent (minatar_breakout_dqn.yaml, seed 0) had 7.4 at 1M.
algo: dqn
env:
  id: MinAtar/SpaceInvaders-v0
  sticky_actions: 0.1
  ramping: true
model:
  torso: minatar_cnn
  policy_gain: 1.0
dqn:
  target: max
  dueling: false
  n_step: 1
  gamma: 0.99
  loss: huber
  target_update: 4000
  replay_capacity: 100000
  replay_start: 5000
  batch_size: 32
  update_every: 4
  epsilon_start: 1.0
  epsilon_final: 0.1
  epsilon_steps: 100000
optim:
  lr: 2.5e-4
  lr_schedule: constant
  rms_decay: 0.95
  rms_eps: 1.0e-4
  clip_norm: 10
runtime:
  threads: 16
  max_steps: 5000000
  max_seconds: 1800
  target_return: auto
checkpoint:
  every_seconds: 300
  include_replay: false
