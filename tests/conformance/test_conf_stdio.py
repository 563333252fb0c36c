"""The subprocess adapter against a tiny correct agent and many broken ones."""

from __future__ import annotations

import gc
import os
import re
import time
from typing import Any

import pytest
from conf_puppets import BROKEN_AGENT, TINY_AGENT

from groundconformance import (
    AdapterError,
    AgentCrashed,
    AgentErrorFrame,
    AgentGarbage,
    AgentHung,
    AgentLineTooLong,
    AgentNotJson,
    AgentSchemaInvalid,
    AgentWrongFrame,
    HandshakeError,
    PooledSubprocessFactory,
    ProcessPool,
    SubprocessHandle,
    minimal_observation,
)

# Short answer timeouts keep the hang tests fast; a generous startup bound keeps a slow
# interpreter start on a loaded machine from reading as a hang.
FAST: dict[str, Any] = {"timeout": 1.0, "startup_timeout": 10.0, "shutdown_grace": 0.3}


def reaped(pid: int) -> bool:
    """True when no process (not even a zombie) has this pid any more."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def broken(mode: str, **options: Any) -> SubprocessHandle:
    return SubprocessHandle([*BROKEN_AGENT, mode], 1, 7, {}, **{**FAST, **options})


def start_failure(mode: str, **options: Any) -> AdapterError:
    with pytest.raises(AdapterError) as info:
        broken(mode, **options)
    return info.value


def step_failure(mode: str, ok_steps: int = 0, **options: Any) -> tuple[AdapterError, int]:
    handle = broken(mode, **options)
    for i in range(ok_steps):
        handle.step(minimal_observation(0.1 * i))
    with pytest.raises(AdapterError) as info:
        handle.step(minimal_observation(1.0))
    assert handle.closed
    return info.value, handle.pid


def test_tiny_agent_handshake_steps_hooks_and_clean_shutdown() -> None:
    handle = SubprocessHandle(TINY_AGENT, 3, 11, {"epsilon": 0.5}, **FAST)
    assert (handle.name, handle.version) == ("tiny", "1.0")
    for i in range(5):
        assert handle.step(minimal_observation(0.1 * i)) == {"messages": [], "motion": None}
    assert handle.hook({"hook": "list_groundings"}) == {"groundings": []}
    made = handle.hook({"hook": "create_grounding", "x": 1.0, "y": -2.0})["grounding"]
    assert 0 <= made["label"] <= 10000 and made["refcount"] == 1
    assert handle.hook({"hook": "list_groundings"})["groundings"] == [made]
    assert handle.hook({"hook": "initiate", "protocol": "location_exchanger", "peer": 4}) == {
        "accepted": False
    }
    handle.close()
    assert handle.exit_code == 0
    assert reaped(handle.pid)
    handle.close()  # idempotent
    with pytest.raises(AgentCrashed):
        handle.step(minimal_observation(1.0))


def test_tiny_agent_draws_labels_from_its_seed() -> None:
    def first_label(seed: int) -> int:
        with SubprocessHandle(TINY_AGENT, 1, seed, {}, **FAST) as h:
            label: int = h.hook({"hook": "create_grounding", "x": 0.0, "y": 0.0})["grounding"][
                "label"
            ]
            return label

    assert first_label(5) == first_label(5)


def test_command_string_is_split_like_a_shell() -> None:
    command = " ".join(f"'{part}'" for part in TINY_AGENT)
    with SubprocessHandle(command, 1, 0, {}, **FAST) as h:
        assert h.name == "tiny"


def test_missing_program_is_an_adapter_error() -> None:
    with pytest.raises(AdapterError, match="cannot start"):
        SubprocessHandle(["/nonexistent/agent-binary"], 1, 0, {}, **FAST)


def test_crash_at_startup_reports_exit_status_and_stderr() -> None:
    err = start_failure("crash_start")
    assert isinstance(err, AgentCrashed)
    assert err.exit_code == 3
    assert "fatal: cannot load my brain" in err.stderr_tail
    assert "exit status 3" in err.report()


def test_hang_at_startup_is_reported_as_hung() -> None:
    err = start_failure("hang_start", startup_timeout=0.5)
    assert isinstance(err, AgentHung)
    assert err.timeout == 0.5
    assert "broken agent (hang_start) starting" in err.stderr_tail


def test_non_json_ready_names_the_line() -> None:
    err = start_failure("not_json_ready")
    assert isinstance(err, AgentNotJson)
    assert err.stdout_tail[-1] == "READY!"


def test_non_ready_answer_is_a_handshake_error_naming_it() -> None:
    err = start_failure("not_ready")
    assert isinstance(err, HandshakeError)
    assert "'ready'" in err.detail and '"action"' in err.detail


def test_port_version_mismatch_stops_the_agent() -> None:
    err = start_failure("wrong_version")
    assert isinstance(err, HandshakeError)
    assert "port_version mismatch" in err.detail and "speaks 3" in err.detail
    assert "offered 1, 2" in err.detail
    assert '"port_version": 3' in err.stdout_tail[-1]


def test_handshake_line_over_the_size_limit() -> None:
    with pytest.raises(AgentLineTooLong):
        SubprocessHandle(TINY_AGENT, 1, 0, {}, max_line=20, **FAST)


def test_crash_mid_run_carries_traceback_and_last_answers() -> None:
    err, pid = step_failure("crash_mid", ok_steps=2)
    assert isinstance(err, AgentCrashed)
    assert err.exit_code == 1
    assert "RuntimeError: lost my map in step 3" in err.stderr_tail
    assert "step 3 at t=1.0" in err.stderr_tail
    assert '"port": "action"' in err.stdout_tail[-1]
    assert "step 3" in err.detail
    assert reaped(pid)


def test_hang_mid_run_is_killed_and_reported() -> None:
    err, pid = step_failure("hang_step", ok_steps=1, timeout=0.5)
    assert isinstance(err, AgentHung)
    assert "no answer to step 2 within 0.5 s" in err.detail
    assert "step 2 at t=1.0" in err.stderr_tail
    assert reaped(pid)


@pytest.mark.parametrize(
    ("mode", "kind", "shown"),
    [
        ("garbage", AgentNotJson, "hello, I am not JSON"),
        ("json_array", AgentWrongFrame, "[1, 2, 3]"),
        ("wrong_frame", AgentWrongFrame, '{"port": "hook_result", "groundings": []}'),
    ],
)
def test_garbage_answers(mode: str, kind: type[AdapterError], shown: str) -> None:
    err, pid = step_failure(mode)
    assert isinstance(err, kind) and isinstance(err, AgentGarbage)
    assert err.stdout_tail[-1] == shown
    assert reaped(pid)


def test_too_long_line_is_refused_at_the_default_one_mebibyte() -> None:
    err, _ = step_failure("long_line")
    assert isinstance(err, AgentLineTooLong)
    assert "1048576" in err.detail
    assert len(err.stdout_tail[-1]) < 1000  # the report quotes only the line's start


def test_schema_invalid_action_lists_the_problems() -> None:
    err, _ = step_failure("invalid_action")
    assert isinstance(err, AgentSchemaInvalid)
    assert any("messages/0" in p and "required" in p for p in err.problems)


def test_unknown_motion_kind_is_schema_invalid() -> None:
    err, _ = step_failure("bad_motion")
    assert isinstance(err, AgentSchemaInvalid)
    assert any("motion" in p for p in err.problems)


def test_invalid_hook_result_is_schema_invalid() -> None:
    handle = broken("bad_hook")
    with pytest.raises(AgentSchemaInvalid) as info:
        handle.hook({"hook": "list_groundings"})
    assert any("groundings/0" in p for p in info.value.problems)
    assert handle.closed


def test_error_frame_leaves_the_agent_running() -> None:
    handle = broken("error_frame")
    with pytest.raises(AgentErrorFrame) as info:
        handle.step(minimal_observation(0.0))
    assert info.value.error == "I do not understand this step"
    assert not handle.closed
    assert handle.hook({"hook": "list_groundings"}) == {"groundings": []}
    handle.close()
    assert handle.exit_code == 0


def test_bad_hook_request_is_the_callers_error() -> None:
    with SubprocessHandle(TINY_AGENT, 1, 0, {}, **FAST) as handle:
        with pytest.raises(ValueError, match="invalid hook request"):
            handle.hook({"hook": "create_grounding", "x": 0.0, "y": 0.0, "label": -1})
        assert not handle.closed


def test_agent_ignoring_shutdown_is_terminated_and_reaped() -> None:
    handle = broken("ignore_shutdown")
    handle.step(minimal_observation(0.0))
    handle.close()
    assert handle.exit_code is not None and handle.exit_code < 0  # killed by a signal
    assert reaped(handle.pid)


def test_nonzero_exit_after_shutdown_is_visible() -> None:
    handle = broken("exit_nonzero")
    handle.close()
    assert handle.exit_code == 5


def stderr_after_three_steps(mode: str, stderr_lines: int) -> list[str]:
    """Step a stderr-writing agent three times, close it cleanly; its stderr tail."""
    handle = broken(mode, stderr_lines=stderr_lines)
    for i in range(3):
        handle.step(minimal_observation(0.1 * i))
    handle.close()
    assert handle.exit_code == 0
    return handle.stderr_tail()


def test_stderr_flood_never_blocks_and_keeps_only_the_last_lines() -> None:
    err = stderr_after_three_steps("stderr_flood", 25)
    assert len(err) == 25
    assert err[-1] == "noise 3.4999"


def test_megabytes_of_stderr_are_drained_within_the_answer_timeout() -> None:
    # 8 MiB per step against a 1 s answer timeout: read a byte per system call (as an
    # unbuffered pipe's readline does) the agent blocks on its full stderr pipe for
    # seconds and reads as hung
    err = stderr_after_three_steps("stderr_volume", 3)
    assert err[-1] == "volume 3"
    # a line longer than the 1 MiB limit is kept in pieces, each quoted cut short
    assert err[0].endswith(f"... ({1 << 20} bytes)")


def test_agent_closing_stdout_is_a_crash() -> None:
    err, pid = step_failure("stdout_close", ok_steps=1)
    assert isinstance(err, AgentCrashed)
    assert "closed its output" in err.detail
    assert reaped(pid)


def test_a_second_answer_line_is_refused_before_the_next_frame() -> None:
    handle = broken("double_answer")
    handle.step(minimal_observation(0.0))
    handle.step(minimal_observation(0.1))
    with pytest.raises(AgentWrongFrame, match="nobody asked for") as info:
        handle.step(minimal_observation(0.2))
    assert '"stop"' in info.value.stdout_tail[-1]


def test_a_dropped_handle_does_not_leave_its_process_behind() -> None:
    handle = SubprocessHandle(TINY_AGENT, 1, 0, {}, **FAST)
    pid = handle.pid
    del handle
    gc.collect()
    assert reaped(pid)


def dead(pid: int) -> bool:
    """True when `pid` is gone or a zombie: a killed process that is not our child
    waits for init to reap it, which some containers' init does only now and then."""
    if reaped(pid):
        return True
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return reaped(pid)


