"""asyncrl from Python: the C++ envs behind the Gymnasium API, a threaded vector env.

    import asyncrl
    env = asyncrl.make("CartPole-v1")                  # a Gymnasium-style env
    envs = asyncrl.vector.make("CartPole-v1", 16)      # 16 envs stepped by C++ threads

See docs/PYTHON.md for the reference.
"""

import os as _os
import sys as _sys

# _core holds the whole C++ library; loaded RTLD_GLOBAL so that C++ env plugins
# (make(..., plugins=[...]), env.plugins) resolve their asyncrl symbols against it
_flags = _sys.getdlopenflags()
_sys.setdlopenflags(_flags | _os.RTLD_GLOBAL)
try:
    from . import _core
finally:
    _sys.setdlopenflags(_flags)

# runs draw curves.png with scripts/plot_run.py: an installed package carries its own copy
# (asyncrl/scripts/), which the C++ side finds through ASYNCRL_SCRIPTS_DIR
_scripts = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "scripts")
if _os.path.isfile(_os.path.join(_scripts, "plot_run.py")):
    _os.environ.setdefault("ASYNCRL_SCRIPTS_DIR", _scripts)

from . import spaces
from . import vector
from .envs import make, registered_ids

__version__ = _core.__version__

__all__ = ["__version__", "make", "registered_ids", "spaces", "vector"]

# --- training API (pytrain) ---
from .training import train, resume, evaluate, register
from .policy import Policy, load_policy

__all__ += ["train", "resume", "evaluate", "register", "Policy", "load_policy"]
