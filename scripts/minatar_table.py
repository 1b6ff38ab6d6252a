#!/usr/bin/env python3
"""The MinAtar learning table (issue 20) from the run directories of scripts/bench_minatar.sh.

    python3 scripts/minatar_table.py OUT_DIR docs/MINATAR_RESULTS.md [--records FILE]
                                     [--configs DIR] [--notes FILE]

One row per game, one column group per algorithm (a3c, acer, dqn = the paper's single-agent
protocol, dqn16 = 16 asynchronous workers): seeds finished, the mean return of the last 100
episodes at the end (median over the seeds, and the range), the wall time to 5M frames (or the
frames reached in the time limit) and steps/s; beside them the published references. Cells
without a finished run say "not run".

Every finished run is also kept as one line of the records file (default: MINATAR_runs.jsonl
beside the table, committed), so the table survives a fresh checkout and can be filled over
several sessions or machines: a run directory wins over a record of the same game, algorithm
, seed and config. A run counts only while its config is the shipped one: each record carries the
sha256 of configs/minatar_<game>_<algo>.yaml as it was when the run started (the run
directory's shipped_config.sha256, written by bench_minatar.sh); a run of an edited config is
kept in the records but left out of its cell, which says so. The notes file (default:
MINATAR_NOTES.md beside the table, hand-written) is appended. Both files are written
atomically (a temporary name, then a rename).
"""
import argparse
import fcntl
import hashlib
import json
import os
import statistics
import sys
from datetime import datetime, timezone

GAMES = [("asterix", "Asterix"), ("breakout", "Breakout"), ("freeway", "Freeway"),
         ("seaquest", "Seaquest"), ("spaceinvaders", "SpaceInvaders")]
ALGOS = [("a3c", "A3C, 16 threads"), ("acer", "ACER, 16 threads"), ("dqn", "DQN, 1 agent (paper)"),
         ("dqn16", "DQN, 16 workers")]
# Young & Tian 2019, read off the README's learning curves at 5M frames (../shared/reference/envs.md 6.1)
PAPER_DQN = {"asterix": 17, "breakout": 10, "freeway": 50, "seaquest": 20, "spaceinvaders": 43}
PAPER_AC = {"asterix": 19, "breakout": 17.5, "freeway": 47, "seaquest": 15.5, "spaceinvaders": 185}
GYMNAX_PPO = {"asterix": 15, "breakout": 28, "freeway": 58, "spaceinvaders": 131}
FIELDS = ("final_mean_return_100", "best_mean_return_100", "wall_s", "global_steps", "steps_per_s",
          "stop_reason", "threads", "git_commit")


def config_path(configs, game, algo):
    return os.path.join(configs, f"minatar_{game}_{algo}.yaml")


def sha256_of(path):
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()
    except OSError:
        return None


def read_run(out, name):
    """The record of one finished run directory, or None."""
    for game, _ in GAMES:
        for algo, _ in ALGOS:
            prefix = f"{game}_{algo}_s"
            if name.startswith(prefix) and name[len(prefix):].isdigit():
                break
        else:
            continue
        break
    else:
        return None
    path = os.path.join(out, name)
    try:
        with open(os.path.join(path, "summary.json")) as f:
            d = json.load(f)
    except (OSError, ValueError):
        return None
    if d.get("stop_reason") not in ("max_steps", "max_seconds"):
        return None  # interrupted or failed: not a cell
    rec = {"game": game, "algo": algo, "seed": int(name[len(prefix):])}
    rec.update({k: d.get(k) for k in FIELDS})
    rec["config_sha256"] = None
    # bench_minatar.sh writes <dir>.sha256 before the run starts and copies it into the
    # directory after: a table written in between (another bench beside this one) sees it
    for sha_file in (os.path.join(path, "shipped_config.sha256"), path + ".sha256"):
        try:
            with open(sha_file) as f:
                rec["config_sha256"] = f.read().split()[0]
            break
        except (OSError, IndexError):
            pass
    rec["finished_utc"] = datetime.fromtimestamp(os.path.getmtime(os.path.join(path, "summary.json")),
                                                 timezone.utc).strftime("%Y-%m-%dT%H:%MZ")
    rec["host"] = os.uname().nodename
    return rec


def load_records(path):
    records = {}
    try:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                line = line.strip()
                if not line:
                    continue
                try:
                    r = json.loads(line)
                    records[(r["game"], r["algo"], int(r["seed"]), r.get("config_sha256") or "")] = r
                except (ValueError, KeyError, TypeError):
                    print(f"minatar_table.py: {path}:{n}: not a run record, skipped", file=sys.stderr)
    except FileNotFoundError:
        pass
    return records


