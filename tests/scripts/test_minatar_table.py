"""scripts/bench_minatar.sh and scripts/minatar_table.py: the MinAtar learning table is resumable
across sessions and machines (the committed records), counts only runs of the configs as shipped,
and never runs a finished cell again. The trainer is a fake (ASYNCRL_BIN) that writes the
summary.json a finished run leaves, so these tests take seconds."""
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BENCH = os.path.join(ROOT, "scripts", "bench_minatar.sh")
TABLE = os.path.join(ROOT, "scripts", "minatar_table.py")
GAMES = ["asterix", "breakout", "freeway", "seaquest", "spaceinvaders"]

FAKE_TRAIN = r"""#!/usr/bin/env python3
# a stand-in for `asyncrl train CONFIG --seed S ... --run-dir DIR`: a finished run's summary
import json, os, signal, sys, time
args = sys.argv[1:]
assert args[0] in ("train", "resume"), args
with open(os.environ["FAKE_TRAIN_LOG"], "a") as f:
    f.write(" ".join(args) + "\n")
if args[0] == "resume":  # `resume RUN_DIR --quiet`: finishes the interrupted run from its checkpoint
    run_dir = args[1]
    assert os.listdir(os.path.join(run_dir, "checkpoints")), "resume without a checkpoint"
    seed = int(run_dir.rsplit("_s", 1)[1])
    json.dump({"stop_reason": "max_steps", "final_mean_return_100": 7.0, "wall_s": 300.0, "global_steps": 5000000,
               "steps_per_s": 16666.0, "threads": 16, "resumed": True},
              open(os.path.join(run_dir, "summary.json"), "w"))
    sys.exit(0)
run_dir = args[args.index("--run-dir") + 1]
seed = int(args[args.index("--seed") + 1])
threads = 16 if "threads: 16" in open(args[1]).read() else 1  # the config's runtime.threads
if os.environ.get("FAKE_TRAIN_HANG"):  # runs until SIGINT, then leaves an interrupted run's summary
    got = []
    signal.signal(signal.SIGINT, lambda *_: got.append(1))
    os.makedirs(run_dir)
    open(os.environ["FAKE_TRAIN_HANG"], "w").write("started")
    deadline = time.time() + 60
    while not got and time.time() < deadline:
        time.sleep(0.05)
    json.dump({"stop_reason": "signal" if got else "timeout"}, open(os.path.join(run_dir, "summary.json"), "w"))
    sys.exit(130)
if os.environ.get("FAKE_TRAIN_FAIL") == str(seed):
    os.makedirs(run_dir)
    if os.environ.get("FAKE_TRAIN_CKPT"):  # interrupted after its first checkpoint
        os.makedirs(os.path.join(run_dir, "checkpoints"))
        open(os.path.join(run_dir, "checkpoints", "ckpt-1000.bin"), "w").write("x")
    json.dump({"stop_reason": "signal", "final_mean_return_100": 99.0}, open(os.path.join(run_dir, "summary.json"), "w"))
    sys.exit(130)
os.makedirs(run_dir)
summary = {"stop_reason": "max_steps", "final_mean_return_100": 10.0 * (seed + 1), "best_mean_return_100": 11.0 * (seed + 1),
           "wall_s": 120.0 + seed, "global_steps": 5000000, "steps_per_s": 41666.0, "threads": threads,
           "git_commit": "fake"}
json.dump(summary, open(os.path.join(run_dir, "summary.json"), "w"))
"""


@pytest.fixture
def work(tmp_path):
    configs = tmp_path / "configs"
    configs.mkdir()
    for g in GAMES:
        for a in ("a3c", "acer", "dqn"):
            (configs / f"minatar_{g}_{a}.yaml").write_text(f"algo: {a}\nenv:\n  id: MinAtar/{g}-v0\n")
        (configs / f"minatar_{g}_dqn16.yaml").write_text(f"algo: dqn\nenv:\n  id: MinAtar/{g}-v0\n"
                                                         "runtime:\n  threads: 16\n")
    fake = tmp_path / "fake_asyncrl"
    fake.write_text(FAKE_TRAIN)
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    (tmp_path / "docs").mkdir()
    return tmp_path


def bench(work, *args, fail_seed=None, checkpointed=False):
    env = dict(os.environ, ASYNCRL_BIN=str(work / "fake_asyncrl"), FAKE_TRAIN_LOG=str(work / "train.log"))
    if fail_seed is not None:
        env["FAKE_TRAIN_FAIL"] = str(fail_seed)
    if checkpointed:
        env["FAKE_TRAIN_CKPT"] = "1"
    return subprocess.run(["bash", BENCH, "--out", str(work / "out"), "--doc", str(work / "docs" / "T.md"),
                           "--configs", str(work / "configs"), *args], env=env, capture_output=True, text=True)


