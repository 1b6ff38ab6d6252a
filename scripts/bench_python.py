#!/usr/bin/env python3
"""Steps per second of asyncrl's envs from Python (docs/BENCHMARKS.md, "From Python").

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py [--seconds 2] [--build build]

Prints, in one run: the C++ figure of `asyncrl bench env` for CartPole-v1 and LunarLander-v3
(before and after the Python loops); a Python loop over one env (asyncrl.make: step, reset at episode ends); and asyncrl.vector with
16 envs on 1 and 2 threads. Every figure counts env steps (of all envs) per second of wall time,
including the Python call per step or batch; actions are random, drawn beforehand (64 batches
cycled), so that no policy is timed. "cpu" is the process's CPU time over the wall time: on a
machine shared with other work it says how much of the cores the run actually got (the C++
row: over the whole `bench env` run); steps per CPU-second divides by it (for threaded cases it
counts the pool threads' spinning too, so it understates them).
"""

import argparse
import os
import pathlib
import re
import resource
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[1]


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=2.0, help="seconds per case (default 2)")
    p.add_argument("--build", default=str(REPO / "build"), help="the build folder (default build/)")
    return p.parse_args()


def timed(run_block, seconds):
    """Calls run_block() (which returns the steps it did) until `seconds` have passed."""
    run_block()  # warm up
    steps = 0
    wall0, cpu0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - wall0 < seconds:
        steps += run_block()
    wall = time.perf_counter() - wall0
    return steps / wall, (time.process_time() - cpu0) / wall


def single_env(asyncrl, np, env_id, seconds):
    env = asyncrl.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(1024)]
    step, reset = env.step, env.reset

    def block():
        for k in range(4096):
            _, _, terminated, truncated, _ = step(actions[k & 1023])
            if terminated or truncated:
                reset()
        return 4096

    return timed(block, seconds)


def vector_env(asyncrl, np, env_id, num_envs, num_threads, seconds, **kwargs):
    envs = asyncrl.vector.make(env_id, num_envs, num_threads=num_threads, seed=0, **kwargs)
    envs.reset()
    envs.action_space.seed(0)
    batches = [envs.action_space.sample() for _ in range(64)]
    step = envs.step
    batches_per_block = 2048 if env_id.startswith(("CartPole", "MountainCar")) else 8

    def block():
        for k in range(batches_per_block):
            step(batches[k & 63])
        return batches_per_block * num_envs

    try:
        sps, cpu = timed(block, seconds)
        # which path step() took in the end: the calling thread alone, or the pool too
        return sps, cpu, "calling thread" if envs._core.running_inline else "pool"
    finally:
        envs.close()


def cxx_bench(build, seconds):
    """{id: steps/s} of `asyncrl bench env`, and the share of a core the child process got."""
    cli = pathlib.Path(build) / "asyncrl"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall0 = time.perf_counter()
    out = subprocess.run([str(cli), "bench", "env", "--seconds", str(seconds)], check=True,
                         capture_output=True, text=True).stdout
    wall = time.perf_counter() - wall0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime) / wall
    figures = {}
    for line in out.splitlines():
        m = re.match(r"^(\S+)\s+(\d+) steps/s", line)
        if m:
            figures[m.group(1)] = float(m.group(2))
    return figures, cpu


def main():
    args = parse_args()
    import numpy as np

    import asyncrl

    print(f"asyncrl {asyncrl.__version__} from {pathlib.Path(asyncrl.__file__).parent}; "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start")
    # the C++ figure before and after the Python loops: how much the machine moved meanwhile
    before, before_cpu = cxx_bench(args.build, min(args.seconds, 1.0))
    singles = {env_id: single_env(asyncrl, np, env_id, args.seconds) for env_id in ("CartPole-v1", "LunarLander-v3")}
    after, after_cpu = cxx_bench(args.build, min(args.seconds, 1.0))
    rows = []
    for env_id, (sps, cpu) in singles.items():
        rows.append((f"C++ `asyncrl bench env` {env_id}, 1 thread (before)", before.get(env_id, float("nan")), before_cpu))
        rows.append((f"Python loop, asyncrl.make({env_id!r})", sps, cpu))
        rows.append((f"C++ `asyncrl bench env` {env_id}, 1 thread (after)", after.get(env_id, float("nan")), after_cpu))
    cases = [
        ("CartPole-v1", 16, 1, {"copy": False}),
        ("CartPole-v1", 16, 2, {"copy": False}),
        ("CartPole-v1", 16, 2, {"copy": True}),
        ("CartPole-v1", 16, 2, {"copy": False, "inline_below_us": 0}),
        ("CartPole-v1", 256, 2, {"copy": False, "inline_below_us": 0}),
        ("LunarLander-v3", 16, 1, {"copy": False}),
        ("LunarLander-v3", 16, 2, {"copy": False}),
    ]
    for env_id, n, threads, kw in cases:
        sps, cpu, path = vector_env(asyncrl, np, env_id, n, threads, args.seconds, **kw)
        extra = ", ".join(f"{k}={v}" for k, v in kw.items())
        rows.append((f"asyncrl.vector {env_id}, {n} envs, {threads} threads, {extra} (stepped on: {path})", sps, cpu))
    print()
    print("| case | env steps/s (wall) | cpu (cores) | env steps per CPU-second |")
    print("| --- | ---: | ---: | ---: |")
    for name, sps, cpu in rows:
        print(f"| {name} | {sps:,.0f} | {cpu:.2f} | {sps / cpu:,.0f} |")
    print(f"\nload average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    sys.exit(main())
