# A3C with a Gaussian policy on LunarLanderContinuous-v3 (main engine, lateral engine in
# [-1, 1]), 16 threads. Solved: mean of the last 100 episodes >= 200.
# Tuned on this 2-core machine (docs/BENCHMARKS.md): the discrete config's lr of 7e-4
# drives the Gaussian's mean outside the action box (full thrust, mean100 ~-1100 for 14M
# steps); 3e-4 with no entropy bonus and sigma starting at 1 learns. tanh in the torso and
# gamma 0.995, as in the discrete config, took it from 2 of 3 seeds (relu, 0.99: the third
# saturated) to 3 of 3.
algo: a3c
env:
  id: LunarLanderContinuous-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: tanh
  log_std_init: 0.0
a3c:
  t_max: 20
  gamma: 0.995
  entropy_beta: 0.0
  value_coef: 0.5
optim:
  lr: 3.0e-4
  lr_schedule: linear   # to 0 at runtime.max_steps
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 25000000
  target_return: auto
