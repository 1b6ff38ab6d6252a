#!/usr/bin/env python3
"""Draws the learning curves of one or more asyncrl run directories into one PNG.

    scripts/plot_run.py RUN_DIR [RUN_DIR...] [--out FILE] [--columns a,b]

Panels, two per row:
  episode return against env steps and against wall time, the target return dashed, the
    evaluations during training (eval.csv) as mean +- std error bars and the last
    `asyncrl eval` (eval.json) as a diamond at its checkpoint's steps. A run of at most
    10,000 episodes, all of them in episodes.csv, has every episode a light dot and the
    mean of the last 100 a line. A longer run (or one whose episodes.csv holds only a
    sample, runtime.episode_log) is drawn per bin of the x axis (480 bins, about one per
    pixel): the mean return of the bin's episodes, their min-max band and, from
    metrics.csv's interval_* columns, the p10-p90 band, with the mean of the last 100
    (metrics.csv's mean_return_100, or computed exactly while streaming episodes.csv for
    runs from before those columns);
  then the policy and value loss and the entropy, and every other metrics.csv column that
    varies (gradient norm, learning rate, updates/s, staleness, phase shares, episode
    length...), against env steps, and env steps/s against wall time (a run with 20 log
    rows or fewer has every row marked; more than 2,000 rows are drawn per bin, mean line
    and min-max band).
--columns a,b draws only those metrics.csv columns after the return panels (--columns ''
for the return panels alone). Several run directories overlay in the same panels, one
colour each, with a legend naming each by its folder name (to compare seeds or
algorithms). The PNG goes to RUN_DIR/curves.png of the first run unless --out says
otherwise.

Every file is read once, row by row, into per-bin sums: memory stays flat (tens of MB)
for a run of any length. It reads what is there: a run still being written or killed (a
cut-off last line, no summary.json, no metrics.csv yet) is drawn from its complete rows.
A path that is not a run directory (neither episodes.csv nor metrics.csv, or a header
without the trainer's columns) is one line on stderr and exit code 2.

Interpreter: when the python3 running it has no matplotlib (a virtualenv or pyenv
python3) it runs itself again with Debian's /usr/bin/python3, the interpreter `asyncrl
report` uses; without matplotlib there either, one line and exit code 1.
"""
import argparse
import csv
import errno
import importlib.util
import json
import math
import os
import sys

EXIT_WRITE_FAILED = 3  # curves.png could not be written (ENOSPC, EFBIG, EIO ...)

EPISODES_HEADER = ["wall_s", "global_steps", "worker", "return", "length"]
# exact statistics of every episode that finished in a log interval (metrics.csv)
INTERVAL_COLUMNS = ["interval_episodes", "interval_return_mean", "interval_return_min", "interval_return_max",
                    "interval_return_p10", "interval_return_p50", "interval_return_p90", "interval_length_mean"]
NOT_PLOTTED = {"wall_s", "global_steps", "updates", "episodes", "mean_return_100"} | set(INTERVAL_COLUMNS[:-1])
# the CPU-time columns (issue 25) drawn are cpu_of_usable, other_load and steps_per_cpu_s;
# the CPU seconds themselves and the phase shares of CPU time stay in the file
NOT_PLOTTED |= {"process_cpu_s", "worker_cpu_s"} | {f"cpu_share_{p}" for p in
                                                   ["env", "forward", "backward", "apply", "sync", "replay",
                                                    "wait", "other"]}
FIRST = ["policy_loss", "value_loss", "entropy"]  # then the other columns in file order
MAX_DOTS = 10000        # episodes drawn one dot each; beyond, per-bin statistics
MAX_METRIC_ROWS = 2000  # metrics.csv rows drawn as a plain line; beyond, per bin
MAX_EVAL_ROWS = 1000    # eval.csv rows drawn one error bar each; beyond, the last of each bin
NBINS = 480             # about the pixel width of a panel's axes
CHUNK = 65536           # rows handed to numpy at a time
REEXEC_ENV = "ASYNCRL_PLOT_RUN_FIRST_PYTHON"


class BadInput(Exception):
    pass


