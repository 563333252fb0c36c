# Protocol parameters: every number the protocols depend on, with its unit and the
# clause that uses it. Values are the defaults; an agent MAY be configured with other
# values, and a host or harness reads them from here. Robot-brain numbers (mapping,
# entropy, goal give-up) live in the reference agent's configuration, not here.
parameters:
  label_min:             {value: 0,     unit: "",  clause: KB-3,  meaning: "smallest label"}
  label_max:             {value: 10000, unit: "",  clause: KB-3,  meaning: "largest label (inclusive)"}
  epsilon:               {value: 0.5,   unit: m,   clause: KB-5,  meaning: "two locations at most this far apart are the same place"}
  flood_radius:          {value: 1.5,   unit: m,   clause: KB-7,  meaning: "radius of the flooding guard"}
  meeting_range:         {value: 4.0,   unit: m,   clause: LM-1,  meaning: "a peer seen within this range may be invited to a meeting"}
  meeting_refcount:      {value: 2,     unit: "",  clause: LM-6,  meaning: "reference count of a grounding made at a meeting"}
  meeting_timeout:       {value: 15.0,  unit: s,   clause: LM-8,  meaning: "a meeting ends unagreed this long after it began"}
  reinvite_backoff:      {value: 20.0,  unit: s,   clause: AG-6,  meaning: "after a refusal, no new invitation of the same protocol for this long"}
  cooldown:              {value: 30.0,  unit: s,   clause: AG-5,  meaning: "busy for this long after an engaged conversation ends"}
  demo_range:            {value: 5.0,   unit: m,   clause: LX-1,  meaning: "a peer seen within this range may be offered a demonstration"}
  demo_grounding_radius: {value: 2.5,   unit: m,   clause: LX-1,  meaning: "only a grounding within this distance of the demonstrator is offered"}
  offer_timeout:         {value: 5.0,   unit: s,   clause: LX-9,  meaning: "wait this long for WILL_FOLLOW or DEMO_DECLINE"}
  demo_drive_timeout:    {value: 30.0,  unit: s,   clause: LX-9,  meaning: "the demonstrator gives up reaching the grounding after this long"}
  verdict_timeout:       {value: 5.0,   unit: s,   clause: LX-9,  meaning: "wait this long for the answer to THIS_IS_LOC"}
  follow_timeout:        {value: 40.0,  unit: s,   clause: LX-9,  meaning: "the follower gives up waiting for THIS_IS_LOC after this long"}
  perception_max_age:    {value: 1.0,   unit: s,   clause: LX-7,  meaning: "the oldest perception of the demonstrator the observer may use to measure the place"}
  duplicate_window:      {value: 256,   unit: "",  clause: AG-9,  meaning: "message ids remembered per sender to drop duplicates"}
  symbolic_min_separation: {value: 1.0, unit: m,   clause: GR-4,  meaning: "the two groundings of a symbolic reference are at least this far apart"}
