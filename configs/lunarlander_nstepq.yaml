# Asynchronous n-step Q-learning on LunarLander-v3, 16 threads, no replay (Mnih et al. 2016,
# Supp. Algorithm S2). Solved: mean100 >= 200. Not tuned: a sanity configuration.
#
# Deviations from the paper, as in configs/cartpole_nstepq.yaml and measured there (its
# header has the figures): one final epsilon for every thread instead of the per-thread draw
# from {0.1, 0.01, 0.5} (with the draw, the threads at epsilon 0.5 end most episodes and so
# fill the last-100 window the solved criterion reads), and the Huber loss instead of the
# squared loss (2.6x the env steps to solve CartPole with the squared loss). Not measured on
# LunarLander itself (a run here takes up to 15 minutes on 16 free cores).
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
