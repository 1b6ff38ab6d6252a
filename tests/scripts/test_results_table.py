"""scripts/results_table.py (the issue-22 learning table) with a stand-in for `asyncrl train`
that writes what a finished run leaves (summary.json, metrics.csv) at once, so these tests
take seconds: the cells it runs and keeps, the overrides of the DQN columns, and the rerun of
a seed whose config was edited."""
import json
import os
import shutil
import stat
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TABLE = os.path.join(ROOT, "scripts", "results_table.py")

# `asyncrl train CONFIG --seed S --max-seconds X --run-dir DIR --quiet [--set K=V]...`: seed s
# solves at (s + 1) * 1000 steps; the command line goes to FAKE_TRAIN_LOG
FAKE_TRAIN = r"""#!/usr/bin/env python3
import json, os, sys
argv = sys.argv[1:]
if argv[0] == "eval":  # `eval RUN_DIR --episodes N --seed 0 --quiet --json FILE`: seed s's policy returns 100 (s + 1)
    with open(os.environ["FAKE_TRAIN_LOG"] + ".eval", "a") as f:
        f.write(json.dumps(argv) + "\n")
    seed = int(argv[1].rsplit("-seed", 1)[1])
    json.dump({"mean_return": 100.0 * (seed + 1), "std_return": 1.5, "episodes": int(argv[argv.index("--episodes") + 1]),
               "global_steps": (seed + 1) * 1000}, open(argv[argv.index("--json") + 1], "w"))
    sys.exit(0)
with open(os.environ["FAKE_TRAIN_LOG"], "a") as f:
    f.write(json.dumps(argv) + "\n")
if argv[0] == "resume":  # `resume RUN_DIR --quiet`: it needs the checkpoint an interrupted run left
    run_dir = argv[1]
    assert os.listdir(os.path.join(run_dir, "checkpoints")), "resume without a checkpoint"
    seed = int(run_dir.rsplit("-seed", 1)[1])
else:
    seed = int(argv[argv.index("--seed") + 1])
    run_dir = argv[argv.index("--run-dir") + 1]
    os.makedirs(run_dir)
    if str(seed) == os.environ.get("FAKE_INTERRUPT_SEED"):
        # SIGINT/SIGTERM halfway: a checkpoint, summary.json with stop_reason "signal", exit 130
        os.makedirs(os.path.join(run_dir, "checkpoints"))
        open(os.path.join(run_dir, "checkpoints", "ckpt-500.bin"), "w").write("x")
        json.dump({"solved": False, "stop_reason": "signal", "global_steps": 500, "wall_s": 1.0, "threads": 16},
                  open(os.path.join(run_dir, "summary.json"), "w"))
        sys.exit(130)
with open(os.path.join(run_dir, "metrics.csv"), "w") as f:
    f.write("wall_s,global_steps,mean_return_100\n1.0,500,100.0\n2.0,%d,480.0\n" % ((seed + 1) * 1000))
json.dump({"solved": True, "solved_at_s": 2.0 * (seed + 1), "solved_at_steps": (seed + 1) * 1000,
           "final_mean_return_100": 480.0, "global_steps": (seed + 1) * 1000, "wall_s": 2.0 * (seed + 1),
           "threads": 16, "stop_reason": "target_return"}, open(os.path.join(run_dir, "summary.json"), "w"))
"""


@pytest.fixture
def work(tmp_path):
    configs = tmp_path / "configs"
    configs.mkdir()
    for name in ("cartpole_a3c.yaml", "cartpole_dqn.yaml"):
        shutil.copy(os.path.join(ROOT, "configs", name), configs / name)
    fake = tmp_path / "fake_asyncrl"
    fake.write_text(FAKE_TRAIN)
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    return tmp_path


def table(work, *args, env_extra=None):
    env = dict(os.environ, ASYNCRL_BIN=str(work / "fake_asyncrl"), FAKE_TRAIN_LOG=str(work / "train.log"),
               **(env_extra or {}))
    return subprocess.run([sys.executable, TABLE, "--out", str(work / "out"), "--doc", str(work / "R.md"),
                           "--configs", str(work / "configs"), *args], env=env, capture_output=True, text=True)


