#!/usr/bin/env python3
"""Draws scale.png from the scale.csv that `asyncrl scale` writes.

    python3 scripts/plot_scale.py OUT/scale.csv OUT/scale.png [--ncores N]

Left: throughput speedup (median env steps/s over seeds, against the first thread count)
and, when the study had a target return, time-to-target speedup, against the thread
count; the ideal linear line, the ideal on this machine (flat beyond its cores) and the
core count are marked. Right: where the workers' time goes per thread count (phase shares).
"""
import argparse
import csv
import math
import os
import statistics
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--ncores", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (Debian: python3-matplotlib; scripts/install_deps.sh installs it)")
        return 1
    with open(a.csv) as f:
        lines = f.read().splitlines()
    per_core = any(l.startswith("#") and "per_core_baseline=true" in l for l in lines)
    rows = list(csv.DictReader(l for l in lines if not l.startswith("#")))
    if not rows:
        print(f"{a.csv}: no runs")
        return 1

    def num(v):
        try:
            x = float(v)
            return x if math.isfinite(x) else None
        except (TypeError, ValueError):
            return None

    threads = sorted({int(r["threads"]) for r in rows})
    def med(n, key):
        # per seed the mean over its runs (several only for a per-core 1-thread baseline,
        # one row per core), then the median over seeds
        seeds = {}
        for r in rows:
            if int(r["threads"]) == n:
                seeds.setdefault(r["seed"], []).append(num(r[key]))
        v = [sum(x) / len(x) for x in seeds.values() if x and all(y is not None for y in x)]
        return statistics.median(v) if v else None

    base = med(threads[0], "steps_per_s")
    speed = [med(n, "steps_per_s") / base for n in threads]
    ttt = [med(n, "time_to_target_s") for n in threads]
    has_ttt = ttt[0] is not None and any(t is not None for t in ttt[1:])
    phases = [k for k in rows[0].keys() if k.startswith("share_")]

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    ideal = [n / threads[0] for n in threads]
    ax.plot(threads, ideal, "k--", lw=1, label="ideal (linear)")
    machine = [min(n, a.ncores) / min(threads[0], a.ncores) for n in threads]
    ax.plot(threads, machine, ":", color="gray", lw=1.5, label=f"ideal on {a.ncores} cores")
    ax.plot(threads, speed, "o-", color="tab:blue", lw=2, label="throughput speedup (env steps/s)")
    if has_ttt:
        pts = [(n, ttt[0] / t) for n, t in zip(threads, ttt) if t]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "s-", color="tab:orange", lw=2,
                label="time-to-target speedup")
    ax.axvline(a.ncores, color="tab:red", lw=1, alpha=0.6)
    lo, hi = ax.get_ylim()
    ax.text(a.ncores, lo + 0.04 * (hi - lo), f" {a.ncores} cores", color="tab:red", va="bottom")
    ax.set_xscale("log", base=2)
    ax.set_xticks(threads)
    ax.set_xticklabels([str(n) for n in threads])
    ax.set_xlabel("worker threads")
    ax.set_ylabel("speedup vs 1 thread (mean over the cores)" if per_core else f"speedup vs {threads[0]} thread(s)")
    ax.set_title("Scaling")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)

    bottom = [0.0] * len(threads)
    xs = list(range(len(threads)))
    def mean(n, key):  # shares are averaged over seeds, so that each bar sums to 1
        v = [num(r[key]) for r in rows if int(r["threads"]) == n]
        v = [x for x in v if x is not None]
        return statistics.mean(v) if v else None

    for key in phases:
        vals = [mean(n, key) or 0.0 for n in threads]
        if max(vals) <= 0:
            continue
        bx.bar(xs, vals, bottom=bottom, label=key[len("share_"):])
        bottom = [b + v for b, v in zip(bottom, vals)]
    bx.set_xticks(xs)
    bx.set_xticklabels([str(n) for n in threads])
    bx.set_xlabel("worker threads")
    bx.set_ylabel("share of worker time")
    bx.set_ylim(0, 1.05)
    bx.set_title("Where the time goes")
    bx.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    title = os.path.basename(os.path.dirname(os.path.abspath(a.csv)))
    fig.suptitle(f"asyncrl scale: {title}", fontsize=10)
    fig.tight_layout()
    # a temporary name, then a rename: a failed write (a full disk) leaves no partial scale.png
    root, ext = os.path.splitext(a.png)
    tmp = os.path.join(os.path.dirname(a.png), "." + os.path.basename(root) + ".tmp" + ext)
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, a.png)
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        print(f"cannot write '{a.png}': {e.strerror}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