def matplotlib_or_reexec():
    """Returns None when this interpreter has matplotlib; else runs the script again with
    /usr/bin/python3 (which has Debian's python3-matplotlib; also when it is this one, run
    with -S or -I), once; else returns the one-line message."""
    if importlib.util.find_spec("matplotlib") is not None:
        return None
    system = "/usr/bin/python3"
    first = os.environ.get(REEXEC_ENV)
    if first is None and os.path.exists(system):
        env = dict(os.environ, **{REEXEC_ENV: sys.executable or "python3"})
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(system, [system, os.path.abspath(__file__)] + sys.argv[1:], env)
    tried = sys.executable if first in (None, sys.executable) else f"{first} nor {sys.executable}"
    return (f"plot_run.py: matplotlib is not installed for {tried} (Debian: python3-matplotlib; "
            f"scripts/install_deps.sh installs it)")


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


def to_float(cell):
    try:
        return float(cell)
    except ValueError:
        return math.nan


def read_header(path):
    """The header of a CSV file as a list, [] for an empty file or one without a whole line."""
    with open(path, newline="") as f:
        line = f.readline()
    return line.rstrip("\r\n").split(",") if line.endswith("\n") else []


def last_row(path, width):
    """The last complete row with `width` cells, reading only the end of the file."""
    with open(path, "rb") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        back = min(size, 1 << 16)
        f.seek(size - back)
        lines = f.read(back).split(b"\n")[:-1]  # the text after the last newline is a row being written
    lines = lines[1:]  # the header, or a line cut by the seek
    for line in reversed(lines):
        cells = line.decode(errors="replace").rstrip("\r").split(",")
        if len(cells) == width:
            return cells
    return None


def floats(cells):
    """A column's cells as floats, NaN where one is not a number."""
    try:
        return list(map(float, cells))
    except ValueError:
        return [to_float(c) for c in cells]


def stream_rows(path, header, names, limit=None):
    """Per chunk of complete rows (at most `limit` rows in all), one list of floats per
    name in `names`; a row with the wrong number of cells or cut off is skipped."""
    idx = [header.index(n) for n in names]
    width = len(header)
    cols = [[] for _ in names]
    appends = [(c.append, i) for c, i in zip(cols, idx)]
    rows = 0
    with open(path, newline="") as f:
        f.readline()
        for line in f:
            if line[-1:] != "\n":
                break  # a row still being written
            cells = line.split(",")
            if len(cells) != width:
                continue
            for append, i in appends:
                append(cells[i])
            rows += 1
            if rows % CHUNK == 0:
                yield [floats(c) for c in cols]
                for c in cols:
                    c.clear()
            if limit is not None and rows >= limit:
                break
    if cols[0]:
        yield [floats(c) for c in cols]


class Series:
    """Points (x, y1..yk) streamed in chunks: every point while there are at most `keep`,
    and for each of NBINS equal bins of x in [0, xmax] the weight (count), and per y the
    weighted sum, min, max and the last value in file order with its x. Memory does not
    depend on the number of points."""

    def __init__(self, np, xmax, ny, keep):
        self.np = np
        self.xmax = xmax if xmax and xmax > 0 else 1.0
        self.weight = np.zeros(NBINS)
        self.sum = np.zeros((ny, NBINS))
        self.min = np.full((ny, NBINS), np.inf)
        self.max = np.full((ny, NBINS), -np.inf)
        self.last = np.full((ny, NBINS), np.nan)
        self.last_x = np.full(NBINS, np.nan)
        self.keep, self.points, self.n = keep, [], 0

    def add(self, x, ys, w=None):
        np = self.np
        x = np.asarray(x, dtype=np.float64)
        ys = np.asarray(ys, dtype=np.float64).reshape(len(self.sum), -1)
        w = np.ones(len(x)) if w is None else np.asarray(w, dtype=np.float64)
        ok = np.isfinite(x) & (w > 0)
        x, ys, w = x[ok], ys[:, ok], w[ok]
        if not len(x):
            return
        self.n += len(x)
        if self.points is not None:
            self.points = self.points + [(x, ys)] if self.n <= self.keep else None
        b = np.clip((x * (NBINS / self.xmax)).astype(np.int64), 0, NBINS - 1)
        order = np.argsort(b, kind="stable")  # the rows come nearly sorted: cheap
        b, x, ys, w = b[order], x[order], ys[:, order], w[order]
        starts = np.flatnonzero(np.r_[True, b[1:] != b[:-1]])
        ends = np.r_[starts[1:], len(b)] - 1
        at = b[starts]
        self.weight[at] += np.add.reduceat(w, starts)
        safe = np.where(np.isfinite(ys), ys, 0.0)
        self.sum[:, at] += np.add.reduceat(safe * w, starts, axis=1)
        lo = np.where(np.isfinite(ys), ys, np.inf)
        hi = np.where(np.isfinite(ys), ys, -np.inf)
        self.min[:, at] = np.minimum(self.min[:, at], np.minimum.reduceat(lo, starts, axis=1))
        self.max[:, at] = np.maximum(self.max[:, at], np.maximum.reduceat(hi, starts, axis=1))
        self.last[:, at] = ys[:, ends]
        self.last_x[at] = x[ends]

    def raw(self):
        """x and the y rows of every point, or None when there were more than `keep`."""
        np = self.np
        if self.points is None:
            return None
        if not self.points:
            return np.zeros(0), np.zeros((len(self.sum), 0))
        return np.concatenate([p[0] for p in self.points]), np.concatenate([p[1] for p in self.points], axis=1)

    def bins(self):
        """The bins with points: their centres, weighted means, min, max, last values and their x."""
        np = self.np
        has = self.weight > 0
        centre = (np.arange(NBINS)[has] + 0.5) * (self.xmax / NBINS)
        mean = self.sum[:, has] / self.weight[has]
        lo, hi = self.min[:, has], self.max[:, has]
        return centre, mean, np.where(np.isfinite(lo), lo, np.nan), np.where(np.isfinite(hi), hi, np.nan), \
            self.last[:, has], self.last_x[has]


