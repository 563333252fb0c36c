#!/usr/bin/env node
// A complete agent of the grounding protocols, version 1, in JavaScript for Node.js 20,
// written from the specification alone (spec/protocol.md, spec/port.md and the data files
// beside them). Standard library only; one file.
//
// It speaks the agent port's NDJSON stdio binding (spec/port.md, "Stdio binding"): one
// JSON frame per line on stdin, exactly one answer line per frame on stdout. Diagnostics
// go to stderr (set GROUNDCOMM_JS_DEBUG=1 to see them).
//
// What it implements, by clause:
//   MSG-*   message envelope, validation against the message schema (hand-written below,
//           mirroring spec/schemas/messages.schema.json), conv and msg_id numbering
//   KB-*    knowledge base: one location per label, fresh labels, same place, flooding guard
//   AG-*    one conversation at a time, refusals while busy, crossing invitations,
//           cooldown, back-off, strict routing, invalid input, duplicates, protocol errors
//   LM-*    label-at-meeting, both roles (spec/machines/label_at_meeting.yaml)
//   LX-*    location exchanger, both roles (spec/machines/location_exchanger.yaml)
//   CR-*    conflict resolution by the decision table (spec/decision_table.yaml)
//   GR-*    goal references: indexical and symbolic, sending and understanding
//   PORT-*  the step exchange, the test hooks and the stdio framing
//
// Transition IDs (LM.I03, LX.O03, ...) in the comments name the machine rows a piece of
// code carries out. The agent only ever changes state, sends a message or requests a
// motion as one of those rows says (AG-10).
//
// Run:  node docs/examples/js/agent.mjs      (then write frames to its stdin)

import { createInterface } from 'node:readline';

const DEBUG = !!process.env.GROUNDCOMM_JS_DEBUG;
const debug = (...args) => { if (DEBUG) process.stderr.write(`[js-agent] ${args.join(' ')}\n`); };

// ---------------------------------------------------------------------------------------
// Parameters (spec/parameters.yaml). Defaults; init's `params` may override any of them,
// either at the top level ({"epsilon": 0.3}) or under "protocol" ({"protocol": {...}}).
// ---------------------------------------------------------------------------------------
const DEFAULT_PARAMS = Object.freeze({
  label_min: 0,
  label_max: 10000,
  epsilon: 0.5,
  flood_radius: 1.5,
  meeting_range: 4.0,
  meeting_refcount: 2,
  meeting_timeout: 15.0,
  reinvite_backoff: 20.0,
  cooldown: 30.0,
  demo_range: 5.0,
  demo_grounding_radius: 2.5,
  offer_timeout: 5.0,
  demo_drive_timeout: 30.0,
  verdict_timeout: 5.0,
  follow_timeout: 40.0,
  perception_max_age: 1.0,
  duplicate_window: 256,
  symbolic_min_separation: 1.0,
});

// Options of this agent's "brain", not protocol parameters (also read from init's params):
//   autonomous  (false)  open conversations by itself (LM-1, LX-1); otherwise only when
//                        the `initiate` hook asks
//   reference   ("symbolic")  the kind of goal reference to send (GR-2, GR-3); symbolic
//                        falls back to indexical when no pair of groundings fits (GR-4)
//   tell_radius (null)   null: always tell, as the seed paper's finder does; a number:
//                        an indexical reference is sent only when the grounding it names
//                        lies this close to the goal (GR-1 allows keeping silent)
const DEFAULT_OPTIONS = Object.freeze({ autonomous: false, reference: 'symbolic', tell_radius: null });

// Schema limits (spec/schemas/messages.schema.json, $defs).
const AGENT_ID_MAX = 2147483647;
const LABEL_SCHEMA_MIN = 0;
const LABEL_SCHEMA_MAX = 10000;
const REFCOUNT_MAX = 2147483647;
const MSG_ID_MAX = 9007199254740991;
const D_MAX = 1000000.0;

// ---------------------------------------------------------------------------------------
// Message validation (MSG-1, MSG-8, AG-8). A faithful hand translation of the message
// schema: every envelope field required, no unknown field anywhere, a body per type.
// Returns null when the message is valid, else a short reason (for diagnostics only).
// ---------------------------------------------------------------------------------------
const ENVELOPE = ['v', 'type', 'sender', 'receiver', 'conv', 'msg_id', 'in_reply_to', 'body'];
const CONV_PATTERN = /^[A-Za-z0-9._:-]{1,64}$/;

const isObject = (x) => x !== null && typeof x === 'object' && !Array.isArray(x);
const isNumber = (x) => typeof x === 'number' && Number.isFinite(x);
const isInt = (x, min, max) => isNumber(x) && Number.isInteger(x) && x >= min && x <= max;
const isLabel = (x) => isInt(x, LABEL_SCHEMA_MIN, LABEL_SCHEMA_MAX);
const isRefcount = (x) => isInt(x, 1, REFCOUNT_MAX);
const isAgentId = (x) => isInt(x, 0, AGENT_ID_MAX);

// Exactly these keys, each satisfying its check.
function hasExactly(obj, checks) {
  if (!isObject(obj)) return false;
  for (const key of Object.keys(obj)) if (!(key in checks)) return false;
  for (const [key, check] of Object.entries(checks)) {
    if (!(key in obj) || !check(obj[key])) return false;
  }
  return true;
}

function validGoalReference(ref) {
  if (!isObject(ref)) return false;
  // oneOf: the two alternatives are told apart by `kind`, so at most one can match.
  if (ref.kind === 'indexical') return hasExactly(ref, { kind: () => true, label: isLabel });
  if (ref.kind === 'symbolic') {
    return hasExactly(ref, {
      kind: () => true,
      p1: isLabel,
      p2: isLabel,
      a: (a) => isNumber(a) && a >= 0 && a < 1,
      d: (d) => isNumber(d) && d >= 0 && d <= D_MAX,
    });
  }
  return false;
}

const BODY_CHECKS = {
  LABEL_MEETING_START: {},
  LABEL_MEETING_DECLINE: {},
  LABEL_MEETING_LOC_NAME: { label: isLabel },
  LABEL_MEETING_ACCEPT: { label: isLabel },
  DEMO_LOC: {},
  WILL_FOLLOW: {},
  DEMO_DECLINE: {},
  THIS_IS_LOC: { label: isLabel, refcount: isRefcount },
  LOC_LABELLED: { label: isLabel },
  LOC_OVERRIDE: { label: isLabel, refcount: isRefcount },
  LOC_FORGET: { label: isLabel },
  GOAL: { ref: validGoalReference },
};