def trained(work):
    try:
        return [json.loads(l) for l in (work / "train.log").read_text().splitlines()]
    except FileNotFoundError:
        return []


def cell(work, col):
    for line in (work / "R.md").read_text().split("## CartPole-v1\n", 1)[1].splitlines():
        if line.startswith(f"| {col} |"):
            return line
    raise AssertionError(f"no CartPole-v1 row for {col}")


def test_each_seed_runs_once_and_a_rerun_keeps_it(work):
    r = table(work, "--only", "CartPole-v1/a3c$", "--seeds", "2")
    assert r.returncode == 0, r.stderr
    assert [a[a.index("--seed") + 1] for a in trained(work)] == ["0", "1"]
    # steps to solve 1000 and 2000: median 1.50k (fmt_num); seconds 2 and 4: median 3.0
    assert cell(work, "a3c").startswith("| a3c | **2/2**; 3.0 s, 1500 steps; greedy eval of the final checkpoint "
                                        "(100 episodes): 100.0 / 200.0; 16 thr; `configs/cartpole_a3c.yaml`")
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "2").returncode == 0
    assert len(trained(work)) == 2, "a finished seed was trained again"
    lines = [json.loads(l) for l in (work / "out" / "cells.jsonl").read_text().splitlines()]
    assert len(lines) == 2 and all(len(l["config_sha256"]) == 64 for l in lines)


def test_the_prioritized_column_sets_every_switch_it_names(work):
    assert table(work, "--only", "CartPole-v1/prioritized", "--seeds", "1").returncode == 0
    (argv,) = trained(work)
    sets = [argv[i + 1] for i, a in enumerate(argv) if a == "--set"]
    assert sets == ["dqn.target=double", "dqn.dueling=true", "dqn.n_step=3", "dqn.prioritized=true"]
    assert argv[1] == str(work / "configs" / "cartpole_dqn.yaml")


def test_a_seed_of_an_edited_config_runs_again_and_is_marked_until_then(work):
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "1").returncode == 0
    with open(work / "configs" / "cartpole_a3c.yaml", "a") as f:
        f.write("# edited\n")
    assert table(work, "--render-only", "--seeds", "1").returncode == 0
    assert "\u2020 (1 of the seeds ran an earlier version of the config" in cell(work, "a3c")
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "1").returncode == 0
    assert len(trained(work)) == 2, "the seed of the edited config was not run again"
    assert "\u2020" not in cell(work, "a3c") and cell(work, "a3c").startswith("| a3c | **1/1**")
    # a line from before the hash was recorded counts as the current config's
    path = work / "out" / "cells.jsonl"
    old = [json.loads(l) for l in path.read_text().splitlines()]
    for l in old:
        del l["config_sha256"]
    path.write_text("".join(json.dumps(l) + "\n" for l in old))
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "1").returncode == 0
    assert len(trained(work)) == 2


def test_an_interrupted_seed_writes_no_line_and_resumes_from_its_checkpoint(work):
    r = table(work, "--only", "CartPole-v1/a3c$", "--seeds", "3", env_extra={"FAKE_INTERRUPT_SEED": "1"})
    assert r.returncode == 130, (r.stdout, r.stderr)
    assert "interrupted (exit 130)" in r.stdout
    path = work / "out" / "cells.jsonl"
    assert [json.loads(l)["seed"] for l in path.read_text().splitlines()] == [0], "the interrupted seed was counted"
    assert [a[0] for a in trained(work)] == ["train", "train"], "the table went on past the interruption"
    # the next table run goes on from seed 1's checkpoint instead of training it again
    r = table(work, "--only", "CartPole-v1/a3c$", "--seeds", "3")
    assert r.returncode == 0, r.stderr
    run_dir = str(work / "out" / "runs" / "cartpole_v1" / "a3c-seed1")
    assert trained(work)[2:] == [["resume", run_dir, "--quiet"], trained(work)[3]]
    assert trained(work)[3][0] == "train" and trained(work)[3][trained(work)[3].index("--seed") + 1] == "2"
    lines = [json.loads(l) for l in path.read_text().splitlines()]
    assert [(l["seed"], l["solved"], l["stop_reason"]) for l in lines] == [
        (0, True, "target_return"), (1, True, "target_return"), (2, True, "target_return")]
    # a run that finished but whose line was lost (killed between the two) is recorded, not rerun
    path.write_text("".join(json.dumps(l) + "\n" for l in lines if l["seed"] != 1))
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "3").returncode == 0
    assert len(trained(work)) == 4, "a finished run was trained again"
    assert sorted(json.loads(l)["seed"] for l in path.read_text().splitlines()) == [0, 1, 2]
    # an interrupted run of an earlier version of the config starts again from scratch
    (work / "out" / "cells.jsonl").write_text("")
    shutil.rmtree(work / "out" / "runs" / "cartpole_v1" / "a3c-seed0")
    r = table(work, "--only", "CartPole-v1/a3c$", "--seeds", "1", env_extra={"FAKE_INTERRUPT_SEED": "0"})
    assert r.returncode == 130
    with open(work / "configs" / "cartpole_a3c.yaml", "a") as f:
        f.write("# edited\n")
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "1").returncode == 0
    assert [a[0] for a in trained(work)[4:]] == ["train", "train"]


