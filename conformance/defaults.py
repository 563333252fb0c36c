"""Default sizes of a conformance run, importable without hypothesis (the command line
reads them for its `--help` before it knows whether the suite can run)."""

from __future__ import annotations

__all__ = [
    "DEFAULT_BOUNDS_EXAMPLES",
    "DEFAULT_CONVERGENCE_EXAMPLES",
    "DEFAULT_EXAMPLES",
    "DEFAULT_STEPS",
    "EXTRA",
]

DEFAULT_EXAMPLES = 100
"""Schedules the chaos scenario tries by default (enough to catch the quality set)."""
DEFAULT_STEPS = 40
"""Rules per schedule."""
DEFAULT_CONVERGENCE_EXAMPLES = 4
"""Populations the convergence scenario (CV-1) tries."""
DEFAULT_BOUNDS_EXAMPLES = 30
"""Examples of the bounds scenario (groundconformance.bounds), each a meeting, a
demonstration and a goal scene."""
EXTRA = "conformance"
"""The optional-dependency extra of the `groundcomm` distribution that installs what
the suite needs to run (hypothesis)."""
