# A3C with an LSTM (as the A3C paper's recurrent agent, after the fully connected layer;
# 128 cells here) on Acrobot-v1: configs/acrobot_a3c.yaml with `model.lstm: 128` and
# `env.reward_scale: 0.1` (the agent trains on reward x 0.1; episode returns, mean100 and the
# target stay the env's own). Why the scale, probably: the LSTM's output h is bounded in
# (-1, 1), so the value head needs large weights to fit returns of order 100, lags behind,
# and R - V is then dominated by that error: with `model.lstm=128` alone the results table's
# cell was 0/3 (docs/RESULTS.md). Solved: mean of the last 100 episodes >= -100.
algo: a3c
env:
  id: Acrobot-v1
  reward_scale: 0.1
model:
  torso: mlp
  hidden: [128]
  activation: relu
  lstm: 128
a3c:
  t_max: 20
  gamma: 0.99
  entropy_beta: 0.01
  value_coef: 0.5
optim:
  lr: 1.0e-3
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 300
  target_return: auto
