"""`RobotAgent`: the whole reference robot on the agent port.

Each step it fuses sonar into its occupancy grid, runs the protocol core, makes
groundings by its strategy, opens meetings and demonstrations (refagent.opening),
and arbitrates its behaviours into one wheel command (`drive`), in this priority:

1. the goal is in sight: stop there and announce it (GR-1);
2. a conversation holds the robot's motion (AG-11): stop, go to the demonstrated
   grounding, follow the demonstrator, or face it;
3. a goal told by a peer and understood (GR-5): drive there, then search around it;
4. search: spots it has not yet looked at closely enough to see the goal, and the
   frontier of its map, ranked by distance and the turn to face them;
with reactive obstacle avoidance over every moving command (on a planned path it reacts
only to echoes the map does not explain, since the plan keeps clear of mapped walls).
Plans go to spots the robot can stand on; standing still, it skips the map update. The
robot gives up the
search `give_up_time` seconds into an iteration. It never imports the simulator: the
same agent can drive a real robot through the port.
"""

from __future__ import annotations

import functools
import math
from collections import Counter
from collections.abc import Mapping
from typing import Any

import numpy as np

from refagent.brain import OccupancyGrid, Planner
from refagent.hooks import answer_hook
from refagent.observation import check_observation
from refagent.opening import OpeningPolicy
from refagent.protocol import (
    GoalHeard,
    Grounded,
    GroundingStore,
    IndexicalRef,
    MotionRequest,
    ProtocolCore,
    Resolved,
    Sent,
)

from .config import RobotConfig
from .navigation import Coverage, PathFollower, avoid, avoid_reach, frontier_points, steer, wrap
from .strategies import StrategyContext, make_strategy, places_to_ground, seen_markers

__all__ = ["RobotAgent", "make_robot_agent"]

Point = tuple[float, float]

#: Metres of random score added to each exploration candidate, so that robots that
#: stand together choose different places to search.
EXPLORE_SPREAD = 1.0
#: Exploration targets are at least this far (m): the spots on the way there are searched
#: in passing, and a target next to the robot would be searched, and replaced, after a
#: few centimetres.
EXPLORE_MIN_DISTANCE = 1.2
#: Transducers aimed within this bearing of ahead (rad) are checked against the map
#: (those further round play no part in avoidance).
UNMAPPED_CHECK_BEARING = math.radians(40.0)


