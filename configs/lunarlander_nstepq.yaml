# Asynchronous n-step Q-learning on LunarLander-v3, 16 threads, no replay (Mnih et al. 2016,
# Supp. Algorithm S2). Solved: mean100 >= 200. Not tuned: a sanity configuration.
algo: async_q
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: relu
  policy_gain: 1.0
dqn:
  target: double
  n_step: 20
  t_max: 20
  gamma: 0.99
  loss: huber
  target_update: 10000
  epsilon_start: 1.0
  epsilon_final: 0.01
  epsilon_steps: 200000
optim:
  lr: 5.0e-4
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 900
  target_return: auto
