# Acrobot-v1 (solved: mean100 >= -100) with the settings of configs/cartpole_nstepq.yaml (its
# comments say why each is what it is), only the env id changed: not tuned for Acrobot;
# its figures are in docs/RESULTS.md.
algo: async_q
env:
  id: Acrobot-v1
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
  epsilon_final: 0.01
  epsilon_steps: 40000
  epsilon_draw: false
optim:
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 120
  target_return: auto
