"""asyncrl.train / resume / evaluate: the CLI's run directory, callbacks, signals, errors."""

import csv
import json
import os
import signal
import threading

import pytest

import asyncrl
from pytrain_runs import CARTPOLE_A3C, cli_error, solved_cartpole  # noqa: F401 (a fixture)

# a short CartPole run: a few thousand steps on 2 threads, no report
SHORT = {"runtime": {"threads": 2, "max_steps": 20000, "log_every_s": 0.2}}


def metrics_rows(run_dir):
    with open(os.path.join(run_dir, "metrics.csv"), newline="") as f:
        return list(csv.DictReader(f))


def test_train_writes_the_cli_run_directory_and_returns_its_summary(solved_cartpole):
    run_dir = solved_cartpole["run_dir"]
    for name in ("config.yaml", "metrics.csv", "episodes.csv", "summary.json", "checkpoints/latest"):
        assert os.path.exists(os.path.join(run_dir, name)), name
    with open(os.path.join(run_dir, "summary.json")) as f:
        on_disk = json.load(f)
    assert {k: v for k, v in solved_cartpole.items() if k != "run_dir"}.keys() == on_disk.keys()
    assert solved_cartpole["params_sha256"] == on_disk["params_sha256"]
    assert solved_cartpole["stop_reason"] == "target_return"
    assert solved_cartpole["final_mean_return_100"] >= 475
    assert solved_cartpole["threads"] == 2


def test_dict_config_and_dotted_or_nested_overrides_resolve_alike(tmp_path):
    a = asyncrl.train({"algo": "a3c", "a3c": {"t_max": 7}}, run_dir=tmp_path / "a", console="quiet", report=False,
                      **{"runtime.threads": 1, "runtime.max_steps": 500, "runtime.seed": 3})
    b = asyncrl.train(None, run_dir=tmp_path / "b", console="quiet", report=False,
                      a3c={"t_max": 7}, runtime={"threads": 1, "max_steps": 500, "seed": 3})
    ya = (tmp_path / "a" / "config.yaml").read_text()
    yb = (tmp_path / "b" / "config.yaml").read_text()
    assert ya == yb and "t_max: 7" in ya
    # one thread, one seed: the same run bit for bit
    assert a["params_sha256"] == b["params_sha256"]


def test_callback_runs_on_the_calling_thread_once_per_interval_and_false_stops(tmp_path):
    rows, threads = [], set()

    def callback(row):
        rows.append(row)
        threads.add(threading.get_ident())
        return len(rows) < 3

    s = asyncrl.train(CARTPOLE_A3C, run_dir=tmp_path / "run", console="quiet", report=False, callback=callback,
                      runtime={"threads": 2, "max_steps": 10**9, "log_every_s": 0.2, "target_return": 1e9})
    assert s["stop_reason"] == "callback"
    assert len(rows) == 3
    assert threads == {threading.get_ident()}
    assert isinstance(rows[0]["global_steps"], int) and isinstance(rows[0]["mean_return_100"], float)
    assert [r["global_steps"] for r in rows] == sorted(r["global_steps"] for r in rows)
    # the rows are metrics.csv's (the final row is written after the stop)
    on_disk = metrics_rows(str(tmp_path / "run"))
    assert [int(r["global_steps"]) for r in on_disk[:3]] == [r["global_steps"] for r in rows]
    assert os.path.exists(tmp_path / "run" / "checkpoints" / "latest")


def test_an_exception_in_the_callback_stops_the_run_and_is_raised(tmp_path):
    def callback(row):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        asyncrl.train(CARTPOLE_A3C, run_dir=tmp_path / "run", console="quiet", report=False, callback=callback,
                      runtime={"threads": 2, "max_steps": 10**9, "log_every_s": 0.2, "target_return": 1e9})
    with open(tmp_path / "run" / "summary.json") as f:
        assert json.load(f)["stop_reason"] == "callback"


@pytest.mark.parametrize("callback", [None, lambda row: None], ids=["no callback", "callback"])
def test_sigint_writes_a_checkpoint_raises_keyboard_interrupt_and_restores_the_handler(tmp_path, callback):
    before = signal.getsignal(signal.SIGINT)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt, match="asyncrl.resume"):
        asyncrl.train(CARTPOLE_A3C, run_dir=tmp_path / "run", console="quiet", report=False, callback=callback,
                      runtime={"threads": 2, "max_steps": 10**9, "target_return": 1e9, "log_every_s": 0.2})
    timer.join()
    assert signal.getsignal(signal.SIGINT) is before
    with open(tmp_path / "run" / "summary.json") as f:
        summary = json.load(f)
    assert summary["stop_reason"] == "signal"
    assert os.path.isfile(summary["last_checkpoint"])


def test_resume_continues_the_run_from_its_checkpoint(tmp_path):
    run_dir = tmp_path / "run"
    first = asyncrl.train(CARTPOLE_A3C, run_dir=run_dir, console="quiet", report=False, **SHORT)
    assert first["stop_reason"] == "max_steps" and not first["resumed"]
    rows_before = len(metrics_rows(str(run_dir)))
    second = asyncrl.resume(run_dir, console="quiet", report=False, **{"runtime.max_steps": 40000})
    assert second["resumed"] and second["stop_reason"] == "max_steps"
    assert second["global_steps"] >= 40000 > first["global_steps"]
    assert len(metrics_rows(str(run_dir))) > rows_before
    with pytest.raises(ValueError, match="cannot change on resume"):
        asyncrl.resume(run_dir, a3c={"t_max": 5})