def trained(work):
    try:
        return (work / "train.log").read_text().splitlines()
    except FileNotFoundError:
        return []


def row(work, game):
    for line in (work / "docs" / "T.md").read_text().splitlines():
        if line.startswith(f"| {game} |"):
            return [c.strip() for c in line.strip("|").split("|")]
    raise AssertionError(f"no row for {game}")


def records(work):
    return [json.loads(l) for l in (work / "docs" / "MINATAR_runs.jsonl").read_text().splitlines()]


def test_median_and_range_over_seeds_and_records_survive_a_fresh_checkout(work):
    r = bench(work, "--games", "breakout", "--algos", "a3c", "--seeds", "0,1,2")
    assert r.returncode == 0, r.stderr
    assert len(trained(work)) == 3
    # finals 10, 20, 30: median 20, range 10-30
    assert row(work, "Breakout")[1].startswith("**>** **20.0** (10.0-30.0), seed(s) 0,1,2; 5M frames in 2.0 min")
    assert len(records(work)) == 3
    # a fresh checkout: no run directories, only the committed records; nothing is trained again
    shutil.rmtree(work / "out")
    r = bench(work, "--games", "breakout", "--algos", "a3c", "--seeds", "0,1,2")
    assert r.returncode == 0, r.stderr
    assert len(trained(work)) == 3, "a cell held by a record was trained again"
    assert "kept (" in r.stdout
    assert row(work, "Breakout")[1].startswith("**>** **20.0** (10.0-30.0)")


def test_a_run_of_an_edited_config_is_kept_in_the_records_but_not_counted_and_is_run_again(work):
    assert bench(work, "--games", "freeway", "--algos", "acer", "--seeds", "0").returncode == 0
    assert len(trained(work)) == 1
    cfg = work / "configs" / "minatar_freeway_acer.yaml"
    cfg.write_text(cfg.read_text() + "optim:\n  rms_eps: 1.0e-8\n")
    r = bench(work, "--table-only")
    assert r.returncode == 0, r.stderr
    assert row(work, "Freeway")[2] == "not run with this config \u2020"
    assert "\u2020 the records also hold runs of another version" in (work / "docs" / "T.md").read_text()
    r = bench(work, "--games", "freeway", "--algos", "acer", "--seeds", "0")
    assert r.returncode == 0, r.stderr
    assert len(trained(work)) == 2, "the run of the edited config was not run again"
    cell = row(work, "Freeway")[2]
    assert cell.startswith("**10.0**, seed(s) 0;") and cell.endswith("\u2020")
    # the old directory is set aside, not deleted
    aside = [n for n in os.listdir(work / "out") if n.startswith("freeway_acer_s0.config-")]
    assert len(aside) == 1 and (work / "out" / aside[0] / "summary.json").exists()
    recs = [r for r in records(work) if r["game"] == "freeway"]
    assert sorted(r["final_mean_return_100"] for r in recs) == [10.0, 10.0] and len({r["config_sha256"] for r in recs}) == 2, \
        "the records keep the run of each config"


def test_an_interrupted_run_is_not_a_cell_and_is_run_again(work):
    r = bench(work, "--games", "seaquest", "--algos", "dqn", "--seeds", "0", fail_seed=0)
    assert r.returncode == 0, r.stderr
    assert "exit 130" in r.stdout
    assert row(work, "Seaquest")[3] == "not run"
    r = bench(work, "--games", "seaquest", "--algos", "dqn", "--seeds", "0")
    assert len(trained(work)) == 2
    assert row(work, "Seaquest")[3].startswith("**10.0**, seed(s) 0; 5M frames")


