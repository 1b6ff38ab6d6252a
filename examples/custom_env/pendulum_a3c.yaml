# A3C with a Gaussian policy on Pendulum-v1 (the example's plugin env). Pendulum never
# terminates and every step costs up to 16.3: reward_scale 0.1 keeps the value targets
# near 1-20, gamma 0.95 is the horizon the swing-up needs (SB3 zoo uses 0.9-0.98).
algo: a3c
env:
  id: Pendulum-v1
  reward_scale: 0.1
model:
  torso: mlp
  hidden: [64, 64]
  activation: tanh
  log_std_init: 0.0
a3c:
  t_max: 10
  gamma: 0.95
  entropy_beta: 0.0
  value_coef: 0.5
optim:
  lr: 1.0e-3
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 4
  max_seconds: 60
  target_return: -200
