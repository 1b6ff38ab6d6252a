#!/usr/bin/env python3
"""The results table: every algorithm on every environment over seeds (docs/RESULTS.md).

    scripts/results_table.py [--seeds N] [--max-seconds S] [--only PATTERN] [--out DIR]
                             [--doc FILE] [--render-only] [--dry-run] [--long] [--redo]
                             [--configs DIR] [--eval-episodes N] [--eval-only]

(`scripts/bench_learning.sh --table ...` runs this.) Each cell (env row, algorithm column)
is a shipped config in configs/ plus the `--set` overrides that make the column's variant
of it, or "n/a" with the reason. For every cell matching --only (a regular expression on
"ROW/COLUMN", e.g. 'CartPole-v1/' or '/dqn$') and every seed 0..N-1 not yet in
DIR/cells.jsonl, it trains once (`asyncrl train CONFIG --seed S --max-seconds S' --quiet`,
S' = the smaller of --max-seconds and the cell's own budget) and appends one JSON line:

    {"row", "col", "seed", "config", "config_sha256", "overrides", "max_seconds", "solved", "solved_at_s",
     "solved_at_steps", "final_mean100", "best_mean100", "global_steps", "wall_s",
     "threads", "date", "machine", "eval_mean", "eval_std", "eval_episodes", "eval_checkpoint_steps"}

(the eval_* fields: `asyncrl eval RUN_DIR --episodes N --seed 0`, greedy, on the seed's final
checkpoint, N = --eval-episodes, default 100, 0 for none; --eval-only adds them, without
training, to the seeds that have a run directory and none yet), so an interrupted table resumes where it stopped (delete a line, or the file, to redo); a
seed whose newest line ran another version of its config (config_sha256) runs again. A seed
whose run was interrupted (a signal: the trainer checkpoints and exits 130; or a kill) writes
no line, and the table stops; the next run of the table goes on from that seed's newest
checkpoint with `asyncrl resume` (DIR/runs/.../SEED.cell.json records the config version,
overrides and budget it was started with; runtime.max_seconds counts the whole run across
the sessions), so a 2-hour CarRacing seed can span several sittings. A run that ended but
whose line was not written is recorded without training again.
Then it writes the table from every line of cells.jsonl: per cell, seeds solved / seeds
run, the median wall seconds and env steps to the threshold over the solved seeds, the
threads and the config; unsolved seeds add their best mean100; a cell with no line says
"not run yet" with the CPU time it needs (seeds x budget x 2 cores). Run directories:
DIR/runs/ROW_SLUG/COLUMN_SLUG-seedS (the folder names plot_run.py's legend shows).
ASYNCRL_BIN=path runs another asyncrl binary (default ./build/asyncrl). Exit status 0,
2 for bad arguments.
"""
import argparse
import csv
import datetime
import hashlib
import json
import math
import os
import platform
import re
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIGS = os.path.join(ROOT, "configs")  # --configs: where "configs/<name>.yaml" is read from

LONG_S = 1800  # rows with a longer budget per seed run only with --long
# rows: (name, config prefix, budget seconds per seed, discrete actions)
ROWS = [
    ("CartPole-v1", "cartpole", 120, True),
    ("Acrobot-v1", "acrobot", 300, True),
    ("MountainCar-v0", "mountaincar", 600, True),
    ("LunarLander-v3", "lunarlander", 600, True),
    ("LunarLanderContinuous-v3", "lunarlandercontinuous", 900, False),
    ("CartPole-v1 (pixels)", "cartpole_pixels", 1800, True),
    ("CarRacing-v3 (pixels)", "carracing", 7200, True),
]