export function validateMessage(m) {
  if (!isObject(m)) return 'not a JSON object';
  for (const key of Object.keys(m)) if (!ENVELOPE.includes(key)) return `unknown field ${key}`;
  for (const key of ENVELOPE) if (!(key in m)) return `missing field ${key}`;
  if (m.v !== 1) return 'v is not 1 (MSG-2)';
  if (!Object.prototype.hasOwnProperty.call(BODY_CHECKS, m.type)) return 'unknown type';
  if (!isAgentId(m.sender)) return 'bad sender';
  // MSG-3: "*" for the goal broadcast and only for it.
  if (m.type === 'GOAL' ? m.receiver !== '*' : !isAgentId(m.receiver)) return 'bad receiver';
  if (typeof m.conv !== 'string' || !CONV_PATTERN.test(m.conv)) return 'bad conv';
  if (!isInt(m.msg_id, 0, MSG_ID_MAX)) return 'bad msg_id';
  if (m.in_reply_to !== null && !isInt(m.in_reply_to, 0, MSG_ID_MAX)) return 'bad in_reply_to';
  if (!hasExactly(m.body, BODY_CHECKS[m.type])) return `bad body for ${m.type}`;
  return null;
}

// ---------------------------------------------------------------------------------------
// Host frame checks (spec/schemas/port.schema.json, $defs/host_frame). A frame that fails
// them is answered with an error frame and changes nothing.
// ---------------------------------------------------------------------------------------
function checkObservation(obs) {
  if (!isObject(obs)) return 'obs is not an object';
  for (const key of ['t', 'pose', 'peers', 'markers', 'sonar', 'messages', 'motion']) {
    if (!(key in obs)) return `obs.${key} is missing`;
  }
  if (!isNumber(obs.t) || obs.t < 0) return 'obs.t must be a number >= 0';
  const p = obs.pose;
  if (!isObject(p) || !isNumber(p.x) || !isNumber(p.y) || !isNumber(p.theta)) return 'bad obs.pose';
  if (!Array.isArray(obs.peers)) return 'obs.peers must be an array';
  for (const q of obs.peers) {
    if (!isObject(q) || !isAgentId(q.id) || !isNumber(q.x) || !isNumber(q.y)) return 'bad obs.peers item';
  }
  if (!Array.isArray(obs.markers)) return 'obs.markers must be an array';
  for (const mk of obs.markers) {
    if (!isObject(mk) || !isInt(mk.id, 0, Number.MAX_SAFE_INTEGER) || !isNumber(mk.x) || !isNumber(mk.y)
        || (mk.kind !== 'feature' && mk.kind !== 'goal')) return 'bad obs.markers item';
  }
  if (obs.sonar !== null && !isObject(obs.sonar)) return 'obs.sonar must be null or an object';
  if (!Array.isArray(obs.messages)) return 'obs.messages must be an array';
  const st = isObject(obs.motion) ? obs.motion.status : undefined;
  if (!['idle', 'moving', 'arrived', 'blocked'].includes(st)) return 'bad obs.motion';
  return null;
}

// ---------------------------------------------------------------------------------------
// Seeded random generator (PORT-10): every random draw of the agent comes from here, so
// the same seed gives the same behaviour. xoshiro128** seeded by splitmix32 from the
// init seed (any non-negative integer; its low and high 32 bits both count).
// ---------------------------------------------------------------------------------------
class Rng {
  constructor(seed) {
    const big = BigInt(Math.trunc(seed));
    let x = Number(big & 0xffffffffn) ^ 0x9e3779b9;
    const hi = Number((big >> 32n) & 0xffffffffn);
    const splitmix32 = () => {
      x = (x + 0x9e3779b9) | 0;
      let z = x ^ (x >>> 16);
      z = Math.imul(z, 0x21f0aaad);
      z ^= z >>> 15;
      z = Math.imul(z, 0x735a2d97);
      return (z ^ (z >>> 15)) >>> 0;
    };
    this.s = [splitmix32(), splitmix32() ^ hi, splitmix32(), splitmix32()];
    if (this.s.every((v) => v === 0)) this.s[0] = 1;
  }

  next32() {
    const s = this.s;
    const result = Math.imul(rotl(Math.imul(s[1], 5), 7), 9) >>> 0;
    const t = s[1] << 9;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 11);
    return result;
  }

  // A uniform integer in lo..hi inclusive (rejection sampling: no modulo bias).
  integer(lo, hi) {
    const n = hi - lo + 1;
    const limit = Math.floor(4294967296 / n) * n;
    let u;
    do u = this.next32(); while (u >= limit);
    return lo + (u % n);
  }
}
const rotl = (v, k) => (v << k) | (v >>> (32 - k));

const dist = (ax, ay, bx, by) => Math.hypot(ax - bx, ay - by);

// ---------------------------------------------------------------------------------------
// Knowledge base (KB-1 .. KB-7): label -> {label, x, y, refcount}, in the agent's frame.
// ---------------------------------------------------------------------------------------
class KnowledgeBase {
  constructor(params) {
    this.p = params;
    this.byLabel = new Map();
  }

  has(label) { return this.byLabel.has(label); }
  get(label) { return this.byLabel.get(label); }
  all() { return [...this.byLabel.values()].sort((a, b) => a.label - b.label); }
  get size() { return this.byLabel.size; }

  // KB-5: the grounding at a place is, of those within epsilon, the nearest; on equal
  // distance the smaller label. Returns undefined when the place is unknown.
  at(x, y) {
    let best;
    let bestD = Infinity;
    for (const g of this.byLabel.values()) {
      const d = dist(g.x, g.y, x, y);
      if (d > this.p.epsilon) continue;
      if (d < bestD || (d === bestD && g.label < best.label)) { best = g; bestD = d; }
    }
    return best;
  }

  // The grounding nearest a point, anywhere (ties: the smaller label); for GR-2, GR-4.
  nearest(x, y) {
    let best;
    let bestD = Infinity;
    for (const g of this.byLabel.values()) {
      const d = dist(g.x, g.y, x, y);
      if (d < bestD || (d === bestD && g.label < best.label)) { best = g; bestD = d; }
    }
    return best;
  }

  // An insertion: KB-2 (the label's old grounding goes first), then KB-7, the flooding
  // guard: every other grounding of refcount 1 within flood_radius is deleted.
  insert(label, x, y, refcount) {
    this.byLabel.delete(label);
    for (const g of [...this.byLabel.values()]) {
      if (g.refcount === 1 && dist(g.x, g.y, x, y) <= this.p.flood_radius) this.byLabel.delete(g.label);
    }
    const g = { label, x, y, refcount };
    this.byLabel.set(label, g);
    return g;
  }

