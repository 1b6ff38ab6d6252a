# DQN on MountainCar-v0 (sparse reward: -1 per step until the car reaches the flag, 200-step
# limit). Solved: mean of the last 100 episodes >= -110 (Gymnasium's threshold).
# The CartPole DQN (Double + dueling + 3-step + prioritized replay, soft target) with
# the settings the sparse reward needs: a wider network, gamma 0.98, a small replay of
# recent experience, epsilon 1 -> 0.07 over the first 24k steps (20% of 120k), two updates
# per env step... measured in docs/RESULTS.md (MountainCar notes).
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
  epsilon_final: 0.07
  epsilon_steps: 24000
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
