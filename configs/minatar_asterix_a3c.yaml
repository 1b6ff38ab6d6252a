# A3C (Mnih et al. 2016) on MinAtar/Asterix-v0 (Young & Tian 2019; the full six actions, sticky
# actions 0.1 and difficulty ramping as the original, docs/ENVS.md) with the MinAtar paper's
# network: one 3x3 convolution of 16 channels, stride 1, then 128 units (model.torso
# minatar_cnn). 16 threads, 5M frames (the paper's budget; a MinAtar frame is one step) or 30
# minutes. The paper's actor-critic is AC(lambda) with RMSProp lr 2^-11 = 4.9e-4 and entropy
# 0.01; A3C's n-step returns (t_max 5) stand in for the eligibility traces. RMSProp as the
# paper's AC: decay 0.999, epsilon 1e-4 added to sqrt(g) (ours sits inside the sqrt: 1e-8).
# With A3C's Atari epsilon 0.1 inside the sqrt, a MinAtar-sized gradient moved the weights
# ~300x less and the policy stayed uniform (Freeway: mean100 0.1 after 5M frames; 54 by
# 1.4M frames with these settings, docs/MINATAR_RESULTS.md). Not tuned otherwise.
algo: a3c
env:
  id: MinAtar/Asterix-v0
  sticky_actions: 0.1
  ramping: true
model:
  torso: minatar_cnn
a3c:
  t_max: 5
  gamma: 0.99
  entropy_beta: 0.01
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