  drop(label) { this.byLabel.delete(label); }

  setCount(label, refcount) {
    const g = this.byLabel.get(label);
    if (g) g.refcount = Math.max(1, Math.min(refcount, REFCOUNT_MAX)); // KB-4
  }

  // CR-9 relabel: the grounding of `from` keeps its location and becomes `to` with the
  // count, after deleting any grounding of `to` held elsewhere (KB-2). Not an insertion,
  // so the flooding guard does not run (KB-7).
  relabel(from, to, refcount) {
    const g = this.byLabel.get(from);
    if (!g) return;
    this.byLabel.delete(to);
    this.byLabel.delete(from);
    this.byLabel.set(to, { label: to, x: g.x, y: g.y, refcount });
  }
}

// ---------------------------------------------------------------------------------------
// The decision table (spec/decision_table.yaml), as data. `compare` names the count c1
// is compared with; each row gives the reply and the observer's operations in order.
// ---------------------------------------------------------------------------------------
const CASES = {
  none: { compare: null },
  case1: { compare: 'cB' },
  case2: { compare: 'cA' },
  case3_same: { compare: 'cA' },
  case3_diff: { compare: 'cA' },
};
const ROWS = [
  { id: 'CR.NONE', case: 'none', cmp: 'any', reply: ['LOC_LABELLED', 'A'], ops: [['ground', 'A', 'c1+1']] },
  { id: 'CR.C1.HIGHER', case: 'case1', cmp: 'higher', reply: ['LOC_LABELLED', 'A'], ops: [['drop', 'B'], ['ground', 'A', 'c1+1']] },
  { id: 'CR.C1.LOWER', case: 'case1', cmp: 'lower', reply: ['LOC_OVERRIDE', 'B', 'cB+1'], ops: [['set_count', 'B', 'cB+1']] },
  { id: 'CR.C1.TIE', case: 'case1', cmp: 'tie', reply: ['LOC_OVERRIDE', 'B', 'cB+1'], ops: [['set_count', 'B', 'cB+1']] },
  { id: 'CR.C2.HIGHER', case: 'case2', cmp: 'higher', reply: ['LOC_LABELLED', 'A'], ops: [['drop', 'A'], ['ground', 'A', 'c1+1']] },
  { id: 'CR.C2.LOWER', case: 'case2', cmp: 'lower', reply: ['LOC_FORGET', 'A'], ops: [] },
  { id: 'CR.C2.TIE', case: 'case2', cmp: 'tie', reply: ['LOC_FORGET', 'A'], ops: [] },
  { id: 'CR.C3S.HIGHER', case: 'case3_same', cmp: 'higher', reply: ['LOC_OVERRIDE', 'A', 'max(c1,cA)'], ops: [['set_count', 'A', 'max(c1,cA)']] },
  { id: 'CR.C3S.LOWER', case: 'case3_same', cmp: 'lower', reply: ['LOC_OVERRIDE', 'A', 'max(c1,cA)'], ops: [['set_count', 'A', 'max(c1,cA)']] },
  { id: 'CR.C3S.TIE', case: 'case3_same', cmp: 'tie', reply: ['LOC_OVERRIDE', 'A', 'max(c1,cA)'], ops: [['set_count', 'A', 'max(c1,cA)']] },
  { id: 'CR.C3D.HIGHER', case: 'case3_diff', cmp: 'higher', reply: ['LOC_LABELLED', 'A'], ops: [['drop', 'B'], ['drop', 'A'], ['ground', 'A', 'c1+1']] },
  { id: 'CR.C3D.LOWER', case: 'case3_diff', cmp: 'lower', reply: ['LOC_FORGET', 'A'], ops: [] },
  { id: 'CR.C3D.TIE', case: 'case3_diff', cmp: 'tie', reply: ['LOC_FORGET', 'A'], ops: [] },
];

// Count expressions of the table: c1, cA, cB, "c1+1", "cB+1", "max(c1,cA)".
function countOf(expr, terms) {
  switch (expr) {
    case 'c1': return terms.c1;
    case 'cA': return terms.cA;
    case 'cB': return terms.cB;
    case 'c1+1': return Math.min(terms.c1 + 1, REFCOUNT_MAX);
    case 'cB+1': return Math.min(terms.cB + 1, REFCOUNT_MAX);
    case 'max(c1,cA)': return Math.max(terms.c1, terms.cA);
    default: throw new Error(`unknown count expression ${expr}`);
  }
}

// Message types that open a conversation (AG-3, AG-4) and their refusals (LM-4, LX-3).
const INVITATIONS = { LABEL_MEETING_START: 'LABEL_MEETING_DECLINE', DEMO_LOC: 'DEMO_DECLINE' };

// ---------------------------------------------------------------------------------------
// The agent.
// ---------------------------------------------------------------------------------------
export class Agent {
  constructor(agentId, seed, params = {}) {
    this.id = agentId;
    this.rng = new Rng(seed);
    const { p, options } = readParams(params);
    this.p = p;
    this.options = options;
    this.kb = new KnowledgeBase(p);

    this.now = 0; // PORT-3: the host's t is the only clock
    this.pose = { x: 0, y: 0, theta: 0 }; // the frame's origin is the start pose
    this.stepCount = 0;
    this.seen = new Map(); // peer id -> {x, y, t}: latest perception of each peer (PORT-4)

    // MSG-4, MSG-5: ids derived from the first step's host time, so that they grow across
    // restarts too (a restarted process starts later).
    this.epochMs = null;
    this.nextMsgId = null;
    this.convCount = 0;

    this.processed = new Map(); // sender -> {ids: Set, order: []}: AG-9

    this.conv = null; // the one conversation held (AG-1), or null in IDLE
    this.cooldownUntil = -Infinity; // AG-5
    this.backoffUntil = { label_at_meeting: -Infinity, location_exchanger: -Infinity }; // AG-6
    this.pendingInitiate = null; // set by the initiate hook, carried out at the next step
    this.shared = new Set(); // "peer:label" pairs settled by a demonstration (LX-1)

    this.goalFound = false; // GR-1: one broadcast per task (PORT-12 resets it)
    this.goalHeard = null; // GR-5: where the last understood reference puts the goal
  }

