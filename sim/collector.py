"""Garbage-collector settings for the long simulation loops of the host.

A simulation creates its long-lived objects (the pymunk space, the robots, the agents
with their maps and beam templates, numpy, networkx, jsonschema and their modules) once,
and then churns short-lived ones at a high rate: every control step builds
observations, actions, arrays and, whenever a robot plans, a graph of some thousand
nodes. With CPython's default thresholds the churn triggers a full collection every few
simulated seconds, and each full collection walks every long-lived object again; on
16 robots that is about a seventh of the CPU time.

`quiet_collector` moves the long-lived objects out of the collector's sight
(`gc.freeze`) and makes the youngest generation larger, so that collections are rarer
and cover only what the loop itself made. Reference cycles are still collected, so
memory stays bounded; only *when* objects die changes, never what the simulation
computes, and results stay bit-for-bit the same.

This is the host's business: the reference agent itself never touches the collector,
so embedding it in another stack leaves that stack's settings alone.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["YOUNG_THRESHOLD", "quiet_collector"]

# Allocations (net of frees) between two collections of the youngest generation; the
# CPython default is 700, which a single plan of a 1500-leaf graph passes several times.
YOUNG_THRESHOLD = 20_000


@contextmanager
def quiet_collector(young_threshold: int = YOUNG_THRESHOLD) -> Iterator[None]:
    """Run the body with the objects alive on entry frozen and a larger youngest
    generation; the previous thresholds are restored and the objects unfrozen on exit.

    Enter it after the world and the agents are built, so that they are among the
    frozen objects. On exit every frozen object is unfrozen, also any frozen before
    entry (`gc.unfreeze` has no partial form), so do not nest it in other freezing.
    """
    if young_threshold < 1:
        raise ValueError(f"young_threshold must be a positive integer, got {young_threshold!r}")
    previous = gc.get_threshold()
    was_enabled = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.set_threshold(young_threshold, previous[1], previous[2])
    gc.enable()
    try:
        yield
    finally:
        gc.set_threshold(*previous)
        gc.unfreeze()
        if not was_enabled:
            gc.disable()
