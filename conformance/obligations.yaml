# Who each MUST clause of spec/protocol.md and spec/port.md binds, for the spec
# coverage (groundconformance.coverage). Every clause that states MUST or MUST NOT has
# an entry; a test fails when one is missing, names an unknown clause, or names a test
# that does not exist.
#
#   party: agent  the agent's obligation: some case of the suite must check it (its own
#                 clause, or one it declares in `also`, groundconformance.cases) and the
#                 default run against the reference agent must reach that case;
#   party: host   the host's obligation (here: the conformance harness's): `tests` names
#                 the tests of this repository that check the harness honours it;
#   party: both   the clause binds both: a case for the agent's part and tests for the
#                 host's.
#
# `tests` are pytest node ids relative to the repository root. `note` says what the
# entry does not make plain.
version: 1
clauses:
  MSG-4: {party: agent}
  MSG-5: {party: agent}
  AG-2: {party: agent}
  AG-6: {party: agent}
  AG-11: {party: agent}
  AG-15: {party: agent}
  LX-7: {party: agent}
  PORT-2:
    party: host
    tests:
      - tests/conformance/test_conf_harness.py::test_same_seed_same_trace_bit_for_bit
      - tests/conformance/test_conf_coverage.py::test_the_harness_steps_agents_in_ascending_id_order
  PORT-3:
    party: host
    tests:
      - tests/conformance/test_conf_coverage.py::test_the_harness_hands_over_only_valid_observations
  PORT-6: {party: agent}
  PORT-8:
    party: host
    note: the harness carries out every kind of request (goto, follow, face, stop, resume, drive)
    tests:
      - tests/conformance/test_conf_harness.py::test_goto_moves_then_arrives_at_the_default_speed
      - tests/conformance/test_conf_harness.py::test_follow_keeps_one_metre_behind_or_falls_behind
      - tests/conformance/test_conf_harness.py::test_face_stop_resume_and_wander
      - tests/conformance/test_conf_harness.py::test_a_goto_too_far_for_the_world_is_blocked_not_a_crash
  PORT-9:
    party: both
    note: >-
      the agent's messages must validate (MSG-1.schema); the harness drops an invalid
      one, counts it (a violation of MSG-1.schema) and carries on with the run (it
      takes the agent that sent it out, as one that broke the port)
    tests:
      - tests/conformance/test_conf_coverage.py::test_the_harness_drops_an_invalid_message_counts_it_and_carries_on
  PORT-10:
    party: agent
    note: >-
      checked by replaying a schedule with the same seeds (PORT-10.repeatable); an
      agent that is not repeatable also breaks the replay of its failures
  PORT-13:
    party: host
    note: >-
      the agent's MUST (a refused observation changes no state) applies only to an
      invalid observation, which a conforming host never hands over, so the suite does
      not provoke it
    tests:
      - tests/conformance/test_conf_coverage.py::test_the_harness_hands_over_only_valid_observations
  PORT-14:
    party: both
    note: >-
      the agent's part (after reset it behaves as a new process) is checked over stdio
      with reused processes by PORT-10.repeatable and by the adapter, which refuses an
      agent that still holds groundings after reset
    tests:
      - tests/conformance/test_conf_reset.py::test_a_process_whose_agent_broke_the_port_is_never_reused
  PORT-15:
    party: both
    note: >-
      the agent's answer is judged by GR-5.understood and GR-5.place, for an agent of
      port version 2; the harness never calls the hook on an agent of version 1
    tests:
      - tests/conformance/test_conf_understanding.py::test_goal_understood_is_never_asked_of_a_version_1_agent
  PORT-16:
    party: host
    note: >-
      an agent that answers a version the host did not offer, or changes its version
      at reset, breaks the port (a handshake error ends the run)
    tests:
      - tests/conformance/test_conf_stdio.py::test_port_version_mismatch_stops_the_agent
      - tests/conformance/test_conf_understanding.py::test_a_version_change_at_reset_stops_the_agent
  stdio 1:
    party: host
    tests:
      - tests/conformance/test_conf_stdio.py::test_port_version_mismatch_stops_the_agent