def test_an_interrupted_run_with_a_checkpoint_is_resumed_not_run_again(work):
    r = bench(work, "--games", "seaquest", "--algos", "dqn", "--seeds", "0", fail_seed=0, checkpointed=True)
    assert r.returncode == 0, r.stderr
    assert row(work, "Seaquest")[3] == "not run"
    r = bench(work, "--games", "seaquest", "--algos", "dqn", "--seeds", "0")
    assert r.returncode == 0, r.stderr
    assert "seaquest dqn seed 0: resuming its checkpoint" in r.stdout
    assert trained(work)[1] == f"resume {work / 'out' / 'seaquest_dqn_s0'} --quiet"
    assert row(work, "Seaquest")[3].startswith("**7.0**, seed(s) 0; 5M frames in 5.0 min")
    assert [x["final_mean_return_100"] for x in records(work)] == [7.0]
    # interrupted again after an edit of the config: its checkpoint is of the old config, so it starts afresh
    assert bench(work, "--games", "seaquest", "--algos", "dqn", "--seeds", "1", fail_seed=1,
                 checkpointed=True).returncode == 0
    cfg = work / "configs" / "minatar_seaquest_dqn.yaml"
    cfg.write_text(cfg.read_text() + "optim:\n  lr: 1.0e-4\n")
    r = bench(work, "--games", "seaquest", "--algos", "dqn", "--seeds", "1")
    assert r.returncode == 0, r.stderr
    assert trained(work)[3].startswith("train ") and len(trained(work)) == 4


