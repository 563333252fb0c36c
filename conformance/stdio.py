"""The subprocess adapter: an agent is any program speaking NDJSON on stdin/stdout.

The stdio binding of spec/port.md: the host writes one JSON object a line to the
agent's standard input (`$defs/host_frame`) and reads exactly one line back for each
(`$defs/agent_frame`), `init` -> `ready` first, then `step` -> `action`,
`hook` -> `hook_result`, and finally `shutdown`, after which the agent exits with 0.

What this adapter guarantees to its caller:

- every answer arrives within `timeout` seconds (`startup_timeout` for `ready`) or the
  agent is killed and `AgentHung` raised;
- no answer line is longer than `max_line` bytes (`AgentLineTooLong`);
- an answer that is not a JSON object, is the wrong frame, or fails the port schema
  raises `AgentNotJson`, `AgentWrongFrame` or `AgentSchemaInvalid` (JSON is read
  strictly, `groundconformance.adapters.parse_json`: no NaN, no number that overflows a
  double, no nesting deeper than `MAX_DEPTH` levels); an agent that dies raises
  `AgentCrashed` with its exit status; `{"port": "error"}` raises `AgentErrorFrame`
  and leaves the agent running, except in answer to `init`: an agent refusing to
  start is stopped;
- an agent that exits while a process it started still holds its output is reported
  as crashed at once, not as hung when the timeout runs out;
- the agent's standard error is drained by a background thread into a ring of its
  last lines, so a chatty agent never blocks on a full pipe; every error carries that
  ring and the last lines read from standard output;
- `close` sends `shutdown`, waits briefly, then terminates and kills the agent's
  process group, and always reaps the process: no zombies; whatever the agent left
  running in its process group is killed too, even after a clean exit;
- a handle made with `release` hands its process back instead when it is closed, so
  that `PooledSubprocessFactory` can start the next agent in it with `reset`
  (PORT-14); a process whose agent broke the port is never handed back.

Timeouts use `selectors` on the raw pipe descriptors (Linux and other POSIX systems).
They are measured with a monotonic wall clock: they bound real waiting on a real
process and never feed the harness's virtual time.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import selectors
import shlex
import signal
import subprocess
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from typing import IO, Any, cast

from groundconformance.adapters import AgentHandle, HandleFactory, check_hook_request, parse_json
from groundconformance.errors import (
    AdapterError,
    AgentCrashed,
    AgentErrorFrame,
    AgentHung,
    AgentLineTooLong,
    AgentNotJson,
    AgentResetStale,
    AgentSchemaInvalid,
    AgentWrongFrame,
    HandshakeError,
)
from groundconformance.schemas import (
    PORT_VERSIONS,
    cached_port_problems,
    frame_problems,
    hook_result_problems,
)

__all__ = [
    "DEFAULT_MAX_LINE",
    "DEFAULT_TIMEOUT",
    "PooledSubprocessFactory",
    "ProcessPool",
    "SubprocessHandle",
    "subprocess_factory",
]

DEFAULT_TIMEOUT = 5.0
"""Seconds an agent may take to answer one frame."""
DEFAULT_MAX_LINE = 1 << 20
"""Longest answer line accepted, in bytes (1 MiB)."""

_SHOWN_CHARS = 400  # how much of one line a report quotes


def _shown(raw: bytes) -> str:
    text = raw.decode("utf-8", errors="replace").rstrip("\r\n")
    if len(text) > _SHOWN_CHARS:
        return text[:_SHOWN_CHARS] + f"... ({len(raw)} bytes)"
    return text


def _brief(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 200 else text[:197] + "..."


def _status(code: int) -> str:
    """An exit status for a report: `3`, or `-9 (killed by SIGKILL)`."""
    if code >= 0:
        return str(code)
    try:
        return f"{code} (killed by {signal.Signals(-code).name})"
    except ValueError:
        return f"{code} (killed by signal {-code})"


_POLL = 0.05  # seconds between checks that the agent is still alive while waiting


class _StderrRing:
    """Drains a stream on a daemon thread into a ring of its last lines."""

    def __init__(self, stream: IO[bytes], keep: int, max_line: int) -> None:
        self.lines: deque[str] = deque(maxlen=keep)
        self._lock = threading.Lock()
        # The agent's pipes are unbuffered (bufsize=0), and readline on an unbuffered
        # stream reads one byte per system call: an agent logging megabytes would then
        # block on its full stderr pipe and look hung. Read through a buffer instead.
        self._stream = io.BufferedReader(cast(io.RawIOBase, stream), buffer_size=1 << 16)
        self._max_line = max_line
        self._thread = threading.Thread(target=self._run, name="agent-stderr", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            while True:
                line = self._stream.readline(self._max_line)
                if not line:
                    return
                with self._lock:
                    self.lines.append(_shown(line))
        except (OSError, ValueError):
            return  # the stream was closed under us: nothing more to read

    def join(self, timeout: float) -> None:
        self._thread.join(timeout)

    def alive(self) -> bool:
        return self._thread.is_alive()

    def tail(self) -> list[str]:
        with self._lock:
            return list(self.lines)

    def mark(self, line: str) -> None:
        """Put a line of the host's own into the ring (where a reset began, say)."""
        with self._lock:
            self.lines.append(line)


