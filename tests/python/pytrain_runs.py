"""Runs shared by test_train.py and test_policy.py: one solved A3C CartPole run per pytest
session (about 5 s on 2 threads), and where the asyncrl CLI is for comparing messages."""

import os
import subprocess

import pytest

import asyncrl

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CARTPOLE_A3C = os.path.join(ROOT, "configs", "cartpole_a3c.yaml")


def cli_path():
    """The asyncrl executable: $ASYNCRL_CLI (ctest sets it), else build/asyncrl."""
    for path in (os.environ.get("ASYNCRL_CLI"),
                 os.path.join(os.environ.get("ASYNCRL_BUILD_DIR", os.path.join(ROOT, "build")), "asyncrl")):
        if path and os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    return None


def cli_error(*args):
    """The one line `asyncrl ARGS` prints for bad input (exit code 2), without "asyncrl: "."""
    cli = cli_path()
    if cli is None:
        pytest.skip("the asyncrl executable was not found (set ASYNCRL_CLI)")
    p = subprocess.run([cli, *args], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("asyncrl: "), line
    return line[len("asyncrl: "):]


_solved = {}  # the run, once per process (each test module that imports the fixture has its own)


@pytest.fixture(scope="session")
def solved_cartpole(tmp_path_factory):
    """A3C on CartPole-v1 trained to mean100 >= 475 (2 threads, seed 1): its summary."""
    if not _solved:
        run_dir = str(tmp_path_factory.mktemp("solved") / "run")
        _solved.update(asyncrl.train(CARTPOLE_A3C, run_dir=run_dir, console="quiet", report=False,
                                     runtime={"threads": 2, "seed": 1, "max_seconds": 40}))
    assert _solved["solved"], _solved
    return dict(_solved)
