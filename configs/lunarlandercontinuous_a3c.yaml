# A3C with a Gaussian policy on LunarLanderContinuous-v3 (main engine, lateral engine in
# [-1, 1]), 16 threads. Solved: mean of the last 100 episodes >= 200.
# DOES NOT LEARN YET (issue 7): the settings of the discrete config, with the Gaussian's
# state-independent log sigma starting at -0.5 (sigma 0.61 on a [-1, 1] box). Measured
# 2026-12-15 (seed 0, 14M steps, 16 threads): mean100 stays at -1000 to -1180 from the
# start; eval of its checkpoint: -1184 both greedy and sampled, against -251 for random
# actions on the same seeds. The policy's mean runs outside the action box, where the env
# sees the clipped action and nothing pulls the mean back: full thrust, off the screen.
# Next to try: a bounded mean (tanh) or a penalty on the mean beyond the box.
algo: a3c
env:
  id: LunarLanderContinuous-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: relu
  log_std_init: -0.5
a3c:
  t_max: 20
  gamma: 0.99
  entropy_beta: 0.001
  value_coef: 0.5
optim:
  lr: 7.0e-4
  lr_schedule: linear   # to 0 at runtime.max_steps
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 25000000
  target_return: auto