def mean100(np, values, tail):
    """The mean of the last 100 values after each one, continuing from the previous
    chunk's last 99 values (`tail`, updated in place)."""
    v = np.concatenate([tail[0], values])
    c = np.concatenate([[0.0], np.cumsum(v)])
    k = len(tail[0])
    i = np.arange(k + 1, len(v) + 1)
    lo = np.maximum(i - 100, 0)
    out = (c[i] - c[lo]) / (i - lo)
    tail[0] = v[-99:]
    return out


def check_run(path):
    """Checks the run directory's files without reading them through; returns their headers."""
    if not os.path.isdir(path):
        raise BadInput(f"'{path}' is not a run directory (no such directory)")
    episodes, metrics = os.path.join(path, "episodes.csv"), os.path.join(path, "metrics.csv")
    if not os.path.isfile(episodes) and not os.path.isfile(metrics):
        raise BadInput(f"'{path}' is not a run directory (no episodes.csv or metrics.csv; asyncrl train writes them)")
    run = {"dir": path, "name": os.path.basename(os.path.normpath(os.path.abspath(path))),
           "episodes_header": [], "metrics_header": [], "eval_header": []}
    if os.path.isfile(episodes):
        header = read_header(episodes)  # empty with runtime.episode_log none
        if header and header[:len(EPISODES_HEADER)] != EPISODES_HEADER:
            raise BadInput(f"'{episodes}' is not an asyncrl episodes.csv (header {','.join(header)})")
        run["episodes_header"] = header
    if os.path.isfile(metrics):
        header = read_header(metrics)
        if header and not {"wall_s", "global_steps"} <= set(header):
            raise BadInput(f"'{metrics}' is not an asyncrl metrics.csv (header {','.join(header)})")
        run["metrics_header"] = header
    ev = os.path.join(path, "eval.csv")
    if os.path.isfile(ev):
        run["eval_header"] = read_header(ev)
    run["eval_json"] = read_json(os.path.join(path, "eval.json"))
    run["summary"] = read_json(os.path.join(path, "summary.json"))
    run["config"] = read_config(os.path.join(path, "config.yaml"))
    return run


def x_range(path, header, summary):
    """The largest env steps and wall seconds of a file's rows: its last row (the rows come
    nearly in order) or the run's totals, whichever is larger."""
    steps = number(summary.get("global_steps")) or 0.0
    wall = number(summary.get("wall_s")) or 0.0
    row = last_row(path, len(header)) if header else None
    if row is not None:
        steps = max(steps, number(row[header.index("global_steps")]) or 0.0)
        wall = max(wall, number(row[header.index("wall_s")]) or 0.0)
    return {"global_steps": steps * 1.0001 or 1.0, "wall_s": wall * 1.0001 or 1.0}


