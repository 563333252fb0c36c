"""Goal references (GR-*): indexical and symbolic, encoded in the sender's frame and
decoded in the receiver's."""

from __future__ import annotations

import math

from .messages import GoalReference, IndexicalRef, SymbolicRef
from .store import Grounding, GroundingStore

__all__ = [
    "choose_reference",
    "decode_reference",
    "decode_symbolic",
    "encode_symbolic",
    "indexical_reference",
    "symbolic_reference",
]

Point = tuple[float, float]
TURN = 2.0 * math.pi


def encode_symbolic(p1: Point, p2: Point, goal: Point) -> tuple[float, float]:
    """(a, d) of GR-3 for `goal`, from the line p1 -> p2 (all in one frame)."""
    ux, uy = p2[0] - p1[0], p2[1] - p1[1]
    length = math.hypot(ux, uy)
    if length == 0.0:
        raise ValueError("p1 and p2 coincide: a symbolic reference needs two places")
    gx, gy = goal[0] - p2[0], goal[1] - p2[1]
    d = math.hypot(gx, gy) / length
    if d == 0.0:
        return 0.0, 0.0
    phi = math.atan2(gy, gx) - math.atan2(uy, ux)
    a = (phi / TURN) % 1.0
    if a >= 1.0:  # (-tiny) % 1.0 rounds to 1.0 in floating point
        a = 0.0
    return a, d


def decode_symbolic(p1: Point, p2: Point, a: float, d: float) -> Point:
    """The point a symbolic reference names, given the receiver's p1 and p2 (GR-3)."""
    ux, uy = p2[0] - p1[0], p2[1] - p1[1]
    length = math.hypot(ux, uy)
    if length == 0.0:
        raise ValueError("p1 and p2 coincide: the reference cannot be decoded")
    angle = math.atan2(uy, ux) + TURN * a
    return (p2[0] + d * length * math.cos(angle), p2[1] + d * length * math.sin(angle))


def _nearest(groundings: list[Grounding], goal: Point) -> Grounding:
    return min(groundings, key=lambda g: (g.distance_to(*goal), g.label))


def indexical_reference(store: GroundingStore, goal: Point) -> IndexicalRef | None:
    """The label of the grounding nearest the goal (GR-2), or None with no grounding."""
    groundings = store.snapshot()
    if not groundings:
        return None
    return IndexicalRef(_nearest(list(groundings), goal).label)


def symbolic_reference(
    store: GroundingStore, goal: Point, min_separation: float | None = None
) -> SymbolicRef | None:
    """A symbolic reference by the pair rule of GR-4, or None when no pair qualifies."""
    sep = store.params.symbolic_min_separation if min_separation is None else min_separation
    groundings = list(store.snapshot())
    if len(groundings) < 2:
        return None
    g2 = _nearest(groundings, goal)
    candidates = [g for g in groundings if g.label != g2.label and g.distance_to(g2.x, g2.y) >= sep]
    if not candidates:
        return None
    g1 = min(candidates, key=lambda g: (-g.refcount, -g.distance_to(g2.x, g2.y), g.label))
    a, d = encode_symbolic((g1.x, g1.y), (g2.x, g2.y), goal)
    return SymbolicRef(g1.label, g2.label, a, d)


def choose_reference(store: GroundingStore, goal: Point, kind: str) -> GoalReference | None:
    """The reference an agent broadcasts for `goal` (GR-1): `kind` is "indexical" or
    "symbolic"; symbolic falls back to indexical when no pair qualifies (GR-4)."""
    if kind == "symbolic":
        ref = symbolic_reference(store, goal)
        if ref is not None:
            return ref
    elif kind != "indexical":
        raise ValueError(f"reference kind must be 'indexical' or 'symbolic', got {kind!r}")
    return indexical_reference(store, goal)


def decode_reference(store: GroundingStore, ref: GoalReference) -> Point | None:
    """Where the reference points in this agent's frame, or None if not understood (GR-5):
    an indexical one needs its label, a symbolic one both labels at distinct places
    (farther apart than epsilon, KB-5)."""
    if isinstance(ref, IndexicalRef):
        g = store.get(ref.label)
        return None if g is None else (g.x, g.y)
    g1, g2 = store.get(ref.p1), store.get(ref.p2)
    if g1 is None or g2 is None or g1.distance_to(g2.x, g2.y) <= store.params.epsilon:
        return None
    return decode_symbolic((g1.x, g1.y), (g2.x, g2.y), ref.a, ref.d)
