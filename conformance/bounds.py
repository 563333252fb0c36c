"""The bounds scenario: agents, peers, groundings and goals placed on both sides of the
bounds the spec draws, so that the choices the agents make there are judged.

`bounds_test(config, sink)` is the body of a `@given(st.data())` test (the runner's
`bounds` scenario). Each example is a fresh world of 2..4 agents, one of which, the
**subject**, starts at the world's origin with heading 0 (so that its private frame is
the world's, and points the harness places are exact in it: equal distances stay
equal). The other agents never open conversations (PORT-10 `autonomous: false`) and
answer what they are asked. One episode is drawn:

- `meeting`: the subject opens conversations on its own (`autonomous: true`) with peers
  just inside and just outside `meeting_range`, on the axes and the diagonals, two of
  them at equal distances now and then; sometimes it already holds a grounding at the
  meeting place of one peer (LM-1), or one within `demo_grounding_radius` of itself, so
  that LX-1 holds and LM-1 asks for a demonstration instead;
- `demo`: the subject holds groundings just inside and just outside
  `demo_grounding_radius` (and farther), two at equal distances now and then with
  equal or different counts, and peers stand just inside and just outside `demo_range`;
  it offers on its own or, now and then (always, for an agent that refuses
  `autonomous: true`), when the `initiate` hook asks, and the demonstration runs until
  it shows its grounding (LX-1);
- `goal`: the subject holds one to four groundings on a half-metre grid, with counts
  that make GR-4's choice of the pair and GR-2's choice of the label turn on their tie
  rules, or with no pair far enough apart (so a symbolic sender falls back to an
  indexical reference), and sees the goal;
- `understand`: the subject, at a drawn pose (its frame turned against the world's),
  receives goal references it can and cannot understand and says what it understood
  (`groundconformance.understanding`, GR-5, PORT-15); only for an agent of port
  version 2, and last, so that the episodes before it draw what they drew without it.

Every step goes through a `groundconformance.checks.Checker`, which judges the openings
(`groundconformance.openings`), the goal references and everything else it judges in
the other scenarios.

Whether the agent runs autonomously is probed once per run: an agent that refuses
`autonomous: true` (PORT-10) gets its demonstrations by `initiate` and no `meeting`
episode, so the cases of its own openings are not applicable; an agent that refuses the
key altogether runs with its own default and never autonomously.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

import numpy as np
from hypothesis import strategies as st

from groundconformance.adapters import AgentHandle, HandleFactory
from groundconformance.checks import Checker
from groundconformance.errors import AdapterError
from groundconformance.harness import HarnessWorld
from groundconformance.scheduler import AdapterAbort, RunConfig, Sink, _raise_new
from groundconformance.understanding import UNDERSTANDING_PORT_VERSION, understanding_scene

__all__ = ["BOUNDS_CASES", "bounds_test", "probe_autonomy"]

BOUNDS_CASES = (
    "LM-1.",
    "LX-1.",
    "AG-14.",
    "GR-2.",
    "GR-3.",
    "GR-4.",
    "GR-5.",
)
"""Prefixes of the cases this scenario is for: the runner skips it when none is selected."""

_ABORT_TRACE_LINES = 30
_COMPASS = [k * math.pi / 4.0 for k in range(8)]
_AXES = [0.0, math.pi / 2.0, math.pi, 3.0 * math.pi / 2.0]
_DIAGONALS = [a for a in _COMPASS if a not in _AXES]
_GOAL_MARKER = 7000
_AWAY = 80.0  # metres: far beyond perception, where the other agents wait in a goal episode


T = TypeVar("T")


class _Picker:
    """Draws a scene's choices from a generator seeded by one hypothesis draw.

    Each example's scene is then uniform over the choices: hypothesis, left to draw
    each choice itself, repeats a few scenes over and over in a few dozen examples
    (measured: the same demonstration scene 7 times in 30), and a scene with one
    episode of at most four agents needs no shrinking beyond its seed.
    """

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, options: Sequence[T]) -> T:
        return options[int(self.rng.integers(len(options)))]


def _exact_point(d: float, angle: float) -> tuple[float, float]:
    """The point at distance d and `angle` from the origin; exact on the axes (so that
    two points on different axes are exactly as far)."""
    for k, axis in enumerate(_AXES):
        if angle == axis:
            return [(d, 0.0), (0.0, d), (-d, 0.0), (0.0, -d)][k]
    return (d * math.cos(angle), d * math.sin(angle))


def probe_autonomy(config: RunConfig) -> tuple[dict[str, Any], str]:
    """Which `autonomous` values the agent accepts (PORT-10), by starting one agent
    with each: the parameter object for agents that must open nothing (the run's with
    `"autonomous": false`, or the run's alone for an agent that refuses the key, which
    then keeps its own default) and "" when `"autonomous": true` is accepted, else the
    agent's refusal. Raises nothing: an agent that starts with neither shows that when
    the scenario starts it again."""
    base = dict(config.agent_params)
    answers: dict[bool, str] = {}
    for mode in (True, False):
        try:
            handle = config.factory(1, 0, {**base, "autonomous": mode})
        except AdapterError as exc:
            answers[mode] = exc.report().splitlines()[0]
            continue
        handle.close()
        answers[mode] = ""
    refusal = answers[True]
    if not answers[False]:
        return {**base, "autonomous": False}, refusal
    return base, refusal or answers[False]


def _agents(
    factory: HandleFactory, subject: int, mine: Mapping[str, Any], others: Mapping[str, Any]
) -> HandleFactory:
    """A factory handing the subject its parameters and every other agent theirs."""

    def make(agent_id: int, seed: int, params: Mapping[str, Any]) -> AgentHandle:
        return factory(agent_id, seed, dict(mine if agent_id == subject else others))

    return make


def bounds_test(config: RunConfig, sink: Sink) -> Callable[[st.DataObject], None]:
    """The body of the bounds scenario, for `hypothesis.given(st.data())`."""

    probed: list[tuple[dict[str, Any], str]] = []
    versions: list[int] = []  # the port version of the agent, once a world has shown it
    p = config.protocol
    meeting_range = float(p["meeting_range"])
    demo_range = float(p["demo_range"])
    radius = float(p["demo_grounding_radius"])
    low, high = int(p["label_min"]), int(p["label_max"])

    def around(bound: float) -> list[float]:
        """Just inside and just outside a bound, by margins beyond the tolerance."""
        return [bound - 0.3, bound - 0.12, bound + 0.12, bound + 0.3]

    def body(data: st.DataObject) -> None:
        if not probed:  # once per run, before the first scene
            probed.append(probe_autonomy(config))
        quiet, refusal = probed[0]
        autonomous_ok = refusal == "" and quiet.get("autonomous") is False
        # every example plays each kind of episode once, each in a world of its own, so
        # that every kind is tried as often
        kinds = ["meeting", "demo", "goal"] if autonomous_ok else ["demo", "goal"]
        pick = _Picker(data.draw(st.integers(0, 2**31 - 1), label="scene seed"))
        sink.example_starts()
        reached: set[str] = set()  # the cases this example (schedule) applied
        try:
            for kind in kinds:
                episode(pick, kind, quiet, autonomous_ok, reached)
            if not versions or versions[0] >= UNDERSTANDING_PORT_VERSION:
                understand(pick, quiet, reached)
        finally:
            sink.schedule_reached(reached)  # its cases, and the clauses they check

    def episode(
        pick: _Picker, kind: str, quiet: dict[str, Any], autonomous_ok: bool, reached: set[str]
    ) -> None:
        n = pick(range(2, min(4, max(2, config.max_agents)) + 1))
        subject = pick(range(1, n + 1))
        asked = kind == "demo" and (not autonomous_ok or pick([False, False, False, True]))
        mine = {**quiet, "autonomous": kind != "goal" and not asked} if autonomous_ok else quiet
        rng = pick.rng
        ids = list(range(1, n + 1))
        poses = []
        for a in ids:
            if a == subject:
                poses.append((0.0, 0.0, 0.0))
            else:
                poses.append((_AWAY * a, _AWAY, float(rng.uniform(-math.pi, math.pi))))
        try:
            world = HarnessWorld(_agents(config.factory, subject, mine, quiet), rng, n, poses=poses)
        except AdapterError as exc:
            raise AdapterAbort(exc, "") from exc
        checker = Checker(world, config.protocol, tolerance=config.tolerance, grace=config.grace)
        others = [a for a in ids if a != subject]
        with _playing(world, checker, sink, reached):
            if kind == "meeting":
                _meeting(pick, checker, subject, others, around(meeting_range), radius)
            elif kind == "demo":
                _demo(pick, checker, subject, others, around(demo_range), asked, radius)
            else:
                _goal(pick, checker, subject, low, high)
            _raise_new(checker, config, 0, sink)

    def understand(pick: _Picker, quiet: dict[str, Any], reached: set[str]) -> None:
        rng = pick.rng
        subject, sender = pick([(1, 2), (2, 1)])
        pose = (
            float(rng.uniform(-5.0, 5.0)),
            float(rng.uniform(-5.0, 5.0)),
            float(rng.uniform(-math.pi, math.pi)),
        )
        away = (_AWAY, _AWAY, 0.0)
        poses = [pose, away] if subject == 1 else [away, pose]
        try:
            world = HarnessWorld(config.factory, rng, 2, poses=poses, params=quiet)
        except AdapterError as exc:
            raise AdapterAbort(exc, "") from exc
        checker = Checker(world, config.protocol, tolerance=config.tolerance, grace=config.grace)
        with _playing(world, checker, sink, reached):
            if not versions:
                versions.append(world.handle(subject).port_version)
            if versions[0] >= UNDERSTANDING_PORT_VERSION:
                understanding_scene(pick, rng, checker, subject, sender)
                _raise_new(checker, config, 0, sink)

    return body


@contextmanager
def _playing(
    world: HarnessWorld, checker: Checker, sink: Sink, reached: set[str]
) -> Iterator[None]:
    """Around one scene: an adapter error aborts the run with the world's last trace
    lines, and whatever happens the cases the scene exercised are counted and the world
    is closed."""
    try:
        yield
    except AdapterError as exc:
        raise AdapterAbort(exc, world.trace.render(last=_ABORT_TRACE_LINES)) from exc
    finally:
        sink.exercised.update(checker.exercised)
        reached.update(c for c, k in checker.exercised.items() if k > 0)
        world.close()


def _place_peers(
    pick: _Picker,
    checker: Checker,
    others: list[int],
    distance: list[float],
) -> list[tuple[float, float]]:
    """Put every other agent at a drawn distance and compass direction from the subject
    (at the origin); now and then the second stands exactly as far as the first."""
    world = checker.world
    spots: list[tuple[float, float]] = []
    tie = len(others) > 1 and pick([False, False, True])
    used: set[float] = set()
    for k, a in enumerate(others):
        if tie and k == 1:
            dist = math.hypot(*spots[0])  # exactly as far: the first is on an axis
        elif k == 0:
            dist = pick(distance[:4])  # the first at the bound
        else:
            # farther than the first, which is thus the nearest (or tied for it): a peer
            # just outside a bound is then the one a wrong bound would pick
            first = math.hypot(*spots[0])
            dist = pick([d for d in distance if d > first] + [first + 0.5])
        if tie and k < 2:
            directions = _AXES
        elif k == 0 and dist > distance[1]:
            directions = _DIAGONALS  # just outside, where a square reaches farthest
        else:
            directions = _COMPASS
        angle = pick(directions)
        if angle in used:
            angle = next(x for x in _COMPASS if x not in used)
        used.add(angle)
        spot = _exact_point(dist, angle)
        world.place(a, *spot)
        spots.append(spot)
    return spots


def _meeting(
    pick: _Picker,
    checker: Checker,
    subject: int,
    others: list[int],
    distance: list[float],
    radius: float,
) -> None:
    spots = _place_peers(pick, checker, others, [*distance, 2.0, 3.0])
    extra = pick(["none", "place", "demo"])
    if extra == "place":
        # A grounding at the meeting place of the first peer (LM-1). It lies within
        # demo_grounding_radius, so LX-1 holds first: the offer it makes is refused,
        # and while it backs off from offers (AG-6) the meeting trigger is its own.
        x, y = spots[0]
        checker.create_grounding(subject, x / 2.0, y / 2.0, refcount=2)
        checker.tick(0.1)
        _refuse_offers(checker, subject)
    elif extra == "demo":
        # a grounding near the subject, away from the peers: LX-1 holds (LM-1)
        x, y = spots[0]
        d = math.hypot(x, y)
        checker.create_grounding(subject, -x / d * 0.6 * radius, -y / d * 0.6 * radius, refcount=2)
    _run(checker, pick(range(2, 7)))


def _run(checker: Checker, ticks: int) -> None:
    """Up to `ticks` steps of 0.5 s, ending early once two steps in a row found every
    agent surely idle and nothing in flight (over stdio every step is a round trip)."""
    quiet = 0
    for k in range(ticks):
        checker.tick(0.5)
        idle = not checker.world.in_flight() and all(
            all(h.conv is None for h in m.hyps) for m in checker.monitors.values()
        )
        quiet = quiet + 1 if idle and k >= 1 else 0
        if quiet >= 2:
            return


def _refuse_offers(checker: Checker, subject: int) -> None:
    """Answer every offer the subject has in flight with a refusal in its peer's name
    (the offer itself is lost), so that the subject backs off from offers (AG-6)."""
    world = checker.world
    for item in world.in_flight():
        m = item.message
        if item.sender != subject or m["type"] != "DEMO_LOC":
            continue
        checker.network_fault(item.seq)
        world.drop(item.seq)
        refusal = {
            "v": 1,
            "type": "DEMO_DECLINE",
            "sender": item.receiver,
            "receiver": subject,
            "conv": m["conv"],
            "msg_id": 1,  # its peer never saw the offer, and has sent nothing to it
            "in_reply_to": m["msg_id"],
            "body": {},
        }
        checker.inject(subject, refusal)


def _demo(
    pick: _Picker,
    checker: Checker,
    subject: int,
    others: list[int],
    distance: list[float],
    asked: bool,
    radius: float,
) -> None:
    world = checker.world
    # The groundings first, with the peers out of sight, so the subject opens nothing
    # before the scene is set.
    for a in others:
        world.set_visible(subject, a, False)
    inside = [radius - 0.3, radius - 0.12]
    outside = [radius + 0.12, radius + 0.3, 4.0]
    layouts = ["outside", "two inside", "two inside", "equal", "inside and out", "one"]
    layout = pick(layouts)
    counts = [pick([2, 3, 4])]
    if layout == "outside":  # nothing to offer: LX-1 does not hold
        spots = [pick(outside)]
    elif layout == "two inside":  # the nearer and a farther one, mostly the heavier
        spots = [pick([1.0, 1.6]), pick(inside)]
        counts = list(pick([(2, 3), (2, 4), (3, 4), (3, 2)]))
    elif layout == "equal":  # exactly as far: the counts, then the labels decide
        spots = [pick([1.0, 1.6, *inside])] * 2
    elif layout == "inside and out":  # the one outside may have the higher count
        spots = [pick(inside), pick(outside)]
    else:
        spots = [pick([*inside, 1.0, 1.6])]
    used: set[float] = set()
    while len(counts) < len(spots):
        counts.append(pick([2, 3, 4]))
    for d, count in zip(spots, counts, strict=True):
        # on the axes, so that equal distances stay exactly equal in the subject's frame
        angle = pick(_AXES)
        if angle in used:
            angle = next(x for x in _AXES if x not in used)
        used.add(angle)
        # counts of 2 and more, so that no insertion's flooding guard deletes another
        checker.create_grounding(subject, *_exact_point(d, angle), refcount=count)
    _place_peers(pick, checker, others, [*distance, 3.0, 4.5])
    checker.tick(0.1)  # the subject knows where it stands before anything is asked
    for a in others:
        world.set_visible(subject, a, None)
    if asked:
        target = pick(others)
        checker.initiate(subject, "location_exchanger", target)
    _run(checker, pick([16, 22]))


def _goal(pick: _Picker, checker: Checker, subject: int, low: int, high: int) -> None:
    world = checker.world
    grid = [v * 0.5 for v in range(-6, 7)]
    k = pick([1, 2, 3, 4])
    for _ in range(k):
        x, y = pick(grid), pick(grid)
        count = pick([1, 2, 3, 4])
        label = pick([None, None, int(pick.rng.integers(low, high + 1))])
        checker.create_grounding(subject, x, y, label=label, refcount=count)
    gx, gy = pick(grid), pick(grid)
    world.place_marker(_GOAL_MARKER, "goal", gx, gy)
    checker.tick(0.1)
    checker.tick(0.1)
