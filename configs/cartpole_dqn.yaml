# DQN on CartPole-v1, one thread with a transition replay (Mnih et al. 2015) plus Double
# DQN, a dueling head and 3-step returns. Solved: mean of the last 100 episodes >= 475.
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
  target_update: 500
  replay_capacity: 50000
  replay_start: 1000
  batch_size: 32
  update_every: 1
  epsilon_start: 1.0
  epsilon_final: 0.01
  epsilon_steps: 10000
optim:
  lr: 5.0e-4
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 1.0e-5
  clip_norm: 10
runtime:
  threads: 1
  max_steps: 200000
  target_return: auto
checkpoint:
  every_seconds: 0