def write_atomically(dest, text):
    tmp = os.path.join(os.path.dirname(dest) or ".", "." + os.path.basename(dest) + ".tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, dest)


def cell(runs, stale):
    if not runs:
        return ("not run with this config \u2020" if stale else "not run"), None
    finals = [r["final_mean_return_100"] for r in runs]
    med = statistics.median(finals)
    if all(r["stop_reason"] == "max_steps" for r in runs):
        when = f"5M frames in {statistics.median(r['wall_s'] for r in runs) / 60:.1f} min"
    else:
        when = (f"{statistics.median(r['global_steps'] for r in runs) / 1e6:.2f}M frames in "
                f"{statistics.median(r['wall_s'] for r in runs) / 60:.0f} min")
    rng = f" ({min(finals):.1f}-{max(finals):.1f})" if len(runs) > 1 else ""
    rate = statistics.median(r["steps_per_s"] for r in runs)
    seeds = ",".join(str(r["seed"]) for r in sorted(runs, key=lambda r: r["seed"]))
    text = f"**{med:.1f}**{rng}, seed(s) {seeds}; {when}; {rate / 1e3:.1f}k steps/s"
    if stale:
        text += " \u2020"
    return text, med


BEGIN = "<!-- minatar-summary:begin (scripts/minatar_table.py writes this table) -->"
END = "<!-- minatar-summary:end -->"


def summary_lines(medians, date):
    """The compact table: one row per game, the median mean100 and the seeds of each algorithm."""
    lines = [f"MinAtar, mean return of the last 100 episodes after 5M frames or 30 minutes on 2 cores, "
             f"median over the seeds (n), configs/minatar_<game>_<algo>.yaml as shipped; **>**: above the "
             f"paper's DQN; the full table with times and ranges: docs/MINATAR_RESULTS.md ({date}).",
             "",
             "| game | " + " | ".join(name for _, name in ALGOS) + " | paper DQN | paper AC(0.8) | gymnax PPO |",
             "| --- | " + " | ".join("---" for _ in ALGOS) + " | --- | --- | --- |"]
    for game, name in GAMES:
        cells = []
        for algo, _ in ALGOS:
            med, n = medians.get((game, algo), (None, 0))
            cells.append("-" if med is None else ("**>** " if med > PAPER_DQN[game] else "") + f"{med:.1f} ({n})")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | ~{PAPER_DQN[game]} | ~{PAPER_AC[game]} | "
                     + (str(GYMNAX_PPO[game]) if game in GYMNAX_PPO else "-") + " |")
    return lines


