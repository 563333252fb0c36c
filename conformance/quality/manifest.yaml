# The quality set: deliberately broken agents the suite must fail. Each is the
# reference agent with ONE injected bug (conformance/quality/agents.py). `catches`
# lists the case IDs that must fail for it; a run may fail more (a superset).
version: 1
agents:
  - name: case2_not_recognised
    factory: groundconformance.quality.agents:case2_not_recognised
    breaks: CR-5
    catches: [CR-5.case2]
    description: the observer treats case 2 (label known elsewhere) as no conflict
  - name: case3_by_nearest
    factory: groundconformance.quality.agents:case3_by_nearest
    breaks: CR-2
    catches: [CR-2.nearer]
    description: the grounding nearest to P is taken as the one at P even when A is held within epsilon of P, so a shared grounding gets LOC_FORGET
  - name: ties_to_demonstrator
    factory: groundconformance.quality.agents:ties_to_demonstrator
    breaks: CR-6
    catches: [CR-6.tie]
    description: ties of counts go to the demonstrator instead of the observer
  - name: counts_not_incremented
    factory: groundconformance.quality.agents:counts_not_incremented
    breaks: CR-3
    catches: [CR-3.none]
    description: an adopted label keeps the demonstrator's count instead of c1+1
  - name: no_follow_timeout
    factory: groundconformance.quality.agents:no_follow_timeout
    breaks: LX-9
    catches: [LX-9.timeout]
    description: the observer's follow timer never fires
  - name: timers_before_messages
    factory: groundconformance.quality.agents:timers_before_messages
    breaks: AG-15
    catches: [AG-15.order]
    description: an expired timer fires before the step's messages, so a reply in the step of its timeout is lost
  - name: no_meeting_timeout
    factory: groundconformance.quality.agents:no_meeting_timeout
    breaks: LM-8
    catches: [LM-8.timeout]
    description: the meeting timer never fires
  - name: replies_to_strangers
    factory: groundconformance.quality.agents:replies_to_strangers
    breaks: AG-7
    catches: [AG-7.stray]
    description: a stray message (a stranger's, or of no held conversation) gets a refusal
  - name: ignores_cooldown
    factory: groundconformance.quality.agents:ignores_cooldown
    breaks: AG-5
    catches: [AG-5.cooldown]
    description: invitations are accepted while cooling down
  - name: answers_own_messages
    factory: groundconformance.quality.agents:answers_own_messages
    breaks: AG-8
    catches: [AG-8.invalid]
    description: a message that names the agent itself as its sender is answered
  - name: answers_duplicates
    factory: groundconformance.quality.agents:answers_duplicates
    breaks: AG-9
    catches: [AG-9.duplicate]
    description: a message delivered twice is handled twice
  - name: declines_never
    factory: groundconformance.quality.agents:declines_never
    breaks: AG-3
    catches: [AG-3.busy]
    description: the agent never refuses; where it should decline it stays silent
  - name: crossing_never_yields
    factory: groundconformance.quality.agents:crossing_never_yields
    breaks: AG-4
    catches: [AG-4.crossing]
    description: with crossing invitations the larger id keeps waiting instead of yielding
  - name: msg_id_restarts
    factory: groundconformance.quality.agents:msg_id_restarts
    breaks: MSG-5
    catches: [MSG-5.msg_id]
    description: msg_ids restart at 0 after a restart
  - name: label_reused
    factory: groundconformance.quality.agents:label_reused
    breaks: LM-5
    catches: [LM-5.fresh]
    description: a proposal reuses a label the agent already holds for another place
  - name: no_flooding_guard
    factory: groundconformance.quality.agents:no_flooding_guard
    breaks: KB-7
    catches: [KB-7.flood]
    description: insertions keep count-1 groundings within 1.5 m
  - name: accepts_taken_label
    factory: groundconformance.quality.agents:accepts_taken_label
    breaks: LM-7
    catches: [LM-7.taken]
    description: a proposal of a label the agent holds is accepted
  - name: meeting_at_own_position
    factory: groundconformance.quality.agents:meeting_at_own_position
    breaks: LM-6
    catches: [LM-6.place]
    description: a meeting is grounded at the agent's own position, not the midpoint
  - name: symbolic_angle_in_degrees
    factory: groundconformance.quality.agents:symbolic_angle_in_degrees
    breaks: GR-3
    catches: [GR-3.symbolic]
    description: symbolic references carry the angle in radians divided by 360
  - name: meeting_range_five
    factory: groundconformance.quality.agents:meeting_range_five
    breaks: LM-1
    catches: [LM-1.range]
    description: a peer is invited to a meeting on the agent's own up to 5 m away, not meeting_range (4 m)
  - name: demo_range_square
    factory: groundconformance.quality.agents:demo_range_square
    breaks: LX-1
    catches: [LX-1.range]
    description: the demonstration range is tested as a square, so a peer 5.3 m away on a diagonal is offered a demonstration
  - name: ignores_demo_radius
    factory: groundconformance.quality.agents:ignores_demo_radius
    breaks: LX-1
    catches: [LX-1.radius]
    description: the nearest grounding is offered however far, demo_grounding_radius ignored
  - name: shows_highest_count
    factory: groundconformance.quality.agents:shows_highest_count
    breaks: LX-1
    catches: [LX-1.nearest]
    description: the grounding demonstrated is the one with the highest count within the radius, not the nearest
  - name: farthest_peer
    factory: groundconformance.quality.agents:farthest_peer
    breaks: AG-14
    catches: [AG-14.nearest]
    description: a conversation the agent opens on its own goes to the farthest qualifying peer (ties to the larger id)
  - name: indexical_by_count
    factory: groundconformance.quality.agents:indexical_by_count
    breaks: GR-2
    catches: [GR-2.indexical]
    description: an indexical reference names the grounding with the highest count, not the one nearest the goal
  - name: symbolic_pair_by_goal
    factory: groundconformance.quality.agents:symbolic_pair_by_goal
    breaks: GR-4
    catches: [GR-4.pair]
    description: a symbolic reference takes as p1 the second grounding nearest the goal, not GR-4's highest count
  - name: drive_timeout_40
    factory: groundconformance.quality.agents:drive_timeout_40
    breaks: LX-9
    catches: [LX-9.timeout]
    description: the demonstrator's drive timer runs 40 s instead of demo_drive_timeout (30 s)
  - name: offer_timeout_short
    factory: groundconformance.quality.agents:offer_timeout_short
    breaks: LX-9
    catches: [LX-9.timeout]
    description: the demonstrator gives up waiting for an answer to DEMO_LOC after 3.5 s instead of offer_timeout (5 s)
  - name: verdict_timeout_long
    factory: groundconformance.quality.agents:verdict_timeout_long
    breaks: LX-9
    catches: [LX-9.timeout]
    description: the demonstrator waits 6 s for the verdict instead of verdict_timeout (5 s)
  - name: follow_timeout_short
    factory: groundconformance.quality.agents:follow_timeout_short
    breaks: LX-9
    catches: [LX-9.timeout]
    description: the observer stops following after 35 s instead of follow_timeout (40 s)
  - name: meeting_timeout_20
    factory: groundconformance.quality.agents:meeting_timeout_20
    breaks: LM-8
    catches: [LM-8.timeout]
    description: a meeting ends unagreed after 20 s instead of meeting_timeout (15 s)
  - name: meeting_timeout_short
    factory: groundconformance.quality.agents:meeting_timeout_short
    breaks: LM-8
    catches: [LM-8.timeout]
    description: a meeting ends unagreed after 14.5 s instead of meeting_timeout (15 s)
  - name: perception_age_2
    factory: groundconformance.quality.agents:perception_age_2
    breaks: LX-7
    catches: [LX-7.age]
    description: the observer answers THIS_IS_LOC from a perception of the demonstrator up to 2 s old instead of perception_max_age (1 s)
  - name: understood_angle_sign
    factory: groundconformance.quality.agents:understood_angle_sign
    breaks: GR-5
    catches: [GR-5.place]
    description: a received symbolic reference is decoded with its angle turned clockwise
  - name: indexical_to_own_position
    factory: groundconformance.quality.agents:indexical_to_own_position
    breaks: GR-5
    catches: [GR-5.place]
    description: a received indexical reference is decoded to where the receiver stands, not to the place of the label
  - name: understands_unheld_label
    factory: groundconformance.quality.agents:understands_unheld_label
    breaks: GR-5
    catches: [GR-5.understood]
    description: an indexical reference of a label the receiver does not hold is taken as understood
  - name: same_place_pair_understood
    factory: groundconformance.quality.agents:same_place_pair_understood
    breaks: GR-5
    catches: [GR-5.understood]
    description: a symbolic reference over two labels within epsilon of each other (one place, KB-5) is decoded as if they were distinct places
  - name: unknown_reference_forgets
    factory: groundconformance.quality.agents:unknown_reference_forgets
    breaks: GR-5
    catches: [GR-5.understood]
    description: a goal reference the receiver does not understand wipes out the one it understood before
