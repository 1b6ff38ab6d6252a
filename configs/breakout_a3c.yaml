# A3C (Mnih et al. 2016) on Breakout from pixels, with the paper's Atari setup: 16 actor-learner
# threads, t_max 5, gamma 0.99, entropy 0.01, shared RMSProp (alpha 0.99), the learning rate
# annealed linearly to 0 (7e-4: the common fixed choice from the paper's LogUniform(1e-4, 1e-2)
# range), gradient norm clipped at 40 (the customary value; the paper does not give it), the
# paper's own small CNN (16 8x8/4, 32 4x4/2, 256 units), DQN's preprocessing (84x84 grayscale,
# max over the last two of 4 repeated frames, 4 frames stacked, rewards clipped to their sign,
# up to 30 no-op starts). Frames, not agent steps: 80M frames = 20M steps.
#
# Needs the ROM (README, Atari): ALE_ROMS_DIR=/path/to/roms (a folder holding breakout.bin) or
# `--set env.rom_path=/path/to/breakout.bin`.
#   asyncrl train configs/breakout_a3c.yaml
algo: a3c
env:
  id: ALE/Breakout-v5
  pixels: true
  pixel_size: 84
  action_repeat: 4
  frame_stack: 4
  clip_reward: true
  noop_max: 30
  sticky_actions: 0.0  # the 2016 papers' deterministic ALE; Machado et al. 2018 (Gymnasium v5): 0.25
model:
  torso: a3c_cnn
a3c:
  t_max: 5
  gamma: 0.99
  entropy_beta: 0.01
optim:
  lr: 7.0e-4
  lr_schedule: linear
  lr_anneal_steps: 20000000
  rms_decay: 0.99
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 20000000
checkpoint:
  every_seconds: 600
