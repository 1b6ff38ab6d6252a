"""The documented install: cmake --install BUILD --component python --prefix P, then an import
from P alone (a clean PYTHONPATH, run outside the source and build trees)."""

import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("ASYNCRL_BUILD_DIR", REPO / "build"))


def cache_value(name):
    cache = BUILD / "CMakeCache.txt"
    if not cache.exists():
        return None
    m = re.search(rf"^{name}:[A-Z]+=(.*)$", cache.read_text(), re.M)
    return m.group(1) if m else None


@pytest.mark.skipif(shutil.which("cmake") is None or cache_value("ASYNCRL_PYTHON_INSTALL_DIR") is None,
                    reason="needs cmake and a configured build with ASYNCRL_WITH_PYTHON")
def test_install_into_a_clean_prefix_and_import_from_there(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", str(BUILD), "--component", "python", "--prefix", str(prefix)],
                   check=True, capture_output=True, text=True)
    site = prefix / cache_value("ASYNCRL_PYTHON_INSTALL_DIR")
    assert (site / "asyncrl" / "__init__.py").exists()
    assert list((site / "asyncrl").glob("_core*.so"))
    # the plot scripts travel with the package: a run from it draws its curves
    assert (site / "asyncrl" / "scripts" / "plot_run.py").exists()
    assert (site / "asyncrl" / "scripts" / "plot_scale.py").exists()
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONPATH"] = str(site)
    code = (
        "import asyncrl, numpy as np\n"
        "print(asyncrl.__file__)\n"
        "print(asyncrl.__version__)\n"
        "env = asyncrl.make('CartPole-v1'); obs, _ = env.reset(seed=0); env.step(1)\n"
        "envs = asyncrl.vector.make('CartPole-v1', 4, num_threads=2, seed=0); envs.reset()\n"
        "print(envs.step(np.zeros(4, dtype=np.int64))[0].shape)\n"
    )
    out = subprocess.run([sys.executable, "-s", "-c", code], cwd=tmp_path, env=env, check=True,
                         capture_output=True, text=True).stdout.splitlines()
    assert pathlib.Path(out[0]).resolve().is_relative_to(site.resolve()), out[0]
    project_version = re.search(r"project\(asyncrl VERSION ([0-9.]+)", (REPO / "CMakeLists.txt").read_text()).group(1)
    assert out[1] == project_version
    assert out[2] == "(4, 4)"
