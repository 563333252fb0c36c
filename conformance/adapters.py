"""The one interface the suite drives agents through, and its in-process implementation.

An `AgentHandle` is one running agent behind the agent port (spec/port.md): `step`
hands it an observation and returns its action (PORT-2), `hook` calls a test hook
(PORT-11), `close` ends it. Every value that comes back has been checked against the
port schema, so the harness can trust its shape; an agent that breaks the port raises
an `AdapterError` subclass instead (see `groundconformance.errors`).

A `HandleFactory` makes handles: `factory(agent_id, seed, params) -> AgentHandle`. The
harness calls it once per agent, and again when it restarts a crashed agent.
`in_process(agent_factory)` turns a Python agent factory (PORT-10:
`agent_factory(agent_id, rng, params)` returning an object with `step` and `hook`) into
one; `groundconformance.stdio.subprocess_factory(command)` makes one for an external program.
"""

from __future__ import annotations

import copy
import importlib
import json
import math
import signal
import sys
import threading
import time
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any, Protocol, Self

import numpy as np

from groundconformance.errors import (
    AgentCrashed,
    AgentHung,
    AgentSchemaInvalid,
    AgentWrongFrame,
    HandshakeError,
)
from groundconformance.schemas import (
    PORT_VERSION,
    PORT_VERSIONS,
    cached_port_problems,
    frame_problems,
    hook_result_problems,
)

__all__ = [
    "AgentFactory",
    "AgentHandle",
    "HandleFactory",
    "InProcessHandle",
    "PortAgent",
    "check_hook_request",
    "declared_port_version",
    "in_process",
    "json_copy",
    "load_factory",
    "parse_json",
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
    port_version: int = 1
    """The port version the agent speaks (PORT-16): from the `ready` frame over stdio,
    from the agent object's `port_version` attribute in process."""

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


def check_hook_request(
    request: Mapping[str, Any], port_version: int = PORT_VERSION
) -> dict[str, Any]:
    """Validate a hook request made by a harness to an agent of `port_version`; return
    it as a plain dict.

    A bad request is a bug of the caller, not of the agent, so it raises ValueError; so
    does a hook the agent's version lacks (PORT-16: a host never calls `goal_understood`
    on an agent of version 1).
    """
    frame = {"port": "hook", **request}
    problems = frame_problems("host_frame", frame)
    needs = HOOK_SINCE.get(str(request.get("hook")), 1)
    if not problems and port_version < needs:
        problems = [f"hook {request.get('hook')!r} needs port version {needs}"]
    if problems:
        raise ValueError(f"invalid hook request {dict(request)!r}: {'; '.join(problems)}")
    return {k: v for k, v in frame.items() if k != "port"}


HOOK_SINCE = {"goal_understood": 2}
"""The port version that brought each hook newer than version 1 (PORT-15, PORT-16)."""


def declared_port_version(agent: object, name: str) -> int:
    """The port version an in-process agent object declares by its `port_version`
    attribute (PORT-16; without one, version 1). `HandshakeError` for a value that is
    no version this suite speaks."""
    declared = getattr(agent, "port_version", 1)
    if isinstance(declared, bool) or declared not in PORT_VERSIONS:
        raise HandshakeError(
            f"port_version mismatch: the agent object declares {declared!r}, this suite "
            f"speaks {', '.join(map(str, PORT_VERSIONS))}",
            agent=name,
        )
    return int(declared)


MAX_DEPTH = 64
"""Deepest nesting of arrays and objects accepted in a value from an agent. A port
value nests a handful of levels; a limit far above that keeps a hostile value from
exhausting the interpreter's recursion limit later (schema checks, reports)."""

_MAX_INT = int(sys.float_info.max)


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"the number {text} is out of range (not a finite double)")
    return value


