"""The quality set: the reference agent with ONE deliberate bug each.

This is the only module of `conformance` that uses the reference agent, and it does so
lazily: `refagent` is imported inside the factories, never at import time, and the
checker reaches these factories only through the `module:callable` strings of
`manifest.yaml` (`groundconformance.quality.load_manifest`). A bug in the reference therefore
cannot hide a bug in the checker, and the checker must fail every agent here.

Each factory `name(agent_id, rng, params)` builds a `refagent.agent.ProtocolAgent` and
wraps it in `_Bugged`, which applies the bug's patches (attribute replacements on
refagent's modules or classes) only for the duration of this agent's own `step` and
`hook` calls and restores them after, so that other agents in the same process (the
reference itself, or another quality agent) are never affected. Agents are stepped
one at a time, so the temporary patches never overlap.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any

import numpy as np

__all__ = [
    "accepts_taken_label",
    "answers_duplicates",
    "answers_own_messages",
    "case2_not_recognised",
    "case3_by_nearest",
    "counts_not_incremented",
    "crossing_never_yields",
    "declines_never",
    "demo_range_square",
    "drive_timeout_40",
    "farthest_peer",
    "follow_timeout_short",
    "ignores_cooldown",
    "ignores_demo_radius",
    "indexical_by_count",
    "indexical_to_own_position",
    "label_reused",
    "meeting_at_own_position",
    "meeting_range_five",
    "meeting_timeout_20",
    "meeting_timeout_short",
    "msg_id_restarts",
    "no_flooding_guard",
    "no_follow_timeout",
    "no_meeting_timeout",
    "offer_timeout_short",
    "perception_age_2",
    "replies_to_strangers",
    "same_place_pair_understood",
    "shows_highest_count",
    "symbolic_angle_in_degrees",
    "symbolic_pair_by_goal",
    "ties_to_demonstrator",
    "timers_before_messages",
    "understands_unheld_label",
    "understood_angle_sign",
    "unknown_reference_forgets",
    "verdict_timeout_long",
]

Patch = tuple[Any, str, Any]


class _Bugged:
    """A reference agent whose `patches` are in force during its own calls only."""

    def __init__(self, inner: Any, patches: list[Patch]) -> None:
        self.inner = inner
        self.patches = patches
        self.name = f"{type(inner).__name__} with a bug"
        self.port_version = getattr(inner, "port_version", 1)  # PORT-16: as the inner's

    @contextmanager
    def _patched(self) -> Iterator[None]:
        saved = [(obj, attr, obj.__dict__[attr]) for obj, attr, _ in self.patches]
        for obj, attr, value in self.patches:
            setattr(obj, attr, value)
        try:
            yield
        finally:
            for obj, attr, value in reversed(saved):
                setattr(obj, attr, value)

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        with self._patched():
            result: dict[str, Any] = self.inner.step(obs)
        return result

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        with self._patched():
            result: dict[str, Any] = self.inner.hook(request)
        return result


def _make(
    agent_id: int,
    rng: np.random.Generator,
    params: Mapping[str, Any],
    patches: Callable[[], list[Patch]],
    extra: Mapping[str, Any] | None = None,
) -> _Bugged:
    from refagent.agent import ProtocolAgent  # lazily: see the module docstring

    inner = ProtocolAgent(agent_id, rng, {**dict(params), **dict(extra or {})})
    return _Bugged(inner, patches())


# -- the decision table ----------------------------------------------------------------


def case2_not_recognised(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The observer does not see case 2 (A held elsewhere): it treats it as no conflict."""

    def patches() -> list[Patch]:
        from refagent.protocol import resolution

        original = resolution.classify

        def classify(store: Any, label: int, c1: int, place: Any) -> Any:
            case, comparison, terms = original(store, label, c1, place)
            if case == "case2":
                return "none", "any", terms
            return case, comparison, terms

        return [(resolution, "classify", classify)]

    return _make(agent_id, rng, params, patches)


