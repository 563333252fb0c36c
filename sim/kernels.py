"""A compiled twin of the world's line-of-sight test, used when numba is installed.

The fiducial reader tests every (robot, marker) pair against every sight wall at every
control step (``geometry.SightWalls.blocked``); at the sizes of a trial (16 robots, two
dozen markers, a few dozen walls) its numpy form is a few dozen array operations whose
fixed cost dominates. The compiled twin `sight_blocked` does the same float32
operations on the same table entries in the same order for every (pair, wall), with no
fast-math (so nothing is reordered or fused), and stops at the first wall that blocks a
pair, which cannot change an "any wall" answer: the readings are the same bit for bit.
tests/sim/test_sim_kernels.py holds both equal on random and degenerate input and a whole
noisy run equal with either.

As for the brain's kernels (refagent.brain.kernels), the environment variable
``GROUNDCOMM_NUMBA=0`` turns it off at import, `COMPILED` says whether it is used and
`select` changes that.
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["COMPILED", "compiled_sight_blocked", "select"]


def _compile() -> Any:
    """The numba twin of the dense sight test, or None when numba cannot be imported."""
    try:
        import numba
    except ImportError:
        return None

    @numba.njit(cache=True, nogil=True, error_model="numpy")
    def sight_blocked(side_p, pa, pb, side_q, qa, qb, p32, q32, out):  # type: ignore[no-untyped-def]
        # The loop body is SightWalls.blocked for one (wall, p, q) entry, in its order:
        # qxp = q x p, o3 = (qa - pa) - qxp, o4 = (qb - pb) - qxp, blocked iff the sides
        # differ and o3 * o4 < 0 (every operand float32, so every result is float32).
        walls = side_p.shape[0]
        for i in range(p32.shape[0]):
            for j in range(q32.shape[0]):
                qxp = q32[j, 0] * p32[i, 1] - q32[j, 1] * p32[i, 0]
                hit = False
                for w in range(walls):
                    if (side_p[w, i] < 0.0) != (side_q[w, j] < 0.0):
                        o3 = qa[w, j] - pa[w, i]
                        o3 = o3 - qxp
                        o4 = qb[w, j] - pb[w, i]
                        o4 = o4 - qxp
                        if o3 * o4 < 0.0:
                            hit = True
                            break
                out[i, j] = hit

    return sight_blocked


#: The compiled sight test (None when numba is not installed), whether or not it is used.
compiled_sight_blocked = _compile()
#: Whether the world uses it.
COMPILED = compiled_sight_blocked is not None and os.environ.get("GROUNDCOMM_NUMBA", "1") != "0"


def select(compiled: bool) -> None:
    """Use the compiled sight test (True) or the numpy one (False) from now on, in this
    process (for tests and benchmarks that compare the two). Raises ``RuntimeError`` when
    the compiled one is asked for without numba."""
    global COMPILED
    if compiled and compiled_sight_blocked is None:
        raise RuntimeError("the compiled sight test needs numba (pip install 'groundcomm[fast]')")
    COMPILED = compiled
