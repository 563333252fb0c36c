# The location exchanger (clauses LX-*). A demonstrator offers to show a grounding it
# holds near itself; the observer follows it there, measures the place where the
# demonstrator stops, and answers with the verdict of the decision table
# (decision_table.yaml, clauses CR-*). Read this table as label_at_meeting.yaml says.
protocol: location_exchanger
title: Location exchanger
version: 1
timers:
  offer:
    parameter: offer_timeout
    clause: LX-9
    description: Waiting for WILL_FOLLOW or DEMO_DECLINE.
  drive:
    parameter: demo_drive_timeout
    clause: LX-9
    description: The demonstrator driving to the grounding with the observer following.
  verdict:
    parameter: verdict_timeout
    clause: LX-9
    description: Waiting for the answer to THIS_IS_LOC.
  follow:
    parameter: follow_timeout
    clause: LX-9
    description: The observer following, waiting for THIS_IS_LOC.
roles:
  demonstrator:
    description: Holds a grounding within demo_grounding_radius and offered to show it to a peer within demo_range.
    initial: IDLE
    states:
      IDLE: {waiting: false, description: "No demonstration in this role."}
      OFFERING: {waiting: true, timer: offer, description: "Sent DEMO_LOC; waits for WILL_FOLLOW or DEMO_DECLINE."}
      LEADING: {waiting: true, timer: drive, description: "Drives to the demonstrated grounding; the observer follows."}
      SHOWING: {waiting: true, timer: verdict, description: "Stands at the grounding, sent THIS_IS_LOC; waits for the verdict."}
  observer:
    description: Accepted an offer and follows the demonstrator.
    initial: IDLE
    states:
      IDLE: {waiting: false, description: "No demonstration in this role."}
      FOLLOWING: {waiting: true, timer: follow, description: "Sent WILL_FOLLOW; follows the demonstrator until THIS_IS_LOC."}
guards:
  may_offer: {clause: LX-1, description: "AG-2 allows a new conversation (no conversation held, not cooling down, not backing off from this protocol) and the agent holds a grounding within demo_grounding_radius of itself; the one chosen by LX-1 becomes the demonstrated grounding of the conversation."}
  available: {clause: AG-5, description: "The agent is not cooling down and its brain is willing to take part."}
  unavailable: {clause: AG-5, description: "Not available."}
  grounding_held: {clause: LX-6, description: "The agent still holds the demonstrated label at the location it had when the offer was made."}
  grounding_lost: {clause: LX-6, description: "Not grounding_held."}
  label_is_shown: {clause: CR-9, description: "The verdict names the label sent in THIS_IS_LOC."}
  peer_perceived: {clause: LX-7, description: "The agent perceived the demonstrator at most perception_max_age ago."}
  peer_unperceived: {clause: LX-7, description: "Not peer_perceived."}
outputs:
  "motion:stop": {clause: LX-2, description: "Request the stop motion."}
  "motion:resume": {clause: AG-11, description: "Hand motion back to the task behaviour."}
  "motion:goto_grounding": {clause: LX-5, description: "Request goto to the demonstrated grounding's location."}
  "motion:follow_peer": {clause: LX-4, description: "Request follow of the demonstrator (a host turns the agent to face it first)."}
  "send:DEMO_LOC": {clause: LX-2, description: "Offer the demonstration (opens a conversation id, MSG-4)."}
  "send:DEMO_DECLINE": {clause: LX-3, description: "Refuse the offer."}
  "send:WILL_FOLLOW": {clause: LX-4, description: "Accept the offer."}
  "send:THIS_IS_LOC": {clause: LX-6, description: "Name the demonstrated grounding: its label and the demonstrator's refcount."}
  "send:verdict": {clause: CR-1, description: "Send the reply chosen by kb:resolve_demonstration: LOC_LABELLED, LOC_OVERRIDE or LOC_FORGET."}
  "timer:offer": {clause: LX-9, description: "Start the offer timer."}
  "timer:drive": {clause: LX-9, description: "Start the drive timer."}
  "timer:verdict": {clause: LX-9, description: "Start the verdict timer."}
  "timer:follow": {clause: LX-9, description: "Start the follow timer."}
  "kb:resolve_demonstration": {clause: CR-1, description: "Classify the demonstration, apply the observer's effects of the matching decision-table row and choose the reply."}
  "kb:apply_verdict": {clause: CR-9, description: "Apply the demonstrator's effects of the reply received (decision table, section demonstrator)."}
  "backoff:location_exchanger": {clause: AG-6, description: "Start the reinvite back-off of this protocol."}
  "end:engaged": {clause: AG-5, description: "The conversation ends after the peer engaged; the cooldown starts."}
  "end:unengaged": {clause: AG-5, description: "The conversation ends before the peer engaged; no cooldown."}
