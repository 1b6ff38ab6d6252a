# DQN (Mnih et al. 2015, "Human-level control through deep reinforcement learning") on Pong:
# the Nature hyperparameters (Extended Data Table 1) with the single-agent protocol: one
# worker, replay of 1,000,000 frames, minibatch 32, an update every 4 agent steps, target
# network copied every 10,000 updates (= 40,000 agent steps), RMSProp lr 2.5e-4 (this
# trainer's RMSProp is the A3C paper's non-centred one: decay 0.95, epsilon 0.01 as the
# "min squared gradient"), epsilon 1 -> 0.1 over 1M frames, 50,000 random frames before
# learning, the error clipped to [-1, 1] (Huber loss), discount 0.99, the Nature CNN, DQN's
# preprocessing, up to 30 no-op starts, 50M frames. The paper's "frames" are the frames the
# agent sees, one per action (50M of them are its "38 days of game experience" at 4
# emulator frames each): here agent steps, each of 4 emulator frames. The replay holds 1M
# 84x84 uint8 frames: about 7 GB.
#
# Needs the ROM (README, Atari): ALE_ROMS_DIR=/path/to/roms (a folder holding pong.bin) or
# `--set env.rom_path=/path/to/pong.bin`.
#   asyncrl train configs/pong_dqn.yaml
algo: dqn
env:
  id: ALE/Pong-v5
  pixels: true
  pixel_size: 84
  action_repeat: 4
  frame_stack: 4
  clip_reward: true
  noop_max: 30
  sticky_actions: 0.0
  episodic_life: true  # Nature DQN marks a lost life as the end of a training episode
model:
  torso: nature_cnn
  policy_gain: 1.0
dqn:
  target: max
  dueling: false
  n_step: 1
  gamma: 0.99
  loss: huber
  target_update: 40000
  replay_capacity: 1000000
  replay_start: 50000
  batch_size: 32
  update_every: 4
  epsilon_start: 1.0
  epsilon_final: 0.1
  epsilon_steps: 1000000
  eval_epsilon: 0.05
optim:
  lr: 2.5e-4
  lr_schedule: constant
  rms_decay: 0.95
  rms_eps: 0.01
  clip_norm: 10
runtime:
  threads: 1
  max_steps: 50000000
checkpoint:
  every_seconds: 900
  include_replay: false
