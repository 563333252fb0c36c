"""The bounds scenario and the opening checks: agents placed on both sides of each bound
of the triggers (LM-1, LX-1, AG-14) and of the goal reference's choices (GR-2, GR-4)."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest

from groundconformance import check_agent
from groundconformance.adapters import in_process
from groundconformance.checks import Checker, _gr4_problem
from groundconformance.harness import HarnessWorld
from groundconformance.machines import spec_parameters
from refagent.agent import AgentConfigError, ProtocolAgent, make_protocol_agent

OPENING_CASES = ["LM-1.*", "LX-1.*", "AG-14.*", "GR-2.*", "GR-4.*"]
OWN_OPENINGS = ["LM-1.range", "LM-1.place", "LM-1.demo", "LX-1.range", "AG-14.nearest"]


def _bounds_only(factory: Any, **options: Any) -> dict[str, str]:
    """The verdicts of the bounds scenario alone (no chaos, no convergence)."""
    result = check_agent(
        factory,
        raise_on_failure=False,
        cases=OPENING_CASES,
        examples=0,
        convergence_examples=0,
        bounds_examples=12,
        shrink=False,
        **options,
    )
    assert result.adapter_error is None
    return result.verdicts()


def test_the_reference_agent_passes_every_opening_case_with_each_reference() -> None:
    verdicts = _bounds_only(make_protocol_agent)
    assert {v for c, v in verdicts.items() if c != "GR-4.pair"} == {"pass"}, verdicts
    assert verdicts["GR-4.pair"] == "n/a"  # it sends indexical references by default
    symbolic = _bounds_only(make_protocol_agent, agent_params={"reference": "symbolic"})
    # the symbolic pair rule, and the indexical fallback when no pair is far enough apart
    assert symbolic["GR-4.pair"] == "pass" and symbolic["GR-2.indexical"] == "pass", symbolic


def _refuses_autonomy(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
    if params.get("autonomous") is True:
        raise AgentConfigError("this agent opens conversations only when asked")
    return ProtocolAgent(agent_id, rng, params)


def test_an_agent_that_refuses_autonomy_is_judged_on_what_it_is_asked_to_do() -> None:
    verdicts = _bounds_only(_refuses_autonomy)
    assert {verdicts[c] for c in OWN_OPENINGS} == {"n/a"}, verdicts
    # its demonstrations, asked for by initiate, are judged all the same (PORT-11, LX-1)
    assert verdicts["LX-1.radius"] == verdicts["LX-1.nearest"] == "pass", verdicts


def _scene(autonomous: bool = True) -> tuple[HarnessWorld, Checker]:
    def factory(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
        return ProtocolAgent(agent_id, rng, {"autonomous": agent_id == 1 and autonomous})

    world = HarnessWorld(
        in_process(factory), np.random.default_rng(3), 3, poses=[(0, 0, 0), (90, 0, 1), (0, 90, 2)]
    )
    return world, Checker(world, spec_parameters())


def test_an_agent_asked_to_demonstrate_shows_the_nearest_grounding_within_the_radius() -> None:
    world, checker = _scene(autonomous=False)
    with world:
        far = checker.create_grounding(1, 0.0, 2.8, refcount=4)  # outside the 2.5 m radius
        near = checker.create_grounding(1, 1.0, 0.0, refcount=2)
        assert far is not None and near is not None
        world.place(2, -7.5, 0.0)  # out of any range: initiate asks all the same
        checker.tick(0.1)
        assert checker.initiate(1, "location_exchanger", 2)
        world.place(2, -5.5, 0.0)
        for _ in range(20):
            checker.tick(0.5)
        shown = re.findall(r"A1 -> A2  THIS_IS_LOC \{label: (\d+)", world.trace.render())
        assert shown == [str(near.label)]
        assert checker.violations == []
        assert checker.exercised["LX-1.radius"] == 1 and checker.exercised["LX-1.nearest"] == 0


def _forged_opening(world: HarnessWorld, checker: Checker, kind: str, to: int) -> None:
    """Step agent 1 with its real step, then judge a forged opening to `to` as its own."""
    obs = world.observation(1)
    sent = [
        {
            "v": 1,
            "type": kind,
            "sender": 1,
            "receiver": to,
            "conv": "1.9.9",
            "msg_id": 99,
            "in_reply_to": None,
            "body": {},
        }
    ]
    checker.openings.step(1, obs, sent, checker.kb[1], checker.monitors[1].hyps)


@pytest.mark.parametrize(
    ("kind", "at", "case"),
    [("LABEL_MEETING_START", 4.12, "LM-1.range"), ("DEMO_LOC", 5.12, "LX-1.range")],
)
def test_an_opening_of_its_own_beyond_its_range_is_a_violation(
    kind: str, at: float, case: str
) -> None:
    world, checker = _scene()
    with world:
        if kind == "DEMO_LOC":
            checker.create_grounding(1, 1.0, 0.0, refcount=2)  # LX-1's grounding
        world.place(2, -at, 0.0)
        _forged_opening(world, checker, kind, 2)
        assert [v.case for v in checker.violations] == [case]
        world.place(2, -(at - 0.24), 0.0)  # just inside, by the same margin
        checker.violations.clear()
        _forged_opening(world, checker, kind, 2)
        assert [v.case for v in checker.violations if v.case == case] == []


def test_an_opening_of_its_own_goes_to_the_nearest_peer_then_the_smaller_id() -> None:
    world, checker = _scene()
    with world:
        world.place(2, 3.0, 0.0)
        world.place(3, 0.0, 3.0)  # exactly as far: the smaller id, A2, is the one
        _forged_opening(world, checker, "LABEL_MEETING_START", 3)
        assert [v.case for v in checker.violations] == ["AG-14.nearest"]
        checker.violations.clear()
        _forged_opening(world, checker, "LABEL_MEETING_START", 2)
        assert checker.violations == []
        assert checker.exercised["AG-14.nearest"] == 2


def test_a_meeting_where_the_agent_holds_the_place_or_could_demonstrate_is_a_violation() -> None:
    world, checker = _scene()
    with world:
        world.place(2, 3.0, 0.0)
        checker.create_grounding(1, 0.6, 0.0, refcount=2)  # within 2.5 m: LX-1 holds
        _forged_opening(world, checker, "LABEL_MEETING_START", 2)
        assert [v.case for v in checker.violations] == ["LM-1.demo"]
        checker.violations.clear()
        checker.create_grounding(1, 1.5, 0.0, refcount=2)  # the meeting place itself
        _forged_opening(world, checker, "LABEL_MEETING_START", 2)
        assert sorted(v.case for v in checker.violations) == ["LM-1.demo", "LM-1.place"]


def _kb(*entries: tuple[int, float, float, int]) -> dict[int, tuple[float, float, int]]:
    return {label: (x, y, count) for label, x, y, count in entries}


def test_the_symbolic_pair_is_judged_by_gr4_and_its_tie_rules() -> None:
    params = spec_parameters()
    goal = (0.0, 0.0)
    # p2 = 5, the nearest the goal; of those at least 1 m from it, 7 and 8 have the
    # highest count, and 8 lies farther from p2
    kb = _kb((5, 0.5, 0.0, 1), (6, 0.5, 2.0, 1), (7, 2.5, 0.0, 3), (8, 0.5, -3.0, 3))
    assert _gr4_problem(kb, 8, 5, goal, params) == ""
    assert "p1 must be [8]" in _gr4_problem(kb, 7, 5, goal, params)
    assert "p1 must be [8]" in _gr4_problem(kb, 6, 5, goal, params)
    assert "p2 must be the grounding nearest the goal" in _gr4_problem(kb, 5, 7, goal, params)
    # as far and as heavy: the smaller label
    tied = _kb((5, 0.5, 0.0, 1), (9, 0.5, 2.0, 3), (4, 0.5, -2.0, 3))
    assert _gr4_problem(tied, 4, 5, goal, params) == ""
    assert "p1 must be [4]" in _gr4_problem(tied, 9, 5, goal, params)