# the DQN columns: the shipped dqn config with the variant's switches set explicitly, also
# in the "prioritized" column (most shipped dqn configs are Double + dueling + 3-step +
# prioritized already, but not all: LunarLander's has no prioritized replay, CarRacing's is
# one-step Double DQN)
PLAIN = ["dqn.dueling=false", "dqn.prioritized=false", "dqn.n_step=1"]
RAINBOWISH = ["dqn.target=double", "dqn.dueling=true", "dqn.n_step=3", "dqn.prioritized=true"]
# columns: (name, slug, config suffix, overrides, needs discrete actions)
COLS = [
    ("a3c", "a3c", "a3c", [], False),
    ("a3c + LSTM", "a3c_lstm", "a3c", ["model.lstm=128"], False),
    ("acer", "acer", "acer", [], True),
    ("dqn", "dqn", "dqn", ["dqn.target=max"] + PLAIN, True),
    ("double dqn", "double_dqn", "dqn", ["dqn.target=double"] + PLAIN, True),
    ("dueling double dqn", "dueling_double_dqn", "dqn",
     ["dqn.target=double", "dqn.dueling=true", "dqn.prioritized=false", "dqn.n_step=1"], True),
    ("prioritized (+ dueling double 3-step)", "prioritized", "dqn", RAINBOWISH, True),
    ("async one-step Q", "onestep_q", "nstepq", ["dqn.n_step=1"], True),
    ("async n-step Q", "nstep_q", "nstepq", [], True),
    ("async one-step Sarsa", "onestep_sarsa", "nstepq", ["dqn.n_step=1", "dqn.target=sarsa"], True),
    ("reinforce + baseline", "reinforce", "reinforce", [], False),
    ("reinforce, no baseline", "reinforce_nobaseline", "reinforce_nobaseline", [], False),
]

# cells that cannot be run, with the reason
NA = {}
for row, _, _, discrete in ROWS:
    if not discrete:
        for col, _, _, _, needs_discrete in COLS:
            if needs_discrete:
                NA[(row, col)] = ("n/a: " + ("ACER here is the discrete ACER of Wang et al. 2017"
                                             if col == "acer" else "Q-learning needs discrete actions")
                                  + " (LunarLanderContinuous has a Box(2) action)")

NOTES = {
    "CarRacing-v3 (pixels)": (
        "CarRacing needs ~2 h per seed on 2 cores (issue 22 item 5): not run in the session that "
        "built this table. The best so far is A3C, configs/carracing_a3c.yaml, 30 min per seed: "
        "mean100 720.3 / 765.5 / 760.0 at 1800 s (best mean100 767.7 / 811.5 / 799.4), 0/3 "
        "reaching Gymnasium's 900 (docs/BENCHMARKS.md, \"CarRacing from pixels\")."),
}


# what is known of a cell from before this table, shown while it has no line of its own
PRIOR = {
    ("CarRacing-v3 (pixels)", "a3c"): "earlier 30-min runs (not this table's 2 h): 0/3, mean100 720.3 / 765.5 / "
                                      "760.0 at 1800 s, 16 thr, docs/BENCHMARKS.md",
    ("MountainCar-v0", "async n-step Q"): "probes of 60-120 s with ez-greedy, 16 thr, seed 0 (not 3 seeds, so no "
                                          "config is shipped): best mean100 -138 at 41M steps, the MountainCar "
                                          "notes below",
}


def slug(text):
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")


def cell_plan(row, prefix, col, suffix, overrides):
    # a column's own config for this env (e.g. configs/acrobot_a3c_lstm.yaml, tuned for the
    # LSTM) replaces the base config and the column's overrides
    own = f"configs/{prefix}_{slug(col)}.yaml"
    if slug(col) != suffix and os.path.exists(config_file(own)):
        return own, [], True
    config = f"configs/{prefix}_{suffix}.yaml"
    return config, overrides, os.path.exists(config_file(config))


def config_file(config):
    # "configs/x.yaml" (as the table names it) -> the file under --configs
    return os.path.join(CONFIGS, os.path.basename(config))


