#!/usr/bin/env python3
"""How often does random exploration reach MountainCar-v0's flag within its 200 steps?

    /usr/bin/python3 scripts/mountaincar_explore_sim.py [--episodes 2000] [--seed 0]

Simulates the env's published equations (Gymnasium MountainCar-v0, ../shared/reference:
v += (a - 1) * 0.001 - 0.0025 cos(3x), clipped to [-0.07, 0.07]; x += v, clipped to
[-1.2, 0.6], v = 0 at the left wall; start x ~ U(-0.6, -0.4), v = 0; the flag at x >= 0.5)
under uniformly random actions, one new action per step (plain epsilon-greedy at epsilon
1), each random action held for n ~ P(n) ~ n^-mu steps on 1..200 (ez-greedy, dqn.ez_greedy,
at epsilon 1), and each held for a fixed k steps (env.vector_action_repeat k). Prints the fraction of episodes that reach the flag, the figure quoted in
docs/RESULTS_NOTES.md (MountainCar).
"""
import argparse
import math
import random


def episode(rng, mu, max_n=200, repeat=1):
    weights = None if mu is None else [n ** -mu for n in range(1, max_n + 1)]
    x, v, a, left = rng.uniform(-0.6, -0.4), 0.0, 1, 0
    for t in range(200):
        if weights is None:
            if t % repeat == 0:  # a new uniform action every `repeat` steps (env.vector_action_repeat)
                a = rng.randrange(3)
        elif left == 0:
            a = rng.randrange(3)
            left = rng.choices(range(1, max_n + 1), weights)[0]
        if weights is not None:
            left -= 1
        v = min(max(v + (a - 1) * 0.001 - 0.0025 * math.cos(3 * x), -0.07), 0.07)
        x = min(max(x + v, -1.2), 0.6)
        if x == -1.2 and v < 0:
            v = 0.0
        if x >= 0.5:
            return True
    return False


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.episodes < 1:
        ap.error("--episodes must be >= 1")
    cases = [("plain random (one action per step)", None, 1), ("held, zeta(2)", 2.0, 1),
             ("held, zeta(1.5)", 1.5, 1)]
    cases += [(f"each random action held for {k} steps (env.vector_action_repeat {k})", None, k) for k in (4, 8, 16)]
    for name, mu, repeat in cases:
        rng = random.Random(args.seed)
        hits = sum(episode(rng, mu, repeat=repeat) for _ in range(args.episodes))
        print(f"{name}: {hits} of {args.episodes} episodes reach the flag ({100.0 * hits / args.episodes:.1f}%)")


if __name__ == "__main__":
    main()
