"""Loading IR-SIM quietly and making an environment without any window.

Importing ``irsim`` tries the interactive matplotlib backends one after another and
prints every failure on standard output; on a machine without a display that is three
lines of noise before anything has run. The host imports it with standard output held
back, and makes every environment ``headless`` (no figure, no window, no keyboard), so
a run needs no display at all.
"""

from __future__ import annotations

import contextlib
import io
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["irsim_module", "make_env"]


@cache
def irsim_module() -> ModuleType:
    """The ``irsim`` package, imported once with its backend chatter held back."""
    with contextlib.redirect_stdout(io.StringIO()):
        import irsim
    module: ModuleType = irsim
    return module


def make_env(path: Path, seed: int, log_level: str) -> Any:
    """A headless IR-SIM environment of the world file at ``path``, its own random
    generator (motion and lidar noise, when the world file turns them on) seeded with
    ``seed``."""
    irsim = irsim_module()
    return irsim.make(str(path), headless=True, seed=seed, log_level=log_level)
