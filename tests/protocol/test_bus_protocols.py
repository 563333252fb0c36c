"""Two and more agents on the in-memory bus, each in a random private frame, running
both protocols to completion; and the engagement rules (AG-*) end to end."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from refagent.agent import ProtocolAgent
from refagent.bus import Bus, Frame
from refagent.protocol import (
    ConversationEnded,
    Discarded,
    LocalProtocolError,
    ProtocolCore,
    Resolved,
    Violation,
)


def make_bus(
    positions: list[tuple[float, float]], seed: int, params: dict[str, Any] | None = None
) -> Bus:
    rng = np.random.default_rng(seed)
    bus = Bus()
    for i, (x, y) in enumerate(positions, start=1):
        agent = ProtocolAgent(i, np.random.default_rng(seed * 100 + i), params or {})
        bus.add(i, agent, x, y, Frame.random(rng), theta=float(rng.uniform(-3, 3)))
    return bus


def agent(bus: Bus, i: int) -> ProtocolAgent:
    a = bus.bodies[i].agent
    assert isinstance(a, ProtocolAgent)
    return a


def same_world_grounding(bus: Bus, a: int, b: int, tol: float = 1e-6) -> set[int]:
    """Labels both agents hold at the same world place."""
    ga = {g[0]: g[1:3] for g in bus.world_groundings(a)}
    gb = {g[0]: g[1:3] for g in bus.world_groundings(b)}
    return {label for label in ga.keys() & gb.keys() if math.dist(ga[label], gb[label]) <= tol}


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.floats(0.5, 3.9))
def test_meeting_gives_both_the_same_label_for_the_midpoint(seed: int, gap: float) -> None:
    bus = make_bus([(0.0, 0.0), (gap, 0.0)], seed)
    bus.run(3.0)
    shared = same_world_grounding(bus, 1, 2)
    assert len(shared) == 1
    (label,) = shared
    (g,) = [g for g in bus.world_groundings(1) if g[0] == label]
    assert math.dist(g[1:3], (gap / 2, 0.0)) <= 1e-9
    assert g[3] == 2  # LM-6: meeting_refcount


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.floats(0.5, 3.9))
def test_meeting_place_survives_the_acceptor_driving_off(seed: int, gap: float) -> None:
    """LM-6: the acceptance arrives after its sender has moved on; both still agree."""
    rng = np.random.default_rng(seed)
    bus = Bus(task_speed=0.5)
    for i, x in ((1, 0.0), (2, gap)):
        bus.add(
            i,
            ProtocolAgent(i, np.random.default_rng(seed + i)),
            x,
            0.0,
            Frame.random(rng),
            theta=float(rng.uniform(-3, 3)),
        )
    bus.run(0.1)
    bus.place(1, 0.0, 0.0)  # the first step moved them: meet where the test says
    bus.place(2, gap, 0.0)
    bus.run(2.0)
    shared = same_world_grounding(bus, 1, 2, tol=1e-9)
    assert len(shared) == 1


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6))
def test_demonstration_teaches_the_grounding(seed: int) -> None:
    bus = make_bus([(0.0, 0.0), (4.5, 0.0)], seed, {"strategy": "none"})
    x, y = bus.own_point(1, 1.5, 1.0)
    made = bus.hook(1, {"hook": "create_grounding", "x": x, "y": y})["grounding"]
    bus.run(30.0)
    assert same_world_grounding(bus, 1, 2) == {made["label"]}
    assert {g[3] for g in bus.world_groundings(1)} == {2}  # both incremented (CR-3)
    assert {g[3] for g in bus.world_groundings(2)} == {2}


def test_label_proposal_collision_swaps_roles() -> None:
    """LM-7: a proposal the other side already uses is answered with a new proposal."""
    bus = make_bus([(0.0, 0.0), (3.0, 0.0)], 3)
    # find what agent 2 will propose, and give agent 1 that label far away first
    probe = ProtocolCore(2, np.random.default_rng(3 * 100 + 2))
    first = probe.store.fresh_label(probe.rng)
    bus.hook(1, {"hook": "create_grounding", "x": 40.0, "y": 40.0, "label": first, "refcount": 2})
    bus.run(3.0)
    types = [line.message["type"] for line in bus.trace]
    assert types.count("LABEL_MEETING_LOC_NAME") == 2
    shared = same_world_grounding(bus, 1, 2)
    assert len(shared) == 1 and first not in shared


def test_four_agents_converge_on_shared_places() -> None:
    """Demonstrations spread a grounding through a line of agents with private frames."""
    bus = make_bus([(0.0, 0.0), (4.0, 0.0), (8.0, 0.0), (12.0, 0.0)], 11, {"strategy": "none"})
    x, y = bus.own_point(1, 0.5, 0.5)
    label = bus.hook(1, {"hook": "create_grounding", "x": x, "y": y})["grounding"]["label"]
    # walk the others past the grounding one at a time
    for i in (2, 3, 4):
        bus.place(i, 3.0, 0.0)
        bus.run(40.0)
    for i in (2, 3, 4):
        assert label in same_world_grounding(bus, 1, i)


def test_simultaneous_invitations_are_settled_by_the_smaller_id() -> None:
    """AG-4: both invite in the same step; agent 1's invitation goes ahead."""
    bus = make_bus([(0.0, 0.0), (2.0, 0.0)], 5)
    bus.run(1.0)
    starts = [line for line in bus.trace if line.message["type"] == "LABEL_MEETING_START"]
    assert [s.sender for s in starts] == [1, 2]
    ended = [e for e in agent(bus, 2).events if isinstance(e, ConversationEnded)]
    assert ended[0].last_transition == "yielded"
    assert len(same_world_grounding(bus, 1, 2)) == 1
    assert not any(line.message["type"].endswith("DECLINE") for line in bus.trace)