  // ----- PORT-2: one step -------------------------------------------------------------
  step(obs) {
    this.now = obs.t;
    this.pose = { x: obs.pose.x, y: obs.pose.y, theta: obs.pose.theta };
    this.stepCount += 1;
    for (const q of obs.peers) this.seen.set(q.id, { x: q.x, y: q.y, t: obs.t });
    if (this.epochMs === null) {
      this.epochMs = Math.round(obs.t * 1000);
      this.nextMsgId = 1000 * this.epochMs; // MSG-5, as the reference agent does
    }
    this.out = [];
    this.motion = null; // PORT-8: null keeps the current request; the last output wins

    // 1. Messages, in arrival order (PORT-6). They reached the agent before this step's
    //    time, so they are handled before the timers are read at `t`: an answer that
    //    arrived in time is not lost to a timer that expired while the agent was not
    //    being stepped.
    for (const item of obs.messages) this.receive(item);

    // 2. Timers (AG-13): a waiting state whose timer has run out ends now.
    this.checkTimer();

    // 3. Perception of the agent's own motion (LX.D06, LX.D07).
    const c = this.conv;
    if (c && c.role === 'demonstrator' && c.state === 'LEADING' && obs.motion.status === 'arrived'
        && this.stepCount > c.gotoStep) {
      this.demonstratorArrived();
    }

    // 4. The goal (GR-1).
    const goal = obs.markers.find((mk) => mk.kind === 'goal');
    if (goal && !this.goalFound) {
      this.goalFound = true;
      this.announceGoal(goal.x, goal.y);
    }

    // 5. Decisions: a conversation the initiate hook asked for, or one of its own.
    if (this.pendingInitiate) {
      const { protocol, peer } = this.pendingInitiate;
      this.pendingInitiate = null;
      this.decideOpen(protocol, peer);
    } else if (this.options.autonomous) {
      this.autonomousTriggers();
    }

    return { messages: this.out, motion: this.motion };
  }

  // ----- PORT-11, PORT-12: test hooks ---------------------------------------------------
  hook(req) {
    switch (req.hook) {
      case 'list_groundings':
        return { groundings: this.kb.all().map(publicGrounding) };
      case 'create_grounding':
        return { grounding: publicGrounding(this.createGrounding(req)) };
      case 'initiate':
        return { accepted: this.initiate(req) };
      case 'begin_iteration':
        this.goalFound = false; // PORT-12: forget the previous goal, keep everything else
        this.goalHeard = null;
        return {};
      default:
        throw new PortError(`unknown hook ${JSON.stringify(req.hook)}`);
    }
  }

  createGrounding(req) {
    if (!isNumber(req.x) || !isNumber(req.y)) throw new PortError('create_grounding needs numbers x and y');
    if ('label' in req && !isLabel(req.label)) throw new PortError('create_grounding: bad label');
    if ('refcount' in req && !isRefcount(req.refcount)) throw new PortError('create_grounding: bad refcount');
    let g;
    if ('label' in req) {
      // With a label: it must not be held already, else the hook fails.
      if (this.kb.has(req.label)) throw new PortError(`create_grounding: label ${req.label} is already held`);
      g = this.kb.insert(req.label, req.x, req.y, req.refcount ?? 1); // KB-7 applies
    } else {
      // Without one, a grounding of its own (KB-6): the existing one at that place
      // stands; else a fresh label (KB-3) with count 1.
      g = this.kb.at(req.x, req.y);
      if (!g) {
        const label = this.freshLabel();
        if (label === null) throw new PortError('create_grounding: no free label left');
        g = this.kb.insert(label, req.x, req.y, 1);
      }
      if ('refcount' in req) g.refcount = req.refcount; // a given refcount becomes its count
    }
    return g;
  }

  // PORT-11: accept when AG-2 and AG-6 allow a new conversation (and, for a
  // demonstration, when there is a grounding to offer); carried out at the next step.
  initiate(req) {
    const protocol = req.protocol ?? 'label_at_meeting';
    if (protocol !== 'label_at_meeting' && protocol !== 'location_exchanger') {
      throw new PortError(`initiate: unknown protocol ${JSON.stringify(protocol)}`);
    }
    if ('peer' in req && !isAgentId(req.peer)) throw new PortError('initiate: bad peer');
    if (!this.mayOpen(protocol)) return false;
    // A demonstration also needs a grounding to offer (LX-1, may_offer).
    if (protocol === 'location_exchanger' && !this.chooseDemonstrated(req.peer ?? null)) return false;
    this.pendingInitiate = { protocol, peer: req.peer ?? null };
    return true;
  }

  // ----- sending --------------------------------------------------------------------------
  send(type, receiver, conv, inReplyTo, body) {
    const msg = {
      v: 1, type, sender: this.id, receiver, conv, msg_id: this.nextMsgId, in_reply_to: inReplyTo, body,
    };
    this.nextMsgId += 1; // MSG-5: strictly increasing
    this.out.push(msg);
    return msg;
  }

  // A message of the held conversation (MSG-6: it answers the peer's last message).
  sendInConv(type, body = {}) {
    const c = this.conv;
    const msg = this.send(type, c.peer, c.id, c.lastPeerMsgId, body);
    c.lastSentId = msg.msg_id;
    return msg;
  }

  // MSG-4: a conv id never used before, across restarts too ("<id>.<epoch>.<n>").
  freshConv() {
    this.convCount += 1;
    return `${this.id}.${this.epochMs}.${this.convCount}`;
  }

  // ----- receiving ------------------------------------------------------------------------
  receive(item) {
    // PORT-6, MSG-8, AG-8: validate first; a string is bytes that were not JSON.
    const why = validateMessage(item);
    if (why !== null) { debug('discard invalid item:', why); return; }
    const m = item;
    if (m.receiver !== this.id && m.receiver !== '*') { debug('discard: addressed to', m.receiver); return; }
    if (m.sender === this.id) { debug('discard: a message of my own'); return; }
    // AG-9: duplicates, by (sender, msg_id), remembering duplicate_window ids per sender.
    if (this.isDuplicate(m)) { debug('discard duplicate', m.sender, m.msg_id); return; }

    if (m.type === 'GOAL') { this.hearGoal(m); return; } // GR-6: any state, no routing
    if (m.type in INVITATIONS) { this.invitation(m); return; }

    // AG-7: it belongs to the held conversation, or it is ignored.
    const c = this.conv;
    if (!c || m.sender !== c.peer || m.conv !== c.id || m.in_reply_to !== c.lastSentId) {
      debug('ignore stray', m.type, 'from', m.sender);
      return;
    }
    const previous = c.lastPeerMsgId;
    c.lastPeerMsgId = m.msg_id; // MSG-6: our answer, if any, replies to this message
    const handled = c.protocol === 'label_at_meeting' ? this.meetingMessage(m) : this.demoMessage(m);
    if (!handled) {
      // AG-10: the peer's protocol error; the message is ignored, nothing changes.
      c.lastPeerMsgId = previous;
      debug('protocol error of peer', m.sender, ':', m.type, 'in', c.role, c.state);
    }
  }