def config_sha256(config):
    try:
        with open(config_file(config), "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()
    except OSError:
        return None


def current(rec):
    # a line of the config as it is now; lines from before the hash was recorded count as current
    sha = rec.get("config_sha256")
    return sha is None or sha == config_sha256(rec["config"])


def machine():
    model = ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {model or platform.processor()}"


def best_mean100(run_dir):
    best = -math.inf
    try:
        with open(os.path.join(run_dir, "metrics.csv")) as f:
            for r in csv.DictReader(f):
                try:
                    v = float(r["mean_return_100"])
                except (KeyError, ValueError):
                    continue
                if not math.isnan(v):
                    best = max(best, v)
    except OSError:
        pass
    return None if best == -math.inf else best


def load(path):
    cells = []
    if os.path.exists(path):
        for line in open(path):
            line = line.strip()
            if line:
                try:
                    cells.append(json.loads(line))
                except json.JSONDecodeError:
                    pass  # a line cut off by a kill: that seed runs again
    return cells


# stop reasons of a run that ended on its own (a diverged one, "nonfinite", is a result too)
FINISHED = ("max_seconds", "max_steps", "target_return", "nonfinite", "error")


def run_state(run_dir, marker):
    """What is left of an earlier try of this seed: "fresh" (nothing usable: train from the
    start), "resume" (a checkpoint of the same cell and config version, the run interrupted:
    `asyncrl resume` goes on from it, runtime.max_seconds counting the whole run) or
    "finished" (the run ended on its own, its line not written: record it)."""
    try:
        with open(run_dir + ".cell.json") as f:
            if json.load(f) != marker:
                return "fresh"
    except (OSError, ValueError):
        return "fresh"
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            if json.load(f).get("stop_reason") in FINISHED:
                return "finished"
    except (OSError, ValueError):
        pass
    ckpt = os.path.join(run_dir, "checkpoints")
    return "resume" if os.path.isdir(ckpt) and os.listdir(ckpt) else "fresh"


def run_cell(args, row, prefix, budget, col, cslug, config, overrides, seed, out):
    run_dir = os.path.join(out, "runs", slug(row), f"{cslug}-seed{seed}")
    seconds = min(args.max_seconds, budget) if args.max_seconds else budget
    sha = config_sha256(config)  # of the file this run reads
    marker = {"config": config, "config_sha256": sha, "overrides": overrides, "seed": seed, "max_seconds": seconds}
    state = run_state(run_dir, marker)
    binary = os.environ.get("ASYNCRL_BIN", os.path.join(ROOT, "build", "asyncrl"))
    if state == "fresh":
        if os.path.exists(run_dir):
            subprocess.run(["rm", "-rf", run_dir], check=True)
        cmd = [binary, "train", config_file(config), "--seed", str(seed), "--max-seconds", str(seconds),
               "--run-dir", run_dir, "--quiet"]
        for o in overrides:
            cmd += ["--set", o]
    else:
        # the run directory's config.yaml holds the seed, the overrides and the budget
        cmd = [binary, "resume", run_dir, "--quiet"]
    verb = {"fresh": "", "resume": "resuming its checkpoint: ", "finished": "finished earlier, recording it: "}[state]
    print(f"[{datetime.datetime.utcnow():%H:%M:%S}] {row} / {col} seed {seed}: {verb}{' '.join(cmd[1:])}", flush=True)
    os.makedirs(os.path.dirname(run_dir), exist_ok=True)
    with open(run_dir + ".cell.json.tmp", "w") as f:
        json.dump(marker, f)
    os.replace(run_dir + ".cell.json.tmp", run_dir + ".cell.json")
    # no curves.png / report.md per seed (a matplotlib start costs tens of seconds on a
    # loaded machine): `asyncrl report RUN_DIR` draws them afterwards
    env = dict(os.environ, ASYNCRL_PYTHON="/bin/true")
    if state != "finished":
        with open(run_dir + ".log", "a" if state == "resume" else "w") as log:
            rc = subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=env).returncode
        if rc in (130, 143) or rc < 0:
            # stopped by a signal (the run checkpointed): no line; the next table run resumes it
            print(f"  interrupted (exit {rc}); run the table again to resume {run_dir}", flush=True)
            sys.exit(130)
    summary = os.path.join(run_dir, "summary.json")
    if not os.path.exists(summary):
        print(f"  no summary.json (see {run_dir}.log)", flush=True)
        return None
    j = json.load(open(summary))
    if j.get("stop_reason") == "signal":
        print(f"  the run was interrupted: no line; run the table again to resume {run_dir}", flush=True)
        return None
    rec = {"row": row, "col": col, "seed": seed, "config": config, "config_sha256": sha, "overrides": overrides,
           "max_seconds": seconds, "solved": bool(j["solved"]), "solved_at_s": j.get("solved_at_s"),
           "solved_at_steps": j.get("solved_at_steps"), "final_mean100": j.get("final_mean_return_100"),
           "best_mean100": best_mean100(run_dir), "global_steps": j.get("global_steps"),
           "wall_s": j.get("wall_s"), "threads": j.get("threads"), "stop_reason": j.get("stop_reason"),
           "date": f"{datetime.datetime.utcnow():%Y-%m-%d %H:%M} UTC", "machine": machine()}
    if args.eval_episodes > 0:
        rec.update(greedy_eval(run_dir, args.eval_episodes))
    print(f"  solved {rec['solved']} at {rec['solved_at_s']} s, {rec['solved_at_steps']} steps; "
          f"best mean100 {rec['best_mean100']}"
          + (f"; greedy eval {rec['eval_mean']:.1f}" if rec.get("eval_mean") is not None else ""), flush=True)
    return rec


