# A3C on LunarLander-v3 (discrete: noop, left, main, right engine), 16 threads.
# Solved: mean of the last 100 episodes >= 200.
# Tuned on this 2-core machine (docs/BENCHMARKS.md). Two things matter:
# - tanh, not relu, in the shared torso. With relu the critic's early errors (returns of
#   -100 to -1000 against V = 0) grow the unbounded features until the policy logits
#   saturate: the value loss reached 1e6-1e9 and the entropy ~0.05 within the first second,
#   and a third of the runs never recovered. tanh bounds the features.
# - gamma 0.995: with 0.99 a third of the runs settled on a lander that sets down and keeps
#   firing (return ~100, 1000-step episodes), the +100 for coming to rest too far away.
# The entropy bonus is 0.001: with the paper's 0.01 the policy stays near-random.
# RMSProp eps 1e-5 (instead of 0.1) collapsed the policy to one action at once.
algo: a3c
env:
  id: LunarLander-v3
model:
  torso: mlp
  hidden: [128, 128]
  activation: tanh
a3c:
  t_max: 20
  gamma: 0.995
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
