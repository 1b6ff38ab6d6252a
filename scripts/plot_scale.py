#!/usr/bin/env python3
"""Draws scale.png from the scale.csv that `asyncrl scale` writes.

    python3 scripts/plot_scale.py OUT/scale.csv OUT/scale.png [--ncores N]

Left: throughput speedup (median env steps/s over seeds, against the first thread count)
and, when the study had a target return, time-to-target speedup, against the thread
count; the ideal linear line, the ideal on this machine (flat beyond its cores) and the
core count are marked; and (issue 25) the ratio of env steps per CPU second to the first
thread count's, which does not depend on how much CPU the runs were given. A thread count
any of whose runs was contended (scale.csv's `contended`: other processes used > 10% of the
usable cores, or the run got < 90% of the CPU it could use) is drawn with hollow markers,
and the figure's caption says so. Right: where the workers' time goes per thread count.
Medians are over seeds and rounds (--repeats).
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
    # issue 21: a study over MPI ranks (`asyncrl scale --ranks`) has the ranks on its x axis
    by_ranks = any(l.startswith("#") and "axis=ranks" in l for l in lines)
    axis = "ranks" if by_ranks else "threads"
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

    threads = sorted({int(r[axis]) for r in rows})
    def med(n, key):
        # per seed and round the mean over its runs (several only for a per-core 1-thread
        # baseline, one row per core), then the median over seeds and rounds
        seeds = {}
        for r in rows:
            if int(r[axis]) == n and key in r:
                seeds.setdefault((r["seed"], r.get("round", "0")), []).append(num(r[key]))
        v = [sum(x) / len(x) for x in seeds.values() if x and all(y is not None for y in x)]
        return statistics.median(v) if v else None

    base = med(threads[0], "steps_per_s")
    speed = [med(n, "steps_per_s") / base for n in threads]
    ttt = [med(n, "time_to_target_s") for n in threads]
    has_ttt = ttt[0] is not None and any(t is not None for t in ttt[1:])
    phases = [k for k in rows[0].keys() if k.startswith("share_")]
    # issue 25: contention per thread count, and the steps-per-CPU-second ratio
    contended = {n: sum(1 for r in rows if int(r[axis]) == n and r.get("contended") == "true")
                 for n in threads}
    total = {n: sum(1 for r in rows if int(r[axis]) == n) for n in threads}
    has_cpu = "steps_per_cpu_s" in rows[0] and med(threads[0], "steps_per_cpu_s")
    cpu_ratio = [(med(n, "steps_per_cpu_s") or float("nan")) / has_cpu for n in threads] if has_cpu else None

    def marked(ax, xs_, ys_, marker, colour, label):
        """A line with filled markers at uncontended thread counts, hollow at contended ones."""
        ax.plot(xs_, ys_, "-", color=colour, lw=2, label=label)
        for x, y in zip(xs_, ys_):
            hollow = contended.get(x, 0) > 0
            ax.plot([x], [y], marker, color=colour, ms=7, mfc="white" if hollow else colour, mew=1.5)

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    # worker threads of each count (a ranks count: all its ranks' workers)
    workers = {n: next((int(r.get("total_workers") or r["threads"]) for r in rows if int(r[axis]) == n), n)
               for n in threads}
    ideal = [workers[n] / workers[threads[0]] for n in threads] if by_ranks else [n / threads[0] for n in threads]
    ax.plot(threads, ideal, "k--", lw=1, label="ideal (linear)")
    machine = [min(workers[n], a.ncores) / min(workers[threads[0]], a.ncores) for n in threads]
    ax.plot(threads, machine, ":", color="gray", lw=1.5, label=f"ideal on {a.ncores} cores")
    marked(ax, threads, speed, "o", "tab:blue", "throughput speedup (env steps/s)")
    if cpu_ratio:
        marked(ax, threads, cpu_ratio, "D", "tab:green", "env steps per CPU-second, ratio")
    # with --ceiling: steps per CPU-second against the ceiling processes' of the same round
    ceil_cpu = [med(n, "ceiling_steps_per_cpu_s") for n in threads]
    if all(c for c in ceil_cpu):
        ratio = [(med(n, "steps_per_cpu_s") or float("nan")) / c for n, c in zip(threads, ceil_cpu)]
        marked(ax, threads, ratio, "^", "tab:brown", "steps per CPU-second / the ceiling's")
    # issue 25: steps per CPU-second of the iterations that ran beside another worker, against
    # the first count's (1 worker: all its iterations): what an idle machine's threads lose
    if "corun_steps_per_cpu_s" in rows[0]:
        def shared(n):
            first_row = next(r for r in rows if int(r[axis]) == n)
            one = int(first_row.get("total_workers") or first_row["threads"]) == 1
            return med(n, "solo_steps_per_cpu_s" if one else "corun_steps_per_cpu_s")
        shared_rates = [shared(n) for n in threads]
        if shared_rates[0] and any(shared_rates[1:]):
            pts = [(n, v / shared_rates[0]) for n, v in zip(threads, shared_rates) if v]
            marked(ax, [p[0] for p in pts], [p[1] for p in pts], "v", "tab:purple",
                   "co-running steps per CPU-second, ratio")
    if has_ttt:
        pts = [(n, ttt[0] / t) for n, t in zip(threads, ttt) if t]
        marked(ax, [p[0] for p in pts], [p[1] for p in pts], "s", "tab:orange", "time-to-target speedup")
    if not by_ranks:  # the core count is a thread count, not a rank count
        ax.axvline(a.ncores, color="tab:red", lw=1, alpha=0.6)
        lo, hi = ax.get_ylim()
        ax.text(a.ncores, lo + 0.04 * (hi - lo), f" {a.ncores} cores", color="tab:red", va="bottom")
    ax.set_xscale("log", base=2)
    ax.set_xticks(threads)
    ax.set_xticklabels([str(n) for n in threads])
    if by_ranks:
        ax.set_xticklabels([f"{n}\n({workers[n] // n} thr)" for n in threads])
        ax.set_xlabel("MPI ranks (worker threads per rank)")
        ax.set_ylabel(f"speedup vs {threads[0]} rank(s)")
    else:
        ax.set_xlabel("worker threads")
        ax.set_ylabel("speedup vs 1 thread (mean over the cores)" if per_core else f"speedup vs {threads[0]} thread(s)")
    ax.set_title("Scaling")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)

    bottom = [0.0] * len(threads)
    xs = list(range(len(threads)))
    def mean(n, key):  # shares are averaged over seeds, so that each bar sums to 1
        v = [num(r[key]) for r in rows if int(r[axis]) == n]
        v = [x for x in v if x is not None]
        return statistics.mean(v) if v else None

    # beside each thread count's wall-time shares, the shares of the workers' CPU time
    # (issue 25: a preempted thread's wait is not its phase's work), hatched
    cpu_phases = [k for k in rows[0].keys() if k.startswith("cpu_share_")]
    has_cpu_shares = any(mean(n, k) for n in threads for k in cpu_phases)
    width = 0.4 if has_cpu_shares else 0.8
    wall_x = [x - 0.21 for x in xs] if has_cpu_shares else xs
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    cpu_bottom = [0.0] * len(threads)
    for i, key in enumerate(phases):
        vals = [mean(n, key) or 0.0 for n in threads]
        cvals = [mean(n, "cpu_" + key) or 0.0 for n in threads] if has_cpu_shares else [0.0]
        if max(vals) <= 0 and max(cvals) <= 0:
            continue
        colour = colours[i % len(colours)]
        bx.bar(wall_x, vals, width=width, bottom=bottom, color=colour, label=key[len("share_"):])
        bottom = [b + v for b, v in zip(bottom, vals)]
        if has_cpu_shares:
            bx.bar([x + 0.21 for x in xs], cvals, width=width, bottom=cpu_bottom, color=colour, hatch="//",
                   edgecolor="white", lw=0)
            cpu_bottom = [b + v for b, v in zip(cpu_bottom, cvals)]
    bx.set_xticks(xs)
    bx.set_xticklabels([f"{n}\nwall | CPU" if has_cpu_shares else str(n) for n in threads])
    bx.set_xlabel("MPI ranks" if by_ranks else "worker threads")
    bx.set_ylabel("share of worker wall time | CPU time (hatched)" if has_cpu_shares else "share of worker time")
    bx.set_ylim(0, 1.05)
    bx.set_title("Where the time goes")
    bx.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.0, 0.5))
    title = os.path.basename(os.path.dirname(os.path.abspath(a.csv)))
    fig.suptitle(f"asyncrl scale: {title}", fontsize=10)
    n_cont = sum(contended.values())
    if n_cont:
        which = ", ".join(str(n) for n in threads if contended[n])
        fig.text(0.5, 0.005, f"CONTENDED: {n_cont} of {sum(total.values())} runs shared the machine "
                 f"(hollow markers; {axis} {which}): their steps/s are the host's as much as the runtime's; "
                 f"the co-running steps-per-CPU-second ratio is not", ha="center", va="bottom", fontsize=8, color="tab:red")
        fig.tight_layout(rect=(0, 0.04, 1, 1))
    else:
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
