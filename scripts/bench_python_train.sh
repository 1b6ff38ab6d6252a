#!/usr/bin/env bash
# Benchmarks of the training half of the Python module (issue 19; docs/BENCHMARKS.md,
# "Python: load_policy and Python envs"):
#
#   latency     asyncrl.load_policy inference: one observation, batches of 16 and 256
#               (the A3C CartPole network of configs/cartpole_a3c.yaml), microseconds per call
#   throughput  A3C training steps/s on the pure-Python CartPole of tests/python/pycartpole.py
#               (asyncrl.register) against the C++ CartPole-v1, at 1, 2 and 16 workers, and on a
#               Python env that does nothing (the fixed cost of a step through Python); for the
#               Python envs, the workers' time spent waiting for the GIL (asyncrl._core._gil_wait),
#               and for reference the Python CartPole stepped by a plain Python loop
#   solve       the Python CartPole trained to mean100 475 on 2 workers, over seeds
#
# Usage: scripts/bench_python_train.sh [--seconds S] [--seeds N] [--only latency|throughput|solve]
#        (PYTHONPATH defaults to build/python; PYTHON to /usr/bin/python3)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_RUN=10
SEEDS=3
ONLY=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seconds) SECONDS_PER_RUN="$2"; shift 2 ;;
    --seeds) SEEDS="$2"; shift 2 ;;
    --only) ONLY="$2"; shift 2 ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    *) echo "bench_python_train.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
export PYTHONPATH="${PYTHONPATH:-build/python}"
PYTHON="${PYTHON:-/usr/bin/python3}"
OUT="$(mktemp -d /tmp/bench_python_train.XXXXXX)"
trap 'rm -rf "$OUT"' EXIT

"$PYTHON" - "$SECONDS_PER_RUN" "$SEEDS" "$ONLY" "$OUT" <<'EOF'
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, "tests/python")
import asyncrl  # noqa: E402
from asyncrl import _core  # noqa: E402
import pycartpole  # noqa: E402

seconds, seeds, only, out = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4]
config = "configs/cartpole_a3c.yaml"
print(f"asyncrl {asyncrl.__version__}, {os.cpu_count()} CPUs (nproc), python {sys.version.split()[0]}, "
      f"load average {os.getloadavg()[0]:.1f} (shared machines: compare rows of one run only)")


class NullEnv:
    """The cheapest env Python can have: one preallocated observation, never terminates."""

    def __init__(self):
        self.observation_space = pycartpole.Box(-np.ones(4, np.float32), np.ones(4, np.float32))
        self.action_space = pycartpole.Discrete(2)
        self.obs = np.zeros(4, np.float32)

    def reset(self, seed=None, options=None):
        return self.obs, {}

    def step(self, action):
        return self.obs, 1.0, False, False, {}


asyncrl.register("bench/PyCartPole-v1", pycartpole.PyCartPole, max_episode_steps=500, reward_threshold=475.0)
asyncrl.register("bench/Null-v0", NullEnv, max_episode_steps=500)


def train(env_id, threads, secs, name, **runtime):
    return asyncrl.train(config, run_dir=os.path.join(out, name), console="quiet", report=False,
                         env={"id": env_id},
                         runtime=dict(threads=threads, max_seconds=secs, target_return=1e9, **runtime))


if only in ("", "latency"):
    train("CartPole-v1", 2, 2.0, "latency-run")
    policy = asyncrl.load_policy(os.path.join(out, "latency-run"))
    rng = np.random.default_rng(0)
    print("\nload_policy latency (A3C CartPole net, mlp [128], greedy), median of 7 repeats:")
    print(f"{'batch':>6} {'us/call':>9} {'us/obs':>8} {'value() us/call':>16}")
    for batch in (1, 16, 256):
        obs = rng.uniform(-0.1, 0.1, size=(4,) if batch == 1 else (batch, 4)).astype(np.float32)
        calls = 20000 if batch == 1 else (5000 if batch == 16 else 500)
        act, val = [], []
        for _ in range(7):
            t = time.perf_counter()
            for _ in range(calls):
                policy(obs)
            act.append((time.perf_counter() - t) / calls * 1e6)
            t = time.perf_counter()
            for _ in range(calls):
                policy.value(obs)
            val.append((time.perf_counter() - t) / calls * 1e6)
        a = statistics.median(act)
        print(f"{batch:>6} {a:9.2f} {a / batch:8.3f} {statistics.median(val):16.2f}")

if only in ("", "throughput"):
    env = pycartpole.PyCartPole()
    env.reset(seed=0)
    n, t = 0, time.perf_counter()
    while time.perf_counter() - t < 2.0:
        for _ in range(1000):
            _, _, terminated, truncated, _ = env.step(n & 1)
            if terminated or truncated:
                env.reset()
            n += 1
    loop = n / (time.perf_counter() - t)
    print(f"\nPython CartPole in a plain Python loop (alternating actions, 1 thread): {loop:,.0f} steps/s")
    print(f"A3C training steps/s, {seconds:g} s per run (steps_per_s of summary.json):")
    print("env share: the workers' time in env steps, GIL waits included (summary.json share_env);")
    print("GIL wait: the workers' time waiting to take the GIL, as a share of their time and per step")
    print(f"{'workers':>7} {'C++ CartPole':>13} {'env':>5} | {'Py CartPole':>12} {'env':>5} {'GIL wait':>8} "
          f"{'us/step':>8} {'Py/C++':>7} | {'Py null env':>12} {'env':>5} {'GIL wait':>8} {'us/step':>8}")

    def python_run(env_id, threads, name):
        _core._gil_wait(True)
        s = train(env_id, threads, seconds, name)
        _, waited = _core._gil_wait(True)
        share = waited / (threads * s["wall_s"])
        return s, share, waited / max(s["global_steps"], 1) * 1e6

    for threads in (1, 2, 16):
        cxx = train("CartPole-v1", threads, seconds, f"cxx-{threads}")
        py, py_wait, py_us = python_run("bench/PyCartPole-v1", threads, f"py-{threads}")
        null, null_wait, null_us = python_run("bench/Null-v0", threads, f"null-{threads}")
        print(f"{threads:>7} {cxx['steps_per_s']:13,.0f} {cxx['share_env']:5.2f} | {py['steps_per_s']:12,.0f} "
              f"{py['share_env']:5.2f} {py_wait:8.2f} {py_us:8.2f} {py['steps_per_s'] / cxx['steps_per_s']:7.3f} | "
              f"{null['steps_per_s']:12,.0f} {null['share_env']:5.2f} {null_wait:8.2f} {null_us:8.2f}")
    print(f"load average after: {os.getloadavg()[0]:.1f}")

if only in ("", "solve"):
    print(f"\nA3C ({config}), 2 workers, to mean100 475 (max 120 s): the Python CartPole, and the C++ one")
    for env_id in ("bench/PyCartPole-v1", "CartPole-v1"):
        for seed in range(1, seeds + 1):
            s = asyncrl.train(config, run_dir=os.path.join(out, f"solve-{env_id.replace('/', '_')}-{seed}"),
                              console="quiet", report=False, env={"id": env_id},
                              runtime=dict(threads=2, max_seconds=120, seed=seed, target_return=475))
            print(f"  {env_id:<20} seed {seed}: solved {s['solved']} at {s['solved_at_s']:.1f} s, "
                  f"{s['solved_at_steps']:,} steps ({s['steps_per_s']:,.0f} steps/s), "
                  f"final mean100 {s['final_mean_return_100']:.1f}")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
EOF
