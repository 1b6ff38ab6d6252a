# Asynchronous n-step Q-learning on CartPole-v1 (Mnih et al. 2016, Supp. Algorithm S2):
# 16 threads, no replay, rollouts of t_max 5 with every state taking the longest return the
# rollout offers (n_step >= t_max), a shared target network copied every 2,000 global steps,
# the shared RMSProp of the A3C configs. Solved: mean of the last 100 episodes >= 475.
#
# Deviation from the paper, measured (docs/BENCHMARKS.md): one final epsilon, 0.01, for every
# thread instead of the per-thread draw from {0.1, 0.01, 0.5} (dqn.epsilon_draw: true). With
# the draw about 30% of the threads keep epsilon 0.5; their episodes last ~45 steps, make up
# over half of the finished episodes and so of the last-100 window the solved criterion reads:
# 0 of 2 seeds solved in 60 s (mean100 100-160), against a median of 0.5 s with one epsilon.
# Also measured (4 seeds, median env steps to solve): n_step 1 (one-step Q) 12M against
# 0.4M; Double DQN targets 1 of 4 solve; target copies every 10,000 steps 0.8M.
#
# Second deviation, measured: the Huber loss (the DQN paper's error clipping) instead of the
# paper's squared loss. `scripts/bench_learning.sh` on this config with max_seconds 60 and
# (a) as is, (b) dqn.loss: mse, (c) the paper's settings, mse and dqn.epsilon_draw: true;
# 4 seeds each, 2026-12-17 08:03-08:13 UTC, a 2-core machine shared with other work (env
# steps comparable, seconds not):
#   (a) huber, one epsilon ........ 4/4 solved, median 0.30M env steps (0.26M-0.41M)
#   (b) mse, one epsilon .......... 4/4 solved, median 0.77M (0.52M-1.50M): 2.6x (a)
#   (c) mse + per-thread draw ..... 2/4 solved in 60 s (5.2M, 10.9M); the others at mean100
#                                   147 and 121 after 13.4M and 20.8M steps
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
