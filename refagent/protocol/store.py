"""The knowledge base: label -> grounding (location in the agent's frame, refcount).

Implements clauses KB-1..KB-7 of spec/protocol.md. The store is the only place that
knows the same-place rule (KB-5), label drawing (KB-3) and the flooding guard (KB-7);
everything else calls it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from .params import ProtocolParams

__all__ = ["Grounding", "GroundingStore", "StoreError"]


class StoreError(ValueError):
    """An operation would break a knowledge-base rule (KB-*)."""


@dataclass(frozen=True, slots=True)
class Grounding:
    """A label grounded at (x, y) of the agent's own frame, with its refcount (KB-1)."""

    label: int
    x: float
    y: float
    refcount: int

    def distance_to(self, x: float, y: float) -> float:
        return math.hypot(self.x - x, self.y - y)

    def to_json(self) -> dict[str, float | int]:
        return {"label": self.label, "x": self.x, "y": self.y, "refcount": self.refcount}


class GroundingStore:
    """An agent's groundings. Iterates in label order, so every scan is deterministic."""

    def __init__(self, params: ProtocolParams | None = None) -> None:
        self.params = params or ProtocolParams.default()
        self._by_label: dict[int, Grounding] = {}

    # ---- queries ---------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._by_label)

    def __iter__(self) -> Iterator[Grounding]:
        return iter([self._by_label[k] for k in sorted(self._by_label)])

    def __contains__(self, label: object) -> bool:
        return label in self._by_label

    def get(self, label: int) -> Grounding | None:
        return self._by_label.get(label)

    def snapshot(self) -> tuple[Grounding, ...]:
        """All groundings, in label order."""
        return tuple(self)

    def nearest(self, x: float, y: float) -> Grounding | None:
        """The grounding nearest (x, y); on equal distance the smaller label."""
        best: Grounding | None = None
        best_d = math.inf
        for g in self:
            d = g.distance_to(x, y)
            if d < best_d:
                best, best_d = g, d
        return best

    def at(self, x: float, y: float) -> Grounding | None:
        """The grounding at the place (x, y) by the same-place rule (KB-5), or None."""
        g = self.nearest(x, y)
        if g is not None and g.distance_to(x, y) <= self.params.epsilon:
            return g
        return None

    def within(self, x: float, y: float, radius: float) -> list[Grounding]:
        """Groundings at most `radius` from (x, y), in label order."""
        return [g for g in self if g.distance_to(x, y) <= radius]

    def has_fresh_label(self, reserved: Iterable[int] = ()) -> bool:
        """Whether some label of label_min..label_max is neither held nor reserved (KB-3)."""
        return self._has_free(self._taken(reserved))

    def fresh_label(self, rng: np.random.Generator, reserved: Iterable[int] = ()) -> int:
        """Draw a label not held and not reserved (KB-3); StoreError when none is left."""
        taken = self._taken(reserved)
        if not self._has_free(taken):
            raise StoreError("every label is in use")
        lo, hi = self.params.label_min, self.params.label_max
        while True:
            label = int(rng.integers(lo, hi + 1))
            if label not in taken:
                return label

    def _taken(self, reserved: Iterable[int]) -> set[int]:
        return set(self._by_label) | set(reserved)

    def _has_free(self, taken: set[int]) -> bool:
        lo, hi = self.params.label_min, self.params.label_max
        return len(taken) <= hi - lo or not taken.issuperset(range(lo, hi + 1))

    # ---- changes ---------------------------------------------------------------
    def make(
        self, x: float, y: float, rng: np.random.Generator, reserved: Iterable[int] = ()
    ) -> tuple[Grounding, bool]:
        """Make a grounding of the agent's own at (x, y) (KB-6).

        Returns (grounding, made): the existing grounding at that place and False when
        there is one, else a new grounding with a fresh label and refcount 1, and True.
        """
        existing = self.at(x, y)
        if existing is not None:
            return existing, False
        return self.insert(self.fresh_label(rng, reserved), x, y, 1), True

    def insert(self, label: int, x: float, y: float, refcount: int) -> Grounding:
        """Ground `label` at (x, y): any old location of the label is replaced (KB-2),
        then the flooding guard runs around the new grounding (KB-7)."""
        self._check_label(label)
        self._check_count(refcount)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise StoreError(f"location must be finite, got ({x}, {y})")
        grounding = Grounding(label, float(x), float(y), int(refcount))
        self._by_label[label] = grounding
        for other in self.within(x, y, self.params.flood_radius):
            if other.label != label and other.refcount == 1:
                del self._by_label[other.label]
        return grounding

    def set_count(self, label: int, refcount: int) -> Grounding:
        """Change a grounding's refcount (not an insertion: no flooding guard)."""
        self._check_count(refcount)
        old = self._require(label)
        new = Grounding(label, old.x, old.y, int(refcount))
        self._by_label[label] = new
        return new

    def relabel(self, old_label: int, new_label: int, refcount: int) -> Grounding:
        """Give the grounding of `old_label` the label `new_label` and the refcount,
        keeping its location; a grounding of `new_label` elsewhere is deleted (KB-2)."""
        self._check_label(new_label)
        self._check_count(refcount)
        old = self._require(old_label)
        del self._by_label[old_label]
        self._by_label.pop(new_label, None)
        new = Grounding(new_label, old.x, old.y, int(refcount))
        self._by_label[new_label] = new
        return new

    def drop(self, label: int) -> Grounding | None:
        """Delete the grounding of `label`, if held; returns what was deleted."""
        return self._by_label.pop(label, None)

    # ---- checks ----------------------------------------------------------------
    def _require(self, label: int) -> Grounding:
        grounding = self._by_label.get(label)
        if grounding is None:
            raise StoreError(f"label {label} is not grounded")
        return grounding

    def _check_label(self, label: int) -> None:
        if isinstance(label, bool) or not isinstance(label, int):
            raise StoreError(f"label must be an integer, got {label!r}")
        if not self.params.label_min <= label <= self.params.label_max:
            raise StoreError(
                f"label {label} outside {self.params.label_min}..{self.params.label_max} (KB-3)"
            )

    @staticmethod
    def _check_count(refcount: int) -> None:
        if isinstance(refcount, bool) or not isinstance(refcount, int) or refcount < 1:
            raise StoreError(f"refcount must be an integer of at least 1, got {refcount!r} (KB-4)")
