# Conflict resolution for a demonstration (clauses CR-*). The observer (R2) reads
# this table when THIS_IS_LOC arrives (transition LX.O03); the demonstrator (R1)
# reads its `demonstrator` section when the reply arrives (LX.D10-D12).
#
# Terms, all evaluated by the observer at the moment THIS_IS_LOC arrives:
#   A    the demonstrated label (THIS_IS_LOC.label)
#   c1   the demonstrator's refcount for A (THIS_IS_LOC.refcount)
#   P    the demonstrated place: where the observer perceives the demonstrator (LX-7)
#   B    the label of the observer's grounding at P, if any (CR-2): A itself when
#        the observer holds A within epsilon of P, even if another of its groundings
#        lies nearer to P; otherwise, of the observer's groundings within epsilon of
#        P (KB-5), the nearest, ties to the smaller label
#   cB   the observer's refcount for B
#   Q    where the observer holds A, if it does
#   cA   the observer's refcount for A
# Cases (exactly one holds):
#   none          no grounding at P, A not held
#   case1         grounding B at P (B != A), A not held
#   case2         no grounding at P, A held at Q (Q not within epsilon of P)
#   case3_same    the grounding at P is A itself (B == A): A is held within epsilon
#                 of P, whatever else the observer holds there
#   case3_diff    grounding B at P (B != A), and A held at Q, not within epsilon of P
# The comparison is c1 against the count named in `compare` of the case:
#   higher (c1 greater), lower (c1 smaller), tie (equal). Ties go to the observer
#   (CR-6), as the seed paper rules for case 1.
# Count expressions: c1, cA, cB, "c1+1", "cB+1", "max(c1,cA)"; in the demonstrator section
# also c (the refcount carried by LOC_OVERRIDE).
# Observer operations, applied in order:
#   drop: X                   delete the observer's grounding of label X
#   ground: {label, at, count} insert a grounding (KB-7 applies: the flooding guard)
#   set_count: {label, count} change a grounding's refcount, nothing else
# Demonstrator operations:
#   set_count: {label, count}
#   relabel: {from, to, count} the grounding of `from` keeps its location and takes
#                              label `to` and the count; a grounding of `to` held
#                              elsewhere is deleted first (KB-2)
#   drop: X
version: 1
cases:
  none:       {place_known: false, label_known: false, compare: null, clause: CR-3}
  case1:      {place_known: true,  label_known: false, compare: cB,   clause: CR-4}
  case2:      {place_known: false, label_known: true,  compare: cA,   clause: CR-5}
  case3_same: {place_known: true,  label_known: true,  same_grounding: true,  compare: cA, clause: CR-7}
  case3_diff: {place_known: true,  label_known: true,  same_grounding: false, compare: cA, clause: CR-8}
rows:
  - id: CR.NONE
    case: none
    comparison: any
    reply: {type: LOC_LABELLED, label: A}
    observer: [{ground: {label: A, at: P, count: "c1+1"}}]
    demonstrator: [{set_count: {label: A, count: "c1+1"}}]
  - id: CR.C1.HIGHER
    case: case1
    comparison: higher
    reply: {type: LOC_LABELLED, label: A}
    observer: [{drop: B}, {ground: {label: A, at: P, count: "c1+1"}}]
    demonstrator: [{set_count: {label: A, count: "c1+1"}}]
  - id: CR.C1.LOWER
    case: case1
    comparison: lower
    reply: {type: LOC_OVERRIDE, label: B, refcount: "cB+1"}
    observer: [{set_count: {label: B, count: "cB+1"}}]
    demonstrator: [{relabel: {from: A, to: B, count: "cB+1"}}]
  - id: CR.C1.TIE
    case: case1
    comparison: tie
    reply: {type: LOC_OVERRIDE, label: B, refcount: "cB+1"}
    observer: [{set_count: {label: B, count: "cB+1"}}]
    demonstrator: [{relabel: {from: A, to: B, count: "cB+1"}}]
  - id: CR.C2.HIGHER
    case: case2
    comparison: higher
    reply: {type: LOC_LABELLED, label: A}
    observer: [{drop: A}, {ground: {label: A, at: P, count: "c1+1"}}]
    demonstrator: [{set_count: {label: A, count: "c1+1"}}]
  - id: CR.C2.LOWER
    case: case2
    comparison: lower
    reply: {type: LOC_FORGET, label: A}
    observer: []
    demonstrator: [{drop: A}]
  - id: CR.C2.TIE
    case: case2
    comparison: tie
    reply: {type: LOC_FORGET, label: A}
    observer: []
    demonstrator: [{drop: A}]
  - id: CR.C3S.HIGHER
    case: case3_same
    comparison: higher
    reply: {type: LOC_OVERRIDE, label: A, refcount: "max(c1,cA)"}
    observer: [{set_count: {label: A, count: "max(c1,cA)"}}]
    demonstrator: [{set_count: {label: A, count: "max(c1,cA)"}}]
  - id: CR.C3S.LOWER
    case: case3_same
    comparison: lower
    reply: {type: LOC_OVERRIDE, label: A, refcount: "max(c1,cA)"}
    observer: [{set_count: {label: A, count: "max(c1,cA)"}}]
    demonstrator: [{set_count: {label: A, count: "max(c1,cA)"}}]
  - id: CR.C3S.TIE
    case: case3_same
    comparison: tie
    reply: {type: LOC_OVERRIDE, label: A, refcount: "max(c1,cA)"}
    observer: [{set_count: {label: A, count: "max(c1,cA)"}}]
    demonstrator: [{set_count: {label: A, count: "max(c1,cA)"}}]
  - id: CR.C3D.HIGHER
    case: case3_diff
    comparison: higher
    reply: {type: LOC_LABELLED, label: A}
    observer: [{drop: B}, {drop: A}, {ground: {label: A, at: P, count: "c1+1"}}]
    demonstrator: [{set_count: {label: A, count: "c1+1"}}]
  - id: CR.C3D.LOWER
    case: case3_diff
    comparison: lower
    reply: {type: LOC_FORGET, label: A}
    observer: []
    demonstrator: [{drop: A}]
  - id: CR.C3D.TIE
    case: case3_diff
    comparison: tie
    reply: {type: LOC_FORGET, label: A}
    observer: []
    demonstrator: [{drop: A}]
# What the demonstrator does with each reply: it cannot see the case, only the reply.
# Each row's `demonstrator` list above is what this section gives for the row's reply.
demonstrator:
  - {reply: LOC_LABELLED, when: "label == A", ops: [{set_count: {label: A, count: "c1+1"}}], clause: CR-9}
  - {reply: LOC_OVERRIDE, when: "label == A", ops: [{set_count: {label: A, count: c}}], clause: CR-9}
  - {reply: LOC_OVERRIDE, when: "label != A", ops: [{relabel: {from: A, to: label, count: c}}], clause: CR-9}
  - {reply: LOC_FORGET, when: "label == A", ops: [{drop: A}], clause: CR-9}
