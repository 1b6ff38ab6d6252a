# Acrobot-v1 (solved: mean100 >= -100) with the settings of configs/cartpole_reinforce_nobaseline.yaml (its
# comments say why each is what it is), only the env id changed: not tuned for Acrobot;
# its figures are in docs/RESULTS.md.
algo: reinforce
env:
  id: Acrobot-v1
model:
  torso: mlp
  hidden: [128]
  activation: relu
reinforce:
  max_steps_per_update: 500
  gamma: 0.99
  baseline: none
  normalize: true
  entropy_beta: 0.01
optim:
  lr: 3.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 2
  max_seconds: 120
  target_return: auto
