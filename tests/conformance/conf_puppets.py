"""Helpers for the conformance tests: a scriptable in-process agent and message builders.

A `Puppet` records every observation it gets and answers each step with the next
action of its script (an empty action when the script is used up). Its hooks keep a
small list of groundings. `PuppetFactory` remembers every puppet it made, by agent id
and generation, so tests can script them and read what they saw.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
TINY_AGENT = [sys.executable, str(HERE / "conf_tiny_agent.py")]
BROKEN_AGENT = [sys.executable, str(HERE / "conf_broken_agent.py")]

EMPTY_ACTION: dict[str, Any] = {"messages": [], "motion": None}


def action(*messages: dict[str, Any], motion: dict[str, Any] | None = None) -> dict[str, Any]:
    """An action sending `messages` with motion request `motion`."""
    return {"messages": list(messages), "motion": motion}


def message(
    sender: int,
    receiver: int | str,
    mtype: str = "LABEL_MEETING_START",
    body: dict[str, Any] | None = None,
    *,
    msg_id: int = 0,
    conv: str = "c1",
    in_reply_to: int | None = None,
) -> dict[str, Any]:
    """A valid protocol message (its body must fit its type)."""
    return {
        "v": 1,
        "type": mtype,
        "sender": sender,
        "receiver": receiver,
        "conv": conv,
        "msg_id": msg_id,
        "in_reply_to": in_reply_to,
        "body": dict(body or {}),
    }


class Puppet:
    """A scriptable agent (see the module docstring)."""

    def __init__(self, agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> None:
        self.agent_id = agent_id
        self.rng = rng
        self.params = params
        self.first_draw = int(rng.integers(1 << 30))
        self.script: list[Any] = []
        self.observations: list[dict[str, Any]] = []
        self.groundings: list[dict[str, Any]] = []

    def step(self, obs: dict[str, Any]) -> Any:
        self.observations.append(obs)
        return self.script.pop(0) if self.script else {"messages": [], "motion": None}

    def hook(self, request: dict[str, Any]) -> Any:
        if request["hook"] == "list_groundings":
            return {"groundings": list(self.groundings)}
        if request["hook"] == "create_grounding":
            label = request.get("label")
            if label is None:
                used = {g["label"] for g in self.groundings}
                label = int(self.rng.integers(0, 10001))
                while label in used:
                    label = int(self.rng.integers(0, 10001))
            x, y = request["x"], request["y"]
            self.groundings = [
                g
                for g in self.groundings
                if g["label"] != label
                and not (g["refcount"] == 1 and math.hypot(g["x"] - x, g["y"] - y) < 1.5)
            ]
            made = {"label": label, "x": x, "y": y, "refcount": request.get("refcount", 1)}
            self.groundings.append(made)
            return {"grounding": made}
        return {"accepted": bool(self.groundings)}


class PuppetFactory:
    """An in-process agent factory that keeps every puppet it made."""

    def __init__(self) -> None:
        self.made: dict[int, list[Puppet]] = {}

    def __call__(self, agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
        puppet = Puppet(agent_id, rng, params)
        self.made.setdefault(agent_id, []).append(puppet)
        return puppet

    def __getitem__(self, agent_id: int) -> Puppet:
        """The latest puppet of `agent_id`."""
        return self.made[agent_id][-1]


def make_puppet(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
    """A module-level factory, for `--factory conf_puppets:make_puppet`."""
    return Puppet(agent_id, rng, params)


class Chatty(Puppet):
    """A puppet that prints to standard output on every step (a common agent bug)."""

    def step(self, obs: dict[str, Any]) -> Any:
        print(f"debug: stepping at t={obs['t']}")
        return super().step(obs)


def make_chatty(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
    """A factory of `Chatty` puppets, for `python -m groundconformance.serve`."""
    return Chatty(agent_id, rng, params)


class Quitter(Puppet):
    """A puppet that calls `sys.exit(0)` in its second step (an agent "shutting down")."""

    def step(self, obs: dict[str, Any]) -> Any:
        if self.observations:
            sys.exit(0)
        return super().step(obs)


def make_quitter(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
    """A factory of `Quitter` puppets, for `--factory conf_puppets:make_quitter`."""
    return Quitter(agent_id, rng, params)


class Sleeper(Puppet):
    """A puppet that sleeps for a minute in its second step (an agent stuck in a loop).
    `woke` counts the sleeps that ran to their end: a harness that waited for one to
    return, instead of giving up at its timeout, would leave it above 0."""

    woke = 0

    def step(self, obs: dict[str, Any]) -> Any:
        if self.observations:
            time.sleep(60)
            Sleeper.woke += 1
        return super().step(obs)


def make_sleeper(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
    """A factory of `Sleeper` puppets, for `--factory conf_puppets:make_sleeper`."""
    return Sleeper(agent_id, rng, params)


class Forger(Puppet):
    """A puppet whose knowledge base lists one label at two places (KB-2) once it has
    taken 20 steps: it fails in nearly every schedule, late enough that shrinking the
    failure takes many schedules."""

    def hook(self, request: dict[str, Any]) -> Any:
        if request["hook"] == "list_groundings" and len(self.observations) >= 20:
            twice = [{"label": 7, "x": 0.0, "y": 0.0, "refcount": 1}]
            return {"groundings": [*twice, {**twice[0], "x": 5.0}]}
        return super().hook(request)


def make_forger(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
    """A factory of `Forger` puppets."""
    return Forger(agent_id, rng, params)


class Dawdler(Puppet):
    """A puppet that takes 0.2 s over every other step: never too slow for one answer,
    but a run against it would last for ever without a budget."""

    def step(self, obs: dict[str, Any]) -> Any:
        if len(self.observations) % 2:
            time.sleep(0.2)
        return super().step(obs)


def make_dawdler(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Puppet:
    """A factory of `Dawdler` puppets, for `--factory conf_puppets:make_dawdler`."""
    return Dawdler(agent_id, rng, params)
