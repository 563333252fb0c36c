"""The suite end to end: the reference agent passes, in process and over stdio."""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conf_puppets import BROKEN_AGENT, Puppet

from groundconformance import (
    ConformanceFailure,
    PooledSubprocessFactory,
    agreed_protocol,
    check_agent,
    load_factory,
    run_suite,
)

REF = "refagent.agent:make_protocol_agent"
REF_STDIO = f"{sys.executable} -m refagent.stdio"


def test_the_reference_agent_passes_every_case_in_process(default_run: Any) -> None:
    result = default_run  # the default run (conftest.py), shared with the coverage tests
    assert result.exit_code == 0
    verdicts = result.verdicts()
    assert set(verdicts.values()) <= {"pass", "n/a"}
    assert verdicts["CR-5.case2"] == "pass" and verdicts["CV-1.converge"] == "pass"
    assert result.examples >= 100


def test_the_reference_agent_passes_the_goal_reference_cases_with_symbolic_references() -> None:
    result = check_agent(
        load_factory(REF),
        cases=["GR-*"],
        agent_params={"reference": "symbolic"},
        examples=30,
        convergence_examples=0,
    )
    assert result.verdicts()["GR-3.symbolic"] == "pass"


def test_the_checks_use_the_protocol_parameters_the_agents_are_given() -> None:
    # A range of three labels runs out in most schedules. The checker must know it: it
    # draws the labels it asks for from that range and does not ask an agent with no
    # fresh label for a new grounding (the hook would fail and read as a crash), and its
    # monitors judge the agents by the same parameters.
    result = check_agent(
        load_factory(REF),
        agent_params={"protocol": {"label_min": 1, "label_max": 3}},
        examples=60,
        convergence_examples=2,
    )
    assert result.adapter_error is None
    assert set(result.verdicts().values()) <= {"pass", "n/a"}
    assert result.settings["agent_params"] == {"protocol": {"label_min": 1, "label_max": 3}}


def test_protocol_overrides_reach_the_agents_as_well() -> None:
    params, protocol = agreed_protocol({"reference": "symbolic"}, {"cooldown": 4.0})
    assert params == {"reference": "symbolic", "protocol": {"cooldown": 4.0}}
    assert protocol["cooldown"] == 4.0 and protocol["epsilon"] == 0.5
    with pytest.raises(ValueError, match="unknown protocol parameter 'nope'"):
        agreed_protocol({"protocol": {"nope": 1}}, None)
    with pytest.raises(ValueError, match="must be an object"):
        agreed_protocol({"protocol": 3}, None)


def test_the_reference_agent_passes_over_stdio() -> None:
    with PooledSubprocessFactory(REF_STDIO, 4) as factory:
        result = run_suite(
            factory, name="refagent stdio", examples=8, steps=25, convergence_examples=1
        )
    assert result.adapter_error is None
    assert result.failed == []
    assert sum(c.verdict == "pass" for c in result.cases) >= 25


def test_runs_are_repeatable_with_a_seed() -> None:
    def run(seed: int) -> tuple[int, dict[str, int]]:
        r = check_agent(
            load_factory(REF),
            cases=["AG-*"],
            examples=6,
            steps=20,
            seed=seed,
            convergence_examples=0,
            raise_on_failure=False,
        )
        return r.examples, {c.id: c.exercised for c in r.cases}

    assert run(3) == run(3)


def test_the_schedules_of_a_seed_do_not_depend_on_the_modules_loaded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Hypothesis draws now and then a literal from the source of any non-library module
    # loaded in the process; the suite turns that off, or a test runner's choice of what
    # to import first would change the schedules (it made a case inconclusive in CI).
    def run() -> tuple[int, dict[str, int]]:
        r = check_agent(
            load_factory(REF),
            cases=["LM-*", "AG-*"],
            examples=20,
            steps=30,
            convergence_examples=0,
            raise_on_failure=False,
        )
        return r.examples, {c.id: c.exercised for c in r.cases}

    before = run()
    numbers = ", ".join(f"{k / 8}" for k in range(1, 400)) + ", " + ", ".join(map(str, range(400)))
    (tmp_path / "constants_pool.py").write_text(f"NUMBERS = ({numbers})\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.import_module("constants_pool")
    assert run() == before


def test_check_agent_raises_for_a_broken_agent() -> None:
    bugged = load_factory("groundconformance.quality.agents:ignores_cooldown")
    with pytest.raises(ConformanceFailure) as info:
        check_agent(
            bugged, cases=["AG-5.cooldown"], examples=60, shrink=False, convergence_examples=0
        )
    failure = info.value.result.by_id("AG-5.cooldown").failure
    assert failure is not None and "cooling down" in failure.violations[0].detail
    assert "->" in failure.trace and "seed 0" in failure.replay


def test_a_hung_agent_ends_the_run_after_one_timeout_not_one_per_replay() -> None:
    # Hypothesis replays and shrinks every failure; for a hung agent each replay waited
    # out the timeout again: about a hundred of them for this three-example run.
    t0 = time.monotonic()
    with PooledSubprocessFactory([*BROKEN_AGENT, "hang_step"], 1, timeout=0.5) as factory:
        result = run_suite(factory, cases=["KB-2.unique"], examples=3, convergence_examples=0)
    assert time.monotonic() - t0 < 8
    assert result.exit_code == 3 and result.examples <= 3
    assert result.adapter_error is not None
    assert "no answer to step 2 within 0.5 s" in result.adapter_error
    assert "message trace before it" in result.adapter_error


def test_an_agent_that_is_not_repeatable_gets_a_verdict_not_a_hypothesis_traceback() -> None:
    listings = []

    class Moody(Puppet):
        """Lists a label twice (KB-2) the first time any agent is asked, never again:
        like an agent drawing from the wall clock instead of its seed (PORT-10)."""

        def hook(self, request: dict[str, Any]) -> Any:
            if request["hook"] == "list_groundings":
                listings.append(self.agent_id)
                if len(listings) == 1:
                    g = {"label": 5, "x": 0.0, "y": 0.0, "refcount": 1}
                    return {"groundings": [g, dict(g)]}
            return super().hook(request)

    def moody(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Moody:
        return Moody(agent_id, rng, params)

    # The replay of the failing example passes: hypothesis raised FlakyFailure, which
    # went through the runner and out of the command as a traceback, with no report.
    result = check_agent(
        moody, cases=["KB-*"], examples=5, steps=10, convergence_examples=0, raise_on_failure=False
    )
    assert result.exit_code == 3
    assert result.adapter_error is not None and "not repeatable" in result.adapter_error
    assert "PORT-10" in result.adapter_error
    assert result.by_id("KB-2.unique").verdict == "fail"  # what it did is still reported