def load_metrics(np, run):
    """metrics.csv, streamed: per column a Series against env steps (steps_per_s against wall
    time) and, where the interval_* columns exist, the return statistics per interval."""
    header = run["metrics_header"]
    run.update(metrics={}, metric_rows=0, interval_returns=None, metrics_mean100=None, metrics_episodes=0)
    if not header:
        return
    path = os.path.join(run["dir"], "metrics.csv")
    xr = x_range(path, header, run["summary"])
    numeric = [n for n in header if n not in ("wall_s", "global_steps")]
    series = {n: Series(np, xr["wall_s" if n == "steps_per_s" else "global_steps"], 1, MAX_METRIC_ROWS)
              for n in numeric if n not in NOT_PLOTTED}
    exact = all(c in header for c in INTERVAL_COLUMNS)
    # the return statistics: weight = the interval's episodes; y = mean, min, max, p10, p90, mean_return_100
    ret = {k: Series(np, xr[k], 6, MAX_DOTS) for k in ("global_steps", "wall_s")} if exact else None
    # without them, mean_return_100 alone (for runs whose episodes.csv is empty)
    m100 = {k: Series(np, xr[k], 1, MAX_DOTS) for k in ("global_steps", "wall_s")}
    names = ["wall_s", "global_steps"] + numeric
    last_episodes = 0.0
    for cols in stream_rows(path, header, names):
        c = dict(zip(names, (np.array(v) for v in cols)))
        run["metric_rows"] += len(c["wall_s"])
        for n, s in series.items():
            s.add(c["wall_s" if n == "steps_per_s" else "global_steps"], c[n][None, :])
        if "episodes" in c and len(c["episodes"]):
            last_episodes = max(last_episodes, float(np.nanmax(c["episodes"])))
        if "mean_return_100" in c:
            for k in m100:
                m100[k].add(c[k], c["mean_return_100"][None, :], None if "episodes" not in c else (c["episodes"] > 0))
        if ret:
            ys = np.vstack([c["interval_return_mean"], c["interval_return_min"], c["interval_return_max"],
                            c["interval_return_p10"], c["interval_return_p90"], c["mean_return_100"]])
            for k in ret:
                ret[k].add(c[k], ys, np.nan_to_num(c["interval_episodes"]))
    run["metrics"], run["interval_returns"], run["metrics_mean100"] = series, ret, m100
    run["metrics_episodes"] = int(sum(ret["global_steps"].weight)) if ret else int(last_episodes)


def load_episodes(np, run):
    """episodes.csv, streamed (when the exact interval columns are missing, or to draw every
    episode of a short run): returns with the running mean of the last 100, binned."""
    header = run["episodes_header"]
    run["episodes"] = None
    if not header:
        return
    path = os.path.join(run["dir"], "episodes.csv")
    exact = run["interval_returns"] is not None
    if exact and run["metrics_episodes"] > MAX_DOTS:
        return  # too many to draw one by one: metrics.csv's exact figures it is
    xr = x_range(path, header, run["summary"])
    # y = return, mean of the last 100 in file order
    s = {k: Series(np, xr[k], 2, MAX_DOTS) for k in ("global_steps", "wall_s")}
    tail = [np.zeros(0)]
    limit = MAX_DOTS + 1 if exact else None
    for wall, steps, ret in stream_rows(path, header, ["wall_s", "global_steps", "return"], limit):
        r = np.array(ret)
        ys = np.vstack([r, mean100(np, r, tail)])
        s["global_steps"].add(np.array(steps), ys)
        s["wall_s"].add(np.array(wall), ys)
    n = s["global_steps"].n
    if exact and (n > MAX_DOTS or n < run["metrics_episodes"]):
        return  # a sample of the episodes, or too many: metrics.csv's exact figures it is
    run["episodes"] = s


def load_eval(np, run):
    header = run["eval_header"]
    run["eval"] = None
    if not header or not {"global_steps", "wall_s", "mean_return", "std_return"} <= set(header):
        return
    path = os.path.join(run["dir"], "eval.csv")
    xr = x_range(path, header, run["summary"])
    names = ["global_steps", "wall_s", "mean_return", "std_return"] + (["episodes"] if "episodes" in header else [])
    s = {k: Series(np, xr[k], 3, MAX_EVAL_ROWS) for k in ("global_steps", "wall_s")}
    for cols in stream_rows(path, header, names):
        c = dict(zip(names, (np.array(v) for v in cols)))
        ys = np.vstack([c["mean_return"], c["std_return"], c.get("episodes", np.full(len(c["mean_return"]), np.nan))])
        for k in s:
            s[k].add(c[k], ys)
    run["eval"] = s if s["global_steps"].n else None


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


