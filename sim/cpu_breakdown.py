"""Where a run's CPU time goes, by part of the stack, from a cProfile profile.

`breakdown` sums each function's own time (cProfile's ``tottime``) into the part of the
project its source file belongs to (`PARTS`). Time spent in code that belongs to no part
(numpy, builtins, the standard library) is charged to the parts that called it, in
proportion to the time each caller spent in it, so that a numpy call made by the map
counts as mapping. A profiler adds a fixed cost to every Python call, so parts made of
many small calls read somewhat high; the shares are a guide to where to look, not a
measurement of the unprofiled run (the benchmark's own figures are that).
"""

from __future__ import annotations

import pstats
from collections import defaultdict
from collections.abc import Mapping
from typing import Any

__all__ = ["PARTS", "breakdown"]

# (part, path fragments of its source files); the first part that matches wins
PARTS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "mapping",
        ("refagent/brain/grid.py", "refagent/brain/beams.py", "refagent/brain/entropy.py"),
    ),
    (
        "planning",
        (
            "refagent/brain/planner.py",
            "refagent/brain/quadtree.py",
            "refagent/brain/raster.py",
            "/networkx/",
        ),
    ),
    ("behaviours", ("refagent/robot/",)),
    (
        "protocol",
        ("refagent/protocol/", "refagent/opening.py", "refagent/hooks.py", "refagent/bus.py"),
    ),
    ("world", ("/sim/", "/pymunk/", "/jsonschema/", "/referencing/", "/spec/", "/groundspec/")),
)
OTHER = "other"

Func = tuple[str, int, str]  # (file, line, name), as pstats keys functions


def _own_part(func: Func) -> str | None:
    path = func[0].replace("\\", "/")
    for part, fragments in PARTS:
        if any(fragment in path for fragment in fragments):
            return part
    return None


def breakdown(stats: pstats.Stats) -> dict[str, float]:
    """CPU seconds per part (`PARTS`, plus ``"other"`` for what no part called)."""
    table: Mapping[Func, tuple[Any, ...]] = stats.stats  # type: ignore[attr-defined]
    shares: dict[Func, dict[str, float]] = {}

    def share_of(func: Func, visiting: frozenset[Func]) -> dict[str, float]:
        """How one second of `func`'s own time splits over the parts; empty when all of
        its callers are on the cycle being followed (they give no information)."""
        if func in shares:
            return shares[func]
        own = _own_part(func)
        if own is not None:
            shares[func] = {own: 1.0}
            return shares[func]
        callers = table[func][4] if func in table else {}
        weights: dict[str, float] = defaultdict(float)
        total = 0.0
        partial = False  # a caller on the cycle being followed was left out
        for caller, caller_stats in callers.items():
            if caller not in table:
                continue
            sub = {} if caller in visiting else share_of(caller, visiting | {func})
            if not sub:
                partial = True
                continue
            spent = caller_stats[2]  # this function's own time when called from there
            for part, fraction in sub.items():
                weights[part] += spent * fraction
            total += spent
        if total > 0:
            result = {part: weight / total for part, weight in weights.items()}
        else:
            result = {} if partial else {OTHER: 1.0}
        if not partial:  # a share that leaves out part of a cycle holds only on it
            shares[func] = result
        return result

    seconds: dict[str, float] = defaultdict(float)
    for func, (_, _, own_time, _, _) in table.items():
        for part, fraction in (share_of(func, frozenset()) or {OTHER: 1.0}).items():
            seconds[part] += own_time * fraction
    return dict(seconds)
