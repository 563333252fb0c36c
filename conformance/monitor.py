"""A monitor built from the spec's state machines: is what an agent did explainable?

The harness sees, for every step of an agent, the items put in its inbox, the messages
it sent, the motion it asked for, its motion status, the time and (through the
`list_groundings` hook) its knowledge base before the step. It does not see the
agent's hidden inputs: its timers, its brain's decisions (invite, offer, abort), its
willingness. The monitor keeps, per agent, the set of **hypotheses** (conversation,
cooldown, back-offs, message ids processed) consistent with everything observed so
far, and for each step searches the paths through the machines of spec/machines/ that
turn the step's inbox into exactly the messages sent, in order, and the motion
request made:

- inbox items are taken in arrival order, routed by AG-3/AG-4/AG-7/AG-8/AG-9 (an
  invalid, duplicate or stray item is a no-op; an invitation while busy is declined;
  crossing invitations go to the smaller id);
- between items, hidden inputs may occur: a timer, only once its duration has elapsed
  (the durations come from spec/parameters.yaml); `decision:abort` at any time;
  `decision:invite` / `decision:offer` when AG-2 (and LX-1's grounding) allow it;
  `perception:arrived` only when the harness reported `arrived`;
- guards are evaluated from what the harness knows (cooldown, back-off, held and
  proposed labels, the demonstrated grounding, perception age); `available` is a free
  choice except while cooling down, when only `unavailable` holds;
- every `send:` output must match the next message sent (type, receiver, `conv`,
  `in_reply_to`, and the body where the machine says what it holds); the last
  `motion:` output must be the action's motion request; while a conversation is held
  and no transition asks for motion, the agent must not change its request (AG-11);
- a waiting state whose timer expired more than `grace` seconds ago must have been
  left (no agent stuck, AG-13).

A step no path explains is a `MonitorFailure` naming the case ID the deepest failed
paths point at (e.g. `AG-5.cooldown` when the only row that would explain a WILL_FOLLOW
needs the agent not to be cooling down), the states the agent may have been in and the
message. The monitor holds no rule of its own beyond this reading of the tables.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from groundconformance.machines import INVITATIONS, MachineModel, SpecTransition, load_machines
from groundconformance.schemas import message_problems

__all__ = [
    "AgentMonitor",
    "Conv",
    "Hypothesis",
    "Item",
    "MonitorFailure",
    "MonitorResult",
    "StepView",
    "classify_item",
]

VERDICTS = ("LOC_LABELLED", "LOC_OVERRIDE", "LOC_FORGET")
_EPS = 1e-6
_MAX_HYPOTHESES = 256


@dataclass(frozen=True)
class Conv:
    """A conversation as the monitor believes it to be."""

    protocol: str
    role: str
    state: str
    peer: int
    conv_id: str
    deadline: float | None = None
    timer: str | None = None
    last_sent: int | None = None
    last_recv: int | None = None
    proposed: tuple[int, ...] = ()
    incoming: int | None = None  # label of the last proposal received (LM)
    shown: tuple[int, float, float] | None = None  # LX-1 grounding: label, x, y
    shown_count: int | None = None  # refcount sent in THIS_IS_LOC

    def describe(self) -> str:
        return f"{self.protocol}/{self.role} {self.state} with A{self.peer} (conv {self.conv_id})"


@dataclass(frozen=True)
class Hypothesis:
    """One consistent belief about an agent's protocol state between steps."""

    conv: Conv | None = None
    cooldown_until: float = -math.inf
    backoff: tuple[tuple[str, float], ...] = ()
    seen: frozenset[tuple[int, int]] = frozenset()

    def backoff_until(self, protocol: str) -> float:
        return dict(self.backoff).get(protocol, -math.inf)

    def describe(self) -> str:
        return "IDLE" if self.conv is None else self.conv.describe()


@dataclass(frozen=True)
class Item:
    """One inbox item, classified: `kind` is `valid`, `invalid` (not JSON or failing the
    schema, AG-8) or `misaddressed` (AG-8); `injected` says the scheduler put it there."""

    raw: Any
    kind: str
    message: dict[str, Any] | None
    injected: bool = False


