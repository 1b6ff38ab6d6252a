# A3C on LunarLander-v3 (discrete: noop, left, main, right engine), 16 threads.
# Solved: mean of the last 100 episodes >= 200.
# Tuned on this 2-core machine (docs/BENCHMARKS.md): the entropy bonus is the key. With
# the paper's 0.01 the policy stays near-random (entropy ~0.5 nats) and plateaus at a
# mean100 of 100-160 over 40M steps; 0.001 solves in ~6M steps. RMSProp eps 1e-5 (instead
# of 0.1) collapsed the policy to one action at once.
algo: a3c
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: relu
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