def test_crossing_across_protocols() -> None:
    """AG-4 applies when one invites to a meeting and the other offers a demonstration."""
    bus = make_bus([(0.0, 0.0), (3.0, 0.0)], 8)
    x, y = bus.own_point(2, 3.5, 0.0)
    bus.hook(2, {"hook": "create_grounding", "x": x, "y": y})
    bus.run(1.0)
    first = [line.message["type"] for line in bus.trace[:2]]
    assert sorted(first) == ["DEMO_LOC", "LABEL_MEETING_START"]
    assert bus.trace[2].message["type"] == "LABEL_MEETING_LOC_NAME"  # agent 1's meeting won


def test_busy_agent_declines_and_initiator_backs_off() -> None:
    bus = make_bus([(0.0, 0.0), (3.0, 0.0), (0.0, 30.0)], 9)
    bus.run(1.0)  # 1 and 2 meet; 3 is far away
    a3 = agent(bus, 3)
    assert a3.hook({"hook": "initiate", "protocol": "label_at_meeting", "peer": 1})["accepted"]
    # 3 comes close and invites 1, which is cooling down (AG-5): a refusal and a 20 s
    # back-off (AG-6)
    bus.place(3, 0.0, 3.0)
    bus.run(1.0)
    types = [(line.sender, line.message["type"]) for line in bus.trace]
    assert (1, "LABEL_MEETING_DECLINE") in types
    assert not a3.core.may_initiate("label_at_meeting")
    assert a3.core.backoff_until["label_at_meeting"] == pytest.approx(a3.core.now + 20.0, abs=1)


def test_vanished_peer_times_out_with_nothing_changed() -> None:
    bus = make_bus([(0.0, 0.0), (4.0, 0.0)], 13, {"strategy": "none"})
    x, y = bus.own_point(1, 2.0, 0.0)
    bus.hook(1, {"hook": "create_grounding", "x": x, "y": y})
    bus.step()  # DEMO_LOC sent
    bus.step()  # WILL_FOLLOW sent
    observer = bus.bodies.pop(2)  # the observer vanishes (crash, out of range)
    before = agent(bus, 1).store.snapshot()
    bus.run(31.0)  # demo_drive_timeout is 30 s, verdict_timeout 5 s
    a1 = agent(bus, 1)
    assert a1.core.conversation is None
    assert a1.store.snapshot() == before
    ended = [e for e in a1.events if isinstance(e, ConversationEnded)]
    assert ended and ended[-1].last_transition in ("LX.D08", "LX.D13")
    # the observer alone, told nothing more, gives up at its follow timer
    o = observer.agent
    assert isinstance(o, ProtocolAgent)
    assert o.core.conversation is not None
    o.core.handle_timers(o.core.now + 40.0)
    assert o.core.conversation is None and o.store.snapshot() == ()