def case3_by_nearest(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The observer takes the grounding nearest to P as the one at P even when it holds
    the demonstrated label A within epsilon of P (CR-2): a shared grounding is then read
    as case 3 with different groundings, and a count not higher gets LOC_FORGET."""

    def patches() -> list[Patch]:
        import dataclasses

        from refagent.protocol import resolution

        original = resolution.classify

        def classify(store: Any, label: int, c1: int, place: Any) -> Any:
            case, comparison, terms = original(store, label, c1, place)
            nearest = store.at(*place)
            if case == "case3_same" and nearest is not None and nearest.label != label:
                # case 3 compares c1 with cA either way, so the comparison stands
                shadowed = dataclasses.replace(terms, B=nearest.label, cB=nearest.refcount)
                return "case3_diff", comparison, shadowed
            return case, comparison, terms

        return [(resolution, "classify", classify)]

    return _make(agent_id, rng, params, patches)


def ties_to_demonstrator(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Ties go to the demonstrator (as if c1 were higher), not to the observer (CR-6)."""

    def patches() -> list[Patch]:
        from refagent.protocol import resolution

        original = resolution._compare

        def compare(c1: int, other: int | None) -> Any:
            result = original(c1, other)
            return "higher" if result == "tie" else result

        return [(resolution, "_compare", compare)]

    return _make(agent_id, rng, params, patches)


def counts_not_incremented(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """The observer adopts a demonstrated label with the demonstrator's count, not c1+1."""

    def patches() -> list[Patch]:
        from refagent.protocol import resolution

        table = copy.deepcopy(resolution._table())
        for row in table["rows"]:
            for op in row["observer"]:
                if "ground" in op and op["ground"]["count"] == "c1+1":
                    op["ground"]["count"] = "c1"
        return [(resolution, "_table", lambda: table)]

    return _make(agent_id, rng, params, patches)


# -- timers ---------------------------------------------------------------------------


def _skip_timer(name: str) -> Callable[[], list[Patch]]:
    def patches() -> list[Patch]:
        from refagent.protocol.core import ProtocolCore

        original = ProtocolCore.handle_timers

        def handle_timers(self: Any, now: float) -> None:
            conv = self.conversation
            if conv is not None and conv.timer == name:
                self._advance(now)
                return  # the timer is never looked at
            original(self, now)

        return [(ProtocolCore, "handle_timers", handle_timers)]

    return patches


def no_follow_timeout(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The observer's follow timer never fires: it follows forever (LX-9)."""
    return _make(agent_id, rng, params, _skip_timer("follow"))


def no_meeting_timeout(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The meeting timer never fires: a meeting can wait forever (LM-8)."""
    return _make(agent_id, rng, params, _skip_timer("meeting"))


def timers_before_messages(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """A step's expired timer fires before the step's messages are taken (AG-15): a
    reply that arrives in the step of its timeout is lost."""

    def patches() -> list[Patch]:
        from refagent.protocol.core import ProtocolCore

        original = ProtocolCore.receive

        def receive(self: Any, raw: Any, now: float) -> None:
            self.handle_timers(now)
            original(self, raw, now)

        return [(ProtocolCore, "receive", receive)]

    return _make(agent_id, rng, params, patches)


# -- routing and engagement ---------------------------------------------------------------


def replies_to_strangers(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """A stray message (no held conversation, or a stranger) is answered by a refusal."""

    def patches() -> list[Patch]:
        from refagent.protocol.core import ProtocolCore
        from refagent.protocol.messages import LabelMeetingDecline

        original = ProtocolCore._route

        def route(self: Any, message: Any) -> bool:
            routed: bool = original(self, message)
            if not routed:
                self._emit(
                    self._message(LabelMeetingDecline, message.sender, message.conv, message.msg_id)
                )
            return routed

        return [(ProtocolCore, "_route", route)]

    return _make(agent_id, rng, params, patches)


def ignores_cooldown(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The agent accepts invitations while cooling down (AG-5)."""

    def patches() -> list[Patch]:
        from refagent.protocol.core import ProtocolCore

        return [(ProtocolCore, "available", lambda self: self.willing)]

    return _make(agent_id, rng, params, patches)


def answers_own_messages(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """A message naming the agent itself as its sender is taken as any other (AG-8)."""

    def patches() -> list[Patch]:
        from refagent.protocol.core import ProtocolCore

        def addressed(self: Any, message: Any) -> bool:
            return message.receiver in ("*", self.agent_id)  # the sender is not looked at

        return [(ProtocolCore, "_addressed_to_me", addressed)]

    return _make(agent_id, rng, params, patches)


def answers_duplicates(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Duplicates are not discarded: a message delivered twice is handled twice (AG-9)."""

    def patches() -> list[Patch]:
        from refagent.protocol import core

        return [(core._SeenIds, "__contains__", lambda self, msg_id: False)]

    return _make(agent_id, rng, params, patches)


def declines_never(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The agent never sends a refusal: where it should decline it stays silent."""

    def patches() -> list[Patch]:
        from refagent.protocol.core import ProtocolCore

        original = ProtocolCore._emit

        def emit(self: Any, message: Any) -> None:
            if message.TYPE in ("LABEL_MEETING_DECLINE", "DEMO_DECLINE"):
                return
            original(self, message)

        return [(ProtocolCore, "_emit", emit)]

    return _make(agent_id, rng, params, patches)


def crossing_never_yields(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """Crossing invitations: the larger id keeps waiting too, instead of yielding (AG-4)."""

    def patches() -> list[Patch]:
        from refagent.protocol.core import _INVITATIONS, ProtocolCore

        original = ProtocolCore._invited

        def invited(self: Any, message: Any) -> None:
            held = self.conversation
            if (
                type(message) in _INVITATIONS
                and held is not None
                and held.awaiting_first_answer
                and held.peer == message.sender
            ):
                return  # both sides ignore each other's invitation
            original(self, message)

        return [(ProtocolCore, "_invited", invited)]

    return _make(agent_id, rng, params, patches)


def msg_id_restarts(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """msg_ids start at 0 at every start, so a restarted agent reuses ids (MSG-5)."""

    def patches() -> list[Patch]:
        from refagent.protocol.core import ProtocolCore

        original = ProtocolCore._advance

        def advance(self: Any, now: float) -> None:
            first = self._epoch is None
            original(self, now)
            if first:
                self._next_msg_id = 0

        return [(ProtocolCore, "_advance", advance)]

    return _make(agent_id, rng, params, patches)


# -- labels and the knowledge base ----------------------------------------------------------


def label_reused(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """A 'fresh' label is one the agent already holds, when it holds any (LM-5, KB-3)."""

    def patches() -> list[Patch]:
        from refagent.protocol.store import GroundingStore

        original = GroundingStore.fresh_label

        def fresh_label(self: Any, rng: Any, reserved: Any = ()) -> int:
            held = [g.label for g in self if g.label not in set(reserved)]
            if held:
                return int(held[0])
            result: int = original(self, rng, reserved)
            return result

        return [(GroundingStore, "fresh_label", fresh_label)]

    return _make(agent_id, rng, params, patches)


def no_flooding_guard(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Insertions keep count-1 groundings nearby (no flooding guard, KB-7)."""

    def patches() -> list[Patch]:
        from refagent.protocol.store import Grounding, GroundingStore

        def insert(self: Any, label: int, x: float, y: float, refcount: int) -> Any:
            self._check_label(label)
            self._check_count(refcount)
            grounding = Grounding(label, float(x), float(y), int(refcount))
            self._by_label[label] = grounding
            return grounding

        return [(GroundingStore, "insert", insert)]

    return _make(agent_id, rng, params, patches)


def accepts_taken_label(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """A proposal of a label the agent already holds is accepted (LM-7)."""

    def patches() -> list[Patch]:
        from refagent.protocol.meeting import Meeting

        def free(self: Any) -> bool:
            return self._incoming_label() not in self.proposed

        return [
            (Meeting, "guard_label_free", free),
            (Meeting, "guard_label_taken", lambda self: not free(self)),
        ]

    return _make(agent_id, rng, params, patches)


def meeting_at_own_position(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """A meeting is grounded where the agent stands, not at the midpoint (LM-6)."""

    def patches() -> list[Patch]:
        from refagent.protocol.meeting import Meeting

        def midpoint(self: Any) -> tuple[float, float] | None:
            if self.core.peer_position(self.peer) is None:
                return None
            own: tuple[float, float] = self.core.position()
            return own

        return [(Meeting, "_midpoint", midpoint)]

    return _make(agent_id, rng, params, patches)


# -- timers with a wrong value ----------------------------------------------------------
# The reference agent configured with one protocol parameter off its spec value: the
# checker judges it by parameters.yaml, the agent runs by its own value, as an agent
# with a mistyped constant would.


def _mistimed(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any], name: str, value: float
) -> _Bugged:
    protocol = {**dict(params.get("protocol") or {}), name: value}
    return _make(agent_id, rng, params, list, {"protocol": protocol})


def drive_timeout_40(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The demonstrator drives for 40 s before it gives up, not demo_drive_timeout (30)."""
    return _mistimed(agent_id, rng, params, "demo_drive_timeout", 40.0)


def offer_timeout_short(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The demonstrator waits 3.5 s for an answer to DEMO_LOC, not offer_timeout (5)."""
    return _mistimed(agent_id, rng, params, "offer_timeout", 3.5)


def verdict_timeout_long(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The demonstrator waits 6 s for the verdict, not verdict_timeout (5)."""
    return _mistimed(agent_id, rng, params, "verdict_timeout", 6.0)


def follow_timeout_short(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The observer follows for 35 s waiting for THIS_IS_LOC, not follow_timeout (40)."""
    return _mistimed(agent_id, rng, params, "follow_timeout", 35.0)


def meeting_timeout_20(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """A meeting ends unagreed after 20 s, not meeting_timeout (15)."""
    return _mistimed(agent_id, rng, params, "meeting_timeout", 20.0)


def meeting_timeout_short(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """A meeting ends unagreed after 14.5 s, not meeting_timeout (15)."""
    return _mistimed(agent_id, rng, params, "meeting_timeout", 14.5)


def perception_age_2(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """The observer measures the place from a perception up to 2 s old, not
    perception_max_age (1)."""
    return _mistimed(agent_id, rng, params, "perception_max_age", 2.0)


# -- goal references ----------------------------------------------------------------------


def symbolic_angle_in_degrees(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """Symbolic references carry the angle as radians / 360, as if it were in degrees."""

    def patches() -> list[Patch]:
        from refagent.protocol import references

        original = references.encode_symbolic

        def encode(p1: Any, p2: Any, goal: Any) -> tuple[float, float]:
            a, d = original(p1, p2, goal)
            return ((a * 2.0 * math.pi) / 360.0) % 1.0, d

        return [(references, "encode_symbolic", encode)]

    return _make(agent_id, rng, params, patches, {"reference": "symbolic"})


# -- openings (LM-1, LX-1, AG-14) ------------------------------------------------------------


def _opening(
    *, meeting_range: float | None = None, square: bool = False, farthest: bool = False
) -> Callable[[], list[Patch]]:
    """Patches replacing the reference's OpeningPolicy.open by a copy of its autonomous
    triggers with one bug: a meeting range of its own, the demonstration range tested
    as a square (|dx| and |dy| each within it), or the peers taken farthest first."""

    def patches() -> list[Patch]:
        from refagent.opening import OpeningPolicy
        from refagent.protocol.exchanger import choose_demonstrated

        original = OpeningPolicy.open

        def open_(
            self: Any,
            core: Any,
            peers: Mapping[int, tuple[float, float]],
            now: float,
            autonomous: bool = True,
        ) -> str | None:
            if core.conversation is not None or self.pending is not None or not autonomous:
                return original(self, core, peers, now, autonomous)
            x, y = core.position()
            by_distance = sorted(
                ((math.hypot(px - x, py - y), pid) for pid, (px, py) in peers.items()),
                reverse=farthest,
            )
            demo_range = float(core.params.demo_range)

            def in_demo_range(pid: int, distance: float) -> bool:
                if square:
                    px, py = peers[pid]
                    return bool(abs(px - x) <= demo_range and abs(py - y) <= demo_range)
                return distance <= demo_range

            if core.may_initiate("location_exchanger"):
                shown = choose_demonstrated(core)
                if shown is not None:
                    for distance, pid in by_distance:
                        if in_demo_range(pid, distance) and (pid, shown.label) not in self.shared:
                            core.offer(pid, now)
                            return "location_exchanger"
            reach = core.params.meeting_range if meeting_range is None else meeting_range
            if self.meetings and core.may_initiate("label_at_meeting"):
                for distance, pid in by_distance:
                    if distance > reach:
                        continue
                    px, py = peers[pid]
                    if core.store.at((x + px) / 2, (y + py) / 2) is None:
                        core.invite(pid, now)
                        return "label_at_meeting"
            return None

        return [(OpeningPolicy, "open", open_)]

    return patches


def meeting_range_five(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Invites peers to meetings up to 5 m away instead of meeting_range (4 m)."""
    return _make(agent_id, rng, params, _opening(meeting_range=5.0))


def demo_range_square(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Tests the demonstration range as a square: a peer 5.3 m away on a diagonal is in."""
    return _make(agent_id, rng, params, _opening(square=True))


def farthest_peer(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Opens with the farthest qualifying peer (on equal distance, the larger id)."""
    return _make(agent_id, rng, params, _opening(farthest=True))


def ignores_demo_radius(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Offers its nearest grounding however far: demo_grounding_radius is ignored."""

    def patches() -> list[Patch]:
        from refagent import opening
        from refagent.protocol import exchanger

        def choose(core: Any) -> Any:
            x, y = core.position()
            held = list(core.store)
            if not held:
                return None
            return min(held, key=lambda g: (g.distance_to(x, y), -g.refcount, g.label))

        return [
            (opening, "choose_demonstrated", choose),
            (exchanger, "choose_demonstrated", choose),
        ]

    return _make(agent_id, rng, params, patches)


def shows_highest_count(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """Demonstrates the grounding with the highest count within the radius, not the
    nearest."""

    def patches() -> list[Patch]:
        from refagent import opening
        from refagent.protocol import exchanger

        def choose(core: Any) -> Any:
            x, y = core.position()
            nearby = core.store.within(x, y, core.params.demo_grounding_radius)
            if not nearby:
                return None
            return min(nearby, key=lambda g: (-g.refcount, g.distance_to(x, y), g.label))

        return [
            (opening, "choose_demonstrated", choose),
            (exchanger, "choose_demonstrated", choose),
        ]

    return _make(agent_id, rng, params, patches)


# -- the choice of the grounding a goal reference names (GR-2, GR-4) ----------------------


def indexical_by_count(agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]) -> Any:
    """An indexical reference names the grounding with the highest count, not the one
    nearest the goal."""

    def patches() -> list[Patch]:
        from refagent.protocol import messages, references

        def indexical(store: Any, goal: Any) -> Any:
            held = list(store.snapshot())
            if not held:
                return None
            best = min(held, key=lambda g: (-g.refcount, g.distance_to(*goal), g.label))
            return messages.IndexicalRef(best.label)

        return [(references, "indexical_reference", indexical)]

    return _make(agent_id, rng, params, patches)


def symbolic_pair_by_goal(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """A symbolic reference takes as p1 the second grounding nearest the goal (at least
    symbolic_min_separation from p2) instead of GR-4's highest count."""

    def patches() -> list[Patch]:
        from refagent.protocol import messages, references

        def symbolic(store: Any, goal: Any, min_separation: float | None = None) -> Any:
            sep = store.params.symbolic_min_separation if min_separation is None else min_separation
            held = sorted(store.snapshot(), key=lambda g: (g.distance_to(*goal), g.label))
            if len(held) < 2:
                return None
            g2 = held[0]
            rest = [g for g in held[1:] if g.distance_to(g2.x, g2.y) >= sep]
            if not rest:
                return None
            g1 = rest[0]
            a, d = references.encode_symbolic((g1.x, g1.y), (g2.x, g2.y), goal)
            return messages.SymbolicRef(g1.label, g2.label, a, d)

        return [(references, "symbolic_reference", symbolic)]

    return _make(agent_id, rng, params, patches, {"reference": "symbolic"})


# -- the receiving side of goal references (GR-5, PORT-15) ------------------------------------


def _decoding(decode: Callable[[Any, Any, Any], Any]) -> Callable[[], list[Patch]]:
    """Patches replacing how the core decodes a goal reference it hears (GR-5):
    `decode(core, ref, right)` is given the correct decoding `right` (a point, or None
    when not understood) and returns the buggy one, which the core then keeps as the
    reference understood (PORT-15) as the reference agent does."""

    def patches() -> list[Patch]:
        from refagent.protocol import core, events, references

        def hear_goal(self: Any, message: Any) -> None:
            right = references.decode_reference(self.store, message.ref)
            heard = events.GoalHeard(message.sender, message.ref, decode(self, message.ref, right))
            if heard.point is not None:
                self.understood = heard
            self.record(heard)

        return [(core.ProtocolCore, "_hear_goal", hear_goal)]

    return patches


def understood_angle_sign(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """A symbolic reference is decoded with the angle turned the wrong way (clockwise)."""

    def patches() -> list[Patch]:
        from refagent.protocol import references

        original = references.decode_symbolic

        def decode(p1: Any, p2: Any, a: float, d: float) -> Any:
            return original(p1, p2, (1.0 - a) % 1.0, d)

        return [(references, "decode_symbolic", decode)]

    return _make(agent_id, rng, params, patches)


def indexical_to_own_position(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """An indexical reference of a held label is decoded to where the agent stands,
    not to the place of the label."""

    def decode(core: Any, ref: Any, right: Any) -> Any:
        if right is not None and not hasattr(ref, "p1"):
            return core.position()
        return right

    return _make(agent_id, rng, params, _decoding(decode))


def understands_unheld_label(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """An indexical reference of a label the agent does not hold is taken as
    understood, pointing where the agent stands."""

    def decode(core: Any, ref: Any, right: Any) -> Any:
        if right is None and not hasattr(ref, "p1"):
            return core.position()
        return right

    return _make(agent_id, rng, params, _decoding(decode))


def same_place_pair_understood(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """A symbolic reference over two labels at the same place (within epsilon) is
    decoded as if they were distinct places: only two groundings at exactly one point
    are refused."""

    def decode(core: Any, ref: Any, right: Any) -> Any:
        from refagent.protocol import references

        if right is not None or not hasattr(ref, "p1"):
            return right
        g1, g2 = core.store.get(ref.p1), core.store.get(ref.p2)
        if g1 is None or g2 is None or (g1.x, g1.y) == (g2.x, g2.y):
            return None
        return references.decode_symbolic((g1.x, g1.y), (g2.x, g2.y), ref.a, ref.d)

    return _make(agent_id, rng, params, _decoding(decode))


def unknown_reference_forgets(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> Any:
    """A goal reference the agent does not understand wipes out the one it understood
    before, instead of changing nothing."""

    def patches() -> list[Patch]:
        from refagent.protocol import core, references

        hear = core.ProtocolCore.__dict__["_hear_goal"]

        def hear_goal(self: Any, message: Any) -> None:
            hear(self, message)
            if references.decode_reference(self.store, message.ref) is None:
                self.understood = None

        return [(core.ProtocolCore, "_hear_goal", hear_goal)]

    return _make(agent_id, rng, params, patches)