def test_evaluate_plays_the_newest_checkpoint_and_writes_eval_json(solved_cartpole):
    run_dir = solved_cartpole["run_dir"]
    e = asyncrl.evaluate(run_dir, episodes=10)
    assert e["episodes"] == 10 and len(e["returns"]) == 10
    assert e["mean_return"] >= 475
    with open(os.path.join(run_dir, "eval.json")) as f:
        assert json.load(f) == e
    random = asyncrl.evaluate(run_dir, episodes=10, policy="random")
    assert random["mean_return"] < 100
    with pytest.raises(ValueError, match="greedy, sample or random"):
        asyncrl.evaluate(run_dir, policy="best")
    with pytest.raises(ValueError, match="does not exist"):
        asyncrl.evaluate(os.path.join(run_dir, "no-such-dir"))


def test_a_bad_config_key_is_a_value_error_with_the_clis_message(tmp_path):
    bad_yaml = tmp_path / "bad.yaml"
    bad_yaml.write_text("algo: a3c\na3c:\n  tmax: 5\n")
    expected = cli_error("train", str(bad_yaml), "--run-dir", str(tmp_path / "cli"))
    with pytest.raises(ValueError) as e:
        asyncrl.train(bad_yaml, run_dir=tmp_path / "py")
    assert str(e.value) == expected
    assert "did you mean a3c.t_max?" in expected
    # a dict's keys are applied as --set
    expected = cli_error("train", CARTPOLE_A3C, "--set", "a3c.tmax=5", "--run-dir", str(tmp_path / "cli"))
    with pytest.raises(ValueError) as e:
        asyncrl.train(CARTPOLE_A3C, run_dir=tmp_path / "py", a3c={"tmax": 5})
    assert str(e.value) == expected
    assert not (tmp_path / "py").exists() and not (tmp_path / "cli").exists()


def test_bad_input_is_a_value_error_and_leaves_no_run_directory(tmp_path):
    with pytest.raises(ValueError, match="runtime.threads"):
        asyncrl.train(CARTPOLE_A3C, run_dir=tmp_path / "run", **{"runtime.threads": 0})
    with pytest.raises(ValueError, match="did you mean CartPole-v1"):
        asyncrl.train({"env": {"id": "CartPole-v9"}}, run_dir=tmp_path / "run")
    with pytest.raises(ValueError, match="console"):
        asyncrl.train(CARTPOLE_A3C, run_dir=tmp_path / "run", console="loud")
    assert not (tmp_path / "run").exists()
    with pytest.raises(TypeError):
        asyncrl.train(42)


def test_the_installed_package_trains_evaluates_and_loads_a_policy(tmp_path):
    """The acceptance check: the documented install (cmake --install ... --component python)
    into a clean prefix, then one /usr/bin/python3 -c that trains CartPole, evaluates the run
    and plays its policy."""
    import re
    import shutil
    import subprocess
    import sys

    build = os.environ.get("ASYNCRL_BUILD_DIR", os.path.join(os.path.dirname(CARTPOLE_A3C), "..", "build"))
    cache = os.path.join(build, "CMakeCache.txt")
    m = re.search(r"^ASYNCRL_PYTHON_INSTALL_DIR:[A-Z]+=(.*)$", open(cache).read(), re.M) if os.path.exists(
        cache) else None
    if shutil.which("cmake") is None or m is None:
        pytest.skip("needs cmake and a configured build with ASYNCRL_WITH_PYTHON")
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", build, "--component", "python", "--prefix", str(prefix)], check=True,
                   capture_output=True, text=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONPATH"] = str(prefix / m.group(1))
    # A second seed when the first run's greedy policy is not at 475: "solved" is the window of
    # 100 training episodes, and at a million steps a second A3C's parameters can move on from
    # the policy that played them (2 of 30 runs of this command scored 305 and 415 greedily,
    # 2 of 40 runs of this test 12 and 362; 2026-12-25). This test is about the installed
    # package, docs/RESULTS.md about how often a run's final policy is good.
    code = (
        "import asyncrl\n"
        "for seed in (1, 2):\n"
        f"    s = asyncrl.train({CARTPOLE_A3C!r}, run_dir=f'run{{seed}}', console='quiet', report=False,\n"
        "                      runtime={'threads': 2, 'seed': seed, 'max_seconds': 40})\n"
        "    e = asyncrl.evaluate(f'run{seed}', episodes=5)\n"
        "    if e['mean_return'] >= 475: break\n"
        "policy = asyncrl.load_policy(f'run{seed}')\n"
        "env = asyncrl.make('CartPole-v1'); obs, _ = env.reset(seed=0); total = 0.0\n"
        "while True:\n"
        "    obs, r, terminated, truncated, _ = env.step(policy(obs)); total += r\n"
        "    if terminated or truncated: break\n"
        "print(asyncrl.__file__, s['solved'], e['mean_return'], total)\n"
    )
    out = subprocess.run([sys.executable, "-s", "-c", code], cwd=tmp_path, env=env, check=True, capture_output=True,
                         text=True, timeout=120).stdout.split()
    assert out[0].startswith(str(prefix)), out
    assert out[1] == "True" and float(out[2]) >= 475 and float(out[3]) >= 475, out
