# Plain REINFORCE, no baseline (returns standardised per episode) on LunarLanderContinuous-v3
# (a Gaussian policy over the two engine throttles, learned state-independent log std): the
# settings of configs/lunarlander_reinforce_nobaseline.yaml (its comments say why each is what
# it is) with the continuous env, log_std_init 0 and no entropy bonus, as
# configs/lunarlandercontinuous_a3c.yaml. Solved: mean100 >= 200. Probe, seed 0, 75 s at 16
# threads on one core's share (2026-12-25): mean100 90-127 at 4.6M-4.7M env steps. The table's
# 3-seed cell (900 s per seed) has not run yet: docs/RESULTS.md.
algo: reinforce
env:
  id: LunarLanderContinuous-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: tanh
  log_std_init: 0.0
reinforce:
  max_steps_per_update: 1000
  gamma: 0.99
  baseline: none
  normalize: true
  entropy_beta: 0.0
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
