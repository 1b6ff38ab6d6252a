# Plain REINFORCE, no baseline (Williams 1992, episodic REINFORCE) on CartPole-v1: every
# worker plays one whole episode, then applies one update in which log pi(a_t|s_t) is
# weighted by the Monte Carlo return G_t, standardised over the episode (mean 0, std 1:
# reinforce.normalize). Without a baseline an episode truncated at 500 steps is treated as
# terminal (docs/CONFIG.md, reinforce.baseline). Solved: mean100 >= 475.
#
# Tried on one thread, 2026-12-17 (2-core machine shared with other work; env steps to
# solve): lr 3e-3 without normalize: not solved (mean100 9.5 after 6.3M: collapsed);
# lr 3e-4 without normalize 1.45M; lr 1e-3 with normalize 0.53M; lr 3e-3 with normalize
# 0.45M, 0.28M, 0.40M on seeds 0, 1, 2.
algo: reinforce
env:
  id: CartPole-v1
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
