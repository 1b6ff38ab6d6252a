# DQN on MinAtar/Seaquest-v0 (sticky actions 0.1, ramping on, as the original) with the
# MinAtar paper's settings (examples/dqn.py of the original, read in
# ../shared/reference/envs.md 6.1): network 16 3x3/1 then 128 units (minatar_cnn), batch 32,
# replay 100,000, target update every 1,000 steps, one update per step, epsilon 1.0 -> 0.1
# over 100,000 steps after 5,000 replay-start steps, RMSProp lr 2.5e-4 (alpha 0.95; the
# original's eps 0.01 is added to sqrt(g), ours sits inside the sqrt: 1e-4 = 0.01^2),
# gamma 0.99, Huber loss, 5M frames. This file is the paper's single-agent protocol
# (runtime.threads 1); `--threads 16` gives our 16-worker asynchronous variant, each worker
# with its own replay of replay_capacity steps.
algo: dqn
env:
  id: MinAtar/Seaquest-v0
  sticky_actions: 0.1
  ramping: true
model:
  torso: minatar_cnn
  policy_gain: 1.0
dqn:
  target: max
  dueling: false
  n_step: 1
  gamma: 0.99
  loss: huber
  target_update: 1000
  replay_capacity: 100000
  replay_start: 5000
  batch_size: 32
  update_every: 1
  epsilon_start: 1.0
  epsilon_final: 0.1
  epsilon_steps: 100000
optim:
  lr: 2.5e-4
  lr_schedule: constant
  rms_decay: 0.95
  rms_eps: 1.0e-4
  clip_norm: 10
runtime:
  threads: 1
  max_steps: 5000000
  max_seconds: 1800
  target_return: auto
checkpoint:
  every_seconds: 300
  include_replay: false
