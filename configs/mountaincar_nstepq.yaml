# Asynchronous n-step Q-learning (Mnih et al. 2016, Supp. Algorithm S2) on MountainCar-v0
# (sparse reward: -1 per step until the flag, 200-step limit; solved: mean100 >= -110), with
# temporally extended epsilon-greedy (dqn.ez_greedy, Dabney et al. 2021) as in
# configs/mountaincar_dqn.yaml: without it, plain epsilon-greedy at 16 threads reached the flag
# in a few episodes of 22-47M env steps and never learnt it (docs/RESULTS.md, MountainCar notes).
# Otherwise the settings of configs/acrobot_nstepq.yaml, with gamma 0.98 and the epsilon
# schedule stretched over the faster global step count of 16 workers. Its figures are in
# docs/RESULTS.md.
algo: async_q
env:
  id: MountainCar-v0
model:
  torso: mlp
  hidden: [128]
  activation: relu
  policy_gain: 1.0
dqn:
  target: max
  n_step: 5
  t_max: 5
  gamma: 0.98
  loss: huber
  target_update: 2000
  epsilon_start: 1.0
  epsilon_final: 0.001
  epsilon_steps: 2000000
  epsilon_draw: false
  ez_greedy: true
  ez_mu: 1.5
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
