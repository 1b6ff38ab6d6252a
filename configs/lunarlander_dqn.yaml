# DQN on LunarLander-v3 (discrete: noop, left, main, right engine), one thread with a
# transition replay, Double DQN, dueling head, 3-step returns. Solved: mean100 >= 200.
# Not tuned: a sanity configuration (docs/BENCHMARKS.md, DQN section).
algo: dqn
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [256, 256]
  activation: relu
  policy_gain: 1.0
dqn:
  target: double
  dueling: true
  n_step: 3
  gamma: 0.99
  loss: huber
  target_update: 1000
  replay_capacity: 200000
  replay_start: 5000
  batch_size: 32
  update_every: 1
  epsilon_start: 1.0
  epsilon_final: 0.01
  epsilon_steps: 50000
optim:
  lr: 3.0e-4
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 1.0e-5
  clip_norm: 10
runtime:
  threads: 1
  max_steps: 1000000
  target_return: auto
