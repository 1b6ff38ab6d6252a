#!/usr/bin/env python3
"""Projected scaling of an asyncrl MPI job, 1..64 nodes x 16 threads (docs/DISTRIBUTED.md).

A model, not a measurement: it is driven by figures measured on one machine (the per-thread
compute rate, the parameter count, the CPU cost of one exchange on each side) and by stated
assumptions about the cluster (cores per node, network latency and bandwidth). The figures
are to be checked on a real cluster.

  node compute   16 worker threads on 16 cores at the measured per-thread rate, minus the
                 core share the rank's communication thread takes
  follower       one exchange every E ms: 2 x 4 x params bytes (+ 1 KB of counters, episodes,
                 statistics); its thread takes a measured constant share of a core (it
                 polls: --comm-share)
  rank 0         handles every follower's exchange in one thread: busy = (R-1)/E' x cost;
                 when that would pass one core, or its NIC's bandwidth, the exchanges slow
                 down: E' = max(E, (R-1) x cost, (R-1) x bytes / bandwidth)
  staleness      global updates between a pull and the application of the delta:
                 updates/s of the job x (E'/2 + round trip)
  time to target steps to target x (1 + k x staleness / 1000) / throughput; k is the measured
                 growth of steps to target per 1000 updates of staleness (0: none assumed)

Usage: project_mpi.py --thread-rate STEPS_PER_S --steps-per-update U --params N
       [--exchange-ms 20] [--comm-share 0.08] [--leader-cost-us C] [--latency-us 5]
       [--bandwidth-gbit 100] [--steps-to-target S] [--k 0] [--cores 16]
"""
import argparse


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--thread-rate", type=float, required=True, help="env steps/s of one worker thread on its own core")
    p.add_argument("--steps-per-update", type=float, required=True, help="env steps per update (t_max)")
    p.add_argument("--params", type=int, required=True)
    p.add_argument("--exchange-ms", type=float, default=20.0)
    p.add_argument("--comm-share", type=float, required=True, help="core share of a rank's communication thread (measured)")
    p.add_argument("--leader-cost-us", type=float, required=True, help="CPU us rank 0 spends on one exchange")
    p.add_argument("--latency-us", type=float, default=5.0)
    p.add_argument("--bandwidth-gbit", type=float, default=100.0)
    p.add_argument("--steps-to-target", type=float, default=0.0)
    p.add_argument("--k", type=float, default=0.0)
    p.add_argument("--cores", type=int, default=16)
    a = p.parse_args()

    bytes_per_exchange = 2 * 4 * a.params + 1024
    bandwidth = a.bandwidth_gbit * 1e9 / 8
    rtt = 2 * a.latency_us * 1e-6 + bytes_per_exchange / bandwidth
    node_alone = a.cores * a.thread_rate
    print(f"params {a.params}, {bytes_per_exchange / 1024:.1f} KiB per exchange (both ways), E = {a.exchange_ms} ms, "
          f"latency {a.latency_us} us, {a.bandwidth_gbit} Gbit/s, round trip {rtt * 1e6:.0f} us")
    print("| nodes | workers | E' (ms) | rank 0 comm core | steps/s | efficiency | staleness (updates) | time to target (s) |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for nodes in (1, 2, 4, 8, 16, 32, 64):
        followers = nodes - 1
        e = a.exchange_ms * 1e-3
        if followers > 0:
            e = max(e, followers * a.leader_cost_us * 1e-6, followers * bytes_per_exchange / bandwidth)
        leader_busy = (a.comm_share + followers / e * a.leader_cost_us * 1e-6) if followers else 0.0
        follower_busy = a.comm_share if followers else 0.0
        # each communication thread takes its busy share of one core from the workers
        rate = (a.cores - min(leader_busy, 1.0)) * a.thread_rate
        rate += followers * (a.cores - min(follower_busy, 1.0)) * a.thread_rate
        eff = rate / (nodes * node_alone)
        updates = rate / a.steps_per_update
        stale = updates * (e / 2 + rtt) if followers else 0.0
        ttt = ""
        if a.steps_to_target > 0:
            ttt = f"{a.steps_to_target * (1 + a.k * stale / 1000) / rate:.2f}"
        print(f"| {nodes} | {nodes * a.cores} | {e * 1e3:.1f} | {leader_busy:.3f} | {rate / 1e6:.2f}M | {eff:.3f} | "
              f"{stale:,.0f} | {ttt} |")


if __name__ == "__main__":
    main()