def greedy_eval(run_dir, episodes):
    """`asyncrl eval RUN_DIR --episodes N --seed 0` (greedy, the run's newest checkpoint: where a
    solved run stopped, or the end of an unsolved one): the eval_* fields of a cell line, {}
    when there is no checkpoint to play."""
    out = run_dir + ".eval.json"
    cmd = [os.environ.get("ASYNCRL_BIN", os.path.join(ROOT, "build", "asyncrl")), "eval", run_dir,
           "--episodes", str(episodes), "--seed", "0", "--quiet", "--json", out]
    with open(run_dir + ".eval.log", "w") as log:
        rc = subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT).returncode
    if rc != 0 or not os.path.exists(out):
        print(f"  no greedy eval (exit {rc}, see {run_dir}.eval.log)", flush=True)
        return {}
    j = json.load(open(out))
    return {"eval_mean": j["mean_return"], "eval_std": j["std_return"], "eval_episodes": j["episodes"],
            "eval_checkpoint_steps": j.get("global_steps")}


def fmt_num(v):
    if v is None:
        return "?"
    if v >= 1e6:
        return f"{v / 1e6:.2f}M"
    if v >= 1e4:
        return f"{v / 1e3:.0f}k"
    return f"{v:.0f}"


def render_cell(recs, seeds, budget, config, overrides, exists):
    cfg = f"`{config}`" + (" " + " ".join(f"`{o}`" for o in overrides) if overrides else "")
    if not recs:
        need = seeds * budget * 2 / 60
        if not exists:
            return f"not run yet: no config yet ({cfg} to be tuned); ~{need:.0f} CPU-min for {seeds} seeds"
        return f"not run yet: needs ~{need:.0f} CPU-min ({seeds} x {budget} s x 2 cores); {cfg}"
    solved = [r for r in recs if r["solved"]]
    threads = sorted({r["threads"] for r in recs})
    parts = [f"**{len(solved)}/{len(recs)}**"]
    stale = [r for r in recs if not current(r)]
    if stale:
        parts[0] += (f" \u2020 ({len(stale)} of the seeds ran an earlier version of the config: "
                     "run the table again to replace them)")
    if solved:
        parts.append(f"{statistics.median(r['solved_at_s'] for r in solved):.1f} s, "
                     f"{fmt_num(statistics.median(r['solved_at_steps'] for r in solved))} steps")
    unsolved = [r for r in recs if not r["solved"]]
    if unsolved:
        bests = ", ".join((f"{r['best_mean100']:.1f}" if r["best_mean100"] is not None else "?") +
                          f" ({fmt_num(r['global_steps'])} steps)" for r in unsolved)
        parts.append(f"unsolved within {max(r['max_seconds'] for r in unsolved):.0f} s or the config's "
                     f"max_steps: best mean100 {bests}")
    evals = [r for r in recs if r.get("eval_mean") is not None]
    if evals:
        parts.append(f"greedy eval of the final checkpoint ({evals[0]['eval_episodes']} episodes): "
                     + " / ".join(f"{r['eval_mean']:.1f}" for r in sorted(evals, key=lambda r: r["seed"]))
                     + (f" (seeds {', '.join(str(r['seed']) for r in sorted(evals, key=lambda r: r['seed']))})"
                        if len(evals) < len(recs) else ""))
    parts.append(f"{'/'.join(str(t) for t in threads)} thr")
    parts.append(cfg)
    return "; ".join(parts)