def _core_state(core: ProtocolCore) -> tuple[object, ...]:
    conv = core.conversation
    return (
        core.store.snapshot(),
        None
        if conv is None
        else (
            conv.state,
            conv.peer,
            conv.conv_id,
            conv.last_sent_id,
            conv.last_received_id,
            conv.deadline,
        ),
        core.cooldown_until,
        tuple(sorted(core.backoff_until.items())),
        core._next_msg_id,
        tuple(sorted((k, tuple(v.order)) for k, v in core._seen_ids.items())),
    )


BAD_ITEMS: list[Any] = [
    "{not json",
    "[]",
    42,
    {"v": 1},
    {
        "v": 1,
        "type": "THIS_IS_LOC",
        "sender": 2,
        "receiver": 1,
        "conv": "x",
        "msg_id": 1,
        "in_reply_to": None,
        "body": {"label": "seven", "refcount": 1},
    },
    {
        "v": 1,
        "type": "NOPE",
        "sender": 2,
        "receiver": 1,
        "conv": "x",
        "msg_id": 2,
        "in_reply_to": None,
        "body": {},
    },
    {
        "v": 2,
        "type": "DEMO_LOC",
        "sender": 2,
        "receiver": 1,
        "conv": "x",
        "msg_id": 3,
        "in_reply_to": None,
        "body": {},
    },
]


