"""Knowledge-base rules (KB-*)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from refagent.protocol import GroundingStore, ProtocolParams, StoreError


class _Rigged:
    """A generator stand-in that draws a fixed sequence of labels."""

    def __init__(self, labels: list[int]) -> None:
        self.labels = list(labels)

    def integers(self, lo: int, hi: int) -> int:
        value = self.labels.pop(0)
        assert lo <= value < hi
        return value


def test_one_location_per_label(store: GroundingStore) -> None:
    store.insert(5, 0.0, 0.0, 2)
    store.insert(5, 9.0, 9.0, 3)
    assert [(g.label, g.x, g.y, g.refcount) for g in store] == [(5, 9.0, 9.0, 3)]


def test_fresh_label_is_redrawn_while_in_use(store: GroundingStore) -> None:
    store.insert(5, 0.0, 0.0, 2)
    rigged = _Rigged([5, 7, 8])
    assert store.fresh_label(rigged, reserved=[7]) == 8  # type: ignore[arg-type]


@given(st.integers(0, 2**32 - 1))
def test_fresh_labels_are_in_range_and_unused(seed: int) -> None:
    params = ProtocolParams.default().with_(label_max=20)
    store = GroundingStore(params)
    rng = np.random.default_rng(seed)
    for i in range(21):
        label = store.fresh_label(rng)
        assert 0 <= label <= 20 and label not in store
        store.insert(label, 10.0 * i, 0.0, 2)
    with pytest.raises(StoreError, match="every label"):
        store.fresh_label(rng)


def test_make_does_not_duplicate_a_place(store: GroundingStore, rng: np.random.Generator) -> None:
    first, made = store.make(1.0, 1.0, rng)
    assert made and first.refcount == 1
    again, made = store.make(1.3, 1.4, rng)  # 0.5 m away: the same place (KB-5, KB-6)
    assert not made and again == first
    assert len(store) == 1


def test_flooding_guard_removes_unshared_neighbours(
    store: GroundingStore, rng: np.random.Generator
) -> None:
    store.insert(1, 0.0, 0.0, 1)
    store.insert(2, 1.0, 0.0, 2)  # shared: kept
    store.insert(3, 1.6, 0.0, 1)  # beyond 1.5 m of the new one below: kept
    new, made = store.make(0.0, 0.6, rng)  # 0.6 m from label 1: a new place
    assert made
    assert sorted(g.label for g in store) == sorted([new.label, 2, 3])


def test_invalid_values_are_rejected(store: GroundingStore) -> None:
    with pytest.raises(StoreError, match="outside"):
        store.insert(10001, 0.0, 0.0, 1)
    with pytest.raises(StoreError, match="refcount"):
        store.insert(1, 0.0, 0.0, 0)
    with pytest.raises(StoreError, match="finite"):
        store.insert(1, float("nan"), 0.0, 1)
    with pytest.raises(StoreError, match="not grounded"):
        store.set_count(3, 2)
    assert len(store) == 0


def test_relabel_keeps_location_and_frees_the_old_label(store: GroundingStore) -> None:
    store.insert(1, 0.0, 0.0, 3)
    store.insert(2, 5.0, 5.0, 2)
    store.relabel(1, 2, 7)
    assert [(g.label, g.x, g.y, g.refcount) for g in store] == [(2, 0.0, 0.0, 7)]


def test_parameters_validate() -> None:
    with pytest.raises(ValueError, match="unknown protocol parameter 'epsilonn'"):
        ProtocolParams.from_mapping({"epsilonn": 1})
    with pytest.raises(ValueError, match="'cooldown' must be a number"):
        ProtocolParams.from_mapping({"cooldown": "30"})
    with pytest.raises(ValueError, match="'label_max' must be an integer"):
        ProtocolParams.from_mapping({"label_max": 10.5})
    with pytest.raises(ValueError, match="must not be negative"):
        ProtocolParams.from_mapping({"epsilon": -1})
    # a label above the message schema's maximum could never be sent
    with pytest.raises(ValueError, match="label_max must be at most 10000"):
        ProtocolParams.from_mapping({"label_max": 10001})
    assert ProtocolParams.from_mapping({"label_max": 10000}).label_max == 10000
    assert ProtocolParams.from_mapping({"epsilon": 1}).epsilon == 1.0
