# A3C on MountainCar-v0 (sparse reward: -1 per step until the car reaches the flag, 200-step
# limit). Solved: mean of the last 100 episodes >= -110 (Gymnasium's threshold).
# Three env settings make it learnable for a policy-gradient agent; the agent is the Acrobot A3C:
# - env.vector_action_repeat 4: each action is held for 4 env steps (frame skip, as on Atari):
#   50 decisions per episode instead of 200. Uniformly random play still never reaches the
#   flag (scripts/mountaincar_explore_sim.py: 0 of 2,000 episodes; 1.4% with 8), but the
#   learning policy, soon not uniform, found it within its first million agent steps;
# - env.rescale_obs: position [-1.2, 0.6] and velocity [-0.07, 0.07] onto [-1, 1], so that
#   the network sees the velocity the swing depends on;
# - env.reward_scale 0.05: -1 per env step, -4 per agent step, gives returns of -100 to -200;
#   scaled to -5 to -10, the entropy bonus (0.01) still counts against the advantages and the
#   policy keeps exploring past the first way up it finds.
# Env steps and episode lengths count agent steps (4 env steps each); returns are the env's.
#
# Tried, 2026-12-25, seed 0, 16 threads on 2 cores shared with two other runs (30-40 s):
# without repeat (and with entropy 0.01, or 0 with policy_gain 1) no episode reached the
# flag in 62M steps; repeat 8 or 4 without the reward scale reached mean100 ~-115 and stayed
# there (the interval mean -115 to -120; a mean100 of -110 came and went by chance among
# thousands of episodes a second); with reward_scale 0.05, repeat 8 reached an interval mean
# of -99.6 by 5M steps and repeat 4 (this file) -99 by 11M.
algo: a3c
env:
  id: MountainCar-v0
  rescale_obs: true
  vector_action_repeat: 4
  reward_scale: 0.05
model:
  torso: mlp
  hidden: [128]
  activation: relu
a3c:
  t_max: 20
  gamma: 0.99
  entropy_beta: 0.01
  value_coef: 0.5
optim:
  lr: 1.0e-3
  lr_schedule: linear
  lr_anneal_steps: 30000000
  rms_decay: 0.99
  rms_eps: 1.0e-5
  clip_norm: 40
runtime:
  threads: 16
  max_steps: 30000000
  max_seconds: 600
  target_return: auto
