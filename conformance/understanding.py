"""The receiving side of goal references: what an agent understood from the goal
broadcasts it received (GR-5), read through the `goal_understood` hook (PORT-15) of
port version 2.

`understanding_scene(pick, checker, subject, sender)` plays one scene in a world the
bounds scenario (`groundconformance.bounds`) made for it: the **subject** stands at a
drawn pose, so that its private frame is turned and shifted against the world's, and
the **sender** waits far away. The subject is given groundings with labels the suite
chooses (the `create_grounding` hook): three at least a metre apart, and now and then a
fourth within epsilon of one of them. The suite then hands the subject `GOAL`
broadcasts in the sender's name, one a step, alternating references it cannot
understand (a label it does not hold; a symbolic pair with a label it lacks, or with
both labels at the same place by KB-5) with references it can (an indexical one of a
held label, a symbolic one over two distant labels with a drawn angle and distance),
and asks `goal_understood` after each. Last comes `begin_iteration` (PORT-12), after
which nothing is understood. Each answer is judged against the suite's own reading of
the subject's groundings (`list_groundings`, mapped into the world):

- `GR-5.understood`: the answer says understood exactly when the latest reference the
  subject could understand since the task began exists (a reference it cannot
  understand leaves the answer as it was);
- `GR-5.place`: an understood answer names the kind of that reference, and its point,
  mapped from the subject's frame into the world, lies within the checker's tolerance
  of the suite's decoding in world coordinates (the place of the label; g' of GR-3).

A symbolic pair is placed well clear of epsilon on either side (at most half of it, or
at least a metre), so that no answer turns on the last bits of a distance. An agent
of port version 1 has no such hook: the scene is never played for it, and the runner
reports both cases as not applicable (`Case.port_version`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from groundconformance.checks import Checker

__all__ = ["UNDERSTANDING_PORT_VERSION", "decode_in_world", "understanding_scene"]

UNDERSTANDING_PORT_VERSION = 2
"""The port version that brought the `goal_understood` hook (PORT-16)."""

Point = tuple[float, float]
Pick = Callable[[Sequence[Any]], Any]

_REACH = 3.0  # metres from the subject within which its groundings lie
_APART = 1.0  # the least distance between two of its distant groundings


def decode_in_world(
    ref: Mapping[str, Any], places: Mapping[int, Point], epsilon: float
) -> Point | None:
    """Where `ref` points in the world, by the groundings `places` (label -> world
    point), or None when GR-5 says it is not understood: a label is missing, or the
    two of a symbolic reference are the same place (at most `epsilon` apart, KB-5)."""
    if ref["kind"] == "indexical":
        return places.get(int(ref["label"]))
    p1, p2 = places.get(int(ref["p1"])), places.get(int(ref["p2"]))
    if p1 is None or p2 is None:
        return None
    ux, uy = p2[0] - p1[0], p2[1] - p1[1]
    norm = math.hypot(ux, uy)
    if norm <= epsilon:
        return None
    angle = math.atan2(uy, ux) + 2.0 * math.pi * float(ref["a"])
    d = float(ref["d"]) * norm
    return (p2[0] + d * math.cos(angle), p2[1] + d * math.sin(angle))


def _spots(rng: np.random.Generator, origin: Point, n: int) -> list[Point]:
    """`n` world points between 1 m and _REACH from `origin`, pairwise _APART or more."""
    out: list[Point] = []
    while len(out) < n:
        r = float(rng.uniform(1.0, _REACH))
        phi = float(rng.uniform(-math.pi, math.pi))
        p = (origin[0] + r * math.cos(phi), origin[1] + r * math.sin(phi))
        if all(math.dist(p, q) >= _APART for q in out):
            out.append(p)
    return out


class _Scene:
    """The bookkeeping of one scene: the references sent and what they should give."""

    def __init__(self, checker: Checker, subject: int, sender: int) -> None:
        self.checker = checker
        self.subject = subject
        self.sender = sender
        self.sent = 0
        self.expected: tuple[dict[str, Any], Point] | None = None

    def places(self) -> dict[int, Point]:
        """The subject's groundings as it listed them last, in world coordinates."""
        world = self.checker.world
        return {
            int(g["label"]): world.to_world(self.subject, float(g["x"]), float(g["y"]))
            for g in self.checker.kb.get(self.subject, [])
        }

    def tell(self, ref: dict[str, Any]) -> None:
        """Hand the subject one goal broadcast in the sender's name, let it step, and
        judge what it says it understood."""
        self.sent += 1
        message = {
            "v": 1,
            "type": "GOAL",
            "sender": self.sender,
            "receiver": "*",
            "conv": f"goal-{self.sent}",
            "msg_id": self.sent,
            "in_reply_to": None,
            "body": {"ref": ref},
        }
        # straight into the inbox, as the network would hand it over: not through
        # Checker.inject, whose items are strays and bad input (AG-7, AG-8)
        self.checker.world.inject(self.subject, message)
        self.checker.tick(0.1)
        point = decode_in_world(ref, self.places(), float(self.checker.params["epsilon"]))
        if point is not None:
            self.expected = (ref, point)
        self.judge(f"after the goal reference {ref}")

    def new_task(self) -> None:
        """begin_iteration (PORT-12): the references of the last task are forgotten."""
        self.checker.world.hook(self.subject, {"hook": "begin_iteration"})
        self.expected = None
        self.judge("after begin_iteration")

    def judge(self, when: str) -> None:
        c = self.checker
        a = self.subject
        answer = c.world.hook(a, {"hook": "goal_understood"})
        c.exercise("GR-5.understood")
        held = ", ".join(
            f"{label} at ({x:.2f}, {y:.2f})" for label, (x, y) in sorted(self.places().items())
        )
        if bool(answer["understood"]) != (self.expected is not None):
            if self.expected is None:
                why = "no reference of this task that it can understand (GR-5)"
            else:
                why = f"the reference {self.expected[0]}, which it can understand (GR-5)"
            c.violation(
                "GR-5.understood",
                a,
                f"A{a} answered goal_understood {answer} {when}; it holds {held} (world "
                f"coordinates), and the latest understood reference of the task is {why}",
            )
            return
        if self.expected is None:
            return
        ref, want = self.expected
        c.exercise("GR-5.place")
        if answer["kind"] != ref["kind"]:
            c.violation(
                "GR-5.place",
                a,
                f"A{a} answered goal_understood {answer} {when}: the latest reference it "
                f"can understand is {ref}, of kind {ref['kind']}",
            )
            return
        x, y = float(answer["point"]["x"]), float(answer["point"]["y"])
        got = c.world.to_world(a, x, y)
        off = math.dist(got, want)
        if off > c.tolerance:
            c.violation(
                "GR-5.place",
                a,
                f"A{a} answered goal_understood with the point ({x:.2f}, {y:.2f}) of its "
                f"frame {when}, ({got[0]:.2f}, {got[1]:.2f}) in the world; the latest "
                f"reference it can understand, {ref}, decodes by its groundings ({held}, "
                f"world coordinates) to ({want[0]:.2f}, {want[1]:.2f}), {off:.2f} m away",
            )