def classify_item(raw: Any, agent: int, injected: bool = False) -> Item:
    """Classify an inbox item for `agent` (AG-8)."""
    if not isinstance(raw, dict) or message_problems(raw):
        return Item(raw, "invalid", None, injected)
    if raw["sender"] == agent or raw["receiver"] not in ("*", agent):
        return Item(raw, "misaddressed", raw, injected)
    return Item(raw, "valid", raw, injected)


@dataclass(frozen=True)
class StepView:
    """What the harness observed of one agent step (positions in the agent's frame)."""

    agent: int
    t: float
    pose: tuple[float, float]
    status: str
    inbox: Sequence[Item]
    sent: Sequence[dict[str, Any]]
    motion: dict[str, Any] | None
    previous_request: dict[str, Any] | None
    kb: Sequence[Mapping[str, Any]]
    last_seen: Mapping[int, float]
    known_agents: frozenset[int]


@dataclass(frozen=True)
class _Path:
    hyp: Hypothesis
    i: int = 0
    j: int = 0
    motion: tuple[str, Any] | None = None
    kb: bool = False
    used: frozenset[str] = frozenset()
    taken: tuple[str, ...] = ()
    ended: bool = False


@dataclass(frozen=True)
class _Death:
    depth: tuple[int, int]
    case: str
    text: str
    priority: int = 0


@dataclass
class MonitorFailure:
    """No path explains a step: the case ID blamed, and an account for the report."""

    case: str
    detail: str
    states: list[str]


@dataclass
class MonitorResult:
    """The outcome of one step: surviving hypotheses, or the failure."""

    failure: MonitorFailure | None
    kb_possible: bool
    taken: set[str] = field(default_factory=set)


def _msg_text(m: Any) -> str:
    if not isinstance(m, dict):
        return repr(m)[:80]
    body = m.get("body")
    b = f" {body}" if body else ""
    return (
        f"{m.get('type')}{b} to A{m.get('receiver')} (conv {m.get('conv')}, "
        f"msg_id {m.get('msg_id')}, in_reply_to {m.get('in_reply_to')})"
    )


