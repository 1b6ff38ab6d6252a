"""The asyncrl package under test: PYTHONPATH (ctest sets it to build/python), else build/python."""

import os
import pathlib
import sys

_REPO = pathlib.Path(__file__).resolve().parents[2]
_BUILD = pathlib.Path(os.environ.get("ASYNCRL_BUILD_DIR", _REPO / "build"))

try:
    import asyncrl  # noqa: F401
except ImportError:
    sys.path.insert(0, str(_BUILD / "python"))
    try:
        import asyncrl  # noqa: F401,F811
    except ImportError as e:  # no module built (ASYNCRL_WITH_PYTHON off): nothing to test
        print(f"tests/python: skipped, asyncrl is not importable ({e})")
        collect_ignore_glob = ["test_*.py"]
