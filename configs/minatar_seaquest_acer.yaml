# ACER (Wang et al. 2016) on MinAtar/Seaquest-v0 (sticky actions 0.1, ramping on, as the
# original) with the MinAtar paper's network (minatar_cnn: 16 3x3/1, 128 units), 16 threads
# with the ACER paper's replay settings scaled to the small observation: 50,000 steps per
# thread, k = 20, replay ratio 4, truncation c = 10, trust region delta = 1. 5M frames or
# 30 minutes. RMSProp as the MinAtar paper's AC: decay 0.999, epsilon 1e-4 added to sqrt(g)
# (ours sits inside the sqrt: 1e-8); with the Atari epsilon 0.1, Breakout was at mean100 5.3
# by 1.5M frames, 17-19 with these (docs/MINATAR_RESULTS.md). Not tuned otherwise.
algo: acer
env:
  id: MinAtar/Seaquest-v0
  sticky_actions: 0.1
  ramping: true
model:
  torso: minatar_cnn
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
  lr: 4.9e-4
  lr_schedule: constant
  rms_decay: 0.999
  rms_eps: 1.0e-8
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 5000000
  max_seconds: 1800
  target_return: auto
checkpoint:
  every_seconds: 300
  include_replay: false
