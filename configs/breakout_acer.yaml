# ACER (Wang et al. 2017, "Sample Efficient Actor-Critic with Experience Replay") on Breakout,
# the paper's Atari setup (section 4): 16 threads, k = 20 steps per update, a replay of
# 50,000 frames per thread, replay ratio 4 (Poisson), truncation c = 10, trust region
# delta = 1 with the average policy network at alpha = 0.99, entropy 0.001, gamma 0.99, the
# learning rate not annealed (its value is not given; 7e-4, the A3C value the paper says it
# adopted without tuning), shared RMSProp as in Mnih et al. 2016, the A3C paper's CNN and
# DQN's preprocessing. docs/ACER.md has the replay's memory: 16 x 50,000 84x84 frames.
#
# Needs the ROM (README, Atari): ALE_ROMS_DIR=/path/to/roms (a folder holding breakout.bin)
# or `--set env.rom_path=/path/to/breakout.bin`.
#   asyncrl train configs/breakout_acer.yaml
algo: acer
env:
  id: ALE/Breakout-v5
  pixels: true
  pixel_size: 84
  action_repeat: 4
  frame_stack: 4
  clip_reward: true
  noop_max: 30
  sticky_actions: 0.0
model:
  torso: a3c_cnn
acer:
  t_max: 20
  gamma: 0.99
  replay_ratio: 4
  replay_capacity: 50000
  replay_start: 1000
  truncation_c: 10
  entropy_beta: 0.001
  q_coef: 0.5
  trust_region: true
  trust_region_delta: 1
  average_alpha: 0.99
optim:
  lr: 7.0e-4
  lr_schedule: constant
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 10000000
checkpoint:
  every_seconds: 600
  include_replay: false