  isDuplicate(m) {
    let rec = this.processed.get(m.sender);
    if (!rec) { rec = { ids: new Set(), order: [] }; this.processed.set(m.sender, rec); }
    if (rec.ids.has(m.msg_id)) return true;
    rec.ids.add(m.msg_id);
    rec.order.push(m.msg_id);
    const window = Math.max(1, Math.floor(this.p.duplicate_window));
    while (rec.order.length > window) rec.ids.delete(rec.order.shift());
    return false;
  }

  // AG-3, AG-4: an invitation, whatever the agent is doing.
  invitation(m) {
    const c = this.conv;
    if (c) {
      const crossing = c.peer === m.sender && (c.state === 'INVITING' || c.state === 'OFFERING');
      if (!crossing) {
        // AG-3: busy; refuse in the invitation's own conversation. The held one goes on.
        this.send(INVITATIONS[m.type], m.sender, m.conv, m.msg_id, {});
        return;
      }
      // AG-4: crossing invitations; the smaller id goes ahead.
      if (this.id < m.sender) { debug('crossing: keep my invitation to', m.sender); return; }
      debug('crossing: abandon my invitation to', m.sender);
      this.conv = null; // to IDLE: no back-off, no cooldown, nothing sent
    }
    if (m.type === 'LABEL_MEETING_START') this.meetingInvited(m);
    else this.demoOffered(m);
  }

  available() { return this.now >= this.cooldownUntil; } // AG-5

  // ----- conversations --------------------------------------------------------------------
  newConv(protocol, role, state, peer, id) {
    this.conv = {
      protocol, role, state, peer, id,
      lastSentId: null, lastPeerMsgId: null,
      deadline: Infinity, timer: null,
      reserved: new Set(), proposal: null, // label-at-meeting
      demo: null, gotoStep: Infinity, shownCount: null, // location exchanger
    };
    return this.conv;
  }

  startTimer(name, seconds) {
    this.conv.timer = name;
    this.conv.deadline = this.now + seconds;
  }

  // End the conversation (outputs end:engaged / end:unengaged, AG-5).
  end(engaged) {
    this.conv = null;
    if (engaged) this.cooldownUntil = this.now + this.p.cooldown;
  }

  checkTimer() {
    const c = this.conv;
    if (!c || this.now < c.deadline) return;
    debug('timer', c.timer, 'expired in', c.role, c.state);
    this.motion = { kind: 'resume' };
    if (c.protocol === 'label_at_meeting') {
      // LM.I05 (INVITING: the peer never engaged), LM.I10 / LM.R06 (NEGOTIATING). LM-8.
      this.end(c.state !== 'INVITING');
    } else {
      // LX.D04 (offer), LX.D08 (drive), LX.D13 (verdict), LX.O05 (follow). LX-9.
      this.end(c.state !== 'OFFERING');
    }
  }

  // AG-2: may a conversation of this protocol be opened now?
  mayOpen(protocol) {
    return this.conv === null && this.now >= this.cooldownUntil && this.now >= this.backoffUntil[protocol];
  }

  // decision:invite (LM.I01) or decision:offer (LX.D01). `peer` null: AG-14 chooses.
  decideOpen(protocol, peer) {
    if (!this.mayOpen(protocol)) {
      debug('own protocol error (AG-10): may not open', protocol, 'now');
      return;
    }
    if (peer === null) {
      const range = protocol === 'label_at_meeting' ? this.p.meeting_range : this.p.demo_range;
      peer = this.nearestPeer(range);
      if (peer === null) { debug('no peer to open', protocol, 'with'); return; }
    }
    if (protocol === 'label_at_meeting') this.invite(peer);
    else this.offer(peer);
  }

  // AG-14: of the peers perceived in this step within range, the nearest; ties the
  // smaller id.
  nearestPeer(range, accept = () => true) {
    let best = null;
    let bestD = Infinity;
    for (const [id, s] of this.seen) {
      if (s.t !== this.now || !accept(id, s)) continue;
      const d = dist(s.x, s.y, this.pose.x, this.pose.y);
      if (d > range) continue;
      if (d < bestD || (d === bestD && id < best)) { best = id; bestD = d; }
    }
    return best;
  }

  // LM-1, LX-1: the triggers of an agent that opens conversations by itself.
  autonomousTriggers() {
    if (this.conv !== null || this.now < this.cooldownUntil) return;
    if (this.now >= this.backoffUntil.location_exchanger) {
      const peer = this.nearestPeer(this.p.demo_range, (id) => this.chooseDemonstrated(id, true) !== null);
      if (peer !== null) { this.offer(peer, true); return; }
    }
    if (this.now >= this.backoffUntil.label_at_meeting) {
      const peer = this.nearestPeer(this.p.meeting_range, (id, s) => {
        const mx = (this.pose.x + s.x) / 2;
        const my = (this.pose.y + s.y) / 2;
        return !this.kb.at(mx, my); // LM-1: not when the meeting place is grounded already
      });
      if (peer !== null) this.invite(peer);
    }
  }

  // ===== Label-at-meeting ===================================================================

  // LM.I01 (LM-2): stop, invite, start the meeting timer.
  invite(peer) {
    this.newConv('label_at_meeting', 'initiator', 'INVITING', peer, this.freshConv());
    this.motion = { kind: 'stop' };
    this.sendInConv('LABEL_MEETING_START');
    this.startTimer('meeting', this.p.meeting_timeout);
    debug('invite', peer, 'in', this.conv.id);
  }

  // LM.R01 / LM.R02: an invitation reached an agent that holds no conversation.
  meetingInvited(m) {
    if (!this.available() || !this.anyFreeLabel(new Set())) {
      this.send('LABEL_MEETING_DECLINE', m.sender, m.conv, m.msg_id, {}); // LM.R02 (LM-4)
      return;
    }
    // LM.R01 (LM-3): stop, propose a fresh label, start the meeting timer (LM-8: the
    // timer runs from receiving the invitation).
    const c = this.newConv('label_at_meeting', 'responder', 'NEGOTIATING', m.sender, m.conv);
    c.lastPeerMsgId = m.msg_id;
    this.motion = { kind: 'stop' };
    this.propose();
    this.startTimer('meeting', this.p.meeting_timeout);
  }

