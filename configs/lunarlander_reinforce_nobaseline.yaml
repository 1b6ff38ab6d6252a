# Plain REINFORCE, no baseline (Williams 1992, episodic REINFORCE) on LunarLander-v3: every
# worker plays one whole episode (up to 1,000 steps), then applies one update in which
# log pi(a_t|s_t) is weighted by the Monte Carlo return G_t, standardised over the episode
# (reinforce.normalize, what made plain REINFORCE work on CartPole). Without a baseline an
# episode truncated at 1,000 steps is treated as terminal. Solved: mean100 >= 200.
#
# Otherwise the settings of configs/lunarlander_reinforce.yaml, without its reward scale
# (standardising G_t makes the policy gradient independent of the reward scale). Tried, seed
# 0 (2026-12-25): solved in 20.5 s, 1.28M env steps with a constant lr; in the table's first
# run of it (the same seed; 16 threads are not deterministic) mean100 swung between 139 and
# -96 over 20M steps, hence the lr annealed linearly to 0 at max_steps. The table's figures
# are in docs/RESULTS.md.
algo: reinforce
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: tanh
reinforce:
  max_steps_per_update: 1000
  gamma: 0.99
  baseline: none
  normalize: true
  entropy_beta: 0.001
optim:
  lr: 1.0e-3
  lr_schedule: linear   # to 0 at runtime.max_steps
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 25000000
  target_return: auto
