"""Goal references: a symbolic reference decoded in another random frame lands on the
intended world point (GR-3), and the choice rules (GR-2, GR-4)."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from refagent.bus import Frame
from refagent.protocol import (
    GroundingStore,
    IndexicalRef,
    SymbolicRef,
    choose_reference,
    decode_reference,
    decode_symbolic,
    encode_symbolic,
)

coord = st.floats(-50, 50, allow_nan=False)
frames = st.builds(Frame, coord, coord, st.floats(-math.pi, math.pi))


@given(frames, frames, coord, coord, coord, coord, coord, coord)
def test_symbolic_round_trip_across_frames(
    f1: Frame, f2: Frame, x1: float, y1: float, x2: float, y2: float, gx: float, gy: float
) -> None:
    assume(math.hypot(x2 - x1, y2 - y1) > 0.5)
    # world points -> the sender's frame -> (a, d) -> the receiver's frame -> world
    a, d = encode_symbolic(f1.to_own(x1, y1), f1.to_own(x2, y2), f1.to_own(gx, gy))
    assert 0.0 <= a < 1.0 and d >= 0.0
    own = decode_symbolic(f2.to_own(x1, y1), f2.to_own(x2, y2), a, d)
    wx, wy = f2.to_world(*own)
    assert math.hypot(wx - gx, wy - gy) <= 1e-6


def test_angle_convention_is_counter_clockwise_turns() -> None:
    # from p2 = (1, 0) on the line (0,0)->(1,0), a quarter turn left, one length away
    assert encode_symbolic((0.0, 0.0), (1.0, 0.0), (1.0, 1.0)) == pytest.approx((0.25, 1.0))
    assert decode_symbolic((0.0, 0.0), (2.0, 0.0), 0.5, 0.5) == pytest.approx((1.0, 0.0))


def test_choice_rules() -> None:
    store = GroundingStore()
    store.insert(1, 0.0, 0.0, 5)
    store.insert(2, 3.0, 0.0, 2)
    store.insert(3, 3.5, 0.4, 2)  # 0.64 m from label 2: too close to pair with it
    goal = (3.4, 0.35)
    assert choose_reference(store, goal, "indexical") == IndexicalRef(3)
    ref = choose_reference(store, goal, "symbolic")
    assert isinstance(ref, SymbolicRef) and (ref.p1, ref.p2) == (1, 3)
    assert decode_reference(store, ref) == pytest.approx(goal)
    lonely = GroundingStore()
    lonely.insert(9, 0.0, 0.0, 1)
    assert choose_reference(lonely, goal, "symbolic") == IndexicalRef(9)  # GR-4 fallback
    assert choose_reference(GroundingStore(), goal, "indexical") is None
    with pytest.raises(ValueError, match="reference kind"):
        choose_reference(store, goal, "iconic")


def test_a_reference_not_understood_decodes_to_none() -> None:
    store = GroundingStore()
    store.insert(1, 0.0, 0.0, 1)
    assert decode_reference(store, IndexicalRef(2)) is None
    assert decode_reference(store, SymbolicRef(1, 2, 0.0, 1.0)) is None
