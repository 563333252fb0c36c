# Label-at-meeting (clauses LM-*). Two agents that meet agree on a label for the
# point halfway between them. The initiator invites; the responder proposes a label;
# whoever receives a proposal accepts it if the label is free for it, or answers with a
# proposal of its own, until one side accepts or the meeting timer runs out.
#
# Reading this table: an agent holds at most one conversation at a time (AG-1). A
# conversation is one instance of one role of this machine, created by the first
# transition out of IDLE and discarded when it returns to IDLE. Inputs are
#   msg:TYPE         a valid message of the conversation arrived (routed by AG-7)
#   timer:NAME       the conversation's running timer expired
#   decision:NAME    the agent's own brain decided something
#   perception:NAME  the host reported something about the agent's motion
# A guard names a predicate defined in the clauses (protocol.md). Outputs run in the
# order listed. A (state, input) pair with no transition whose guard holds is a
# protocol error: the peer's when the input is a message, the agent's own otherwise
# (AG-10).
protocol: label_at_meeting
title: Label-at-meeting
version: 1
timers:
  meeting:
    parameter: meeting_timeout
    clause: LM-8
    description: Started when the conversation begins and never restarted; when it expires the meeting ends unagreed.
roles:
  initiator:
    description: Saw a peer within meeting_range and invited it.
    initial: IDLE
    states:
      IDLE: {waiting: false, description: "No meeting in this role."}
      INVITING: {waiting: true, timer: meeting, description: "Sent LABEL_MEETING_START; waits for a proposal or a refusal."}
      NEGOTIATING: {waiting: true, timer: meeting, description: "Sent a proposal of its own; waits for acceptance or a counter-proposal."}
  responder:
    description: Was invited and agreed to meet.
    initial: IDLE
    states:
      IDLE: {waiting: false, description: "No meeting in this role."}
      NEGOTIATING: {waiting: true, timer: meeting, description: "Sent a proposal; waits for acceptance or a counter-proposal."}
guards:
  may_initiate: {clause: AG-2, description: "The agent holds no conversation, is not cooling down (AG-5) and is not backing off from this protocol (AG-6)."}
  available: {clause: AG-5, description: "The agent is not cooling down, its brain is willing to take part, and it has a fresh label left to propose (KB-3)."}
  unavailable: {clause: AG-5, description: "Not available."}
  label_free: {clause: LM-6, description: "The proposed label is neither held (KB-2) nor reserved (LM-5) by this agent."}
  label_taken: {clause: LM-7, description: "The proposed label is held or reserved by this agent."}
  label_is_proposal: {clause: LM-6, description: "The accepted label is the one this agent proposed last."}
outputs:
  "motion:stop": {clause: LM-9, description: "Request the stop motion; both agents stand still while they meet."}
  "motion:resume": {clause: AG-11, description: "Hand motion back to the task behaviour."}
  "send:LABEL_MEETING_START": {clause: LM-2, description: "Invite the peer (opens a conversation id, MSG-4)."}
  "send:LABEL_MEETING_DECLINE": {clause: LM-4, description: "Refuse the invitation."}
  "send:LABEL_MEETING_LOC_NAME": {clause: LM-5, description: "Draw a fresh label (KB-3) other than any label proposed in this conversation, reserve it and propose it."}
  "send:LABEL_MEETING_ACCEPT": {clause: LM-6, description: "Accept the label just proposed by the peer."}
  "timer:meeting": {clause: LM-8, description: "Start the meeting timer."}
  "kb:ground_meeting_place": {clause: LM-6, description: "Insert the agreed label at the meeting place (LM-6) with refcount meeting_refcount, applying KB-7."}
  "backoff:label_at_meeting": {clause: AG-6, description: "Start the reinvite back-off of this protocol."}
  "end:engaged": {clause: AG-5, description: "The conversation ends after the peer engaged; the cooldown starts."}
  "end:unengaged": {clause: AG-5, description: "The conversation ends before the peer engaged; no cooldown."}