def render(cells, seeds, doc):
    by = {}
    for r in cells:
        by.setdefault((r["row"], r["col"]), {})[r["seed"]] = r  # the newest line of a seed wins
    dates = sorted(r["date"] for r in cells)
    machines = sorted({r["machine"] for r in cells})
    lines = [
        "# Results: every algorithm on every environment",
        "",
        "Generated by `scripts/bench_learning.sh --table` (scripts/results_table.py) from",
        "`out/results/cells.jsonl`; do not edit by hand. Each cell: **seeds solved / seeds run**",
        "(solved: the mean return of the last 100 episodes reached the env's threshold, CartPole",
        "475, Acrobot -100, MountainCar -110, LunarLander 200, CarRacing 900); the median wall",
        "seconds and env steps to the threshold over the solved seeds; for unsolved seeds the",
        "best mean100 within the cell's time budget; the worker threads; the shipped config and",
        "the `--set` overrides that make the column's variant. Env steps of pixel envs are agent",
        "steps (4 frames each), and so are those of configs with `env.vector_action_repeat` (the",
        "MountainCar configs other than DQN's: 4 env steps each). Then, per seed, the mean return",
        "of the greedy policy of its final checkpoint (where a solved run stopped) over 100",
        "episodes on the fixed eval seeds (`asyncrl eval RUN_DIR --episodes 100 --seed 0`): what",
        "the policy is worth at that moment, not the training episodes' window.",
        "",
        f"Runs: {dates[0] if dates else '-'} to {dates[-1] if dates else '-'}, on "
        f"{'; '.join(machines) or '-'}, a machine **shared with other engineers' builds and runs**: "
        "the seconds are upper bounds of what an idle 2-core machine gives, the env steps are",
        "what to compare.",
        "",
        "Regenerate (resumable: finished seeds are kept in out/results/cells.jsonl; the lines behind",
        "this page are committed as docs/RESULTS_cells.jsonl: copy it there to continue this table;",
        "an interrupted seed goes on from its newest checkpoint, so a 2-hour seed can span sittings):",
        "",
        "```",
        "scripts/bench_learning.sh --table                              # every runnable cell, 3 seeds",
        "scripts/bench_learning.sh --table --only 'CartPole-v1/' --max-seconds 120",
        "scripts/bench_learning.sh --table --render-only                # the table from cells.jsonl",
        "```",
        "",
        "The DQN columns use each env's shipped DQN config with the variant's switches set",
        "explicitly (the \"prioritized\" column: Double + dueling + 3-step + prioritized replay;",
        "then those switched off one by one); `dqn` is then Nature DQN with that config's",
        "replay, optimiser and exploration. Each line records the sha256 of the config it ran: a",
        "seed whose config has been edited since is run again (\u2020 marks such seeds until then).",
        "",
    ]
    # what is left: the CPU time of the seeds without a line, by whether the cell's config exists
    left = {True: [0, 0.0], False: [0, 0.0]}
    partial = 0  # cells with some of their seeds
    for row, prefix, budget, _ in ROWS:
        for col, cslug, suffix, overrides, _ in COLS:
            if (row, col) in NA:
                continue
            missing = seeds - len([s for s in by.get((row, col), {}) if s < seeds])
            if missing <= 0:
                continue
            partial += missing < seeds
            exists = cell_plan(row, prefix, col, suffix, overrides)[2]
            left[exists][0] += 1
            left[exists][1] += missing * budget * 2 / 60
    lines += [
        f"**Left to run:** {left[True][0]} cells with a shipped config"
        + (f" ({partial} of them with some of their seeds)" if partial else "")
        + f", ~{left[True][1] / 60:.0f} CPU-hours "
        f"at their budgets ({seeds} seeds each, 2 cores); {left[False][0]} cells without a config yet "
        f"(to be written and tuned), ~{left[False][1] / 60:.0f} CPU-hours at the same budgets before any tuning.",
        "",
    ]
    for row, prefix, budget, _ in ROWS:
        lines.append(f"## {row}")
        lines.append("")
        lines.append("| algorithm | result |")
        lines.append("| --- | --- |")
        for col, cslug, suffix, overrides, _ in COLS:
            if (row, col) in NA:
                text = NA[(row, col)]
            else:
                config, ov, exists = cell_plan(row, prefix, col, suffix, overrides)
                recs = [by[(row, col)][s] for s in sorted(by.get((row, col), {}))]
                text = render_cell(recs, seeds, budget, config, ov, exists)
                if not recs and (row, col) in PRIOR:
                    text += "; " + PRIOR[(row, col)]
            lines.append(f"| {col} | {text} |")
        lines.append("")
        if row in NOTES:
            lines.append(NOTES[row])
            lines.append("")
    extra = os.path.join(ROOT, "docs", "RESULTS_NOTES.md")
    if os.path.exists(extra):
        lines.append(open(extra).read().rstrip())
        lines.append("")
    tmp = doc + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines))
    os.replace(tmp, doc)
    print(f"wrote {doc}")


