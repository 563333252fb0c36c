"""The receiving side of goal references (GR-5) through the goal_understood hook
(PORT-15), and the port versions of the handshake (PORT-16)."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
import pytest
from conf_puppets import BROKEN_AGENT

from groundconformance import (
    Checker,
    HarnessWorld,
    PooledSubprocessFactory,
    in_process,
    load_factory,
    run_suite,
)
from groundconformance.adapters import check_hook_request
from groundconformance.errors import HandshakeError
from groundconformance.harness import Frame
from groundconformance.machines import spec_parameters
from groundconformance.stdio import SubprocessHandle
from groundconformance.understanding import decode_in_world, understanding_scene

REF = "refagent.agent:make_protocol_agent"
REFAGENT = [sys.executable, "-m", "refagent.stdio"]
GR5 = ["GR-5.understood", "GR-5.place"]
SMALL: dict[str, Any] = {"examples": 0, "convergence_examples": 0, "shrink": False}


class _Version1:
    """The reference agent declaring port version 1, recording the hooks it is asked."""

    port_version = 1

    def __init__(self, inner: Any, asked: list[str]) -> None:
        self.inner = inner
        self.asked = asked

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        result: dict[str, Any] = self.inner.step(obs)
        return result

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        self.asked.append(str(request["hook"]))
        result: dict[str, Any] = self.inner.hook(request)
        return result


def test_the_reference_agent_passes_both_cases_in_process() -> None:
    factory = in_process(load_factory(REF), name="refagent")
    result = run_suite(factory, cases=GR5, bounds_examples=3, **SMALL)
    assert result.handshake["port_version"] == "2"
    assert {c.id: c.verdict for c in result.cases} == dict.fromkeys(GR5, "pass")
    assert all(c.schedules == 3 for c in result.cases)


def test_goal_understood_is_never_asked_of_a_version_1_agent() -> None:
    asked: list[str] = []
    make = load_factory(REF)

    def version_1(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
        return _Version1(make(agent_id, rng, params), asked)

    cases = ["GR-5.*", "GR-2.*"]
    result = run_suite(in_process(version_1), cases=cases, bounds_examples=2, **SMALL)
    verdicts = {c.id: c.verdict for c in result.cases}
    assert verdicts == {"GR-2.indexical": "pass", "GR-5.understood": "n/a", "GR-5.place": "n/a"}
    assert "port version 1" in result.by_id("GR-5.place").reason
    assert "PORT-15" in result.by_id("GR-5.place").reason
    assert asked and "goal_understood" not in asked
    assert result.exit_code == 0
    with pytest.raises(ValueError, match="needs port version 2"):
        check_hook_request({"hook": "goal_understood"}, 1)


def test_over_stdio_the_agent_speaks_the_version_the_host_offers() -> None:
    protocol = spec_parameters()
    with PooledSubprocessFactory(REFAGENT, 2) as factory:
        rng = np.random.default_rng(4)
        poses = [(1.0, -2.0, 2.5), (80.0, 80.0, 0.0)]
        with HarnessWorld(factory, rng, 2, poses=poses, params={"autonomous": False}) as world:
            checker = Checker(world, protocol)
            assert world.handle(1).port_version == 2
            understanding_scene(lambda options: options[0], rng, checker, 1, 2)
            assert checker.violations == []
            assert checker.exercised["GR-5.understood"] == 7
            assert checker.exercised["GR-5.place"] == 4
    # a host of version 1 only: the same agent answers version 1, and is never asked
    # goal_understood
    with SubprocessHandle(REFAGENT, 1, 0, {}, port_versions=(1,), timeout=5.0) as old:
        assert old.port_version == 1
        with pytest.raises(ValueError, match="needs port version 2"):
            old.hook({"hook": "goal_understood"})


def test_a_version_change_at_reset_stops_the_agent() -> None:
    spare: list[SubprocessHandle] = []
    first = SubprocessHandle(
        [*BROKEN_AGENT, "version_at_reset"], 1, 0, {}, release=spare.append, timeout=5.0
    )
    assert first.port_version == 2
    first.close()
    (old,) = spare
    with pytest.raises(HandshakeError, match="chose 2 at init and 1 at reset"):
        SubprocessHandle.adopt(old, 2, 1, {})
    assert old._proc.poll() is not None or old._proc.wait(timeout=5) is not None


def test_an_in_process_agent_declaring_an_unknown_version_is_refused() -> None:
    make = load_factory(REF)

    class Future:
        port_version = 7

        def __init__(self, inner: Any) -> None:
            self.step, self.hook = inner.step, inner.hook

    factory = in_process(lambda i, rng, params: Future(make(i, rng, params)))
    with pytest.raises(HandshakeError, match="declares 7"):
        factory(1, 0, {})


def test_the_suite_decodes_in_the_world_as_the_agent_does_in_its_turned_frame() -> None:
    from refagent.protocol.references import decode_symbolic

    rng = np.random.default_rng(5)
    for _ in range(20):
        frame = Frame(*rng.uniform(-5, 5, 2), float(rng.uniform(-math.pi, math.pi)))
        p1, p2 = (tuple(rng.uniform(-3, 3, 2)) for _ in range(2))
        a, d = float(rng.uniform()), float(rng.uniform(0.1, 3))
        mine = decode_symbolic(p1, p2, a, d)
        places = {1: frame.to_world(*p1), 2: frame.to_world(*p2)}
        ref = {"kind": "symbolic", "p1": 1, "p2": 2, "a": a, "d": d}
        world = decode_in_world(ref, places, 0.0)
        assert world == pytest.approx(frame.to_world(*mine))
    same = {1: (0.0, 0.0), 2: (0.3, 0.0)}
    pair = {"kind": "symbolic", "p1": 1, "p2": 2, "a": 0.1, "d": 1.0}
    assert decode_in_world(pair, same, 0.5) is None
    assert decode_in_world({"kind": "indexical", "label": 3}, same, 0.5) is None


def test_smoke_asks_goal_understood_of_a_version_2_agent_only() -> None:
    from groundconformance import smoke

    make = load_factory(REF)
    report = smoke(in_process(make))
    assert report.ok and "port version 2" in report.checks[0].detail
    assert [c.detail for c in report.checks if c.name == "hook goal_understood"] == ["none"]

    def version_1(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
        return _Version1(make(agent_id, rng, params), [])

    older = smoke(in_process(version_1))
    assert older.ok and "port version 1" in older.checks[0].detail
    assert "hook goal_understood" not in [c.name for c in older.checks]


@pytest.mark.parametrize("label_max", [1, 2])
def test_a_narrow_label_range_still_gives_a_scene(label_max: int) -> None:
    # five labels are drawn from a wide range; with one label there is none to lack
    params = {"protocol": {"label_min": 1, "label_max": label_max}}
    factory = in_process(load_factory(REF))
    result = run_suite(factory, cases=GR5, bounds_examples=1, agent_params=params, **SMALL)
    assert {c.id: c.verdict for c in result.cases} == dict.fromkeys(GR5, "pass")