@pytest.mark.parametrize("stage", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("item", BAD_ITEMS, ids=range(len(BAD_ITEMS)))
def test_malformed_messages_change_nothing(stage: int, item: Any) -> None:
    """AG-8: at every stage of a demonstration, an invalid item leaves all state as it was."""
    bus = make_bus([(0.0, 0.0), (4.0, 0.0)], 21, {"strategy": "none"})
    x, y = bus.own_point(1, 2.0, 0.0)
    bus.hook(1, {"hook": "create_grounding", "x": x, "y": y})
    for _ in range(stage):
        bus.step()
    for i in (1, 2):
        core = agent(bus, i).core
        before = _core_state(core)
        core.receive(item, core.now)
        assert _core_state(core) == before
        assert isinstance(core.take_output().events[-1], Discarded)


def test_stray_duplicate_and_stranger_messages_change_nothing() -> None:
    bus = make_bus([(0.0, 0.0), (4.0, 0.0)], 22, {"strategy": "none"})
    x, y = bus.own_point(1, 2.0, 0.0)
    bus.hook(1, {"hook": "create_grounding", "x": x, "y": y})
    bus.step()
    bus.step()  # 2 sent WILL_FOLLOW; 1 receives it next step
    will_follow = bus.trace[-1].message
    assert will_follow["type"] == "WILL_FOLLOW"
    core = agent(bus, 1).core
    stranger = {**will_follow, "sender": 9, "msg_id": 10**9}
    wrong_conv = {**will_follow, "conv": "other", "msg_id": 10**9 + 1}
    stale = {**will_follow, "in_reply_to": 12345, "msg_id": 10**9 + 2}
    for item in (stranger, wrong_conv, stale):
        before = _core_state(core)
        core.receive(item, core.now)
        assert _core_state(core) == before
    bus.step()  # delivered for real: 1 is now leading
    assert core.conversation is not None and core.conversation.state == "LEADING"
    before = _core_state(core)
    core.receive(will_follow, core.now)  # a duplicate (AG-9)
    assert _core_state(core) == before
    events = core.take_output().events
    assert [e.reason for e in events if isinstance(e, Discarded)] == ["duplicate"]


def test_peer_protocol_error_is_ignored_and_reported() -> None:
    bus = make_bus([(0.0, 0.0), (3.0, 0.0)], 4)
    bus.step()
    bus.step()  # agent 2 proposed a label; agent 1 receives it next step
    proposal = bus.trace[-1].message
    assert proposal["type"] == "LABEL_MEETING_LOC_NAME"
    core = agent(bus, 1).core
    # an acceptance while agent 1 is INVITING has no transition: the peer's error
    bogus = {**proposal, "type": "LABEL_MEETING_ACCEPT", "msg_id": proposal["msg_id"] + 50}
    before = _core_state(core)
    core.receive(bogus, core.now)
    events = core.take_output().events
    assert any(isinstance(e, Violation) and e.error.who == "remote" for e in events)
    assert _core_state(core) == before


def test_local_protocol_error_names_this_agent() -> None:
    core = ProtocolCore(1, np.random.default_rng(0))
    core.observe(0.0, (0.0, 0.0, 0.0), {2: (1.0, 0.0)})
    core.invite(2, 0.0)
    with pytest.raises(LocalProtocolError, match="this agent broke the protocol"):
        core.invite(2, 0.1)
    with pytest.raises(LocalProtocolError):
        core.offer(2, 0.1)  # holds a meeting already, and no grounding to show
    core.abort(0.2)
    with pytest.raises(LocalProtocolError):
        core.abort(0.3)


def test_every_conflict_case_end_to_end() -> None:
    """One demonstration per case, through the bus, with random frames (CR-3..CR-8)."""
    seen = set()
    for case in ("none", "case1", "case2", "case3_same", "case3_diff"):
        bus = make_bus([(0.0, 0.0), (4.0, 0.0)], 31, {"strategy": "none"})
        demo = bus.own_point(1, 2.0, 0.0)
        bus.hook(
            1, {"hook": "create_grounding", "x": demo[0], "y": demo[1], "label": 10, "refcount": 3}
        )
        # the observer will measure the demonstrator at world (2, 0): seed its knowledge
        here = bus.own_point(2, 2.2, 0.0)
        far = bus.own_point(2, 9.0, 9.0)
        if case in ("case1", "case3_diff"):
            bus.hook(
                2,
                {
                    "hook": "create_grounding",
                    "x": here[0],
                    "y": here[1],
                    "label": 20,
                    "refcount": 2,
                },
            )
        if case in ("case2", "case3_diff"):
            bus.hook(
                2,
                {"hook": "create_grounding", "x": far[0], "y": far[1], "label": 10, "refcount": 1},
            )
        if case == "case3_same":
            bus.hook(
                2,
                {
                    "hook": "create_grounding",
                    "x": here[0],
                    "y": here[1],
                    "label": 10,
                    "refcount": 5,
                },
            )
        bus.run(30.0)
        resolved = [e for e in agent(bus, 2).events if isinstance(e, Resolved)]
        assert resolved and resolved[0].resolution.case == case
        seen.add(resolved[0].resolution.row)
        held = {g[0]: g for g in bus.world_groundings(2)}
        if resolved[0].resolution.reply_type in ("LOC_LABELLED", "LOC_OVERRIDE"):
            assert same_world_grounding(bus, 1, 2, tol=0.5)
        assert all(g[3] >= 1 for g in held.values())
    assert seen == {"CR.NONE", "CR.C1.HIGHER", "CR.C2.HIGHER", "CR.C3S.LOWER", "CR.C3D.HIGHER"}


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 6), st.integers(1, 6))
def test_a_grounding_both_hold_survives_a_nearer_grounding(seed: int, c1: int, ca: int) -> None:
    """CR-2 in random frames: the observer holds the demonstrated label 0.35 m from where
    the demonstrator stops and another grounding nearer to it. The demonstration is case
    3 with the same grounding whatever the counts: nobody forgets label 10, both end with
    max(c1, cA), and the nearer grounding stays."""
    bus = make_bus([(0.0, 0.0), (4.0, 0.0)], seed, {"strategy": "none"})
    demo = bus.own_point(1, 2.0, 0.0)
    bus.hook(1, {"hook": "create_grounding", "x": demo[0], "y": demo[1], "label": 10,
                 "refcount": c1})  # fmt: skip
    nearer = bus.own_point(2, 2.05, 0.0)
    bus.hook(2, {"hook": "create_grounding", "x": nearer[0], "y": nearer[1], "label": 20,
                 "refcount": 2})  # fmt: skip
    held = bus.own_point(2, 2.0, 0.35)
    bus.hook(2, {"hook": "create_grounding", "x": held[0], "y": held[1], "label": 10,
                 "refcount": ca})  # fmt: skip
    bus.run(30.0)
    resolved = [e for e in agent(bus, 2).events if isinstance(e, Resolved)]
    assert resolved and resolved[0].resolution.case == "case3_same"
    count = max(c1, ca)
    assert {g[0]: g[3] for g in bus.world_groundings(1)} == {10: count}
    assert {g[0]: g[3] for g in bus.world_groundings(2)} == {10: count, 20: 2}