def gone(pid: int, within: float = 2.0) -> bool:
    """True when `pid` is dead (see `dead`) within `within` seconds."""
    deadline = time.monotonic() + within
    while not dead(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


@pytest.mark.parametrize(
    ("mode", "needle"),
    [
        # json.loads raises RecursionError, which no caller expected
        ("deep_json", "nested deeper than the 64 levels"),
        # json.loads reads 1e400 as inf, and an infinite goto reached the harness
        ("huge_number", "1e400 is out of range"),
    ],
)
def test_json_the_wire_cannot_carry_is_not_json(mode: str, needle: str) -> None:
    err, pid = step_failure(mode)
    assert isinstance(err, AgentNotJson)
    assert needle in err.detail
    assert reaped(pid)


def test_an_agent_exiting_with_a_child_holding_its_pipes_is_a_crash_and_the_child_dies() -> None:
    # The agent's output never reaches end of file while its child lives: it used to be
    # reported as hung after the full timeout, and the child (ignoring SIGTERM) lived on.
    handle = broken("fork_exit", timeout=5.0)
    handle.step(minimal_observation(0.0))
    t0 = time.monotonic()
    with pytest.raises(AgentCrashed) as info:
        handle.step(minimal_observation(0.1))
    assert time.monotonic() - t0 < 2.0
    err = info.value
    assert "exited before answering step 2" in err.detail and err.exit_code == 0
    child = [int(m.group(1)) for line in err.stderr_tail if (m := re.match(r"child (\d+)", line))]
    assert child and gone(child[0])
    assert reaped(handle.pid)


def test_an_agent_killed_by_a_signal_is_named() -> None:
    err, _ = step_failure("signal_exit", ok_steps=1)
    assert isinstance(err, AgentCrashed) and err.exit_code == -9
    assert "killed by SIGKILL" in err.detail


def test_an_agent_refusing_init_is_stopped() -> None:
    pool = ProcessPool([*BROKEN_AGENT, "refuse_init"], 0)
    process = pool.take()
    with pytest.raises(AgentErrorFrame, match="cannot honour these parameters") as info:
        SubprocessHandle([*BROKEN_AGENT, "refuse_init"], 1, 0, {}, process=process, **FAST)
    # Stopped at once, not whenever the half-made handle is collected: the error held
    # here keeps that handle alive through its traceback.
    assert reaped(process.pid)
    assert info.value.error == "I cannot honour these parameters"


def test_an_agent_program_that_cannot_be_started_from_the_pool_is_an_adapter_error() -> None:
    # An empty pool starts each process on demand; an OSError there escaped the suite.
    factory = PooledSubprocessFactory(["/nonexistent/agent-binary"], 0)
    with pytest.raises(AdapterError, match="cannot start"):
        factory(1, 0, {})