def main():
    global CONFIGS
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--max-seconds", type=float, default=0, help="per seed; 0: each row's own budget")
    ap.add_argument("--only", default="", help="regular expression on ROW/COLUMN")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "results"))
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "RESULTS.md"))
    ap.add_argument("--render-only", action="store_true")
    ap.add_argument("--long", action="store_true", help=f"also the rows whose budget exceeds {LONG_S} s (CarRacing)")
    ap.add_argument("--dry-run", action="store_true", help="list the runs it would do")
    ap.add_argument("--redo", action="store_true", help="run the --only cells again even if done (newest line wins)")
    ap.add_argument("--configs", default=os.path.join(ROOT, "configs"), help="the folder of the configs (default: the repository's)")
    ap.add_argument("--eval-episodes", type=int, default=100,
                    help="greedy episodes of `asyncrl eval` on each seed's final checkpoint (0: none)")
    ap.add_argument("--eval-only", action="store_true",
                    help="no training: evaluate the --only cells' seeds that have a run directory and no eval yet")
    args = ap.parse_args()
    CONFIGS = os.path.abspath(args.configs)
    if not os.path.isdir(CONFIGS):
        print(f"results_table.py: --configs: no folder '{args.configs}'", file=sys.stderr)
        return 2
    if args.seeds < 1:
        print("results_table.py: --seeds must be >= 1", file=sys.stderr)
        return 2
    if args.eval_episodes < 0 or (args.eval_only and args.eval_episodes == 0):
        print("results_table.py: --eval-episodes must be >= 0 (>= 1 with --eval-only)", file=sys.stderr)
        return 2
    try:
        only = re.compile(args.only)
    except re.error as e:
        print(f"results_table.py: --only: {e}", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "cells.jsonl")
    cells = load(path)
    newest = {}
    for r in cells:
        newest[(r["row"], r["col"], r["seed"])] = r
    # a seed is done when its newest line ran the config as it is now: an edited config's
    # cells run again
    done = {k for k, r in newest.items() if current(r)}
    if args.eval_only and not args.render_only:
        for (row, col, seed), r in sorted(newest.items()):
            if r.get("eval_mean") is not None or not current(r) or not only.search(f"{row}/{col}"):
                continue
            cslug = next(c for name, c, _, _, _ in COLS if name == col)
            run_dir = os.path.join(args.out, "runs", slug(row), f"{cslug}-seed{seed}")
            if not os.path.isdir(run_dir):
                continue
            print(f"[{datetime.datetime.utcnow():%H:%M:%S}] {row} / {col} seed {seed}: greedy eval of {run_dir}",
                  flush=True)
            ev = greedy_eval(run_dir, args.eval_episodes)
            if ev:
                rec = dict(r, **ev)  # the same line with its eval: the newest line wins
                with open(path, "a") as f:
                    f.write(json.dumps(rec) + "\n")
                cells.append(rec)
                print(f"  greedy eval {ev['eval_mean']:.1f} +- {ev['eval_std']:.1f}", flush=True)
    elif not args.render_only:
        for row, prefix, budget, _ in ROWS:
            for col, cslug, suffix, overrides, _ in COLS:
                if (row, col) in NA or not only.search(f"{row}/{col}") or (budget > LONG_S and not args.long):
                    continue
                config, ov, exists = cell_plan(row, prefix, col, suffix, overrides)
                if not exists:
                    continue
                for seed in range(args.seeds):
                    if (row, col, seed) in done and not args.redo:
                        continue
                    if args.dry_run:
                        print(f"would run {row} / {col} seed {seed}: {config} {' '.join(ov)}")
                        continue
                    rec = run_cell(args, row, prefix, budget, col, cslug, config, ov, seed, args.out)
                    if rec:
                        with open(path, "a") as f:
                            f.write(json.dumps(rec) + "\n")
                        cells.append(rec)
    if not args.dry_run:
        render(cells, args.seeds, args.doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