def varies(np, s):
    """Whether a Series has more than one distinct finite value."""
    has = s.weight > 0
    if not has.any():
        return False
    lo, hi = s.min[0, has], s.max[0, has]
    lo, hi = lo[np.isfinite(lo)], hi[np.isfinite(hi)]
    return len(lo) > 0 and (lo.min() < hi.max()) and s.n > 1


def any_finite(np, s):
    return bool(np.isfinite(s.min[0, s.weight > 0]).any())


def sorted_by(np, x, y):
    order = np.argsort(x, kind="stable")
    return x[order], y[order]


def draw_returns(np, ax, run, xkey, colour, overlay):
    """One run's episode returns in a return panel; returns the episodes it shows."""
    label = run["name"] if overlay else None
    ep = run["episodes"]
    raw = ep[xkey].raw() if ep else None
    if raw is not None and ep[xkey].n:
        # every episode: the figure of a short run
        x, y = sorted_by(np, raw[0], raw[1][0])
        c = np.cumsum(np.r_[0.0, y])
        i = np.arange(1, len(y) + 1)
        lo = np.maximum(i - 100, 0)
        ax.plot(x, y, ".", color=colour, alpha=0.3, ms=4, mew=0, label=None if overlay else "episodes")
        ax.plot(x, (c[i] - c[lo]) / (i - lo), "-", color=colour, lw=1.8, label=label or "mean of the last 100")
        return len(y)
    if ep and ep[xkey].n:
        # per bin, streamed from episodes.csv (a run from before the interval columns)
        centre, mean, lo, hi, last, last_x = ep[xkey].bins()
        width = ep[xkey].xmax / NBINS
        ax.fill_between(centre, lo[0], hi[0], color=colour, alpha=0.15, lw=0, step="mid",
                        label=None if overlay else "min-max per bin")
        ax.plot(centre, mean[0], "-", color=colour, lw=0.8, alpha=0.7,
                label=None if overlay else f"mean per bin ({bin_width(width, xkey)})")
        ax.plot(last_x, last[1], "-", color=colour, lw=1.8, label=label or "mean of the last 100")
        return ep[xkey].n
    iv = run.get("interval_returns")
    if iv and iv[xkey].n:
        # per bin, from metrics.csv's exact statistics of every episode of each log interval
        s = iv[xkey]
        centre, mean, lo, hi, last, last_x = s.bins()
        width = s.xmax / NBINS
        per_interval = int((s.weight > 0).sum()) == s.n  # one log interval per bin
        ax.fill_between(centre, lo[1], hi[2], color=colour, alpha=0.12, lw=0, step="mid",
                        label=None if overlay else "min-max per bin")
        ax.fill_between(centre, mean[3], mean[4], color=colour, alpha=0.25, lw=0, step="mid",
                        label=None if overlay else ("p10-p90 per log interval" if per_interval else
                                                    "p10-p90 (per log interval, mean over the bin)"))
        ax.plot(centre, mean[0], "-", color=colour, lw=0.8, alpha=0.8,
                label=None if overlay else f"mean per bin ({bin_width(width, xkey)})")
        ax.plot(last_x, last[5], "-", color=colour, lw=1.8, label=label or "mean of the last 100")
        return int(s.weight.sum())
    m = run.get("metrics_mean100")
    if m and m[xkey].n:
        # no episodes logged (runtime.episode_log none): metrics.csv's mean of the last 100
        _, _, _, _, last, last_x = m[xkey].bins()
        ax.plot(last_x, last[0], "-", color=colour, lw=1.8, label=label or "mean of the last 100")
        return run.get("metrics_episodes", 0)
    return 0


def bin_width(width, xkey):
    return f"{width:,.0f} env steps" if xkey == "global_steps" else f"{width:.3g} s"