def test_sigterm_stops_the_running_trainer_with_sigint_and_starts_no_other_run(work):
    started = work / "started"
    env = dict(os.environ, ASYNCRL_BIN=str(work / "fake_asyncrl"), FAKE_TRAIN_LOG=str(work / "train.log"),
               FAKE_TRAIN_HANG=str(started))
    p = subprocess.Popen(["bash", BENCH, "--out", str(work / "out"), "--doc", str(work / "docs" / "T.md"),
                          "--configs", str(work / "configs"), "--games", "breakout", "--algos", "a3c",
                          "--seeds", "0,1"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 30
    while not started.exists() and time.time() < deadline:
        time.sleep(0.05)
    assert started.exists(), "the fake trainer never started"
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 130, (out, err)
    assert "interrupted" in err
    assert len(trained(work)) == 1, "a second run was started after the signal"
    summary = json.loads((work / "out" / "breakout_a3c_s0" / "summary.json").read_text())
    assert summary["stop_reason"] == "signal", "the trainer did not get SIGINT"
    assert row(work, "Breakout")[1] == "not run"


def test_dqn16_runs_its_own_config_and_a_dqn_edit_leaves_it_counted(work):
    assert bench(work, "--games", "asterix", "--algos", "dqn16", "--seeds", "1").returncode == 0
    (line,) = trained(work)
    assert "minatar_asterix_dqn16.yaml" in line and "--seed 1" in line
    assert row(work, "Asterix")[4].startswith("**>** **20.0**, seed(s) 1;")
    with open(work / "configs" / "minatar_asterix_dqn.yaml", "a") as f:
        f.write("# edited\n")
    assert bench(work, "--games", "asterix", "--algos", "dqn16", "--seeds", "1").returncode == 0
    assert len(trained(work)) == 1, "editing the paper-protocol config ran the dqn16 cell again"
    assert row(work, "Asterix")[4].startswith("**>** **20.0**, seed(s) 1;")


@pytest.mark.parametrize("args, message", [
    (["--games", "pong"], "no "),
    (["--seeds", "x"], "is not a non-negative integer"),
    (["--max-steps", "5e6"], "is not a positive whole number"),
    (["--out"], "needs a value"),
    (["--frobnicate"], "unknown argument"),
    (["--summary", "/nonexistent/README.md"], "has no '<!-- minatar-summary:begin' line"),
])
def test_bad_arguments_are_one_line_exit_2_and_train_nothing(work, args, message):
    r = bench(work, *args)
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert trained(work) == [] and not (work / "docs" / "T.md").exists()


def test_a_corrupt_record_line_is_skipped_with_a_message(work):
    assert bench(work, "--games", "breakout", "--algos", "a3c", "--seeds", "0").returncode == 0
    path = work / "docs" / "MINATAR_runs.jsonl"
    path.write_text(path.read_text() + "{not json\n")
    r = subprocess.run([sys.executable, TABLE, str(work / "out"), str(work / "docs" / "T.md"),
                        "--configs", str(work / "configs")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "MINATAR_runs.jsonl:2: not a run record, skipped" in r.stderr
    assert len(records(work)) == 1


def test_a_run_that_ends_while_another_bench_writes_the_table_is_recorded_with_its_config(work):
    # bench_minatar.sh writes <dir>.sha256 before the run: a table written between the run's
    # summary.json and the copy into the directory (another bench beside it) records the sha
    out = work / "out"
    run = out / "seaquest_acer_s4"
    run.mkdir(parents=True)
    (run / "summary.json").write_text(json.dumps({"stop_reason": "max_steps", "final_mean_return_100": 7.0,
                                                  "wall_s": 60.0, "global_steps": 5000000, "steps_per_s": 1.0}))
    import hashlib
    sha = hashlib.sha256((work / "configs" / "minatar_seaquest_acer.yaml").read_bytes()).hexdigest()
    (out / "seaquest_acer_s4.sha256").write_text(sha + "\n")
    r = subprocess.run([sys.executable, TABLE, str(out), str(work / "docs" / "T.md"), "--configs", str(work / "configs")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    (rec,) = records(work)
    assert rec["config_sha256"] == sha
    assert row(work, "Seaquest")[2].startswith("**7.0**, seed(s) 4;")


PLOT = os.path.join(ROOT, "scripts", "plot_minatar.py")


def fake_run(out, name, sha, rows):
    run = out / name
    run.mkdir(parents=True)
    (run / "shipped_config.sha256").write_text(sha + "\n")
    lines = ["wall_s,global_steps,mean_return_100"] + [f"{i},{s},{r}" for i, (s, r) in enumerate(rows)]
    (run / "metrics.csv").write_text("\n".join(lines) + "\n1.5,99")  # and a cut-off last line


def test_the_curves_figure_draws_only_runs_of_the_shipped_configs(work):
    pytest.importorskip("matplotlib")
    import hashlib
    out = work / "out"
    sha = hashlib.sha256((work / "configs" / "minatar_freeway_a3c.yaml").read_bytes()).hexdigest()
    fake_run(out, "freeway_a3c_s0", sha, [(1e6, 20.0), (5e6, 55.0)])
    fake_run(out, "freeway_dqn16_s2", hashlib.sha256((work / "configs" / "minatar_freeway_dqn16.yaml")
                                                      .read_bytes()).hexdigest(), [(1e6, 5.0)])
    fake_run(out, "breakout_acer_s1", "0" * 64, [(1e6, 3.0)])  # a run of an older config
    dest = work / "docs" / "curves.png"
    r = subprocess.run([sys.executable, PLOT, str(out), "--dest", str(dest), "--configs", str(work / "configs")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "2 runs (freeway_a3c_s0, freeway_dqn16_s2)" in r.stdout
    assert "not drawn (older config): breakout_acer_s1" in r.stdout
    assert dest.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in os.listdir(work / "docs") if p.endswith(".tmp.png")]


def test_the_curves_figure_of_no_shipped_run_is_one_line_exit_2(work):
    (work / "out").mkdir()
    dest = work / "docs" / "curves.png"
    r = subprocess.run([sys.executable, PLOT, str(work / "out"), "--dest", str(dest), "--configs", str(work / "configs")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and not dest.exists()


def test_the_compact_table_goes_between_the_summary_lines_of_each_summary_file(work):
    readme = work / "README.md"
    readme.write_text("# x\nbefore\n<!-- minatar-summary:begin (scripts/minatar_table.py writes this table) -->\n"
                      "stale\n<!-- minatar-summary:end -->\nafter\n")
    r = bench(work, "--games", "breakout,freeway", "--algos", "a3c", "--seeds", "0,1", "--summary", str(readme))
    assert r.returncode == 0, r.stderr
    text = readme.read_text()
    assert text.startswith("# x\nbefore\n<!-- minatar-summary:begin") and text.endswith("<!-- minatar-summary:end -->\nafter\n")
    assert "stale" not in text
    rows = {line.split(" | ")[0].lstrip("| "): line.split(" | ") for line in text.splitlines() if line.startswith("| ")}
    # the fake trainer's seed s ends at 10 (s + 1): median over seeds 0,1 is 15.0; Breakout's paper DQN is ~10
    assert rows["Breakout"][1] == "**>** 15.0 (2)" and rows["Freeway"][1] == "15.0 (2)"
    assert rows["Asterix"][1] == "-" and rows["Breakout"][2] == "-"
    before = readme.read_text()
    assert bench(work, "--table-only", "--summary", str(readme)).returncode == 0
    assert readme.read_text() == before  # nothing new: the same text (its date is the last run's)


def test_the_full_table_is_dated_by_its_last_counted_run_so_a_rerun_changes_no_byte(work):
    assert bench(work, "--games", "breakout", "--algos", "a3c", "--seeds", "0,1").returncode == 0
    doc = work / "docs" / "T.md"
    last = max(r["finished_utc"] for r in records(work))  # e.g. 2026-12-25T05:23Z
    assert f"last counted run finished {last[:10]} {last[11:16]} UTC" in doc.read_text()
    before = doc.read_bytes()
    os.utime(work / "docs" / "MINATAR_runs.jsonl")
    assert bench(work, "--table-only").returncode == 0
    assert doc.read_bytes() == before
