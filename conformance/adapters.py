"""The one interface the suite drives agents through, and its in-process implementation.

An `AgentHandle` is one running agent behind the agent port (spec/port.md): `step`
hands it an observation and returns its action (PORT-2), `hook` calls a test hook
(PORT-11), `close` ends it. Every value that comes back has been checked against the
port schema, so the harness can trust its shape; an agent that breaks the port raises
an `AdapterError` subclass instead (see `conformance.errors`).

A `HandleFactory` makes handles: `factory(agent_id, seed, params) -> AgentHandle`. The
harness calls it once per agent, and again when it restarts a crashed agent.
`in_process(agent_factory)` turns a Python agent factory (PORT-10:
`agent_factory(agent_id, rng, params)` returning an object with `step` and `hook`) into
one; `conformance.stdio.subprocess_factory(command)` makes one for an external program.
"""

from __future__ import annotations

import importlib
import json
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from typing import Any, Protocol, Self

import numpy as np

from conformance.errors import AgentCrashed, AgentSchemaInvalid, AgentWrongFrame
from conformance.schemas import cached_port_problems, frame_problems, hook_result_problems

__all__ = [
    "AgentFactory",
    "AgentHandle",
    "HandleFactory",
    "InProcessHandle",
    "PortAgent",
    "check_hook_request",
    "in_process",
    "json_copy",
    "load_factory",
]


class PortAgent(Protocol):
    """What an in-process agent object offers (the in-process binding of spec/port.md)."""

    def step(self, obs: dict[str, Any]) -> dict[str, Any]: ...

    def hook(self, request: dict[str, Any]) -> dict[str, Any]: ...


AgentFactory = Callable[[int, np.random.Generator, dict[str, Any]], PortAgent]
"""`factory(agent_id, rng, params)` -> an in-process agent (PORT-10)."""


class AgentHandle(ABC):
    """One agent behind the port. Values in and out are JSON-shaped (PORT-1).

    `step` and `hook` raise an `AdapterError` subclass when the agent breaks the port;
    after a crash, a hang or garbage the handle is closed and every further call raises
    `AgentCrashed`. `close` is idempotent and never raises.
    """

    agent_id: int
    name: str
    """The agent's own name (from the `ready` frame over stdio), for reports."""

    @abstractmethod
    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        """Hand the agent one observation and return its validated action."""

    @abstractmethod
    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        """Call a test hook: `{"hook": name, ...}` -> the result without the `port` key."""

    @abstractmethod
    def close(self) -> None:
        """End the agent and release what it holds."""

    @property
    @abstractmethod
    def closed(self) -> bool:
        """True once the handle is closed (by `close` or by a fatal error)."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


HandleFactory = Callable[[int, int, Mapping[str, Any]], AgentHandle]
"""`factory(agent_id, seed, params)` -> a running `AgentHandle`."""


def check_hook_request(request: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a hook request made by a harness; return it as a plain dict.

    A bad request is a bug of the caller, not of the agent, so it raises ValueError.
    """
    frame = {"port": "hook", **request}
    problems = frame_problems("host_frame", frame)
    if problems:
        raise ValueError(f"invalid hook request {dict(request)!r}: {'; '.join(problems)}")
    return {k: v for k, v in frame.items() if k != "port"}


def json_copy(value: Any, what: str) -> Any:
    """A deep copy of a JSON-shaped value through JSON text; ValueError when it is not one.

    Copying isolates the harness from an agent that mutates what it returned, and
    rejects values that could not cross the stdio binding (NaN, numpy scalars, tuples
    are accepted by json and become lists, which is what the wire would do).
    """
    try:
        return json.loads(json.dumps(value, allow_nan=False))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not JSON-shaped: {exc}") from exc


class InProcessHandle(AgentHandle):
    """An agent object living in this interpreter.

    Every action and hook result is validated against the port schema; a value that
    is not JSON-shaped or fails the schema raises `AgentSchemaInvalid`, and an exception
    raised by the agent raises `AgentCrashed` carrying its formatted traceback. Both
    close the handle.
    """

    def __init__(self, agent: PortAgent, agent_id: int, name: str = "") -> None:
        self._agent: PortAgent | None = agent
        self.agent_id = agent_id
        self.name = name or type(agent).__name__

    @property
    def closed(self) -> bool:
        return self._agent is None

    def _live(self) -> PortAgent:
        if self._agent is None:
            raise AgentCrashed("the agent is closed", agent=self.name)
        return self._agent

    def _call(self, method: str, arg: dict[str, Any]) -> Any:
        agent = self._live()
        try:
            return getattr(agent, method)(arg)
        except Exception as exc:
            self.close()
            raise AgentCrashed(
                f"{method}() raised {type(exc).__name__}: {exc}",
                traceback=traceback.format_exc(),
                agent=self.name,
            ) from exc

    def _reject(self, detail: str, problems: list[str]) -> AgentSchemaInvalid:
        self.close()
        return AgentSchemaInvalid(
            detail + ": " + "; ".join(problems), problems=problems, agent=self.name
        )

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        raw = self._call("step", json_copy(obs, "observation"))
        try:
            action = json_copy(raw, "the action")
        except ValueError as exc:
            raise self._reject("step() returned an invalid action", [str(exc)]) from None
        if not isinstance(action, dict):
            self.close()
            raise AgentWrongFrame(
                f"step() returned {type(action).__name__}, not an action object",
                agent=self.name,
            )
        problems = cached_port_problems("action", action)
        if problems:
            raise self._reject("step() returned an invalid action", problems)
        return action

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        req = check_hook_request(request)
        raw = self._call("hook", req)
        try:
            result = json_copy(raw, "the hook result")
        except ValueError as exc:
            raise self._reject(f"hook {req['hook']!r} returned garbage", [str(exc)]) from None
        problems = hook_result_problems(req, result)
        if problems:
            raise self._reject(f"hook {req['hook']!r} returned an invalid result", problems)
        return dict(result)

    def close(self) -> None:
        # Dropping the reference is all an in-process agent needs; it owns no process.
        self._agent = None


def load_factory(spec: str) -> AgentFactory:
    """Import `module:callable` and return the callable, an in-process agent factory.

    Raises ImportError when the module cannot be imported and ValueError when the
    spec is malformed or names something that is not callable.
    """
    module_name, sep, attr = spec.partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"expected 'module:callable', got {spec!r}")
    module = importlib.import_module(module_name)
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise ValueError(f"{spec!r} is not a callable")
    result: AgentFactory = factory
    return result


def in_process(agent_factory: AgentFactory, name: str = "") -> HandleFactory:
    """A `HandleFactory` for a Python agent factory `agent_factory(agent_id, rng, params)`.

    The agent's generator is `numpy.random.default_rng(seed)` (PORT-10). An exception
    raised while constructing the agent is reported as `AgentCrashed`.
    """

    def make(agent_id: int, seed: int, params: Mapping[str, Any]) -> AgentHandle:
        label = name or getattr(agent_factory, "__name__", "agent")
        try:
            agent = agent_factory(agent_id, np.random.default_rng(seed), dict(params))
        except Exception as exc:
            raise AgentCrashed(
                f"the factory raised {type(exc).__name__}: {exc}",
                traceback=traceback.format_exc(),
                agent=label,
            ) from exc
        return InProcessHandle(agent, agent_id, label)

    return make
