#!/usr/bin/env python3
"""Draws the learning curves of one or more asyncrl run directories into one PNG.

    python3 scripts/plot_run.py RUN_DIR [RUN_DIR...] [--out FILE]

Panels, two per row:
  episode return against env steps and against wall time: every finished episode
    (episodes.csv) a light dot, the mean of the last 100 a line, the target return
    dashed, the evaluations during training (eval.csv) as mean +- std error bars and the
    last `asyncrl eval` (eval.json) as a diamond at its checkpoint's steps;
  then the policy and value loss and the entropy, and every other metrics.csv column that
    varies (gradient norm, learning rate, updates/s, staleness, phase shares...), against
    env steps, and env steps/s against wall time (a run with 20 log rows or fewer has
    every row marked).
--columns a,b draws only those metrics.csv columns after the return panels (--columns ''
for the return panels alone). Several run directories overlay in the same panels, one colour each, with a legend naming
each by its folder name (to compare seeds or algorithms). The PNG goes to
RUN_DIR/curves.png of the first run unless --out says otherwise.

It reads what is there: a run still being written or killed (a cut-off last line, no
summary.json, no metrics.csv yet) is drawn from its complete rows. A path that is not a
run directory (no episodes.csv with the trainer's header) is one line on stderr and exit
code 2; a missing matplotlib is one line and exit code 1.
"""
import argparse
import csv
import json
import math
import os
import sys

EPISODES_HEADER = ["wall_s", "global_steps", "worker", "return", "length"]
NOT_PLOTTED = {"wall_s", "global_steps", "updates", "episodes", "mean_return_100"}
FIRST = ["policy_loss", "value_loss", "entropy"]  # then the other columns in file order


class BadInput(Exception):
    pass


def read_table(path):
    """A CSV file as {column: [float]}, skipping rows that are cut off or unreadable."""
    columns, header = {}, []
    with open(path, newline="") as f:
        lines = f.read().split("\n")
    if not lines or not lines[0].strip():
        return header, columns
    header = next(csv.reader([lines[0]]))
    for name in header:
        columns[name] = []
    complete = lines[:-1]  # the text after the last newline is a row still being written
    for row in csv.reader(complete[1:]):
        if len(row) != len(header):
            continue
        for name, cell in zip(header, row):
            try:
                columns[name].append(float(cell))
            except ValueError:
                columns[name].append(math.nan)
    return header, columns


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def read_config(path):
    """The few keys of config.yaml the plot needs, without a YAML library."""
    out, section = {}, ""
    try:
        with open(path) as f:
            for line in f:
                if not line.strip() or line.lstrip().startswith("#") or ":" not in line:
                    continue
                key, _, value = line.rstrip("\n").partition(":")
                if not line.startswith(" "):
                    section = key.strip() if not value.strip() else ""
                    if value.strip():
                        out[key.strip()] = value.strip()
                else:
                    out[section + "." + key.strip()] = value.strip()
    except OSError:
        pass
    return out


def number(text):
    try:
        v = float(text)
        return v if math.isfinite(v) else None
    except (TypeError, ValueError):
        return None


def mean100(values):
    out, window, total = [], [], 0.0
    for v in values:
        window.append(v)
        total += v
        if len(window) > 100:
            total -= window.pop(0)
        out.append(total / len(window))
    return out


def sorted_by(x, y):
    pairs = sorted(zip(x, y), key=lambda p: p[0])
    return [p[0] for p in pairs], [p[1] for p in pairs]


def load_run(path):
    if not os.path.isdir(path):
        raise BadInput(f"'{path}' is not a run directory (no such directory)")
    episodes = os.path.join(path, "episodes.csv")
    if not os.path.isfile(episodes):
        raise BadInput(f"'{path}' is not a run directory (no episodes.csv; asyncrl train writes one)")
    header, ep = read_table(episodes)
    if header[:len(EPISODES_HEADER)] != EPISODES_HEADER:
        raise BadInput(f"'{episodes}' is not an asyncrl episodes.csv (header {','.join(header) or 'empty'})")
    run = {"dir": path, "name": os.path.basename(os.path.normpath(os.path.abspath(path))), "episodes": ep}
    metrics = os.path.join(path, "metrics.csv")
    run["metrics"] = read_table(metrics) if os.path.isfile(metrics) else ([], {})
    ev = os.path.join(path, "eval.csv")
    run["eval"] = read_table(ev)[1] if os.path.isfile(ev) else {}
    run["eval_json"] = read_json(os.path.join(path, "eval.json"))
    run["summary"] = read_json(os.path.join(path, "summary.json"))
    run["config"] = read_config(os.path.join(path, "config.yaml"))
    return run


def target_of(run):
    t = number(run["summary"].get("target_return"))
    return t if t is not None else number(run["config"].get("runtime.target_return"))


def title_of(run):
    s, c = run["summary"], run["config"]
    algo, env = s.get("algo") or c.get("algo", "?"), s.get("env_id") or c.get("env.id", "?")
    t = f"{run['name']}: {algo} on {env}"
    threads = s.get("threads") or c.get("runtime.threads")
    if threads:
        t += f", {threads} thread{'' if str(threads) == '1' else 's'}"
    if "solved" in s:
        if s["solved"]:
            t += f", solved at {float(s.get('solved_at_s') or 0):.1f} s ({int(s.get('solved_at_steps') or 0):,} env steps)"
        else:
            t += f", not solved ({s.get('stop_reason', '?')})"
    elif s == {}:
        t += " (still running or killed: no summary.json)"
    return t


