#!/usr/bin/env python3
"""The MinAtar learning curves of scripts/bench_minatar.sh's runs in one figure.

    python3 scripts/plot_minatar.py [OUT_DIR] [--dest docs/minatar_curves.png] [--configs DIR]

One panel per game: the mean return of the last 100 episodes (metrics.csv's mean_return_100)
against frames, one colour per algorithm (A3C, ACER, DQN as the paper's single agent, DQN
with 16 workers) and one line per seed, with the MinAtar paper's DQN and AC(lambda) figures
at 5M frames as dashed lines (the same references as docs/MINATAR_RESULTS.md). A run counts
as in the table: its directory's shipped_config.sha256 (or <dir>.sha256 while it runs) must be
the sha256 of the config as shipped now, so a run of an older config is not drawn; a run still
going is drawn up to its last complete row. Each run's own curves.png (every metric) stays in
its directory. Prints the runs drawn; exit 2 with one line when OUT_DIR holds no run to draw.
The PNG is written atomically (a temporary name, then a rename).
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import minatar_table as mt  # noqa: E402  (the games, algorithms, references and config check)

COLOURS = {"a3c": "tab:blue", "acer": "tab:orange", "dqn": "tab:green", "dqn16": "tab:purple"}


def run_sha(path):
    for sha_file in (os.path.join(path, "shipped_config.sha256"), path + ".sha256"):
        try:
            with open(sha_file) as f:
                return f.read().split()[0]
        except (OSError, IndexError):
            pass
    return None


def read_curve(path):
    """(frames, mean100) from metrics.csv's complete rows."""
    xs, ys = [], []
    try:
        with open(os.path.join(path, "metrics.csv"), newline="") as f:
            for row in csv.DictReader(f):
                try:
                    x, y = float(row["global_steps"]), float(row["mean_return_100"])
                except (KeyError, TypeError, ValueError):
                    continue  # a cut-off last line
                xs.append(x)
                ys.append(y)
    except OSError:
        pass
    return xs, ys


def collect(out, configs):
    """{(game, algo): [(seed, xs, ys)]} of the runs of the shipped configs."""
    runs, skipped = {}, []
    try:
        names = sorted(os.listdir(out))
    except OSError as e:
        raise SystemExit(f"plot_minatar.py: cannot read {out}: {e.strerror}")
    for name in names:
        path = os.path.join(out, name)
        if not os.path.isdir(path):
            continue
        for game, _ in mt.GAMES:
            for algo, _ in mt.ALGOS:
                prefix = f"{game}_{algo}_s"
                if name.startswith(prefix) and name[len(prefix):].isdigit():
                    if run_sha(path) != mt.sha256_of(mt.config_path(configs, game, algo)):
                        skipped.append(name)
                        break
                    xs, ys = read_curve(path)
                    if xs:
                        runs.setdefault((game, algo), []).append((int(name[len(prefix):]), xs, ys))
                    break
    return runs, skipped


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("out", nargs="?", default="out/minatar")
    p.add_argument("--dest", default="docs/minatar_curves.png")
    p.add_argument("--configs", default="configs")
    a = p.parse_args(argv)
    runs, skipped = collect(a.out, a.configs)
    if not runs:
        print(f"plot_minatar.py: no run of a shipped MinAtar config in {a.out}", file=sys.stderr)
        return 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        if sys.executable != "/usr/bin/python3" and os.path.exists("/usr/bin/python3"):
            os.execv("/usr/bin/python3", ["/usr/bin/python3", os.path.abspath(__file__)] + sys.argv[1:])
        print("plot_minatar.py: matplotlib is missing (apt-get install python3-matplotlib)", file=sys.stderr)
        return 1
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    for ax, (game, title) in zip(axes.flat, mt.GAMES):
        for algo, label in mt.ALGOS:
            for i, (seed, xs, ys) in enumerate(sorted(runs.get((game, algo), []))):
                ax.plot([x / 1e6 for x in xs], ys, color=COLOURS[algo], lw=1.2, alpha=0.85,
                        label=label if i == 0 else None)
        ax.axhline(mt.PAPER_DQN[game], color="black", ls="--", lw=1, label="paper DQN at 5M")
        ax.axhline(mt.PAPER_AC[game], color="grey", ls=":", lw=1.2, label="paper AC(0.8) at 5M")
        seeds = {algo: len(runs.get((game, algo), [])) for algo, _ in mt.ALGOS}
        ax.set_title(f"{title}  (seeds: " + ", ".join(f"{k} {v}" for k, v in seeds.items() if v) + ")",
                     fontsize=10)
        ax.set_xlabel("frames (millions)")
        ax.set_ylabel("mean return, last 100 episodes")
        ax.set_xlim(0, 5)
        ax.grid(alpha=0.3)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    for ax in axes.flat[1:5]:
        for h, l in zip(*ax.get_legend_handles_labels()):
            if l not in labels:
                handles.append(h)
                labels.append(l)
    axes.flat[5].axis("off")
    axes.flat[5].legend(handles, labels, loc="center", fontsize=11,
                        title="one line per seed; sticky 0.1, ramping, -v0")
    fig.suptitle("MinAtar, configs/minatar_<game>_<algo>.yaml as shipped, 2 cores "
                 "(scripts/bench_minatar.sh; scripts/plot_minatar.py)")
    fig.tight_layout()
    # a name of this process's own: two benches beside each other may draw at the same moment
    tmp = os.path.join(os.path.dirname(a.dest) or ".", f".{os.path.basename(a.dest)}.{os.getpid()}.tmp.png")
    try:
        fig.savefig(tmp, dpi=80)
        os.replace(tmp, a.dest)
    except OSError as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        print(f"plot_minatar.py: cannot write {a.dest}: {e.strerror}", file=sys.stderr)
        return 3
    drawn = sorted(f"{g}_{al}_s{s}" for (g, al), rs in runs.items() for s, _, _ in rs)
    print(f"plot_minatar.py: {a.dest}: {len(drawn)} runs ({', '.join(drawn)})"
          + (f"; not drawn (older config): {', '.join(skipped)}" if skipped else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
