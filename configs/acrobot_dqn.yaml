# Acrobot-v1 (solved: mean100 >= -100) with the settings of configs/cartpole_dqn.yaml (its
# comments say why each is what it is), only the env id changed: not tuned for Acrobot;
# its figures are in docs/RESULTS.md.
algo: dqn
env:
  id: Acrobot-v1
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