class RobotAgent:
    """The reference robot: mapping, planning, behaviours, strategies and protocols."""

    name = "refagent.RobotAgent"
    port_version = 2  # PORT-16: it answers the goal_understood hook (PORT-15)

    def __init__(
        self, agent_id: int, rng: np.random.Generator, config: RobotConfig | None = None
    ) -> None:
        self.agent_id = agent_id
        self.config = config or RobotConfig()
        self.rng = rng
        self.core = ProtocolCore(agent_id, rng, self.config.protocol)
        self.grid = OccupancyGrid(self.config.grid)
        self.planner = Planner(self.config.planner)
        self.follower = PathFollower(
            self.planner, self.config.waypoint_tolerance, self.config.replan_period
        )
        self.strategy = make_strategy(self.config.strategy, self.config, rng)
        self.opening = OpeningPolicy(meetings=self.strategy.opens_meetings)
        self.stats: Counter[str] = Counter()  # messages sent by type, groundings, cases
        self._protocol_motion: MotionRequest | None = None
        self._last_map = -math.inf
        self._mapped_from: tuple[float, float, float] | None = None
        self._explore_target: Point | None = None
        self._explore_chosen_at = -math.inf
        self._failed_targets: list[tuple[float, Point]] = []
        self._pose = (0.0, 0.0, 0.0)
        self._peers: dict[int, Point] = {}
        self._last_seen: dict[int, Point] = {}
        self._blocked_since: float | None = None
        self._escape_until = -math.inf
        self._escape_turn = 1.0
        self.coverage = Coverage(sight=self.config.goal_sight)
        self._progress_mark: tuple[float, Point] | None = None
        self.begin_iteration()

    @property
    def store(self) -> GroundingStore:
        return self.core.store

    def begin_iteration(self) -> None:
        """A new task (PORT-12): forget the goal, keep map and groundings."""
        self.iteration_start: float | None = None
        self.found_goal = False
        self.told_goal: Point | None = None  # where a peer's reference put the goal
        self.told_at: float | None = None
        self._told_label: int | None = None  # the label an indexical hint named
        self._restart_told_search()
        self.follower.clear()
        self._explore_target = None
        self.coverage.reset()  # the goal is somewhere new

    # ---- the port ------------------------------------------------------------
    def step(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        """One control step (PORT-2). Raises `ObservationError` for an observation it
        refuses (PORT-13), having changed nothing."""
        check_observation(obs, self.core.now)
        now = float(obs["t"])
        pose = obs["pose"]
        self._pose = (float(pose["x"]), float(pose["y"]), float(pose["theta"]))
        if self.iteration_start is None:
            self.iteration_start = now
        self._peers = {int(p["id"]): (float(p["x"]), float(p["y"])) for p in obs["peers"]}
        self.coverage.visit(self._pose[0], self._pose[1])
        self._last_seen.update(self._peers)
        self._map(obs.get("sonar"), now)
        core = self.core
        core.observe(now, self._pose, self._peers)
        for item in obs["messages"]:
            core.receive(item, now)
        core.handle_timers(now)
        self._watch_blocked(obs["motion"]["status"], now)
        if self.core.conversation is None:
            self._watch_progress(now)
        else:
            self._progress_mark = None  # a conversation may stand still on purpose
        self._see_markers(obs["markers"], now)
        # a robot that knows where the goal is gives the goal priority (AG-5): it takes
        # part in no new conversation until the next iteration
        core.willing = self.told_goal is None
        if self.config.makes_groundings and core.willing:
            self.opening.open(core, self._peers, now, self.config.autonomous)
        self._report_arrival(now)
        messages = self._absorb_output(now)
        command = self._command(obs.get("sonar"), now)
        if command is None:
            return {"messages": messages, "motion": {"kind": "stop"}}
        return {"messages": messages, "motion": {"kind": "drive", "v": command[0], "w": command[1]}}

    def hook(self, request: Mapping[str, Any]) -> dict[str, Any]:
        """A test hook (PORT-11, PORT-12); `begin_iteration` starts a new task."""
        return answer_hook(self.core, self.opening, request, self.begin_iteration)

    # ---- perception and the map ------------------------------------------------
    def _map(self, sonar: Mapping[str, Any] | None, now: float) -> None:
        x, y, theta = self._pose
        if sonar is None or now - self._last_map < self.config.map_period:
            return
        self._last_map = now
        if self._mapped_from is not None:
            mx, my, mt = self._mapped_from
            if (
                math.hypot(x - mx, y - my) < self.config.map_min_travel
                and abs(wrap(theta - mt)) < self.config.map_min_turn
            ):
                return  # still where it last listened: the same echoes again
        self._mapped_from = self._pose
        offset = float(sonar.get("offset", 0.0))
        angles, ranges = self._without_peer_echoes(sonar["angles"], sonar["ranges"], offset)
        self.grid.update_sonar(self._pose, angles, ranges, float(sonar["max_range"]), offset=offset)
        self.grid.mark_free_disk(x, y, self.config.robot_radius)

    def _without_peer_echoes(
        self, angles: list[float], ranges: list[float | None], offset: float
    ) -> tuple[list[float], list[float | None]]:
        """The sonar reading less every echo within peer_echo_radius of a perceived robot:
        the echo of another robot is not part of the map.

        An echo further than the radius from a robot along either axis is further than
        the radius from it, so only the robots within that box (with a micrometre to
        spare for the rounding of math.dist) are measured; the box test is what makes
        this cheap, since most echoes have no robot near them."""
        if not self._peers:
            return angles, ranges
        x, y, theta = self._pose
        radius = self.config.peer_echo_radius
        box = radius + 1e-6
        peers = list(self._peers.values())
        kept_angles, kept_ranges = [], []
        for a, r in zip(angles, ranges, strict=True):
            if r is not None:
                reach = offset + r
                ex, ey = x + reach * math.cos(theta + a), y + reach * math.sin(theta + a)
                if any(
                    abs(ex - px) <= box
                    and abs(ey - py) <= box
                    and math.dist((ex, ey), (px, py)) <= radius
                    for px, py in peers
                ):
                    continue
            kept_angles.append(a)
            kept_ranges.append(r)
        return kept_angles, kept_ranges

    def _see_markers(self, markers: list[Mapping[str, Any]], now: float) -> None:
        """Make this step's groundings by the strategy, then handle a goal seen."""
        seen = seen_markers(markers)
        context = StrategyContext(
            now, self._pose, self.grid, seen, self.core.conversation is not None, self.config
        )
        # grounding before the goal: a feature seen with the goal is grounded before the
        # goal is announced, as when the host lists the goal marker last (the simulator)
        for x, y, how in places_to_ground(self.strategy, context):
            self._make_grounding(x, y, how)
        for marker in seen:
            if marker.kind == "goal" and not self.found_goal:
                self.found_goal = True
                if self.config.makes_groundings and self._worth_telling(marker.x, marker.y):
                    self.core.broadcast_goal((marker.x, marker.y), self.config.reference, now)

    def _worth_telling(self, x: float, y: float) -> bool:
        """Whether to announce the goal (GR-1 is a SHOULD). By default always, as in the
        seed paper: the finder broadcasts the label of its grounding nearest the goal,
        wherever that lies. With `tell_radius` set, an indexical reference is sent only
        when a grounding lies within that distance of the goal: the reference names the
        grounding's place, and a hint that points metres from the goal can cost the
        robots it draws there more than their own search would."""
        radius = self.config.tell_radius
        if self.config.reference != "indexical" or radius is None:
            return True
        return any(math.hypot(g.x - x, g.y - y) <= radius for g in self.store)

    def _make_grounding(self, x: float, y: float, how: str) -> None:
        # places_to_ground gives places only with no conversation held, so no label is
        # reserved (LM-5)
        if self.store.at(x, y) is None and not self.store.has_fresh_label():
            return  # every label is in use (KB-3): this place stays unnamed
        grounding, made = self.store.make(x, y, self.rng)
        if made:
            self.core.record(Grounded(how, None, grounding))

    # ---- protocol bookkeeping ----------------------------------------------------
    def _absorb_output(self, now: float) -> list[dict[str, Any]]:
        """Take the core's output: follow its motion requests, count its events, learn
        told goals; returns the messages to send."""
        out = self.core.take_output()
        if out.motion is not None:
            self._protocol_motion = None if out.motion.kind == "resume" else out.motion
            if out.motion.kind != "goto":
                self.follower.clear()
        self.opening.observe(out.events)
        for event in out.events:
            if isinstance(event, Sent):
                self.stats[f"sent_{event.message.TYPE}"] += 1
            elif isinstance(event, Resolved):
                self.stats[f"case_{event.resolution.case}"] += 1
            elif isinstance(event, Grounded):
                self.stats[f"grounded_{event.how}"] += 1
            elif (
                isinstance(event, GoalHeard)
                and event.point is not None
                and not self.found_goal
                and self.told_goal is None
            ):
                self.told_goal = event.point
                self.told_at = now
                # an indexical reference names the finder's grounding nearest the goal
                ref = event.ref
                self._told_label = ref.label if isinstance(ref, IndexicalRef) else None
                self._restart_told_search()  # a fresh hint: its search starts anew
                self.follower.clear()
        return [m.to_json() for m in out.messages]

    def _restart_told_search(self) -> None:
        """Forget the progress of a search round a told goal (`_seek_told_goal`)."""
        self._search_until = -math.inf
        self._search_point: Point | None = None
        self._search_radius = self.config.goal_search_radius

    def _report_arrival(self, now: float) -> None:
        """Tell the core the demonstrated grounding is reached, once the follower has
        caught up and can see where the robot stands (LX-6, LX-7)."""
        request = self._protocol_motion
        if request is not None and request.kind == "goto" and request.x is not None:
            assert request.y is not None
            here = math.dist(self._pose[:2], (request.x, request.y))
            if here <= self.config.waypoint_tolerance and self._follower_in_tow():
                self.core.motion_arrived(now)

    def _leading_peer_position(self) -> Point | None:
        conv = self.core.conversation
        if conv is None:
            return None
        return self._peers.get(conv.peer, self._last_seen.get(conv.peer))

    def _follower_in_tow(self) -> bool:
        """While leading a demonstration, whether the follower is seen close behind;
        the leader waits for it otherwise, so that it is not lost on the way."""
        conv = self.core.conversation
        if conv is None or conv.role != "demonstrator":
            return True
        peer = self._peers.get(conv.peer)
        return peer is not None and math.dist(self._pose[:2], peer) <= self.config.tow_distance

    def _face(self, target: Point | None, now: float) -> tuple[float, float] | None:
        if target is None:
            return None
        x, y, theta = self._pose
        error = wrap(math.atan2(target[1] - y, target[0] - x) - theta)
        return (0.0, max(-self.config.max_turn, min(self.config.max_turn, 2.0 * error)))

    # ---- behaviours --------------------------------------------------------------
    def _command(self, sonar: Mapping[str, Any] | None, now: float) -> tuple[float, float] | None:
        """The arbitrated wheel command, or None to stop."""
        cfg = self.config
        if self.found_goal:
            return None
        request = self._protocol_motion
        if request is not None:
            command = self._protocol_command(request, now)
        elif self.iteration_start is not None and now - self.iteration_start >= cfg.give_up_time:
            return None  # gave up (the host counts it)
        elif self.told_goal is not None:
            command = self._seek_told_goal(now)
        else:
            command = self._explore(now)
        if command is None:
            return None
        if now < self._escape_until:
            return (-0.1, self._escape_turn)
        if sonar is not None and command[0] > 0.0:
            ranges = sonar["ranges"]
            if request is None or request.kind == "goto":
                # on a planned path, walls the map holds are the planner's business (its
                # path keeps clear of them); reacting to them as well would make the robot
                # turn away from a doorway its path goes through, and back, for ever
                ranges = self._unmapped_echoes(sonar)
            command = avoid(command, sonar["angles"], ranges, cfg.avoid_distance, cfg.max_turn)
        return command

    def _unmapped_echoes(self, sonar: Mapping[str, Any]) -> list[float | None]:
        """The sonar ranges with every echo from an occupied cell of the map (or next to
        one) left out: what remains is what the map does not show, other robots above all.
        Echoes too far to matter to `avoid` are passed on unchecked (the look-up is the
        cost here, and most echoes are far)."""
        x, y, theta = self._pose
        offset = float(sonar.get("offset", 0.0))
        reach_limit = avoid_reach(self.config.avoid_distance)
        angles, ranges = sonar["angles"], sonar["ranges"]
        if len(angles) != len(ranges):
            raise ValueError(f"{len(angles)} sonar angles but {len(ranges)} ranges")
        out: list[float | None] = list(ranges)
        for k in _checked_transducers(tuple(angles)):
            r = ranges[k]
            if r is not None and r < reach_limit:
                reach = offset + r
                a = angles[k]
                ex, ey = x + reach * math.cos(theta + a), y + reach * math.sin(theta + a)
                if self.grid.occupied_near(ex, ey):
                    out[k] = None
        return out

    def _protocol_command(self, request: MotionRequest, now: float) -> tuple[float, float] | None:
        cfg = self.config
        x, y, _ = self._pose
        if request.kind == "stop":
            return None
        if request.kind == "goto":
            assert request.x is not None and request.y is not None
            target = (request.x, request.y)
            if not self._follower_in_tow():
                return self._face(self._leading_peer_position(), now)
            if self.follower.goal != target:
                self.follower.set_goal(self.grid, (x, y), target, now)
            return self.follower.command(self.grid, self._pose, now, cfg.max_speed, cfg.max_turn)
        peer = self._peers.get(request.peer) if request.peer is not None else None
        sought = peer if peer is not None else self._last_seen.get(request.peer or -1)
        if sought is None:
            return None
        distance = math.dist((x, y), sought)
        if request.kind == "follow" and peer is not None and distance > cfg.follow_distance:
            # in sight: head straight for it (avoidance keeps it off walls), keeping the
            # following distance
            self.follower.clear()
            v, w = steer(self._pose, peer, cfg.max_speed, cfg.max_turn)
            return (v * min(1.0, (distance - cfg.follow_distance) / 0.5), w)
        if request.kind == "follow" and peer is None:
            # out of sight: plan around walls to where it was last seen
            if self.follower.goal != sought:
                self.follower.set_goal(self.grid, (x, y), sought, now)
            if not self.follower.arrived((x, y)):
                return self.follower.command(
                    self.grid, self._pose, now, cfg.max_speed, cfg.max_turn
                )
        return self._face(sought, now)

    def _seek_told_goal(self, now: float) -> tuple[float, float] | None:
        """Search where a peer said the goal is (GR-5): drive to the told point, then
        search the spots not looked at yet round it (`_next_search_point`); when none is
        left, or goal_search_time has passed since arriving within goal_search_radius of
        it, the hint is spent and the robot explores again."""
        cfg = self.config
        told = self.told_goal
        assert told is not None
        position = self._pose[:2]
        if self._search_until == -math.inf and math.dist(position, told) <= cfg.goal_search_radius:
            self._search_until = now + cfg.goal_search_time  # arrived: the search begins
        target = self._search_point
        c = self.coverage.cell
        if (
            target is None
            or self.follower.unreachable
            or (math.floor(target[0] / c), math.floor(target[1] / c)) in self.coverage.seen
        ):
            target = self._next_search_point(told, now)
        searching = self._search_until != -math.inf
        if target is None or (searching and now >= self._search_until):
            self.told_goal = None  # the hint did not pay off
            self.follower.clear()
            return self._explore(now)
        return self.follower.command(self.grid, self._pose, now, cfg.max_speed, cfg.max_turn)

    def _next_search_point(self, told: Point, now: float) -> Point | None:
        """The next spot of the search around a told goal: first the told point itself,
        then the unsearched spot nearest the robot within a radius of the told point that
        starts at goal_search_radius and grows by a metre whenever nothing within it is
        left; for an indexical hint, spots in the named grounding's cell first
        (`_likely_first`). An indexical reference names the grounding nearest the goal,
        which may lie some metres from it; sweeping outwards ring by ring covers the
        likely places first without crossing back and forth over the told point."""
        points = self.coverage.unsearched_targets(self.grid, self._target_cells())
        for _, p in self._failed_targets:  # places it could not reach lately
            points = points[np.hypot(points[:, 0] - p[0], points[:, 1] - p[1]) > 0.5]
        gave_up_on_told = any(math.dist(told, p) <= 0.5 for _, p in self._failed_targets)
        if self._search_until == -math.inf and not gave_up_on_told:
            candidates = [told]  # on the way: head for the told point itself
        else:
            points = self._likely_first(points, told)
            d_told = np.hypot(points[:, 0] - told[0], points[:, 1] - told[1])
            if len(points) and not (d_told <= self._search_radius).any():
                # the ring is searched: widen it to the nearest spot left, by whole metres
                self._search_radius += math.ceil(float(d_told.min()) - self._search_radius)
            near = np.flatnonzero(d_told <= self._search_radius)
            x, y = self._pose[0], self._pose[1]
            d_robot = np.hypot(points[near, 0] - x, points[near, 1] - y)
            candidates = [
                (float(points[i, 0]), float(points[i, 1]))
                for i in near[np.argsort(d_robot, kind="stable")[:3]]
            ]
        for target in candidates:
            if self.follower.set_goal(self.grid, self._pose[:2], target, now):
                self._search_point = target
                return target
        self._search_point = None
        return None

    def _likely_first(self, points: np.ndarray, told: Point) -> np.ndarray:
        """The spots where an indexical hint puts the goal, if any is left unsearched:
        those nearer the named grounding than any other this robot holds. The finder named
        the grounding nearest the goal among its own, and groundings are shared, so the
        goal most likely lies in the named grounding's cell of that partition."""
        if self._told_label is None or len(points) == 0:
            return points
        others = [(g.x, g.y) for g in self.store if g.label != self._told_label]
        if not others:
            return points
        o = np.asarray(others)
        d_told = np.hypot(points[:, 0] - told[0], points[:, 1] - told[1])
        d_other = np.hypot(points[:, None, 0] - o[None, :, 0], points[:, None, 1] - o[None, :, 1])
        inside = d_told <= d_other.min(axis=1)
        return points[inside] if inside.any() else points

    def _target_cells(self) -> np.ndarray:
        """The map cells a search target may be in: free, and where the robot can stand,
        so that a plan there is often the straight line and never to a stand-in."""
        return self.grid.free_mask() & self.planner.standable_cells(self.grid)

    def _explore(self, now: float) -> tuple[float, float] | None:
        """Search for the goal: spots not looked at yet and the map's frontier."""
        cfg = self.config
        position = self._pose[:2]
        stale = now - self._explore_chosen_at >= 5.0 * cfg.replan_period
        if (
            self._explore_target is None
            or self.follower.goal != self._explore_target
            or self.follower.arrived(position)
            or self.follower.unreachable
            or stale
            or self._target_searched()
        ):
            self._choose_explore_target(now)
        if self._explore_target is None:
            return (0.0, cfg.max_turn)  # nothing to aim for yet: look around
        return self.follower.command(self.grid, self._pose, now, cfg.max_speed, cfg.max_turn)

    def _target_searched(self) -> bool:
        target = self._explore_target
        if target is None:
            return False
        c = self.coverage.cell
        return (math.floor(target[0] / c), math.floor(target[1] / c)) in self.coverage.seen

    def _choose_explore_target(self, now: float) -> None:
        """The next place to search: a coarse cell not looked at yet, or a point of the
        map's frontier (beyond it lies space not even mapped) in such a cell. Candidates
        are ranked by distance plus the cost of turning to face them, with a random
        share added so that robots spread out; the best few are tried in that order.
        Once everything is searched, start again."""
        cfg = self.config
        x, y, theta = self._pose
        self._failed_targets = [(t, p) for t, p in self._failed_targets if now - t < 30.0]
        allowed = self._target_cells()
        points = np.concatenate(
            (
                self.coverage.unsearched_targets(self.grid, allowed),
                self.coverage.unsearched(frontier_points(self.grid)),
            )
        )
        if len(points) == 0 and self.coverage.seen:
            self.coverage.reset()
            points = self.coverage.unsearched_targets(self.grid, allowed)
        if len(points) == 0:
            self._explore_target = None
            return
        dx, dy = points[:, 0] - x, points[:, 1] - y
        d = np.hypot(dx, dy)
        keep = (d >= EXPLORE_MIN_DISTANCE) & self.planner.standable(self.grid, points)
        for _, p in self._failed_targets:
            keep &= np.hypot(points[:, 0] - p[0], points[:, 1] - p[1]) > 1.0
        if not keep.any():
            self._explore_target = None
            return
        points, d, dx, dy = points[keep], d[keep], dx[keep], dy[keep]
        # turning on the spot to face a target costs time the robot could drive in
        turn = np.abs((np.arctan2(dy, dx) - theta + math.pi) % (2.0 * math.pi) - math.pi)
        score = d + turn * (cfg.max_speed / cfg.max_turn)
        score = score + self.rng.uniform(0.0, EXPLORE_SPREAD, size=score.size)
        for i in np.argsort(score, kind="stable")[:3].tolist():
            target = (float(points[i, 0]), float(points[i, 1]))
            if self.follower.set_goal(self.grid, (x, y), target, now):
                self._explore_target = target
                self._explore_chosen_at = now
                return
            self._failed_targets.append((now, target))
        self._explore_target = None

    def _watch_progress(self, now: float) -> None:
        """A robot that has a place to go but has not moved for a while gives that place
        up (it may lie where the robot cannot get), so that it never waits forever."""
        here = self._pose[:2]
        if self._progress_mark is None or math.dist(here, self._progress_mark[1]) > 0.2:
            self._progress_mark = (now, here)
            return
        if now - self._progress_mark[0] < self.config.stuck_time:
            return
        self._progress_mark = (now, here)
        target = self._search_point or self._explore_target
        if target is not None:
            self._failed_targets.append((now, target))
        self._search_point = None
        self._explore_target = None
        self.follower.clear()

    def _watch_blocked(self, status: str, now: float) -> None:
        """Pushed against something for a second: back off turning, and replan."""
        if status != "blocked":
            self._blocked_since = None
            return
        if self._blocked_since is None:
            self._blocked_since = now
        elif now - self._blocked_since >= 1.0 and now >= self._escape_until:
            self._escape_until = now + 1.5
            self._escape_turn = float(self.rng.choice([-1.0, 1.0])) * self.config.max_turn
            self._blocked_since = None
            self.follower.clear()
            self._explore_target = None


@functools.lru_cache(maxsize=32)
def _checked_transducers(angles: tuple[float, ...]) -> tuple[int, ...]:
    """The transducers `_unmapped_echoes` checks against the map: those aimed within
    UNMAPPED_CHECK_BEARING of ahead. A robot's ring is the same at every step, so they
    are found once per ring rather than looked at one by one at every step."""
    return tuple(k for k, a in enumerate(angles) if abs(a) <= UNMAPPED_CHECK_BEARING)


def make_robot_agent(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> RobotAgent:
    """The in-process factory of the agent port (PORT-10): params as RobotConfig keys."""
    return RobotAgent(agent_id, rng, RobotConfig.from_mapping(params))