  // send:LABEL_MEETING_LOC_NAME (LM-5): a fresh label (KB-3) not proposed before in this
  // conversation, reserved from now on. The agent's position and its perception of the
  // peer are kept with it: LM-6 grounds where they were when this proposal was sent.
  propose() {
    const c = this.conv;
    const label = this.freshLabel(c.reserved);
    if (label === null) return false;
    c.reserved.add(label);
    c.proposal = { label, place: this.meetingPlace(c.peer) };
    this.sendInConv('LABEL_MEETING_LOC_NAME', { label });
    return true;
  }

  // KB-3: uniform in label_min..label_max, drawn again while held or reserved. Null when
  // every label is taken; the spec is silent on that, and this agent then refuses the
  // invitation (LM.R02) or aborts the meeting (AG-12) rather than loop for ever.
  freshLabel(reserved = this.conv ? this.conv.reserved : new Set()) {
    if (!this.anyFreeLabel(reserved)) return null;
    const [lo, hi] = this.labelRange();
    for (;;) {
      const label = this.rng.integer(lo, hi);
      if (!this.kb.has(label) && !reserved.has(label)) return label;
    }
  }

  // label_min..label_max, kept inside the schema's 0..10000 so every message validates.
  labelRange() {
    return [Math.max(LABEL_SCHEMA_MIN, Math.ceil(this.p.label_min)),
      Math.min(LABEL_SCHEMA_MAX, Math.floor(this.p.label_max))];
  }

  // Is any label of the range neither held nor reserved? (Draws nothing.)
  anyFreeLabel(reserved) {
    const [lo, hi] = this.labelRange();
    if (hi < lo) return false;
    let taken = 0;
    for (const l of this.kb.byLabel.keys()) if (l >= lo && l <= hi) taken += 1;
    for (const l of reserved) if (l >= lo && l <= hi && !this.kb.has(l)) taken += 1;
    return taken < hi - lo + 1;
  }

  // LM-6: the midpoint between the agent's own position and its latest perception of
  // the peer, or null when it has never perceived the peer.
  meetingPlace(peer) {
    const s = this.seen.get(peer);
    if (!s) return null;
    return { x: (this.pose.x + s.x) / 2, y: (this.pose.y + s.y) / 2 };
  }

  // kb:ground_meeting_place (LM-6): insert at meeting_refcount; KB-7 applies.
  groundMeetingPlace(label, place) {
    if (!place) { debug('never perceived the peer: nothing grounded'); return; }
    this.kb.insert(label, place.x, place.y, Math.max(1, Math.round(this.p.meeting_refcount)));
  }

  // A routed message of a meeting. Returns false for a protocol error (AG-10).
  meetingMessage(m) {
    const c = this.conv;
    const t = m.type;
    if (c.state === 'INVITING' && t === 'LABEL_MEETING_DECLINE') {
      // LM.I02 (LM-4): refused; back off from meetings (AG-6).
      this.backoffUntil.label_at_meeting = this.now + this.p.reinvite_backoff;
      this.motion = { kind: 'resume' };
      this.end(false);
      return true;
    }
    if (t === 'LABEL_MEETING_LOC_NAME') {
      // LM.I03 / LM.I08 / LM.R04 (label_free) or LM.I04 / LM.I09 / LM.R05 (label_taken).
      const label = m.body.label;
      const free = !this.kb.has(label) && !c.reserved.has(label);
      if (free) {
        this.sendInConv('LABEL_MEETING_ACCEPT', { label }); // LM-6
        this.groundMeetingPlace(label, this.meetingPlace(c.peer)); // taken now
        this.motion = { kind: 'resume' };
        this.end(true);
        return true;
      }
      // LM-7: answer with a proposal of its own.
      if (!this.propose()) {
        // No label left to propose: the agent aborts (AG-12), its own choice.
        debug('no fresh label left: abort the meeting');
        this.motion = { kind: 'resume' };
        this.end(c.state !== 'INVITING');
        return true;
      }
      c.state = 'NEGOTIATING';
      return true;
    }
    if (c.state === 'NEGOTIATING' && t === 'LABEL_MEETING_ACCEPT') {
      // LM.I07 / LM.R03: only an acceptance of the last proposal (label_is_proposal).
      if (!c.proposal || m.body.label !== c.proposal.label) return false;
      this.groundMeetingPlace(c.proposal.label, c.proposal.place); // as at the proposal
      this.motion = { kind: 'resume' };
      this.end(true);
      return true;
    }
    return false;
  }

  // ===== Location exchanger =================================================================

  // LX-1: the grounding to demonstrate: of those within demo_grounding_radius of the
  // agent, the nearest (ties: the higher refcount, then the smaller label). For an offer
  // of its own (`avoidShared`), none when that one is a label it already shares with the
  // peer (LX-1's SHOULD NOT: the demonstrated grounding is the nearest or none, never
  // a farther one in its place); an offer the `initiate` hook asks for takes the nearest
  // anyway.
  chooseDemonstrated(peer, avoidShared = false) {
    const near = [];
    for (const g of this.kb.byLabel.values()) {
      const d = dist(g.x, g.y, this.pose.x, this.pose.y);
      if (d <= this.p.demo_grounding_radius) near.push({ g, d });
    }
    near.sort((a, b) => a.d - b.d || b.g.refcount - a.g.refcount || a.g.label - b.g.label);
    if (near.length === 0) return null;
    if (avoidShared && this.shared.has(`${peer}:${near[0].g.label}`)) return null;
    return near[0].g;
  }

  // LX.D01 (LX-2): stop, offer, start the offer timer. The demonstrated grounding is
  // fixed here for the whole conversation.
  offer(peer, avoidShared = false) {
    const g = this.chooseDemonstrated(peer, avoidShared);
    if (!g) { debug('own protocol error (AG-10): no grounding to offer'); return; }
    const c = this.newConv('location_exchanger', 'demonstrator', 'OFFERING', peer, this.freshConv());
    c.demo = { label: g.label, x: g.x, y: g.y };
    this.motion = { kind: 'stop' };
    this.sendInConv('DEMO_LOC');
    this.startTimer('offer', this.p.offer_timeout);
    debug('offer', peer, 'label', g.label, 'in', c.id);
  }

