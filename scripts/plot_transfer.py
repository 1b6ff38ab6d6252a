#!/usr/bin/env python3
"""The curves of a scripts/bench_transfer.sh folder overlaid, one panel per target: the mean
return of the last 100 episodes against env steps, one colour per init (scratch, torso,
all), one line per seed, the target dashed. (scripts/plot_run.py overlays runs too, one
colour per run; with nine runs a panel that is hard to read.)

    python3 scripts/plot_transfer.py OUT_DIR --out FILE.png
"""
import argparse
import csv
import os
import sys


def mean100(run_dir):
    steps, means, window = [], [], []
    with open(os.path.join(run_dir, "episodes.csv")) as f:
        for row in csv.DictReader(f):
            window.append(float(row["return"]))
            window = window[-100:]
            steps.append(int(row["global_steps"]))
            means.append(sum(window) / len(window))
    return steps, means


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out_dir")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_transfer.py: matplotlib is not installed (Debian: python3-matplotlib)", file=sys.stderr)
        return 1
    results = os.path.join(args.out_dir, "results.csv")
    if not os.path.isfile(results):
        print(f"plot_transfer.py: {results} does not exist", file=sys.stderr)
        return 2
    with open(results) as f:
        rows = list(csv.DictReader(f))
    targets = list(dict.fromkeys(r["target"] for r in rows))
    colours = {"scratch": "tab:gray", "torso": "tab:blue", "all": "tab:red"}
    fig, axes = plt.subplots(1, len(targets), figsize=(5.5 * len(targets), 4), squeeze=False)
    for ax, target in zip(axes[0], targets):
        for r in (r for r in rows if r["target"] == target):
            steps, means = mean100(os.path.join(args.out_dir, f"{target}-{r['init']}-s{r['seed']}"))
            label = r["init"] if r["seed"] == "0" else None
            ax.plot(steps, means, color=colours.get(r["init"], "k"), lw=1.2, alpha=0.85, label=label)
        ax.axhline(200, color="k", ls="--", lw=0.8)
        ax.set_ylim(-600, 300)
        ax.set_title(target)
        ax.set_xlabel("env steps")
        ax.set_ylabel("mean return of the last 100 episodes")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"plot_transfer.py: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
