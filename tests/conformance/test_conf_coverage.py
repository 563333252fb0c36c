"""Spec coverage: every MUST clause is checked by a case the default run reaches, or by
tests of the harness; the published table is what the code computes; the harness
honours the host's MUSTs."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
from conf_puppets import Puppet, PuppetFactory, action, message
from docs_coverage_tool import gen_coverage

import groundspec
from groundconformance import Checker, HarnessWorld, in_process, load_factory, run_suite
from groundconformance.coverage import (
    coverage_problems,
    coverage_rows,
    load_obligations,
    spec_clauses,
)
from groundconformance.machines import spec_parameters
from groundconformance.report import to_index, to_markdown
from groundconformance.schemas import port_problems

ROOT = Path(__file__).resolve().parents[2]
REF = "refagent.agent:make_protocol_agent"


def test_every_clause_of_both_spec_files_is_read_with_its_strongest_key_word() -> None:
    clauses = {c.id: c for c in spec_clauses()}
    for name in ("protocol.md", "port.md"):
        text = (groundspec.SPEC_DIR / name).read_text(encoding="utf-8")
        for ident in re.findall(r"^- \*\*([A-Z]+-\d+)\*\*", text, flags=re.M):
            assert clauses[ident].source == name
    assert clauses["MSG-4"].keyword == "MUST NOT"
    assert clauses["PORT-8"].keyword == "MUST"  # MUST and MUST NOT: the plain one
    assert clauses["LM-1"].keyword == "SHOULD" and clauses["AG-12"].keyword == "MAY"
    assert clauses["CR-3"].keyword == ""
    assert clauses["stdio 1"].keyword == "MUST" and "port_version" in clauses["stdio 1"].text
    # a clause runs to the next bullet, continuation lines included
    assert clauses["PORT-11"].text.endswith("Hooks are called between steps, never during one.")


def test_no_must_clause_is_left_unchecked_in_the_default_run(default_run: Any) -> None:
    rows = default_run.coverage()
    assert [r["clause"] for r in rows] == [c.id for c in spec_clauses()]
    assert coverage_problems(rows, root=ROOT) == []
    must = [r for r in rows if r["keyword"] in ("MUST", "MUST NOT")]
    assert must and all(r["party"] in ("agent", "host", "both") for r in must)
    lx7 = next(r for r in rows if r["clause"] == "LX-7")
    assert lx7["cases"] == ["LX-7.age"] and lx7["schedules"] > 0


def test_a_must_clause_no_case_reaches_or_no_test_checks_is_named(default_run: Any) -> None:
    reached = {c.id: c.schedules for c in default_run.cases}
    without = [cid for cid in reached if not cid.startswith("LX-7.")]
    rows = coverage_rows({**reached, "AG-15.order": 0}, None, without)
    problems = coverage_problems(rows, root=ROOT)
    assert "LX-7 (agent): no case checks it" in problems
    assert "AG-15 (agent): no schedule reached ['AG-15.order']" in problems
    obligations = load_obligations()
    nope = ("tests/conformance/test_conf_coverage.py::nope",)
    broken = {
        **obligations,
        "PORT-2": dataclasses.replace(obligations["PORT-2"], tests=nope),
        "PORT-3": dataclasses.replace(obligations["PORT-3"], tests=()),
    }
    del broken["MSG-5"]
    problems = coverage_problems(default_run.coverage(), ROOT, broken)
    assert "PORT-2: tests/conformance/test_conf_coverage.py has no test nope" in problems
    assert "PORT-3 (host): names no test of the harness" in problems
    assert "MSG-5 states MUST; obligations.yaml has no entry" in problems


def _without_counts(page: str) -> str:
    """The page with its schedule counts blanked (they depend on hypothesis's version)."""
    page = re.sub(r"\d+ schedules, seed", "N schedules, seed", page)
    page = re.sub(r"hypothesis [\w.]+", "hypothesis X", page)
    return re.sub(r"\| (\d+) \| (?=[^|]*\|$)", "| N | ", page, flags=re.M)


def test_the_published_coverage_page_is_what_the_code_computes(default_run: Any) -> None:
    committed = gen_coverage.PAGE.read_text(encoding="utf-8")
    computed = gen_coverage.render(default_run)
    hint = f"docs/reference/coverage.md is stale; run {gen_coverage.REGENERATE_COMMAND}"
    if f"hypothesis {default_run.environment['hypothesis']}," in committed:
        assert committed == computed, hint
    else:  # another hypothesis draws other schedules: the table must still agree
        assert _without_counts(committed) == _without_counts(computed), hint


def test_every_report_holds_the_coverage_table(default_run: Any) -> None:
    index = json.loads(json.dumps(to_index(default_run)))
    rows = {r["clause"]: r for r in index["coverage"]}
    assert rows["PORT-6"]["cases"] == ["AG-8.invalid"] and rows["PORT-6"]["party"] == "agent"
    assert rows["PORT-6"]["link"].endswith("/reference/port/#PORT-6")
    assert rows["PORT-2"]["party"] == "host" and rows["PORT-2"]["tests"]
    page = to_markdown(default_run)
    assert "## Spec coverage" in page
    row = r"^\| \[LX-9\]\(https://[^)]+#LX-9\) \| none \|  \| `LX-9.timeout` \| \d+ \|"
    assert re.search(row, page, re.M)


# -- the host's MUSTs, kept by the harness ---------------------------------------------


def test_the_harness_steps_agents_in_ascending_id_order() -> None:
    order: list[int] = []

    class Counting(Puppet):
        def step(self, obs: dict[str, Any]) -> Any:
            order.append(self.agent_id)
            return super().step(obs)

    def make(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Counting:
        return Counting(agent_id, rng, params)

    world = HarnessWorld(in_process(make), np.random.default_rng(3), agent_ids=[9, 2, 5])
    checker = Checker(world, spec_parameters())
    for _ in range(3):
        checker.tick(0.1)
    assert order == [2, 5, 9] * 3  # PORT-2


def test_the_harness_hands_over_only_valid_observations() -> None:
    problems: list[str] = []
    last_t: dict[int, float] = {}
    reference = load_factory(REF)

    class Auditor:
        """The reference agent, auditing every observation it is handed (PORT-3, PORT-13)."""

        def __init__(self, agent_id: int, rng: np.random.Generator, params: dict[str, Any]):
            self.agent_id = agent_id
            self.inner = reference(agent_id, rng, params)
            self.last: float | None = None

        def step(self, obs: dict[str, Any]) -> Any:
            problems.extend(port_problems("observation", obs))
            numbers = json.dumps(obs)  # NaN and Infinity would be spelled out
            if "NaN" in numbers or "Infinity" in numbers:
                problems.append(f"a number that is not finite at t={obs['t']}")
            if self.last is not None and obs["t"] < self.last:
                problems.append(f"t went back from {self.last} to {obs['t']}")
            sonar = obs["sonar"]
            if sonar is not None and len(sonar["ranges"]) != len(sonar["angles"]):
                problems.append("sonar ranges and angles differ in number")
            self.last = obs["t"]
            last_t[self.agent_id] = obs["t"]
            return self.inner.step(obs)

        def hook(self, request: dict[str, Any]) -> Any:
            return self.inner.hook(request)

    result = run_suite(
        in_process(Auditor), name="auditor", examples=12, steps=30, convergence_examples=1
    )
    assert result.adapter_error is None and result.examples >= 12
    assert last_t and all(math.isfinite(t) for t in last_t.values())
    assert problems == []


def test_the_harness_drops_an_invalid_message_counts_it_and_carries_on() -> None:
    puppets = PuppetFactory()
    world = HarnessWorld(in_process(puppets), np.random.default_rng(2), 2)
    checker = Checker(world, spec_parameters())
    bad = message(1, 2, body={"label": "seventeen"})  # a body START does not have
    puppets[1].script = [action(bad)]
    puppets[2].script = [action(), action(message(2, 1, msg_id=1, conv="c2"))]
    checker.tick(0.1)
    assert world.in_flight() == []  # dropped, not sent
    assert [v.case for v in checker.violations] == ["MSG-1.schema"]  # counted
    checker.tick(0.1)  # and the run goes on: the other agent's message goes out
    assert [m.message["conv"] for m in world.in_flight()] == ["c2"]
    assert len(puppets[2].observations) == 2


# -- gaps the table showed, closed ------------------------------------------------------


def test_an_agent_drawing_its_randomness_elsewhere_fails_the_replay_of_a_schedule() -> None:
    import random

    reference = load_factory(REF)
    system = random.SystemRandom()  # not the seed: hypothesis cannot make it repeat

    def unseeded(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
        return reference(agent_id, np.random.default_rng(system.randrange(2**31)), params)

    kwargs: dict[str, Any] = {"cases": ["PORT-10.*"], "examples": 3, "convergence_examples": 0}
    result = run_suite(in_process(unseeded), name="unseeded", **kwargs)
    case = result.by_id("PORT-10.repeatable")
    assert case.verdict == "fail" and case.failure is not None
    assert "replayed with the same seeds went differently" in case.reason
    assert "PORT-10" in case.failure.violations[0].detail
    again = run_suite(in_process(reference), name="reference", **kwargs)
    assert again.by_id("PORT-10.repeatable").verdict == "pass"