  // LX.O01 / LX.O02: an offer reached an agent that holds no conversation.
  demoOffered(m) {
    if (!this.available()) {
      this.send('DEMO_DECLINE', m.sender, m.conv, m.msg_id, {}); // LX.O02 (LX-3)
      return;
    }
    // LX.O01 (LX-4): accept, follow the demonstrator, start the follow timer.
    const c = this.newConv('location_exchanger', 'observer', 'FOLLOWING', m.sender, m.conv);
    c.lastPeerMsgId = m.msg_id;
    this.sendInConv('WILL_FOLLOW');
    this.motion = { kind: 'follow', peer: m.sender };
    this.startTimer('follow', this.p.follow_timeout);
  }

  // perception:arrived while LEADING: LX.D06 (grounding_held) or LX.D07 (grounding_lost).
  demonstratorArrived() {
    const c = this.conv;
    const g = this.kb.get(c.demo.label);
    if (g && g.x === c.demo.x && g.y === c.demo.y) {
      // LX.D06 (LX-6): stop, name the grounding with its current count, wait for the verdict.
      c.state = 'SHOWING';
      c.shownCount = g.refcount;
      this.motion = { kind: 'stop' };
      this.sendInConv('THIS_IS_LOC', { label: g.label, refcount: g.refcount });
      this.startTimer('verdict', this.p.verdict_timeout);
    } else {
      this.motion = { kind: 'resume' }; // LX.D07: the label is gone or has moved
      this.end(true);
    }
  }

  // A routed message of a demonstration. Returns false for a protocol error (AG-10).
  demoMessage(m) {
    const c = this.conv;
    const t = m.type;
    if (c.role === 'demonstrator') {
      if (c.state === 'OFFERING' && t === 'WILL_FOLLOW') {
        // LX.D02 (LX-5): drive to the grounding; the observer follows.
        c.state = 'LEADING';
        this.motion = { kind: 'goto', x: c.demo.x, y: c.demo.y };
        c.gotoStep = this.stepCount;
        this.startTimer('drive', this.p.demo_drive_timeout);
        return true;
      }
      if (c.state === 'OFFERING' && t === 'DEMO_DECLINE') {
        // LX.D03 (LX-3): refused; back off from demonstrations (AG-6).
        this.backoffUntil.location_exchanger = this.now + this.p.reinvite_backoff;
        this.motion = { kind: 'resume' };
        this.end(false);
        return true;
      }
      if (c.state === 'SHOWING' && (t === 'LOC_LABELLED' || t === 'LOC_OVERRIDE' || t === 'LOC_FORGET')) {
        // LX.D10 / LX.D12 need label_is_shown; LX.D11 takes any label.
        const A = c.demo.label;
        if (t !== 'LOC_OVERRIDE' && m.body.label !== A) return false; // CR-9: observer's error
        this.applyVerdict(m, A, c.shownCount);
        if (t !== 'LOC_FORGET') this.shared.add(`${c.peer}:${t === 'LOC_OVERRIDE' ? m.body.label : A}`);
        this.motion = { kind: 'resume' };
        this.end(true);
        return true;
      }
      return false;
    }
    // observer
    if (c.state === 'FOLLOWING' && t === 'THIS_IS_LOC') {
      // LX-7: the demonstrated place P is where the observer perceives the demonstrator
      // now, from a perception at most perception_max_age old.
      const s = this.seen.get(c.peer);
      if (s && this.now - s.t <= this.p.perception_max_age) {
        // LX.O03 (LX-8, CR-1): resolve by the decision table and answer.
        const reply = this.resolveDemonstration(m.body.label, m.body.refcount, s.x, s.y);
        this.sendInConv(reply.type, reply.body);
        if (reply.type !== 'LOC_FORGET') this.shared.add(`${c.peer}:${reply.body.label}`);
      } else {
        debug('no recent perception of the demonstrator: no answer (LX.O04)');
      }
      this.motion = { kind: 'resume' }; // LX.O03 / LX.O04
      this.end(true);
      return true;
    }
    return false;
  }

  // kb:resolve_demonstration (CR-1 .. CR-8): classify, compare, apply the row, choose the
  // reply.
  resolveDemonstration(A, c1, px, py) {
    const heldA = this.kb.get(A);
    // CR-2: A held within epsilon of P is the grounding at P, even if another is nearer
    const atP = heldA && dist(heldA.x, heldA.y, px, py) <= this.p.epsilon
      ? heldA : this.kb.at(px, py); // KB-5
    const terms = { c1, cA: heldA ? heldA.refcount : null, cB: atP ? atP.refcount : null };
    const B = atP ? atP.label : null;
    let kase;
    if (!atP) kase = heldA ? 'case2' : 'none';
    else if (B === A) kase = 'case3_same';
    else kase = heldA ? 'case3_diff' : 'case1';
    const against = CASES[kase].compare;
    const cmp = against === null ? 'any'
      : c1 > terms[against] ? 'higher' : c1 < terms[against] ? 'lower' : 'tie'; // CR-6
    const row = ROWS.find((r) => r.case === kase && (r.cmp === 'any' || r.cmp === cmp));
    const labelOf = (name) => (name === 'A' ? A : B);
    for (const [op, who, count] of row.ops) {
      if (op === 'drop') this.kb.drop(labelOf(who));
      else if (op === 'set_count') this.kb.setCount(labelOf(who), countOf(count, terms));
      else if (op === 'ground') this.kb.insert(labelOf(who), px, py, countOf(count, terms)); // KB-7
    }
    const [type, who, count] = row.reply;
    const body = { label: labelOf(who) };
    if (count) body.refcount = countOf(count, terms);
    debug('resolved by', row.id, '->', type, JSON.stringify(body));
    return { type, body };
  }

  // kb:apply_verdict (CR-9): the demonstrator acts on the reply alone.
  applyVerdict(m, A, c1) {
    const { label, refcount } = m.body;
    if (m.type === 'LOC_LABELLED') this.kb.setCount(A, Math.min(c1 + 1, REFCOUNT_MAX));
    else if (m.type === 'LOC_OVERRIDE' && label === A) this.kb.setCount(A, refcount);
    else if (m.type === 'LOC_OVERRIDE') this.kb.relabel(A, label, refcount);
    else if (m.type === 'LOC_FORGET') this.kb.drop(A);
  }

  // ===== Goal references ====================================================================

  // GR-1: one GOAL broadcast, if the agent holds a grounding (and, for an indexical
  // reference with tell_radius set, only when its grounding lies that close to the goal).
  announceGoal(gx, gy) {
    if (this.kb.size === 0) return;
    let ref = null;
    if (this.options.reference === 'symbolic') ref = this.symbolicReference(gx, gy);
    if (ref === null) {
      const g = this.kb.nearest(gx, gy); // GR-2: nearest the goal, ties the smaller label
      const radius = this.options.tell_radius;
      if (radius !== null && dist(g.x, g.y, gx, gy) > radius) return;
      ref = { kind: 'indexical', label: g.label };
    }
    this.send('GOAL', '*', this.freshConv(), null, { ref });
  }

