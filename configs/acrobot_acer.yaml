# Acrobot-v1 (solved: mean100 >= -100) with the settings of configs/cartpole_acer.yaml (its
# comments say why each is what it is), only the env id changed: not tuned for Acrobot;
# its figures are in docs/RESULTS.md.
algo: acer
env:
  id: Acrobot-v1
model:
  torso: mlp
  hidden: [128]
  activation: relu
acer:
  t_max: 20
  gamma: 0.99
  replay_ratio: 4
  replay_capacity: 50000
  replay_start: 1000
  truncation_c: 10
  entropy_beta: 0.01
  q_coef: 0.5
  trust_region: true
  trust_region_delta: 1
  average_alpha: 0.99
optim:
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 600
  target_return: auto
