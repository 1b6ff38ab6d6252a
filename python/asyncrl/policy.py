"""Trained policies for deployment: asyncrl.load_policy.

A Policy is a checkpoint's network and its parameters and nothing else: no workers,
parameter server or replay. It acts on one observation or a batch, greedily by default
(see docs/PYTHON.md, "Trained policies").
"""

import os

from . import _core

__all__ = ["Policy", "load_policy"]

Policy = _core.Policy


def load_policy(run_dir_or_checkpoint, seed=None):
    """The policy of a run directory's newest valid checkpoint, or of a checkpoint file.

    policy(obs, deterministic=True) -> action (an int, or a float32 array for Box actions;
    a batch of observations gives an array of actions); policy.value(obs) -> V(s);
    policy.reset_state() zeroes an LSTM's state. seed seeds the sampling of
    deterministic=False (default 0). A bad path or a damaged checkpoint raises ValueError.
    """
    return _core.Policy(os.fspath(run_dir_or_checkpoint), seed)
