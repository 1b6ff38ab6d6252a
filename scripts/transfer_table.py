#!/usr/bin/env python3
"""The side-by-side table of a scripts/bench_transfer.sh output folder, as Markdown.

    python3 scripts/transfer_table.py OUT_DIR

One row per (target, init): seeds solved (mean100 >= target), env steps and wall seconds
to solve per seed ("-" for a seed that did not solve in the budget), the best mean100 per
seed, and the mean return of each run's first 100 episodes (where it starts from). Reads
OUT_DIR/results.csv and each run's episodes.csv.
"""
import csv
import os
import sys


def first100(run_dir):
    with open(os.path.join(run_dir, "episodes.csv")) as f:
        rows = list(csv.DictReader(f))[:100]
    return sum(float(r["return"]) for r in rows) / len(rows) if rows else float("nan")


def main():
    if len(sys.argv) != 2 or not os.path.isfile(os.path.join(sys.argv[1], "results.csv")):
        print("usage: transfer_table.py OUT_DIR (a scripts/bench_transfer.sh folder)", file=sys.stderr)
        return 2
    out = sys.argv[1]
    with open(os.path.join(out, "results.csv")) as f:
        rows = list(csv.DictReader(f))
    groups = {}
    for r in rows:
        groups.setdefault((r["target"], r["init"]), []).append(r)
    print("| target | init | solved | env steps to 200, per seed | seconds to 200 | best mean100 | "
          "first 100 episodes' mean |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for (target, init), runs in groups.items():
        runs.sort(key=lambda r: int(r["seed"]))
        solved = sum(r["solved"] == "true" for r in runs)
        steps = ", ".join(f"{int(r['solved_at_steps']) / 1e6:.2f}M" if r["solved"] == "true" else "-" for r in runs)
        secs = ", ".join(f"{float(r['solved_at_s']):.0f}" if r["solved"] == "true" else "-" for r in runs)
        best = ", ".join(f"{float(r['best_mean100']):.0f}" for r in runs)
        dirs = [os.path.join(out, "%s-%s-s%s" % (target, init, r["seed"])) for r in runs]
        start = ", ".join(f"{first100(d):.0f}" for d in dirs)
        print(f"| {target} | {init} | {solved}/{len(runs)} | {steps} | {secs} | {best} | {start} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