transitions:
  # ---- initiator -------------------------------------------------------------
  - {id: LM.I01, role: initiator, from: IDLE, input: "decision:invite", guard: may_initiate, to: INVITING, clause: LM-2,
     outputs: ["motion:stop", "send:LABEL_MEETING_START", "timer:meeting"]}
  - {id: LM.I02, role: initiator, from: INVITING, input: "msg:LABEL_MEETING_DECLINE", guard: null, to: IDLE, clause: LM-4,
     outputs: ["backoff:label_at_meeting", "motion:resume", "end:unengaged"]}
  - {id: LM.I03, role: initiator, from: INVITING, input: "msg:LABEL_MEETING_LOC_NAME", guard: label_free, to: IDLE, clause: LM-6,
     outputs: ["send:LABEL_MEETING_ACCEPT", "kb:ground_meeting_place", "motion:resume", "end:engaged"]}
  - {id: LM.I04, role: initiator, from: INVITING, input: "msg:LABEL_MEETING_LOC_NAME", guard: label_taken, to: NEGOTIATING, clause: LM-7,
     outputs: ["send:LABEL_MEETING_LOC_NAME"]}
  - {id: LM.I05, role: initiator, from: INVITING, input: "timer:meeting", guard: null, to: IDLE, clause: LM-8,
     outputs: ["motion:resume", "end:unengaged"]}
  - {id: LM.I06, role: initiator, from: INVITING, input: "decision:abort", guard: null, to: IDLE, clause: AG-12,
     outputs: ["motion:resume", "end:unengaged"]}
  - {id: LM.I07, role: initiator, from: NEGOTIATING, input: "msg:LABEL_MEETING_ACCEPT", guard: label_is_proposal, to: IDLE, clause: LM-6,
     outputs: ["kb:ground_meeting_place", "motion:resume", "end:engaged"]}
  - {id: LM.I08, role: initiator, from: NEGOTIATING, input: "msg:LABEL_MEETING_LOC_NAME", guard: label_free, to: IDLE, clause: LM-6,
     outputs: ["send:LABEL_MEETING_ACCEPT", "kb:ground_meeting_place", "motion:resume", "end:engaged"]}
  - {id: LM.I09, role: initiator, from: NEGOTIATING, input: "msg:LABEL_MEETING_LOC_NAME", guard: label_taken, to: NEGOTIATING, clause: LM-7,
     outputs: ["send:LABEL_MEETING_LOC_NAME"]}
  - {id: LM.I10, role: initiator, from: NEGOTIATING, input: "timer:meeting", guard: null, to: IDLE, clause: LM-8,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LM.I11, role: initiator, from: NEGOTIATING, input: "decision:abort", guard: null, to: IDLE, clause: AG-12,
     outputs: ["motion:resume", "end:engaged"]}
  # ---- responder -------------------------------------------------------------
  - {id: LM.R01, role: responder, from: IDLE, input: "msg:LABEL_MEETING_START", guard: available, to: NEGOTIATING, clause: LM-3,
     outputs: ["motion:stop", "send:LABEL_MEETING_LOC_NAME", "timer:meeting"]}
  - {id: LM.R02, role: responder, from: IDLE, input: "msg:LABEL_MEETING_START", guard: unavailable, to: IDLE, clause: LM-4,
     outputs: ["send:LABEL_MEETING_DECLINE"]}
  - {id: LM.R03, role: responder, from: NEGOTIATING, input: "msg:LABEL_MEETING_ACCEPT", guard: label_is_proposal, to: IDLE, clause: LM-6,
     outputs: ["kb:ground_meeting_place", "motion:resume", "end:engaged"]}
  - {id: LM.R04, role: responder, from: NEGOTIATING, input: "msg:LABEL_MEETING_LOC_NAME", guard: label_free, to: IDLE, clause: LM-6,
     outputs: ["send:LABEL_MEETING_ACCEPT", "kb:ground_meeting_place", "motion:resume", "end:engaged"]}
  - {id: LM.R05, role: responder, from: NEGOTIATING, input: "msg:LABEL_MEETING_LOC_NAME", guard: label_taken, to: NEGOTIATING, clause: LM-7,
     outputs: ["send:LABEL_MEETING_LOC_NAME"]}
  - {id: LM.R06, role: responder, from: NEGOTIATING, input: "timer:meeting", guard: null, to: IDLE, clause: LM-8,
     outputs: ["motion:resume", "end:engaged"]}
  - {id: LM.R07, role: responder, from: NEGOTIATING, input: "decision:abort", guard: null, to: IDLE, clause: AG-12,
     outputs: ["motion:resume", "end:engaged"]}