def _bounded(text: str) -> int:
    value = int(text)
    if abs(value) > _MAX_INT:
        raise ValueError(f"the integer {text[:20]}... ({len(text)} digits) is out of range")
    return value


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def _nesting(value: Any) -> int:
    """How deep arrays and objects nest in a parsed JSON value (a tree: no cycles)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list):
            if depth > MAX_DEPTH:
                return depth
            deepest = max(deepest, depth)
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)
    return deepest


def parse_json(text: str | bytes) -> Any:
    """Parse one JSON value from an agent, as strictly as the wire allows.

    Python's json module accepts more than interoperable JSON, and what it accepts
    would break the harness later instead of being reported as the agent's fault:
    `NaN` and `Infinity`, numbers like `1e400` that become infinite, integers too
    large to become a float, and nesting deep enough to raise RecursionError. Each of
    those raises ValueError here, naming what is wrong.
    """
    try:
        value = json.loads(
            text, parse_constant=_reject_constant, parse_float=_finite, parse_int=_bounded
        )
    except RecursionError:
        raise ValueError(f"nested deeper than the {MAX_DEPTH} levels accepted") from None
    if _nesting(value) > MAX_DEPTH:
        raise ValueError(f"nested deeper than the {MAX_DEPTH} levels accepted")
    return value


def json_copy(value: Any, what: str) -> Any:
    """A deep copy of a JSON-shaped value through JSON text; ValueError when it is not one.

    Copying isolates the harness from an agent that mutates what it returned, and
    rejects values that could not cross the stdio binding (NaN, numpy scalars, tuples
    are accepted by json and become lists, which is what the wire would do), with the
    limits of `parse_json`.
    """
    try:
        return parse_json(json.dumps(value, allow_nan=False))
    except RecursionError:
        raise ValueError(f"{what} is nested deeper than {MAX_DEPTH} levels") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} is not JSON-shaped: {exc}") from exc


class _TimedOut(BaseException):
    """Raised inside a slow in-process agent by the alarm of `_deadline`.

    A BaseException, so that an agent's own `except Exception` does not swallow it.
    """


@contextmanager
def _deadline(seconds: float | None) -> Iterator[None]:
    """Interrupt the block with `_TimedOut` after `seconds` (SIGALRM), where possible.

    An alarm can only be delivered to the main thread, and must not replace an alarm
    somebody else set (a test runner's timeout, say); elsewhere the block runs
    unbounded and the caller measures it afterwards instead.
    """
    usable = (
        seconds is not None
        and seconds > 0
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
        and signal.getsignal(signal.SIGALRM) in (signal.SIG_DFL, signal.SIG_IGN, None)
        and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    )
    if not usable:
        yield
        return

    inside = [True]  # the alarm interrupts only the block, never this cleanup

    def ring(signum: int, frame: object) -> None:
        if inside[0]:
            raise _TimedOut

    previous = signal.signal(signal.SIGALRM, ring)
    try:
        assert seconds is not None
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            yield
        finally:
            inside[0] = False
            signal.setitimer(signal.ITIMER_REAL, 0.0)
    finally:
        signal.signal(signal.SIGALRM, previous)


class InProcessHandle(AgentHandle):
    """An agent object living in this interpreter.

    Every action and hook result is validated against the port schema; a value that
    is not JSON-shaped or fails the schema raises `AgentSchemaInvalid`, and an exception
    raised by the agent raises `AgentCrashed` carrying its formatted traceback (also
    `SystemExit`: an agent calling `sys.exit` must not end the harness). With a
    `timeout`, a call that takes longer raises `AgentHung`; it is interrupted when the
    harness runs in the main thread, and otherwise judged when it returns. All of these
    close the handle. `KeyboardInterrupt` passes through: it stops the run.
    """

    def __init__(
        self, agent: PortAgent, agent_id: int, name: str = "", *, timeout: float | None = None
    ) -> None:
        self._agent: PortAgent | None = agent
        self.agent_id = agent_id
        self.name = name or type(agent).__name__
        self.timeout = timeout
        self.port_version = declared_port_version(agent, self.name)

    @property
    def closed(self) -> bool:
        return self._agent is None

    def _live(self) -> PortAgent:
        if self._agent is None:
            raise AgentCrashed("the agent is closed", agent=self.name)
        return self._agent

    def _call(self, method: str, arg: dict[str, Any]) -> Any:
        agent = self._live()
        start = time.monotonic()
        try:
            with _deadline(self.timeout):
                result = getattr(agent, method)(arg)
        except _TimedOut:
            self.close()
            raise AgentHung(
                f"{method}() did not return within {self.timeout} s",
                timeout=float(self.timeout or 0.0),
                agent=self.name,
            ) from None
        except (Exception, SystemExit) as exc:
            self.close()
            raise AgentCrashed(
                f"{method}() raised {type(exc).__name__}: {exc}",
                traceback=traceback.format_exc(),
                agent=self.name,
            ) from exc
        took = time.monotonic() - start
        if self.timeout is not None and took > self.timeout:
            self.close()
            raise AgentHung(
                f"{method}() took {took:.1f} s, over the {self.timeout} s limit",
                timeout=self.timeout,
                agent=self.name,
            )
        return result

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
        req = check_hook_request(request, self.port_version)
        # The agent gets its own copy: one that rewrote the request (dropped its "hook"
        # key, say) would otherwise change how its result is judged below.
        raw = self._call("hook", json_copy(req, "hook request"))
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

    Raises ImportError when the module does not exist and ValueError when the spec is
    malformed or names something that is not callable. A module that exists but fails
    while it is imported (raises, or calls `sys.exit`) is a broken agent, not a wrong
    name: that raises `AgentCrashed` with the traceback.
    """
    module_name, sep, attr = spec.partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"expected 'module:callable', got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        if module_name == missing or module_name.startswith(missing + "."):
            raise  # the named module (or its package) is not there: a wrong name
        raise _import_crash(module_name, exc) from exc
    except (Exception, SystemExit) as exc:
        raise _import_crash(module_name, exc) from exc
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise ValueError(f"{spec!r} is not a callable")
    result: AgentFactory = factory
    return result


def _import_crash(module_name: str, exc: BaseException) -> AgentCrashed:
    return AgentCrashed(
        f"importing {module_name!r} raised {type(exc).__name__}: {exc}",
        traceback=traceback.format_exc(),
        agent=module_name,
    )


def in_process(
    agent_factory: AgentFactory, name: str = "", *, timeout: float | None = None
) -> HandleFactory:
    """A `HandleFactory` for a Python agent factory `agent_factory(agent_id, rng, params)`.

    The agent's generator is `numpy.random.default_rng(seed)` (PORT-10). An exception
    raised while constructing the agent is reported as `AgentCrashed`, and a factory
    that returns something without `step` and `hook` methods as `HandshakeError`.
    `timeout` bounds each call of the agent, as `InProcessHandle` says.
    """

    def make(agent_id: int, seed: int, params: Mapping[str, Any]) -> AgentHandle:
        label = name or getattr(agent_factory, "__name__", "agent")
        try:
            # A deep copy: the parameter object is shared by every agent of a run, and
            # one agent changing its "protocol" overrides would change the next ones'.
            own = copy.deepcopy(dict(params))
            agent = agent_factory(agent_id, np.random.default_rng(seed), own)
        except (Exception, SystemExit) as exc:
            raise AgentCrashed(
                f"the factory raised {type(exc).__name__}: {exc}",
                traceback=traceback.format_exc(),
                agent=label,
            ) from exc
        lacking = [m for m in ("step", "hook") if not callable(getattr(agent, m, None))]
        if lacking:
            raise HandshakeError(
                f"the factory returned {type(agent).__name__}, which has no "
                + " and no ".join(f"{m}()" for m in lacking)
                + " method",
                agent=label,
            )
        return InProcessHandle(agent, agent_id, label, timeout=timeout)

    return make