transitions:
  # ---- demonstrator ----------------------------------------------------------
  - {id: LX.D01, role: demonstrator, from: IDLE, input: "decision:offer", guard: may_offer, to: OFFERING, clause: LX-2,
     outputs: ["motion:stop", "send:DEMO_LOC", "timer:offer"]}
  - {id: LX.D02, role: demonstrator, from: OFFERING, input: "msg:WILL_FOLLOW", guard: null, to: LEADING, clause: LX-5,
     outputs: ["motion:goto_grounding", "timer:drive"]}
  - {id: LX.D03, role: demonstrator, from: OFFERING, input: "msg:DEMO_DECLINE", guard: null, to: IDLE, clause: LX-3,
     outputs: ["backoff:location_exchanger", "motion:resume", "end:unengaged"]}
  - {id: LX.D04, role: demonstrator, from: OFFERING, input: "timer:offer", guard: null, to: IDLE, clause: LX-9,
     outputs: ["motion:resume", "end:unengaged"]}
  - {id: LX.D05, role: demonstrator, from: OFFERING, input: "decision:abort", guard: null, to: IDLE, clause: AG-12,
     outputs: ["motion:resume", "end:unengaged"]}
  - {id: LX.D06, role: demonstrator, from: LEADING, input: "perception:arrived", guard: grounding_held, to: SHOWING, clause: LX-6,
     outputs: ["motion:stop", "send:THIS_IS_LOC", "timer:verdict"]}
  - {id: LX.D07, role: demonstrator, from: LEADING, input: "perception:arrived", guard: grounding_lost, to: IDLE, clause: LX-6,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LX.D08, role: demonstrator, from: LEADING, input: "timer:drive", guard: null, to: IDLE, clause: LX-9,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LX.D09, role: demonstrator, from: LEADING, input: "decision:abort", guard: null, to: IDLE, clause: AG-12,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LX.D10, role: demonstrator, from: SHOWING, input: "msg:LOC_LABELLED", guard: label_is_shown, to: IDLE, clause: CR-9,
     outputs: ["kb:apply_verdict", "motion:resume", "end:engaged"]}
  - {id: LX.D11, role: demonstrator, from: SHOWING, input: "msg:LOC_OVERRIDE", guard: null, to: IDLE, clause: CR-9,
     outputs: ["kb:apply_verdict", "motion:resume", "end:engaged"]}
  - {id: LX.D12, role: demonstrator, from: SHOWING, input: "msg:LOC_FORGET", guard: label_is_shown, to: IDLE, clause: CR-9,
     outputs: ["kb:apply_verdict", "motion:resume", "end:engaged"]}
  - {id: LX.D13, role: demonstrator, from: SHOWING, input: "timer:verdict", guard: null, to: IDLE, clause: LX-9,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LX.D14, role: demonstrator, from: SHOWING, input: "decision:abort", guard: null, to: IDLE, clause: AG-12,
     outputs: ["motion:resume", "end:engaged"]}
  # ---- observer --------------------------------------------------------------
  - {id: LX.O01, role: observer, from: IDLE, input: "msg:DEMO_LOC", guard: available, to: FOLLOWING, clause: LX-4,
     outputs: ["send:WILL_FOLLOW", "motion:follow_peer", "timer:follow"]}
  - {id: LX.O02, role: observer, from: IDLE, input: "msg:DEMO_LOC", guard: unavailable, to: IDLE, clause: LX-3,
     outputs: ["send:DEMO_DECLINE"]}
  - {id: LX.O03, role: observer, from: FOLLOWING, input: "msg:THIS_IS_LOC", guard: peer_perceived, to: IDLE, clause: LX-7,
     outputs: ["kb:resolve_demonstration", "send:verdict", "motion:resume", "end:engaged"]}
  - {id: LX.O04, role: observer, from: FOLLOWING, input: "msg:THIS_IS_LOC", guard: peer_unperceived, to: IDLE, clause: LX-7,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LX.O05, role: observer, from: FOLLOWING, input: "timer:follow", guard: null, to: IDLE, clause: LX-9,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LX.O06, role: observer, from: FOLLOWING, input: "decision:abort", guard: null, to: IDLE, clause: AG-12,
     outputs: ["motion:resume", "end:engaged"]}