def evals(work):
    try:
        return [json.loads(l) for l in (work / "train.log.eval").read_text().splitlines()]
    except FileNotFoundError:
        return []


def test_each_seed_line_records_a_greedy_eval_of_its_final_checkpoint(work):
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "2", "--eval-episodes", "7").returncode == 0
    lines = [json.loads(l) for l in (work / "out" / "cells.jsonl").read_text().splitlines()]
    assert [(l["seed"], l["eval_mean"], l["eval_episodes"]) for l in lines] == [(0, 100.0, 7), (1, 200.0, 7)]
    assert [a[:2] for a in evals(work)] == [["eval", str(work / "out" / "runs" / "cartpole_v1" / f"a3c-seed{s}")]
                                            for s in (0, 1)]
    assert all(a[a.index("--seed") + 1] == "0" for a in evals(work)), "not the fixed eval seed"
    assert "greedy eval of the final checkpoint (7 episodes): 100.0 / 200.0;" in cell(work, "a3c")


def test_eval_only_adds_the_evals_of_finished_seeds_without_training(work):
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "2", "--eval-episodes", "0").returncode == 0
    assert evals(work) == [] and "greedy eval" not in cell(work, "a3c")
    r = table(work, "--only", "CartPole-v1/a3c$", "--seeds", "2", "--eval-only")
    assert r.returncode == 0, r.stderr
    assert len(trained(work)) == 2, "--eval-only trained"
    assert len(evals(work)) == 2
    assert "greedy eval of the final checkpoint (100 episodes): 100.0 / 200.0;" in cell(work, "a3c")
    assert cell(work, "a3c").startswith("| a3c | **2/2**;"), "the eval lines counted as more seeds"
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "2", "--eval-only").returncode == 0
    assert len(evals(work)) == 2, "a seed with an eval was evaluated again"


@pytest.mark.parametrize("args, message", [
    (["--seeds", "0"], "--seeds must be >= 1"),
    (["--eval-episodes", "-1"], "--eval-episodes must be >= 0"),
    (["--eval-only", "--eval-episodes", "0"], "--eval-episodes must be >= 0"),
    (["--only", "("], "--only"),
    (["--configs", "/nonexistent"], "no folder"),
])
def test_bad_arguments_are_one_line_exit_2(work, args, message):
    r = table(work, *args)
    assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert trained(work) == []


def test_left_to_run_counts_the_missing_seeds_of_a_partly_run_cell(work):
    def left():
        return [l for l in (work / "R.md").read_text().splitlines() if l.startswith("**Left to run:**")][0]
    assert table(work, "--render-only", "--seeds", "3").returncode == 0
    before = left()
    assert "with some of their seeds" not in before
    assert table(work, "--only", "CartPole-v1/a3c$", "--seeds", "1").returncode == 0
    assert table(work, "--render-only", "--seeds", "3").returncode == 0
    assert "(1 of them with some of their seeds)" in left()
    n_before = int(before.split("**Left to run:** ")[1].split(" ")[0])
    assert int(left().split("**Left to run:** ")[1].split(" ")[0]) == n_before