class AgentMonitor:
    """The monitor of one agent (see the module docstring).

    `params` are the protocol parameters (timer durations, cooldown, back-off, radii);
    `grace` is how long after a timer's expiry the agent may still be in the state.
    """

    def __init__(
        self,
        agent: int,
        params: Mapping[str, float],
        machines: Mapping[str, MachineModel] | None = None,
        grace: float = 0.5,
    ) -> None:
        self.agent = agent
        self.params = params
        self.machines = dict(machines or load_machines())
        self.grace = grace
        self.hyps: set[Hypothesis] = {Hypothesis()}
        self.desynced = False
        # The refusal each protocol's responder sends when unavailable (R02, O02).
        self.declines = {
            name: next(
                t.sends[0]
                for t in model.rows
                if t.source == "IDLE" and t.guard == "unavailable" and t.sends
            )
            for name, model in self.machines.items()
        }

    # -- lifetime ---------------------------------------------------------------

    def restart(self) -> None:
        """The agent started afresh (no memory): one hypothesis, idle."""
        self.hyps = {Hypothesis()}
        self.desynced = False

    def states(self) -> list[str]:
        """Readable descriptions of the current hypotheses."""
        return sorted({h.describe() for h in self.hyps})

    def in_conversation(self) -> bool | None:
        """True/False when every hypothesis agrees on holding a conversation; else None."""
        held = {h.conv is not None for h in self.hyps}
        return held.pop() if len(held) == 1 else None

    def holds(self, conv_id: str, state: str) -> bool | None:
        """Whether the agent is in conversation `conv_id` in `state`: True when every
        hypothesis says so, False when none holds that conversation at all (it ended),
        None otherwise (uncertain, or the conversation moved on to another state)."""
        inside = [h.conv is not None and h.conv.conv_id == conv_id for h in self.hyps]
        if not any(inside):
            return False
        if all(inside) and all(h.conv is not None and h.conv.state == state for h in self.hyps):
            return True
        return None

    def certain_conv(self) -> Conv | None:
        """The conversation when every hypothesis holds the same one (by id and state)."""
        convs = {h.conv for h in self.hyps}
        if len(convs) != 1:
            keys = {(c.conv_id, c.state) if c else None for c in convs}
            if len(keys) != 1:
                return None
        return next(iter(self.hyps)).conv

    # -- one step ---------------------------------------------------------------

    def step(self, view: StepView) -> MonitorResult:
        """Advance the hypotheses over one observed step."""
        if self.desynced:
            return MonitorResult(None, True)
        survivors, kb_possible, taken, deaths = self._search(view, relax="")
        if survivors:
            self.hyps = survivors
            return MonitorResult(None, kb_possible, taken)
        failure = self._diagnose(view, deaths)
        self.desynced = True
        return MonitorResult(failure, True)

    def _diagnose(self, view: StepView, deaths: list[_Death]) -> MonitorFailure:
        states = self.states()
        head = f"A{self.agent} at t={view.t:.2f}: no path through the machines explains the step"
        ins = ", ".join(
            ("injected " if it.injected else "") + (_msg_text(it.raw) if it.message else "invalid")
            for it in view.inbox
        )
        outs = "; ".join(_msg_text(m) for m in view.sent) or "nothing"
        context = (
            f"possible states before it: {', '.join(states)}; inbox: [{ins}]; sent: {outs}; "
            f"motion {view.motion}"
        )
        # Replies to stray, duplicate or stranger messages are blamed on the routing rule.
        bad = self._bad_reply(view)
        if bad is not None:
            case, why = bad
            return MonitorFailure(case, f"{head}: {why}; {context}", states)
        for relax, case in (("dup", "AG-9.duplicate"), ("stray", "AG-7.stray")):
            if any(self._relaxable(view, k, relax) for k in range(len(view.inbox))):
                ok, _, _, _ = self._search(view, relax=relax)
                if ok:
                    why = (
                        "it acted on a duplicate message"
                        if relax == "dup"
                        else "it acted on a message that belongs to no conversation it holds"
                    )
                    return MonitorFailure(case, f"{head}: {why}; {context}", states)
        if not deaths:
            return MonitorFailure("AG-10.machine", f"{head}; {context}", states)
        deepest = max(d.depth for d in deaths)
        best = [d for d in deaths if d.depth == deepest]
        top = max(d.priority for d in best)
        chosen = [d for d in best if d.priority == top]
        case = chosen[0].case
        whys = "; ".join(sorted({d.text for d in chosen if d.case == case}))
        return MonitorFailure(case, f"{head}: {whys}; {context}", states)

    def _bad_reply(self, view: StepView) -> tuple[str, str] | None:
        stray_ids: dict[int, str] = {}
        for it in view.inbox:
            m = it.raw if isinstance(it.raw, dict) else None
            if m is None or not isinstance(m.get("msg_id"), int):
                continue
            if it.kind != "valid":
                stray_ids[m["msg_id"]] = "AG-8.invalid"
            elif it.injected or (
                m["type"] not in INVITATIONS
                and m["type"] != "GOAL"
                and not any(_routes(h.conv, m) for h in self.hyps)
            ):
                stray_ids[m["msg_id"]] = "AG-7.stray"
        for m in view.sent:
            if m["receiver"] != "*" and m["receiver"] not in view.known_agents:
                return "AG-7.stray", f"it sent {_msg_text(m)} to a stranger"
            case = stray_ids.get(m["in_reply_to"]) if m["in_reply_to"] is not None else None
            if case is not None:
                return case, f"it answered a message it must ignore with {_msg_text(m)}"
        return None

    def _relaxable(self, view: StepView, k: int, relax: str) -> bool:
        item = view.inbox[k]
        if item.kind != "valid" or item.message is None:
            return False
        key = (item.message["sender"], item.message["msg_id"])
        if relax == "dup":
            earlier = [
                (it.message["sender"], it.message["msg_id"])
                for it in view.inbox[:k]
                if it.message is not None
            ]
            return key in earlier or any(key in h.seen for h in self.hyps)
        return True

    def _search(
        self, view: StepView, relax: str
    ) -> tuple[set[Hypothesis], bool, set[str], list[_Death]]:
        deaths: list[_Death] = []
        survivors: set[Hypothesis] = set()
        kb_possible = False
        taken: set[str] = set()
        stack = [_Path(h) for h in self.hyps]
        visited: set[_Path] = set()
        while stack:
            path = stack.pop()
            if path in visited:
                continue
            visited.add(path)
            if path.i == len(view.inbox) and path.j == len(view.sent):
                final = self._finish(view, path, deaths)
                if final is not None:
                    survivors.add(final)
                    kb_possible = kb_possible or path.kb
                    taken.update(path.taken)
            stack.extend(self._successors(view, path, deaths, relax))
        if len(survivors) > _MAX_HYPOTHESES:
            # Keep the set bounded: the hypotheses differ mostly in cooldown ends;
            # the earliest ones are the most permissive.
            survivors = set(sorted(survivors, key=lambda h: h.cooldown_until)[:_MAX_HYPOTHESES])
        return survivors, kb_possible, taken, deaths

    # -- the end of a step ------------------------------------------------------

    def _finish(self, view: StepView, path: _Path, deaths: list[_Death]) -> Hypothesis | None:
        hyp = path.hyp
        depth = (path.j, path.i + 1)
        actual = view.motion
        if path.motion is not None:
            problem = self._motion_mismatch(view, path.motion, hyp)
            if problem:
                deaths.append(_Death(depth, "AG-11.motion", problem, 1))
                return None
        elif hyp.conv is not None and actual is not None and actual != view.previous_request:
            deaths.append(
                _Death(
                    depth,
                    "AG-11.motion",
                    f"it asked for motion {actual} while in {hyp.conv.describe()} "
                    "with no transition asking for motion",
                    1,
                )
            )
            return None
        conv = hyp.conv
        if (
            conv is not None
            and conv.deadline is not None
            and view.t > conv.deadline + self.grace + _EPS
        ):
            case = "LM-8.timeout" if conv.protocol == "label_at_meeting" else "LX-9.timeout"
            deaths.append(
                _Death(
                    depth,
                    case,
                    f"it is still in {conv.describe()} at t={view.t:.2f}, although its "
                    f"{conv.timer} timer expired at t={conv.deadline:.2f}",
                    2,
                )
            )
            return None
        return hyp

    def _motion_mismatch(
        self, view: StepView, wanted: tuple[str, Any], hyp: Hypothesis
    ) -> str | None:
        kind, arg = wanted
        actual = view.motion
        expected: dict[str, Any]
        if kind == "goto_grounding":
            expected = {"kind": "goto", "x": arg[0], "y": arg[1]}
        elif kind == "follow_peer":
            expected = {"kind": "follow", "peer": arg}
        else:
            expected = {"kind": kind}
        if actual is None:
            if view.previous_request is not None and _same_motion(view.previous_request, expected):
                return None  # keeping a request equal to the one asked for
            return f"the machine asks for motion {expected['kind']} but the agent kept its request"
        if not _same_motion(actual, expected):
            return f"the machine asks for motion {expected} but the agent asked for {actual}"
        return None

    # -- successors ---------------------------------------------------------------

    def _successors(
        self, view: StepView, path: _Path, deaths: list[_Death], relax: str
    ) -> Iterable[_Path]:
        out: list[_Path] = []
        hyp = path.hyp
        conv = hyp.conv
        # Hidden inputs first (each at most once per step).
        if conv is not None:
            model = self.machines[conv.protocol]
            if (
                "timer" not in path.used
                and conv.timer is not None
                and conv.deadline is not None
                and view.t >= conv.deadline - _EPS
            ):
                for t in model.candidates(conv.role, conv.state, f"timer:{conv.timer}"):
                    out.extend(self._apply(view, path, t, None, deaths, used="timer"))
            if "abort" not in path.used:
                for t in model.candidates(conv.role, conv.state, "decision:abort"):
                    out.extend(self._apply(view, path, t, None, deaths, used="abort"))
            if "arrived" not in path.used and view.status == "arrived":
                for t in model.candidates(conv.role, conv.state, "perception:arrived"):
                    if self._guard(view, path, t, None):
                        out.extend(self._apply(view, path, t, None, deaths, used="arrived"))
        opening = self._opening(view, path, deaths)
        out.extend(opening)
        if path.i < len(view.inbox):
            out.extend(self._take_item(view, path, view.inbox[path.i], deaths, relax))
        return out

    def _opening(self, view: StepView, path: _Path, deaths: list[_Death]) -> list[_Path]:
        if "open" in path.used or path.j >= len(view.sent):
            return []
        m = view.sent[path.j]
        protocol = INVITATIONS.get(m["type"])
        if protocol is None:
            return []
        model = self.machines[protocol]
        hyp = path.hyp
        depth = (path.j + 1, path.i)
        if hyp.conv is not None:
            deaths.append(
                _Death(
                    depth,
                    "AG-2.open",
                    f"it opened a conversation with {_msg_text(m)} while holding "
                    f"{hyp.conv.describe()}",
                    1,
                )
            )
            return []
        if view.t < hyp.cooldown_until - _EPS:
            deaths.append(
                _Death(
                    depth,
                    "AG-5.cooldown",
                    f"it opened a conversation with {_msg_text(m)} while cooling down "
                    f"(until t={hyp.cooldown_until:.2f})",
                    2,
                )
            )
            return []
        if view.t < hyp.backoff_until(protocol) - _EPS:
            deaths.append(
                _Death(
                    depth,
                    "AG-6.backoff",
                    f"it sent {_msg_text(m)} while backing off from {protocol} "
                    f"(until t={hyp.backoff_until(protocol):.2f})",
                    2,
                )
            )
            return []
        if not isinstance(m["receiver"], int) or m["in_reply_to"] is not None:
            deaths.append(
                _Death(depth, "MSG-6.reply", f"an opening {_msg_text(m)} must reply to nothing", 1)
            )
            return []
        shown = None
        if protocol == "location_exchanger":
            shown = self._lx1_choice(view)
            if shown is None:
                deaths.append(
                    _Death(
                        depth,
                        "LX-1.radius",
                        f"it offered a demonstration ({_msg_text(m)}) holding no grounding "
                        f"within {self.params['demo_grounding_radius']} m (LX-1)",
                        1,
                    )
                )
                return []
        conv = Conv(protocol, model.initiator, "IDLE", int(m["receiver"]), str(m["conv"]))
        conv = replace(conv, shown=shown)
        start = replace(path, hyp=replace(hyp, conv=conv), used=path.used | {"open"})
        out: list[_Path] = []
        for t in model.candidates(model.initiator, "IDLE", model.opening_input):
            out.extend(self._apply(view, start, t, None, deaths))
        return out

    def _lx1_choice(self, view: StepView) -> tuple[int, float, float] | None:
        x, y = view.pose
        radius = float(self.params["demo_grounding_radius"])
        near = []
        for g in view.kb:
            d = math.hypot(float(g["x"]) - x, float(g["y"]) - y)
            if d <= radius + _EPS:
                near.append((d, -int(g["refcount"]), int(g["label"]), g))
        if not near:
            return None
        g = min(near, key=lambda e: e[:3])[3]
        return (int(g["label"]), float(g["x"]), float(g["y"]))

    def _take_item(
        self, view: StepView, path: _Path, item: Item, deaths: list[_Death], relax: str
    ) -> list[_Path]:
        skip = replace(path, i=path.i + 1)
        if item.kind != "valid" or item.message is None:
            return [skip]  # AG-8
        m = item.message
        key = (int(m["sender"]), int(m["msg_id"]))
        hyp = path.hyp
        if key in hyp.seen and relax != "dup":
            return [skip]  # AG-9
        seen = replace(hyp, seen=hyp.seen | {key})
        if m["type"] == "GOAL":
            return [replace(skip, hyp=seen)]  # GR-6
        protocol = INVITATIONS.get(m["type"])
        if protocol is not None:
            return self._invitation(view, replace(skip, hyp=seen), m, protocol, deaths)
        conv = hyp.conv
        routed = conv is not None and (
            relax == "stray"
            or (
                m["sender"] == conv.peer
                and m["conv"] == conv.conv_id
                and m["in_reply_to"] == conv.last_sent
            )
        )
        if not routed or conv is None:
            return [skip]  # AG-7
        model = self.machines[conv.protocol]
        rows = model.candidates(conv.role, conv.state, f"msg:{m['type']}")
        out: list[_Path] = []
        fed = replace(
            skip,
            hyp=replace(seen, conv=replace(conv, last_recv=int(m["msg_id"]))),
        )
        any_guard = False
        if (
            m["type"] == "LABEL_MEETING_LOC_NAME"
            and m.get("body", {}).get("label") in self._taken_labels(view, conv)
            and any(
                x["type"] == "LABEL_MEETING_ACCEPT" and x["conv"] == conv.conv_id
                for x in view.sent[path.j :]
            )
        ):
            deaths.append(
                _Death(
                    (path.j + 1, path.i),
                    "LM-7.taken",
                    f"it accepted label {m['body']['label']}, which it holds or reserves; "
                    "it must answer with a proposal of its own",
                    3,
                )
            )
        for t in rows:
            if self._guard(view, fed, t, m):
                any_guard = True
                out.extend(self._apply(view, fed, t, m, deaths))
        if not any_guard:
            out.append(skip)  # AG-10: the peer's error, ignored
        return out

    def _invitation(
        self, view: StepView, path: _Path, m: dict[str, Any], protocol: str, deaths: list[_Death]
    ) -> list[_Path]:
        hyp = path.hyp
        conv = hyp.conv
        model = self.machines[protocol]
        depth = (path.j + 1, path.i)
        if conv is not None:
            own = self.machines[conv.protocol]
            crossing = (
                conv.role == own.initiator
                and conv.state == own.opening_state
                and conv.peer == m["sender"]
            )
            if crossing and self.agent < int(m["sender"]):
                if any(x["in_reply_to"] == m["msg_id"] for x in view.sent[path.j :]):
                    deaths.append(
                        _Death(
                            (path.j + 1, path.i),
                            "AG-4.crossing",
                            f"crossing invitations with A{m['sender']}: the smaller id "
                            f"(A{self.agent}) must ignore {m['type']} and keep waiting",
                            3,
                        )
                    )
                return [path]  # AG-4: ours goes ahead, theirs is ignored
            if crossing:
                path = replace(path, hyp=replace(hyp, conv=None))  # AG-4: we yield
                if not any(x["in_reply_to"] == m["msg_id"] for x in view.sent[path.j :]):
                    deaths.append(
                        _Death(
                            (path.j, path.i),
                            "AG-4.crossing",
                            f"crossing invitations with A{m['sender']}: the larger id "
                            f"(A{self.agent}) must give up its own and answer {m['type']}",
                            3,
                        )
                    )
            else:
                # AG-3: refuse, keep the held conversation.
                expect = {
                    "type": self.declines[protocol],
                    "receiver": m["sender"],
                    "conv": m["conv"],
                    "in_reply_to": m["msg_id"],
                }
                if path.j < len(view.sent) and _envelope_matches(view.sent[path.j], expect):
                    return [replace(path, j=path.j + 1)]
                got = _msg_text(view.sent[path.j]) if path.j < len(view.sent) else "nothing"
                deaths.append(
                    _Death(
                        (path.j, path.i),
                        "AG-3.busy",
                        f"holding {conv.describe()}, it must refuse {m['type']} from "
                        f"A{m['sender']} with {self.declines[protocol]}; it sent {got}",
                        2,
                    )
                )
                return []
        cooling = view.t < path.hyp.cooldown_until - _EPS
        new = Conv(protocol, model.responder, "IDLE", int(m["sender"]), str(m["conv"]))
        start = replace(path, hyp=replace(path.hyp, conv=new))
        out: list[_Path] = []
        for t in model.candidates(model.responder, "IDLE", f"msg:{m['type']}"):
            if t.guard == "available" and cooling:
                if path.j < len(view.sent) and t.sends and view.sent[path.j]["type"] == t.sends[0]:
                    deaths.append(
                        _Death(
                            depth,
                            "AG-5.cooldown",
                            f"it accepted {m['type']} from A{m['sender']} with "
                            f"{view.sent[path.j]['type']} while cooling down "
                            f"(until t={path.hyp.cooldown_until:.2f}); it must refuse",
                            3,
                        )
                    )
                continue
            fed = replace(start, hyp=replace(start.hyp, conv=replace(new, last_recv=m["msg_id"])))
            out.extend(self._apply(view, fed, t, m, deaths))
        return out

    # -- guards and transitions -------------------------------------------------------

    def _taken_labels(self, view: StepView, conv: Conv) -> set[int]:
        return set(self._kb_labels(view)) | set(conv.proposed)

    def _kb_labels(self, view: StepView) -> dict[int, Mapping[str, Any]]:
        return {int(g["label"]): g for g in view.kb}

    def _guard(
        self, view: StepView, path: _Path, t: SpecTransition, m: dict[str, Any] | None
    ) -> bool:
        g = t.guard
        conv = path.hyp.conv
        if g is None or g in ("available", "unavailable", "may_initiate", "may_offer"):
            return True  # choices, or checked where the conversation opens
        assert conv is not None
        body = (m or {}).get("body", {})
        labels = self._kb_labels(view)
        if g in ("label_free", "label_taken"):
            label = body.get("label")
            free = label not in labels and label not in conv.proposed
            return free if g == "label_free" else not free
        if g == "label_is_proposal":
            return bool(conv.proposed) and body.get("label") == conv.proposed[-1]
        if g == "label_is_shown":
            return conv.shown is not None and body.get("label") == conv.shown[0]
        if g in ("grounding_held", "grounding_lost"):
            held = False
            if conv.shown is not None:
                now = labels.get(conv.shown[0])
                held = now is not None and (
                    math.hypot(float(now["x"]) - conv.shown[1], float(now["y"]) - conv.shown[2])
                    <= _EPS
                )
            return held if g == "grounding_held" else not held
        if g in ("peer_perceived", "peer_unperceived"):
            seen = view.last_seen.get(conv.peer)
            max_age = float(self.params["perception_max_age"])
            ok = seen is not None and view.t - seen <= max_age + _EPS
            return ok if g == "peer_perceived" else not ok
        raise ValueError(f"the monitor does not know guard {g!r} (spec/machines)")

    def _apply(
        self,
        view: StepView,
        path: _Path,
        t: SpecTransition,
        m: dict[str, Any] | None,
        deaths: list[_Death],
        used: str = "",
    ) -> list[_Path]:
        hyp = path.hyp
        conv = hyp.conv
        assert conv is not None
        model = self.machines[conv.protocol]
        if m is not None and m["type"] == "LABEL_MEETING_LOC_NAME":
            conv = replace(conv, incoming=int(m["body"]["label"]))
        j = path.j
        motion = path.motion
        cooldown = hyp.cooldown_until
        backoff = dict(hyp.backoff)
        kb = path.kb
        for output in t.outputs:
            kind, name = output.split(":", 1)
            if kind == "send":
                if j >= len(view.sent):
                    deaths.append(
                        _Death(
                            (j, path.i),
                            "AG-10.machine",
                            f"{t.id} ({conv.describe()}) must send {name}, but the agent "
                            "sent nothing more",
                            0,
                        )
                    )
                    return []
                sent = view.sent[j]
                problem = self._send_problem(view, conv, name, sent, m)
                if problem is not None:
                    case, text, prio = problem
                    deaths.append(
                        _Death((j, path.i), case, f"{t.id} ({conv.describe()}): {text}", prio)
                    )
                    return []
                conv = replace(conv, last_sent=int(sent["msg_id"]))
                if name == "LABEL_MEETING_LOC_NAME":
                    conv = replace(conv, proposed=(*conv.proposed, int(sent["body"]["label"])))
                if name == "THIS_IS_LOC":
                    conv = replace(conv, shown_count=int(sent["body"]["refcount"]))
                j += 1
            elif kind == "motion":
                arg: Any = None
                if name == "goto_grounding":
                    assert conv.shown is not None
                    arg = (conv.shown[1], conv.shown[2])
                elif name == "follow_peer":
                    arg = conv.peer
                motion = (name, arg)
            elif kind == "timer":
                conv = replace(conv, timer=name, deadline=view.t + model.timers[name])
            elif kind == "kb":
                kb = True
            elif kind == "backoff":
                backoff[name] = view.t + float(self.params["reinvite_backoff"])
            elif kind == "end" and name == "engaged":
                cooldown = view.t + float(self.params["cooldown"])
        new_conv: Conv | None = replace(conv, state=t.target)
        if t.target == "IDLE":
            new_conv = None
        new_hyp = replace(
            hyp, conv=new_conv, cooldown_until=cooldown, backoff=tuple(sorted(backoff.items()))
        )
        return [
            replace(
                path,
                hyp=new_hyp,
                j=j,
                motion=motion,
                kb=kb,
                used=path.used | {used} if used else path.used,
                taken=(*path.taken, t.id),
            )
        ]

    def _send_problem(
        self,
        view: StepView,
        conv: Conv,
        name: str,
        sent: dict[str, Any],
        m: dict[str, Any] | None,
    ) -> tuple[str, str, int] | None:
        types = VERDICTS if name == "verdict" else (name,)
        if sent["type"] not in types:
            return ("AG-10.machine", f"must send {name}; the agent sent {_msg_text(sent)}", 0)
        if sent["receiver"] != conv.peer:
            return ("AG-10.machine", f"{_msg_text(sent)} must go to A{conv.peer}", 1)
        if sent["conv"] != conv.conv_id:
            return ("MSG-4.conv", f"{_msg_text(sent)} must carry conv {conv.conv_id}", 1)
        if sent["in_reply_to"] != conv.last_recv:
            return (
                "MSG-6.reply",
                f"{_msg_text(sent)} must reply to msg_id {conv.last_recv}",
                1,
            )
        body = sent.get("body", {})
        labels = self._kb_labels(view)
        if name == "LABEL_MEETING_LOC_NAME":
            label = body.get("label")
            if label in labels or label in conv.proposed:
                why = "it holds it" if label in labels else "it proposed it before here"
                return ("LM-5.fresh", f"proposed label {label}, which is not fresh: {why}", 2)
        if name == "LABEL_MEETING_ACCEPT" and m is not None:
            wanted = m.get("body", {}).get("label")
            if body.get("label") != wanted:
                return ("AG-10.machine", f"accepted {body.get('label')}, not {wanted}", 1)
        if name == "THIS_IS_LOC":
            if conv.shown is None or body.get("label") != conv.shown[0]:
                return (
                    "LX-6.shown",
                    f"THIS_IS_LOC names {body.get('label')}, not the demonstrated grounding "
                    f"{None if conv.shown is None else conv.shown[0]} chosen by LX-1",
                    2,
                )
            held = labels.get(conv.shown[0])
            if held is None or int(held["refcount"]) != body.get("refcount"):
                count = None if held is None else held["refcount"]
                return (
                    "LX-6.shown",
                    f"THIS_IS_LOC carries refcount {body.get('refcount')}, not its count {count}",
                    2,
                )
        return None


def _routes(conv: Conv | None, m: Mapping[str, Any]) -> bool:
    """AG-7: whether message `m` belongs to conversation `conv`."""
    return (
        conv is not None
        and m["sender"] == conv.peer
        and m["conv"] == conv.conv_id
        and m["in_reply_to"] == conv.last_sent
    )


def _envelope_matches(sent: Mapping[str, Any], expect: Mapping[str, Any]) -> bool:
    return all(sent.get(k) == v for k, v in expect.items())


def _same_motion(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    if a.get("kind") != b.get("kind"):
        return False
    if a["kind"] == "goto":
        return math.hypot(float(a["x"]) - float(b["x"]), float(a["y"]) - float(b["y"])) <= 1e-6
    if a["kind"] in ("follow", "face"):
        return bool(a.get("peer") == b.get("peer"))
    return True