def understanding_scene(
    pick: Pick, rng: np.random.Generator, checker: Checker, subject: int, sender: int
) -> None:
    """Play one scene (see the module docstring); `pick` and `rng` draw its choices.
    The subject must speak port version 2; the sender stays out of its sight."""
    world = checker.world
    p = checker.params
    low, high = int(p["label_min"]), int(p["label_max"])
    epsilon = float(p["epsilon"])
    # four labels to hold and one to lack; a narrower label range gives fewer
    size = high - low + 1
    drawn = rng.choice(np.arange(low, high + 1), size=min(5, size), replace=False)
    labels = [int(x) for x in drawn]
    # with a range of one label there is none to lack: every reference is understood
    held, unheld = (labels[:-1], labels[-1]) if len(labels) > 1 else (labels, None)
    distant = held[:3]
    close = held[3] if len(held) > 3 else None
    near = distant[0]
    far_a, far_b = distant[min(1, len(distant) - 1)], distant[-1]
    origin = world.world_position(subject)
    spots = dict(zip(distant, _spots(rng, origin, len(distant)), strict=True))
    if close is not None and pick([False, True]):
        # within epsilon of `near` (at most half of it): the same place by KB-5, so a
        # symbolic pair of the two is not understood
        r = float(rng.uniform(0.1, 0.5)) * epsilon
        phi = float(rng.uniform(-math.pi, math.pi))
        spots[close] = (spots[near][0] + r * math.cos(phi), spots[near][1] + r * math.sin(phi))
    for label, (x, y) in spots.items():
        # counts of 2 and more, so that no insertion's flooding guard deletes another
        if checker.create_grounding(subject, x, y, label=label, refcount=pick([2, 3, 4])) is None:
            return  # the agent made none: nothing here to understand by
    checker.tick(0.1)
    scene = _Scene(checker, subject, sender)
    scene.judge("before any goal reference")

    def symbolic(p1: int, p2: int) -> dict[str, Any]:
        a = float(rng.uniform(0.0, 1.0))
        d = float(rng.uniform(0.2, 2.5))
        return {"kind": "symbolic", "p1": p1, "p2": p2, "a": a, "d": d}

    unknown = []
    if unheld is not None:
        unknown.append({"kind": "indexical", "label": unheld})
        unknown.append(symbolic(*pick([(unheld, far_a), (far_b, unheld)])))
    if close is not None and close in spots:
        unknown.append(symbolic(*pick([(near, close), (close, near)])))
    first, second = pick([("indexical", "symbolic"), ("symbolic", "indexical")])

    def known(kind: str) -> dict[str, Any]:
        if kind == "indexical" or len(distant) < 2:
            return {"kind": "indexical", "label": pick(distant)}
        i = pick(range(len(distant)))
        j = pick([k for k in range(len(distant)) if k != i])
        return symbolic(distant[i], distant[j])

    # unknown, known, unknown, known of the other kind, unknown: each unknown one after
    # a known one must leave the answer as it was
    if unknown:
        order = [pick(unknown), known(first), pick(unknown), known(second), pick(unknown)]
    else:
        order = [known(first), known(second)]
    for ref in order:
        scene.tell(ref)
    scene.new_task()
