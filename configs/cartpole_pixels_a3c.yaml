# A3C with the Nature CNN (Mnih et al. 2015) on CartPole-v1 seen from pixels: the rendered
# 600x400 screen, grayscale, 84x84, action repeat 4 with max-pooling, 4 frames stacked.
# Used by docs/BENCHMARKS.md for the checkpoint pause of a nature_cnn run with 16 workers.
algo: a3c
env:
  id: CartPole-v1
  pixels: true
  clip_reward: false
model:
  torso: nature_cnn
a3c:
  t_max: 5
  gamma: 0.99
  entropy_beta: 0.01
optim:
  lr: 7.0e-4
runtime:
  threads: 16
  max_seconds: 600
checkpoint:
  every_seconds: 60