def varies(values):
    finite = [v for v in values if math.isfinite(v)]
    return len(finite) > 1 and min(finite) < max(finite)


def draw(runs, out_path, plt, only=None):
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    overlay = len(runs) > 1
    columns = []
    for run in runs:
        header, table = run["metrics"]
        for name in header:
            if name in NOT_PLOTTED or name in columns or (only is not None and name not in only):
                continue
            # the losses and entropy even from a single row (a run of a few seconds)
            if varies(table[name]) or (name in FIRST and any(math.isfinite(v) for v in table[name])):
                columns.append(name)
    columns.sort(key=lambda n: FIRST.index(n) if n in FIRST else len(FIRST))
    panels = 2 + len(columns)
    rows = (panels + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(13, 3.6 * rows), squeeze=False)
    flat = [ax for row in axes for ax in row]
    for ax in flat[panels:]:
        ax.set_visible(False)

    episodes_total = 0
    for p, (xkey, xlabel) in enumerate([("global_steps", "env steps"), ("wall_s", "wall seconds")]):
        ax = flat[p]
        for r, run in enumerate(runs):
            colour = colours[r % len(colours)]
            ep = run["episodes"]
            x, y = sorted_by(ep[xkey], ep["return"])
            if p == 0:
                episodes_total += len(x)
            label = run["name"] if overlay else None
            ax.plot(x, y, ".", color=colour, alpha=0.3, ms=4, mew=0,
                    label=None if overlay else "episodes")
            ax.plot(x, mean100(y), "-", color=colour, lw=1.8, label=label or "mean of the last 100")
            ev = run["eval"]
            if ev.get("mean_return"):
                ax.errorbar(ev[xkey], ev["mean_return"], yerr=ev["std_return"], fmt="o", ms=4, color=colour,
                            ecolor=colour, elinewidth=1, capsize=2, mec="black", mew=0.5,
                            label=None if overlay else f"eval during training: mean +- std of "
                                                       f"{int(ev['episodes'][-1])} episodes")
            ej = run["eval_json"]
            ex = number(ej.get("global_steps" if p == 0 else "train_wall_s"))
            em = number(ej.get("mean_return"))
            if ex is not None and em is not None:
                ax.errorbar([ex], [em], yerr=[number(ej.get("std_return")) or 0.0], fmt="D", ms=6, color=colour,
                            mec="black", capsize=3,
                            label=None if overlay else f"asyncrl eval: {int(ej.get('episodes', 0))} episodes")
        target = target_of(runs[0])
        if target is not None:
            ax.axhline(target, color="gray", ls="--", lw=1, label=f"target {target:g}")
        if episodes_total == 0 and p == 0:
            ax.text(0.5, 0.5, "no finished episodes yet", transform=ax.transAxes, ha="center", color="gray")
        ax.set_title(f"episode return vs {xlabel}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("return")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")

    for i, name in enumerate(columns):
        ax = flat[2 + i]
        rate = name == "steps_per_s"
        xkey = "wall_s" if rate else "global_steps"
        for r, run in enumerate(runs):
            header, table = run["metrics"]
            if name not in table:
                continue
            few = len(table[name]) <= 20  # a short run: mark every logged row
            ax.plot(table[xkey], table[name], "o-" if few else "-", ms=3, color=colours[r % len(colours)], lw=1.2,
                    label=run["name"] if overlay else None)
        ax.set_xlim(left=0)  # from the start of the run, also with few rows
        ax.set_title("env steps per second vs wall time" if rate else f"{name} vs env steps")
        ax.set_xlabel("wall seconds" if rate else "env steps")
        ax.grid(alpha=0.3)
        if overlay:
            ax.legend(fontsize=7, loc="best")

    title = title_of(runs[0]) if not overlay else f"{len(runs)} runs: " + ", ".join(r["name"] for r in runs)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    tmp = out_path + ".tmp.png"
    fig.savefig(tmp, dpi=90)
    os.replace(tmp, out_path)
    return panels, episodes_total


def main():
    ap = argparse.ArgumentParser(description="asyncrl learning curves: RUN_DIR/curves.png")
    ap.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    ap.add_argument("--out", help="the PNG to write (default: the first RUN_DIR/curves.png)")
    ap.add_argument("--columns", help="comma-separated metrics.csv columns to draw after the two return "
                    "panels (default: every column that varies; '' for the return panels alone)")
    a = ap.parse_args()
    only = None if a.columns is None else [c for c in a.columns.split(",") if c]
    try:
        runs = [load_run(d) for d in a.run_dirs]
        if only:
            known = {name for run in runs for name in run["metrics"][0]}
            unknown = [c for c in only if c not in known]
            if unknown:
                raise BadInput(f"--columns: no column {', '.join(unknown)} in metrics.csv (columns: "
                               f"{', '.join(sorted(known - NOT_PLOTTED))})")
    except BadInput as e:
        print(f"plot_run.py: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"plot_run.py: cannot read {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_run.py: matplotlib is not installed (Debian: python3-matplotlib; scripts/install_deps.sh "
              "installs it)", file=sys.stderr)
        return 1
    out = a.out or os.path.join(a.run_dirs[0], "curves.png")
    try:
        panels, episodes = draw(runs, out, plt, only)
    except OSError as e:
        print(f"plot_run.py: cannot write '{out}': {e.strerror}", file=sys.stderr)
        return 2
    print(f"curves: {out} ({panels} panels, {episodes} episodes, {len(runs)} run{'s' if len(runs) > 1 else ''})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
