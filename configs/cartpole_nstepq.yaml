# Asynchronous n-step Q-learning on CartPole-v1 (Mnih et al. 2016, Supp. Algorithm S2):
# 16 threads, no replay, each thread with its own final epsilon from {0.1, 0.01, 0.5}
# (probabilities 0.4, 0.3, 0.3), a shared target network, shared RMSProp.
algo: async_q
env:
  id: CartPole-v1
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
  epsilon_steps: 40000
  epsilon_draw: true
optim:
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 300
  target_return: auto