def _spawn(
    argv: Sequence[str], env: Mapping[str, str] | None, cwd: str | None
) -> subprocess.Popen[bytes]:
    """Start an agent process with piped standard streams, in its own process group."""
    return subprocess.Popen(
        list(argv),
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        bufsize=0,
        start_new_session=True,  # its own process group, so close() reaches children
        env=None if env is None else dict(env),
        cwd=cwd,
    )


class SubprocessHandle(AgentHandle):
    """An agent running as a child process, driven over NDJSON (see the module docstring).

    The constructor starts the process and performs the handshake (PORT-16): `init`
    offers `port_versions` (default: every version this suite speaks) and the agent's
    `ready` chooses one, kept as `port_version`. It raises `HandshakeError` when the
    answer is not `ready` with a version offered, and the other `AdapterError`s when the
    agent crashes, hangs or writes garbage before that. With
    `release`, `close` hands the healthy process to `release(handle)` instead of
    stopping it; `adopt` then starts a new agent in it (PORT-14), and `shutdown` stops it.
    """

    def __init__(
        self,
        command: str | Sequence[str],
        agent_id: int,
        seed: int,
        params: Mapping[str, Any] | None = None,
        *,
        timeout: float = DEFAULT_TIMEOUT,
        startup_timeout: float | None = None,
        max_line: int = DEFAULT_MAX_LINE,
        stderr_lines: int = 40,
        stdout_lines: int = 10,
        shutdown_grace: float = 1.0,
        env: Mapping[str, str] | None = None,
        cwd: str | None = None,
        process: subprocess.Popen[bytes] | None = None,
        release: Callable[[SubprocessHandle], None] | None = None,
        port_versions: Sequence[int] = PORT_VERSIONS,
    ) -> None:
        argv = shlex.split(command) if isinstance(command, str) else list(command)
        if not argv:
            raise ValueError("empty agent command")
        offered = tuple(sorted(set(port_versions)))
        if not offered or not set(offered) <= set(PORT_VERSIONS):
            raise ValueError(f"port_versions must be some of {PORT_VERSIONS}, not {port_versions}")
        self.port_versions = offered
        self.port_version = offered[0]
        self.agent_id = agent_id
        self.name = " ".join(argv)
        self.command = argv
        self.timeout = timeout
        self.max_line = max_line
        self.shutdown_grace = shutdown_grace
        self.exit_code: int | None = None
        """The process's exit status once it has ended (negative: killed by a signal)."""
        self.version = ""
        self._stdout_tail: deque[str] = deque(maxlen=stdout_lines)
        self._buf = bytearray()
        self._scan_from = 0
        self._closed = False  # this agent's session is over
        self._ended = False  # the process is stopped and reaped (or now another's)
        self._release = release
        self._steps = 0
        try:
            # A process started ahead of time (ProcessPool) has done its imports already.
            self._proc = process if process is not None else _spawn(argv, env, cwd)
        except OSError as exc:
            self._closed = self._ended = True
            raise AdapterError(f"cannot start {self.name!r}: {exc}", agent=self.name) from exc
        assert self._proc.stdin and self._proc.stdout and self._proc.stderr
        self._stdin: IO[bytes] = self._proc.stdin
        self._stdout: IO[bytes] = self._proc.stdout
        self._stderr_stream: IO[bytes] = self._proc.stderr
        self._stderr = _StderrRing(self._stderr_stream, stderr_lines, max_line)
        os.set_blocking(self._stdin.fileno(), False)
        os.set_blocking(self._stdout.fileno(), False)
        self._read_sel = selectors.DefaultSelector()
        self._read_sel.register(self._stdout.fileno(), selectors.EVENT_READ)
        self._write_sel = selectors.DefaultSelector()
        self._write_sel.register(self._stdin.fileno(), selectors.EVENT_WRITE)
        try:
            self._handshake(seed, dict(params or {}), startup_timeout or timeout)
        except BaseException:
            # Nobody gets this handle to close it; whatever stopped the handshake (the
            # agent, Ctrl-C, SIGTERM) must not leave the process running.
            self._terminate(graceful=False)
            raise

    # -- the frames -----------------------------------------------------------------

    def _handshake(self, seed: int, params: dict[str, Any], timeout: float) -> None:
        # port_version is the lowest version offered, so that an agent of version 1,
        # which reads only that key, sees the init it always saw (PORT-16)
        init = {
            "port": "init",
            "port_version": self.port_versions[0],
            "port_versions": list(self.port_versions),
            "agent_id": self.agent_id,
            "seed": seed,
            "params": params,
        }
        problems = frame_problems("host_frame", init)
        if problems:
            self.shutdown()
            raise ValueError(f"invalid init frame: {'; '.join(problems)}")
        try:
            frame = self._exchange(init, timeout, "init")
        except AgentErrorFrame as exc:
            # The agent refuses to start (PORT-10): nobody will drive it further, and
            # the handle is never returned to be closed, so stop it here.
            self.shutdown()
            exc.stderr_tail = self._stderr.tail()
            raise
        self._check_ready(frame, "init")

    def _check_ready(self, frame: dict[str, Any], answering: str) -> None:
        if frame.get("port") != "ready":
            raise self._fail(
                HandshakeError,
                f"expected a 'ready' frame in answer to {answering}, got {_brief(frame)}",
            )
        chosen = frame.get("port_version")
        offered = ", ".join(map(str, self.port_versions))
        if isinstance(chosen, bool) or chosen not in self.port_versions:
            raise self._fail(
                HandshakeError,
                f"port_version mismatch: the agent speaks {chosen!r}, this suite offered "
                f"{offered}",
            )
        if answering == "reset" and chosen != self.port_version:
            raise self._fail(
                HandshakeError,
                f"port_version mismatch: the agent chose {self.port_version} at init and "
                f"{chosen!r} at reset (PORT-16: a process's agent keeps its version)",
            )
        problems = frame_problems("agent_frame", frame)
        if problems:
            raise self._fail(HandshakeError, f"invalid ready frame: {'; '.join(problems)}")
        self.port_version = int(chosen)
        self.name = str(frame["name"]) or self.name
        self.version = str(frame.get("version", ""))

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        self._steps += 1
        what = f"step {self._steps}"
        frame = self._exchange({"port": "step", "obs": obs}, self.timeout, what)
        if frame.get("port") != "action":
            raise self._fail(AgentWrongFrame, f"expected an 'action' frame, got {_brief(frame)}")
        extra = sorted(set(frame) - {"port", "action"})
        problems = [f"unexpected key {k!r} in the action frame" for k in extra]
        if "action" not in frame:
            problems.append("the action frame lacks 'action'")
        else:
            problems += cached_port_problems("action", frame["action"])
        if problems:
            raise self._fail(
                AgentSchemaInvalid,
                "invalid action: " + "; ".join(problems),
                problems=problems,
            )
        action: dict[str, Any] = frame["action"]
        return action

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        req = check_hook_request(request, self.port_version)
        frame = self._exchange({"port": "hook", **req}, self.timeout, f"hook {req['hook']}")
        if frame.get("port") != "hook_result":
            raise self._fail(
                AgentWrongFrame, f"expected a 'hook_result' frame, got {_brief(frame)}"
            )
        result = {k: v for k, v in frame.items() if k != "port"}
        problems = hook_result_problems(req, result)
        if problems:
            raise self._fail(
                AgentSchemaInvalid,
                f"invalid result of hook {req['hook']!r}: " + "; ".join(problems),
                problems=problems,
            )
        return result

    def _exchange(self, frame: dict[str, Any], timeout: float, what: str) -> dict[str, Any]:
        """Send one frame and return the answer, parsed and known to be a JSON object."""
        if self._closed:
            raise AgentCrashed("the agent is closed", agent=self.name, exit_code=self.exit_code)
        self._check_quiet(what)
        deadline = time.monotonic() + timeout
        self._write(json.dumps(frame, allow_nan=False).encode() + b"\n", deadline, what)
        line = self._read_line(deadline, what, timeout)
        try:
            value = parse_json(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            raise self._fail(AgentNotJson, f"answer to {what} is not JSON: {exc}") from None
        if not isinstance(value, dict):
            raise self._fail(
                AgentWrongFrame, f"answer to {what} is a JSON {type(value).__name__}, not a frame"
            )
        if value.get("port") == "error":
            problems = frame_problems("agent_frame", value)
            if problems:
                raise self._fail(AgentSchemaInvalid, "invalid error frame", problems=problems)
            raise AgentErrorFrame(
                f"the agent could not process {what}: {value['error']}",
                error=str(value["error"]),
                agent=self.name,
                stdout_tail=list(self._stdout_tail),
                stderr_tail=self._stderr.tail(),
            )
        return value

    # -- reuse (PORT-14) ----------------------------------------------------------------

    _PROCESS_STATE = (
        "command",
        "port_versions",
        "port_version",
        "timeout",
        "max_line",
        "shutdown_grace",
        "_proc",
        "_stdin",
        "_stdout",
        "_stderr_stream",
        "_stderr",
        "_read_sel",
        "_write_sel",
        "_stdout_tail",
        "_buf",
        "_scan_from",
    )

    @classmethod
    def adopt(
        cls,
        old: SubprocessHandle,
        agent_id: int,
        seed: int,
        params: Mapping[str, Any] | None = None,
        *,
        release: Callable[[SubprocessHandle], None] | None = None,
    ) -> SubprocessHandle:
        """A new agent in the process of the closed handle `old`, started by `reset`.

        `old` must have been closed and handed back (not broken). Raises
        `AgentErrorFrame` when the agent answers `error` (it does not support reset; the
        process is stopped), `AgentResetStale` when after `ready` it still holds a
        grounding (PORT-14: it must start afresh), and the other `AdapterError`s when it
        breaks the port.
        """
        if not old._closed or old._ended:
            raise ValueError("only a handle closed and handed back can be adopted")
        new = cls.__new__(cls)
        for name in cls._PROCESS_STATE:
            setattr(new, name, getattr(old, name))
        old._ended = True  # the process is the new handle's now
        new.agent_id = agent_id
        new.name = " ".join(new.command)
        new.version = ""
        new.exit_code = None
        new._closed = new._ended = False
        new._release = release
        new._steps = 0
        new._stderr.mark(f"--- [host] reset: agent {agent_id}, seed {seed} ---")
        try:
            new._reset(agent_id, seed, dict(params or {}))
        except BaseException:
            new.shutdown()
            raise
        return new

    def _reset(self, agent_id: int, seed: int, params: dict[str, Any]) -> None:
        reset: dict[str, Any] = {"port": "reset"}
        if self.port_version >= 2:  # a version-1 agent gets the reset it always got
            reset["port_version"] = self.port_versions[0]
            reset["port_versions"] = list(self.port_versions)
        reset.update(agent_id=agent_id, seed=seed, params=params)
        problems = frame_problems("host_frame", reset)
        if problems:
            raise ValueError(f"invalid reset frame: {'; '.join(problems)}")
        self._check_ready(self._exchange(reset, self.timeout, "reset"), "reset")
        held = self.hook({"hook": "list_groundings"})["groundings"]
        if held:
            raise self._fail(
                AgentResetStale,
                f"after reset the agent still holds {len(held)} grounding(s), e.g. "
                f"{_brief(held[0])}; a reset agent must start afresh (PORT-14). "
                "Run with --no-reset to start a process for every agent.",
            )

    def shutdown(self) -> None:
        """Stop the process for good: `shutdown`, a grace period, then the signals."""
        if self._ended:
            return
        if self._proc.poll() is None:
            with contextlib.suppress(AdapterError, OSError):
                deadline = time.monotonic() + self.shutdown_grace
                self._write(b'{"port": "shutdown"}\n', deadline, "shutdown")
        self._terminate()


    # -- the pipes ------------------------------------------------------------------

    def _check_quiet(self, what: str) -> None:
        """Refuse an agent that wrote output nobody asked for (a second answer line).

        Each frame gets exactly one line; anything waiting before the next frame is sent
        would be taken as the answer to it and put the stream out of step.
        """
        if not self._buf and self._read_sel.select(0):
            try:
                chunk = os.read(self._stdout.fileno(), 1 << 16)
            except BlockingIOError:
                chunk = None
            if chunk == b"":
                raise self._crashed(f"closed its output before {what}")
            self._buf += chunk or b""
        if self._buf:
            extra = bytes(self._buf[: self._buf.find(b"\n")] if b"\n" in self._buf else self._buf)
            self._stdout_tail.append(_shown(extra))
            raise self._fail(
                AgentWrongFrame, f"wrote a line nobody asked for before {what}: {_shown(extra)}"
            )

    def _write(self, data: bytes, deadline: float, what: str) -> None:
        view = memoryview(data)
        while view:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise self._fail(
                    AgentHung,
                    f"did not read its input ({what}) within {self.timeout} s",
                    timeout=self.timeout,
                )
            if not self._write_sel.select(remaining):
                continue
            try:
                written = os.write(self._stdin.fileno(), view)
            except BlockingIOError:
                continue
            except (BrokenPipeError, ConnectionResetError):
                raise self._crashed(f"closed its input before {what}") from None
            view = view[written:]

    def _read_line(self, deadline: float, what: str, timeout: float) -> bytes:
        while True:
            newline = self._buf.find(b"\n", self._scan_from)
            if newline >= 0:
                line = bytes(self._buf[:newline])
                del self._buf[: newline + 1]
                self._scan_from = 0
                self._stdout_tail.append(_shown(line))
                if len(line) > self.max_line:
                    raise self._fail(
                        AgentLineTooLong,
                        f"answer to {what} is {len(line)} bytes, over the {self.max_line} limit",
                    )
                return line
            self._scan_from = len(self._buf)
            if len(self._buf) > self.max_line:
                self._stdout_tail.append(_shown(bytes(self._buf[:_SHOWN_CHARS])))
                raise self._fail(
                    AgentLineTooLong,
                    f"answer to {what} exceeds the {self.max_line}-byte line limit",
                )
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                if self._buf:
                    self._stdout_tail.append(_shown(bytes(self._buf)) + "  (no newline)")
                raise self._fail(
                    AgentHung, f"no answer to {what} within {timeout} s", timeout=timeout
                )
            if not self._read_sel.select(min(remaining, _POLL)):
                # An exited process has closed its descriptors: if its output is still
                # not readable (not even end of file), a process it started holds it.
                if self._proc.poll() is not None and not self._read_sel.select(0):
                    # No answer is coming; waiting out the timeout would only report a
                    # crash as a hang.
                    if self._buf:
                        self._stdout_tail.append(_shown(bytes(self._buf)) + "  (no newline)")
                    raise self._crashed(
                        f"exited before answering {what}, leaving a process it started "
                        "holding its output (killed)"
                    )
                continue
            try:
                chunk = os.read(self._stdout.fileno(), 1 << 16)
            except BlockingIOError:
                continue
            if not chunk:
                if self._buf:
                    self._stdout_tail.append(_shown(bytes(self._buf)) + "  (no newline)")
                raise self._crashed(f"closed its output before answering {what}")
            self._buf += chunk

    # -- failure and shutdown -----------------------------------------------------

    def _crashed(self, detail: str) -> AgentCrashed:
        """The agent's pipes closed: give it a moment to exit, then report its status."""
        try:
            code: int | None = self._proc.wait(self.shutdown_grace)
        except subprocess.TimeoutExpired:
            code = None
            detail += " (and was still running; killed)"
        suffix = "" if code is None else f"; exit status {_status(code)}"
        error = self._fail(AgentCrashed, detail + suffix, exit_code=code)
        assert isinstance(error, AgentCrashed)
        return error

    def _fail(self, cls: type[AdapterError], detail: str, **extra: Any) -> AdapterError:
        """Stop the agent for good and build the error `cls`, carrying its last lines."""
        self._terminate(graceful=False)
        return cls(
            detail,
            agent=self.name,
            stdout_tail=list(self._stdout_tail),
            stderr_tail=self._stderr.tail(),
            **extra,
        )

    @property
    def closed(self) -> bool:
        return self._closed

    def __del__(self) -> None:
        # A handle dropped without close() (or dropped while handed back) must not
        # leave a process behind.
        if not getattr(self, "_ended", True):
            with contextlib.suppress(Exception):
                self._terminate(graceful=False)

    def stderr_tail(self) -> list[str]:
        """The last lines the agent wrote on standard error (complete once closed)."""
        return self._stderr.tail()

    def stdout_tail(self) -> list[str]:
        """The last lines read from the agent's standard output."""
        return list(self._stdout_tail)

    @property
    def pid(self) -> int:
        """The agent's process id (its process group id too)."""
        return self._proc.pid

    def close(self) -> None:
        """End this agent's session: hand the process to `release` when there is one and
        the agent is healthy (still running, nothing unread), else `shutdown`."""
        if self._closed:
            return
        if self._release is not None and self._proc.poll() is None and not self._buf:
            self._closed = True
            self._release(self)
            return
        self.shutdown()

    def _terminate(self, graceful: bool = True) -> None:
        """End the process for good and reap it; `graceful` first lets it exit by itself."""
        if self._ended:
            return
        self._closed = self._ended = True
        with contextlib.suppress(OSError):
            self._stdin.close()  # EOF tells a well-behaved agent to stop even if it missed shutdown
        signals = [signal.SIGTERM, signal.SIGKILL]
        if not graceful:
            self._signal(signals.pop(0))  # a hung or garbling agent gets no grace
        while True:
            try:
                self._proc.wait(self.shutdown_grace)
                break
            except subprocess.TimeoutExpired:
                if not signals:
                    self._proc.wait()  # after SIGKILL this returns promptly
                    break
                self._signal(signals.pop(0))
        # Whatever the agent started and left behind goes with it.
        self._signal(signal.SIGKILL)
        self.exit_code = self._proc.returncode
        # The process group is gone; stderr reaches EOF unless a process that left the
        # group (a daemon in a session of its own) still holds it.
        self._stderr.join(self.shutdown_grace)
        self._read_sel.close()
        self._write_sel.close()
        with contextlib.suppress(OSError):
            self._stdout.close()
        if not self._stderr.alive():
            with contextlib.suppress(OSError):
                self._stderr_stream.close()

    def _signal(self, sig: signal.Signals) -> None:
        # The whole process group, even when the agent itself has exited: a process it
        # started (and left holding its pipes) is still in the group, and would outlive
        # the run otherwise. The group id cannot be reused while any member lives.
        try:
            os.killpg(self._proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            if self._proc.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    self._proc.send_signal(sig)


class ProcessPool:
    """Agent processes started ahead of time, so that their start-up (an interpreter
    importing its libraries, say) overlaps the harness's work instead of adding to it.

    `take()` hands out a started process (and starts a replacement); the handshake
    still happens when a `SubprocessHandle` adopts it. `close()` ends the idle ones.
    Only for agents that wait for their `init` frame before doing anything that
    depends on it, which the port requires (spec/port.md, stdio binding).
    """

    def __init__(
        self,
        command: str | Sequence[str],
        size: int = 4,
        env: Mapping[str, str] | None = None,
        cwd: str | None = None,
    ) -> None:
        self.argv = shlex.split(command) if isinstance(command, str) else list(command)
        self.size = max(0, size)
        self.env = env
        self.cwd = cwd
        self._idle: deque[subprocess.Popen[bytes]] = deque()
        self._closed = False
        self._fill()

    def _fill(self) -> None:
        while not self._closed and len(self._idle) < self.size:
            self._idle.append(_spawn(self.argv, self.env, self.cwd))

    def take(self) -> subprocess.Popen[bytes]:
        """A started process (a fresh one when the pool is empty or closed)."""
        proc = None
        while self._idle:
            candidate = self._idle.popleft()
            if candidate.poll() is None:
                proc = candidate
                break
            _reap(candidate)
        if proc is None:
            proc = _spawn(self.argv, self.env, self.cwd)
        self._fill()
        return proc

    def close(self) -> None:
        """Stop every idle process and reap it. Idempotent."""
        self._closed = True
        while self._idle:
            _reap(self._idle.popleft())


def _reap(proc: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(OSError):
        proc.kill()
    proc.wait()
    for stream in (proc.stdin, proc.stdout, proc.stderr):
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()


class PooledSubprocessFactory:
    """A `HandleFactory` whose agent processes come from a `ProcessPool` and, with
    `reuse`, are reused: a closed agent's healthy process is kept (up to `keep` of
    them) and the next agent is started in it with `reset` (PORT-14). Starting a
    process (an interpreter importing its libraries) costs far more than a reset, and
    a run starts agents by the hundred. The first agent that answers `reset` with
    anything but `ready` shows that the program does not support it: from then on
    every agent gets a new process (`reset_supported` is False, `reset_refusal` says
    why). Once reset has worked, a failed one is the agent's fault (an `AdapterError`),
    and so is an agent that answers `ready` but keeps its groundings (`AgentResetStale`).
    `close()` it (or use it as a context manager) to stop the spare processes.
    """

    def __init__(
        self,
        command: str | Sequence[str],
        pool_size: int = 4,
        *,
        reuse: bool = True,
        keep: int = 10,
        **options: Any,
    ):
        self.command = command
        self.options = options
        self.pool = ProcessPool(command, pool_size, env=options.get("env"), cwd=options.get("cwd"))
        self.reset_supported: bool | None = None if reuse else False
        self.reset_refusal = ""
        self.keep = keep
        self.started = 0
        """Agent processes started (handshakes by `init`)."""
        self.resets = 0
        """Agents started in a reused process (handshakes by `reset`)."""
        self._spare: deque[SubprocessHandle] = deque()
        self._closed = False

    def __call__(self, agent_id: int, seed: int, params: Mapping[str, Any]) -> AgentHandle:
        while self._spare and self.reset_supported is not False:
            old = self._spare.popleft()
            try:
                handle = SubprocessHandle.adopt(old, agent_id, seed, params, release=self._release)
            except AgentResetStale:
                raise  # it claims to support reset, and its reset is broken
            except AdapterError as exc:
                if self.reset_supported:
                    raise  # it did reset before: this one is broken
                self.reset_supported = False
                self.reset_refusal = exc.report().splitlines()[0]
                self._stop_spares()
                break
            self.reset_supported = True
            self.resets += 1
            return handle
        try:
            process = self.pool.take()
        except OSError as exc:  # the program went away, or the system is out of processes
            name = " ".join(self.pool.argv)
            raise AdapterError(f"cannot start {name!r}: {exc}", agent=name) from exc
        self.started += 1
        release = None if self.reset_supported is False else self._release
        return SubprocessHandle(
            self.command, agent_id, seed, params, process=process, release=release, **self.options
        )

    def _release(self, handle: SubprocessHandle) -> None:
        if self._closed or self.reset_supported is False or len(self._spare) >= self.keep:
            handle.shutdown()
        else:
            self._spare.append(handle)

    def _stop_spares(self) -> None:
        while self._spare:
            self._spare.popleft().shutdown()

    def close(self) -> None:
        """Stop every spare and idle process. Idempotent."""
        self._closed = True
        self._stop_spares()
        self.pool.close()

    def __enter__(self) -> PooledSubprocessFactory:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def subprocess_factory(command: str | Sequence[str], **options: Any) -> HandleFactory:
    """A `HandleFactory` starting `command` once per agent; `options` go to SubprocessHandle."""

    def make(agent_id: int, seed: int, params: Mapping[str, Any]) -> AgentHandle:
        return SubprocessHandle(command, agent_id, seed, params, **options)

    return make