def draw(np, runs, out_path, plt, only=None):
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    overlay = len(runs) > 1
    columns = []
    for run in runs:
        for name in run["metrics_header"]:
            s = run["metrics"].get(name)
            if s is None or name in columns or (only is not None and name not in only):
                continue
            # the losses and entropy even from a single row (a run of a few seconds)
            if varies(np, s) or (name in FIRST and any_finite(np, s)):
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
        shown = 0
        for r, run in enumerate(runs):
            colour = colours[r % len(colours)]
            shown += draw_returns(np, ax, run, xkey, colour, overlay)
            ev = run["eval"]
            if ev:
                raw = ev[xkey].raw()
                if raw is not None:
                    ex, (em, es, en) = raw[0], raw[1]
                else:  # more evaluations than fit: the last of each bin
                    _, _, _, _, (em, es, en), ex = ev[xkey].bins()
                ax.errorbar(ex, em, yerr=es, fmt="o", ms=4, color=colour, ecolor=colour, elinewidth=1, capsize=2,
                            mec="black", mew=0.5,
                            label=None if overlay else f"eval during training: mean +- std of "
                                                       f"{int(np.nan_to_num(en[-1]))} episodes")
            ej = run["eval_json"]
            ex = number(ej.get("global_steps" if p == 0 else "train_wall_s"))
            em = number(ej.get("mean_return"))
            if ex is not None and em is not None:
                ax.errorbar([ex], [em], yerr=[number(ej.get("std_return")) or 0.0], fmt="D", ms=6, color=colour,
                            mec="black", capsize=3,
                            label=None if overlay else f"asyncrl eval: {int(ej.get('episodes', 0))} episodes")
        if p == 0:
            episodes_total = shown
        target = target_of(runs[0])
        if target is not None:
            # a target far beyond the returns (--target-return 1e9: run for the time) is
            # named, not drawn: it would squash the curves into a line
            low, high = ax.get_ylim()
            drawn = shown == 0 or low - 10 * (high - low) <= target <= high + 10 * (high - low)
            ax.axhline(target, color="gray", ls="--", lw=1,
                       label=f"target {target:g}" + ("" if drawn else " (off the scale)"))
            if not drawn:
                ax.set_ylim(low, high)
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
        for r, run in enumerate(runs):
            s = run["metrics"].get(name)
            if s is None or not s.n:
                continue
            colour = colours[r % len(colours)]
            raw = s.raw()
            if raw is not None:
                few = s.n <= 20  # a short run: mark every logged row
                ax.plot(raw[0], raw[1][0], "o-" if few else "-", ms=3, color=colour, lw=1.2,
                        label=run["name"] if overlay else None)
            else:
                centre, mean, lo, hi, _, _ = s.bins()
                ax.fill_between(centre, lo[0], hi[0], color=colour, alpha=0.15, lw=0, step="mid")
                ax.plot(centre, mean[0], "-", color=colour, lw=1.2, label=run["name"] if overlay else None)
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
    try:
        fig.savefig(tmp, dpi=90)
        os.replace(tmp, out_path)
    except OSError as e:
        try:
            os.remove(tmp)
        except OSError:
            pass
        if e.errno not in (errno.ENOSPC, errno.EFBIG, errno.EIO, errno.EDQUOT):
            raise  # a path that cannot be written at all (--out in a missing folder): bad input
        # a full disk or a file size limit: nothing left under either name, one line, exit 3
        # (asyncrl turns it into the run's I/O error, exit 1)
        print(f"cannot write '{out_path}': {os.strerror(e.errno)}", file=sys.stderr)
        sys.exit(EXIT_WRITE_FAILED)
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
        runs = [check_run(d) for d in a.run_dirs]
        if only:
            known = {name for run in runs for name in run["metrics_header"]}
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
    missing = matplotlib_or_reexec()
    if missing:
        print(missing, file=sys.stderr)
        return 1
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    try:
        for run in runs:
            load_metrics(np, run)
            load_episodes(np, run)
            load_eval(np, run)
    except OSError as e:
        print(f"plot_run.py: cannot read {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    out = a.out or os.path.join(a.run_dirs[0], "curves.png")
    try:
        panels, episodes = draw(np, runs, out, plt, only)
    except OSError as e:
        print(f"plot_run.py: cannot write '{out}': {e.strerror}", file=sys.stderr)
        return 2
    print(f"curves: {out} ({panels} panels, {episodes} episodes, {len(runs)} run{'s' if len(runs) > 1 else ''})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
