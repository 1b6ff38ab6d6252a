# A3C (Mnih et al. 2016) with its own small CNN (a3c_cnn: 16 8x8/4, 32 4x4/2, 256 units) on
# CarRacing-v3 with the 5 discrete actions (noop, right, left, gas 0.2, brake 0.8), seen
# through the pixel chain: the 96x96 state frame, grayscale, 84x84 (INTER_AREA), action
# repeat 4 with a max over the last two frames, 4 frames stacked. 16 threads.
# Gymnasium counts mean100 >= 900 as solved.
algo: a3c
env:
  id: CarRacingDiscrete-v3
  pixels: true
  pixel_size: 84
  action_repeat: 4
  frame_stack: 4
  clip_reward: false
  reward_scale: 0.1
  noop_max: 0
model:
  torso: a3c_cnn
a3c:
  t_max: 5
  gamma: 0.99
  entropy_beta: 0.01
optim:
  lr: 3.0e-4
  lr_schedule: constant
  rms_eps: 0.1
  clip_norm: 40
runtime:
  threads: 16
  max_seconds: 1800
  target_return: auto
checkpoint:
  every_seconds: 300