def write_summary_into(path, lines):
    """Replaces what is between BEGIN and END in path; 1 (and a message) when path lacks them."""
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        print(f"minatar_table.py: --summary-into {path}: {e.strerror}", file=sys.stderr)
        return 1
    b, e = text.find(BEGIN), text.find(END)
    if b < 0 or e < b:
        print(f"minatar_table.py: --summary-into {path}: no '{BEGIN}' ... '{END}' lines to write between",
              file=sys.stderr)
        return 1
    new = text[:b + len(BEGIN)] + "\n" + "\n".join(lines) + "\n" + text[e:]
    if new != text:
        write_atomically(path, new)
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description="The MinAtar learning table (docs/MINATAR_RESULTS.md).")
    ap.add_argument("out", help="the run directories of scripts/bench_minatar.sh")
    ap.add_argument("dest", help="the table to write")
    ap.add_argument("--records", help="the committed run records (default: MINATAR_runs.jsonl beside dest)")
    ap.add_argument("--configs", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "configs"))
    ap.add_argument("--notes", help="hand-written notes appended (default: MINATAR_NOTES.md beside dest)")
    ap.add_argument("--summary-into", action="append", default=[], metavar="FILE",
                    help="also write the compact table (median mean100 and seeds per cell) between the "
                         f"lines {BEGIN} and {END} of FILE (README.md, docs/BENCHMARKS.md); repeatable")
    ap.add_argument("--done", nargs=3, metavar=("GAME", "ALGO", "SEED"),
                    help="write nothing; exit 0 when that cell has a finished run of the shipped config "
                         "(a run directory or a record), 1 otherwise")
    args = ap.parse_args(argv)
    here = os.path.dirname(args.dest) or "."
    records_path = args.records or os.path.join(here, "MINATAR_runs.jsonl")
    notes_path = args.notes or os.path.join(here, "MINATAR_NOTES.md")

    if not args.done:
        # two benches beside each other (different games) share the records: one at a time
        lock = open(records_path + ".lock", "w")
        fcntl.flock(lock, fcntl.LOCK_EX)
    records = load_records(records_path)
    if args.done:
        game, algo, seed = args.done
        sha = sha256_of(config_path(args.configs, game, algo))
        rec = read_run(args.out, f"{game}_{algo}_s{int(seed)}") if os.path.isdir(args.out) else None
        if rec is not None and rec.get("config_sha256") == sha:
            return 0
        return 0 if sha is not None and (game, algo, int(seed), sha) in records else 1
    if os.path.isdir(args.out):
        for name in sorted(os.listdir(args.out)):
            rec = read_run(args.out, name)
            if rec is not None:
                records[(rec["game"], rec["algo"], rec["seed"], rec["config_sha256"] or "")] = rec
    write_atomically(records_path, "".join(json.dumps(records[k], sort_keys=True) + "\n" for k in sorted(records)))

    lines = [
        "# MinAtar learning table (issue 20)",
        "",
        "Generated by `scripts/bench_minatar.sh` (`scripts/minatar_table.py " + args.out + " " + args.dest + "`), "
        + "@LAST_RUN@, from the runs in "
        + f"`{os.path.basename(records_path)}` (host and finishing time in each line). Each cell: the mean "
        "return of the last 100 episodes at the end of the run, median over the seeds that finished (their "
        "range), the seeds, the wall time to 5M frames (or the frames the 30-minute limit allowed) and env "
        "steps/s, on 2 cores. Sticky actions 0.1 and difficulty ramping on (the MinAtar defaults), the full "
        "six actions (`-v0`), the paper's network (`model.torso: minatar_cnn`), "
        "configs/minatar_<game>_<algo>.yaml as shipped (a run of another version of its config is not "
        "counted); dqn16 (configs/minatar_<game>_dqn16.yaml) is the paper's DQN run by 16 asynchronous "
        "workers, each with its own replay, submitting one update every 4 of its env steps (the target "
        "copied every 4,000 env steps: 1,000 updates apart, as in the paper).",
        "",
        "References at 5M frames: the MinAtar paper's DQN and AC(lambda = 0.8), read off its README's "
        "learning curves (30 seeds, 100-episode moving average; approximate, ../shared/reference/envs.md "
        "6.1; Seaquest under the older oxygen rule), and gymnax's published PPO figures. Goal: above the "
        "paper's DQN on every game within 30 minutes on 2 cores; a bold **>** marks a cell above it.",
        "",
        "Regenerate or continue (resumable; finished seeds of the shipped configs are kept):",
        "",
        "```",
        "scripts/bench_minatar.sh                                   # every cell, seeds 0,1,2",
        "scripts/bench_minatar.sh --algos a3c --seeds 1 --games freeway",
        "scripts/bench_minatar.sh --table-only                      # the table from the records",
        "```",
        "",
        "| game | " + " | ".join(name for _, name in ALGOS) + " | paper DQN | paper AC(0.8) | gymnax PPO |",
        "| --- | " + " | ".join("---" for _ in ALGOS) + " | --- | --- | --- |",
    ]
    any_stale = False
    medians, last_run = {}, ""
    for game, name in GAMES:
        cells = []
        for algo, _ in ALGOS:
            sha = sha256_of(config_path(args.configs, game, algo))
            mine = [r for (g, a, _, _), r in records.items() if g == game and a == algo]
            runs = [r for r in mine if sha is not None and r.get("config_sha256") == sha]
            text, med = cell(runs, len(mine) - len(runs))
            any_stale = any_stale or len(mine) > len(runs)
            medians[(game, algo)] = (med, len(runs))
            last_run = max([last_run] + [r.get("finished_utc") or "" for r in runs])
            if med is not None and med > PAPER_DQN[game]:
                text = "**>** " + text
            cells.append(text)
        lines.append(f"| {name} | " + " | ".join(cells) + f" | ~{PAPER_DQN[game]} | ~{PAPER_AC[game]} | "
                     + (str(GYMNAX_PPO[game]) if game in GYMNAX_PPO else "-") + " |")
    # the date is the last counted run's, not now: a rerun that adds nothing changes no byte
    when = (f"last counted run finished {last_run[:10]} {last_run[11:16]} UTC" if last_run
            else "no run counted yet")
    lines[2] = lines[2].replace("@LAST_RUN@", when)
    if any_stale:
        lines += ["", "\u2020 the records also hold runs of another version of this cell's config "
                  f"({os.path.basename(records_path)}), not counted here."]
    lines += ["", "Each run directory (" + args.out + "/<game>_<algo>_s<seed>, on the machine that ran it) "
              "holds curves.png, metrics.csv, episodes.csv and summary.json; the mean100 curves of the runs there "
              "are drawn together in minatar_curves.png beside this file (scripts/plot_minatar.py).", ""]
    try:
        with open(notes_path) as f:
            lines += ["", f.read().rstrip(), ""]
    except FileNotFoundError:
        pass
    write_atomically(args.dest, "\n".join(lines))
    print(f"wrote {args.dest} ({len(records)} runs in {records_path})")
    summary = summary_lines(medians, f"runs to {last_run[:10]}" if last_run else "no run yet")
    return max([0] + [write_summary_into(path, summary) for path in args.summary_into])


if __name__ == "__main__":
    sys.exit(main())