  // GR-3, GR-4: L2 the grounding nearest the goal; L1 of those at least
  // symbolic_min_separation from L2, the highest refcount (ties: the farther from L2,
  // then the smaller label). Null when no L1 exists.
  symbolicReference(gx, gy) {
    const p2 = this.kb.nearest(gx, gy);
    let p1 = null;
    let p1d = -1;
    for (const g of this.kb.byLabel.values()) {
      if (g.label === p2.label) continue;
      const d = dist(g.x, g.y, p2.x, p2.y);
      if (d < this.p.symbolic_min_separation || d === 0) continue;
      if (p1 === null || g.refcount > p1.refcount
          || (g.refcount === p1.refcount && (d > p1d || (d === p1d && g.label < p1.label)))) {
        p1 = g;
        p1d = d;
      }
    }
    if (p1 === null) return null;
    const ux = p2.x - p1.x;
    const uy = p2.y - p1.y;
    const vx = gx - p2.x;
    const vy = gy - p2.y;
    const phi = Math.atan2(ux * vy - uy * vx, ux * vx + uy * vy); // from u to g - p2, CCW
    let a = phi / (2 * Math.PI);
    a -= Math.floor(a); // reduced to [0, 1)
    if (!(a >= 0 && a < 1)) a = 0;
    const d = Math.hypot(vx, vy) / Math.hypot(ux, uy);
    if (!(d <= D_MAX)) return null;
    return { kind: 'symbolic', p1: p1.label, p2: p2.label, a, d };
  }

  // GR-5: understand a reference when it names held labels; else nothing changes.
  hearGoal(m) {
    const ref = m.body.ref;
    if (ref.kind === 'indexical') {
      const g = this.kb.get(ref.label);
      if (g) this.goalHeard = { x: g.x, y: g.y, from: m.sender };
    } else {
      const g1 = this.kb.get(ref.p1);
      const g2 = this.kb.get(ref.p2);
      if (!g1 || !g2 || ref.p1 === ref.p2) return;
      const ux = g2.x - g1.x;
      const uy = g2.y - g1.y;
      const n = Math.hypot(ux, uy);
      if (n === 0) return; // not at distinct locations
      const ang = 2 * Math.PI * ref.a;
      const k = ref.d; // g' = p2' + d |u'| R(2 pi a) u'/|u'| = p2' + d R(2 pi a) u'
      this.goalHeard = {
        x: g2.x + k * (Math.cos(ang) * ux - Math.sin(ang) * uy),
        y: g2.y + k * (Math.sin(ang) * ux + Math.cos(ang) * uy),
        from: m.sender,
      };
    }
    if (this.goalHeard) debug('goal heard near', this.goalHeard.x.toFixed(2), this.goalHeard.y.toFixed(2));
  }
}

const publicGrounding = (g) => ({ label: g.label, x: g.x, y: g.y, refcount: g.refcount });

class PortError extends Error {}

function readParams(params) {
  const p = { ...DEFAULT_PARAMS };
  const options = { ...DEFAULT_OPTIONS };
  const sources = [params, isObject(params.protocol) ? params.protocol : {}];
  for (const src of sources) {
    for (const [key, value] of Object.entries(src)) {
      if (key in DEFAULT_PARAMS && isNumber(value)) p[key] = value;
    }
  }
  if (typeof params.autonomous === 'boolean') options.autonomous = params.autonomous;
  if (params.reference === 'indexical' || params.reference === 'symbolic') {
    options.reference = params.reference;
  }
  if (isNumber(params.tell_radius)) options.tell_radius = params.tell_radius;
  return { p, options };
}

// ---------------------------------------------------------------------------------------
// The stdio binding (spec/port.md): init -> ready, reset -> ready (PORT-14), step ->
// action, hook -> hook_result, shutdown -> exit 0 without answering; anything it cannot process -> error, carry on.
// ---------------------------------------------------------------------------------------
function startAgent(state, frame) {
  if (!isAgentId(frame.agent_id)) return { port: 'error', error: 'bad agent_id' };
  if (!isInt(frame.seed, 0, Number.MAX_VALUE)) return { port: 'error', error: 'bad seed' };
  if (!isObject(frame.params)) return { port: 'error', error: 'params must be an object' };
  state.agent = new Agent(frame.agent_id, frame.seed, frame.params);
  return { port: 'ready', port_version: 1, name: 'groundcomm-js', version: '1.0.0' };
}

export function handleFrame(state, line) {
  let frame;
  try {
    frame = JSON.parse(line);
  } catch (e) {
    return { port: 'error', error: `not JSON: ${e.message}` };
  }
  if (!isObject(frame)) return { port: 'error', error: 'a frame is a JSON object' };
  try {
    switch (frame.port) {
      case 'init': {
        if (state.agent) return { port: 'error', error: 'init was already received' };
        if (frame.port_version !== 1) return { port: 'error', error: 'unsupported port_version' };
        return startAgent(state, frame);
      }
      case 'reset': {
        // PORT-14: a new agent in this process, as if it had received init; nothing of
        // the previous agent is kept (it lives entirely in its Agent object)
        if (!state.agent) return { port: 'error', error: 'reset before init' };
        return startAgent(state, frame);
      }
      case 'step': {
        if (!state.agent) return { port: 'error', error: 'step before init' };
        const why = checkObservation(frame.obs);
        if (why) return { port: 'error', error: why };
        return { port: 'action', action: state.agent.step(frame.obs) };
      }
      case 'hook': {
        if (!state.agent) return { port: 'error', error: 'hook before init' };
        return { port: 'hook_result', ...state.agent.hook(frame) };
      }
      case 'shutdown':
        return null;
      default:
        return { port: 'error', error: `unknown frame ${JSON.stringify(frame.port)}` };
    }
  } catch (e) {
    if (!(e instanceof PortError)) process.stderr.write(`[js-agent] ${e.stack}\n`);
    return { port: 'error', error: e.message };
  }
}

function main() {
  const state = { agent: null };
  const rl = createInterface({ input: process.stdin, crlfDelay: Infinity });
  rl.on('line', (line) => {
    const answer = handleFrame(state, line);
    if (answer === null) process.exit(0); // shutdown: exit 0, no answer
    process.stdout.write(`${JSON.stringify(answer)}\n`);
  });
  rl.on('close', () => process.exit(0));
}

main();
