"""Sonar and fiducial reader against hand-computed geometry."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from sim_testkit import box_layout

from groundsim import (
    PIONEER_SONAR_ANGLES_DEG,
    FiducialConfig,
    ScriptedAgent,
    SonarConfig,
    World,
    WorldConfig,
    load_layout,
)
from groundsim.geometry import RayRing, cast_rays, cast_ring, segments_blocked

R = 0.2


def _ray_to_box(x: float, y: float, a: float, size: float) -> float:
    """Distance from (x, y) along angle a to the inside of the [0, size]^2 box."""
    c, s = math.cos(a), math.sin(a)
    hits = []
    if c > 1e-12:
        hits.append((size - x) / c)
    if c < -1e-12:
        hits.append(-x / c)
    if s > 1e-12:
        hits.append((size - y) / s)
    if s < -1e-12:
        hits.append(-y / s)
    return min(hits)


def _ray_to_circle(x: float, y: float, a: float, cx: float, cy: float) -> float:
    c, s = math.cos(a), math.sin(a)
    px, py = cx - x, cy - y
    b = px * c + py * s
    disc = b * b - (px * px + py * py - R * R)
    if disc < 0 or b - math.sqrt(disc) <= 0:
        return math.inf
    return b - math.sqrt(disc)


def _expected_ranges(
    pose: tuple[float, float, float], others: list[tuple[float, float]], size: float
) -> list[float | None]:
    """Analytic sonar reading: nearest echo over each beam's rays, minus the body radius."""
    config = SonarConfig()
    offsets = config.ray_offsets().reshape(16, config.rays_per_beam)
    x, y, theta = pose
    out: list[float | None] = []
    for beam in offsets:
        d = (
            min(
                min(
                    [_ray_to_box(x, y, theta + o, size)]
                    + [_ray_to_circle(x, y, theta + o, *c) for c in others]
                )
                for o in beam
            )
            - R
        )
        out.append(None if d > config.max_range else max(d, config.min_range))
    return out


def _world(tmp_path: Path, config: WorldConfig | None = None, size: float = 8.0) -> World:
    return World(box_layout(tmp_path, size=size), np.random.default_rng(0), config)


def test_ring_angles_are_the_pioneer_ones() -> None:
    front = PIONEER_SONAR_ANGLES_DEG[:8]
    assert front == (90, 50, 30, 10, -10, -30, -50, -90)
    rear = PIONEER_SONAR_ANGLES_DEG[8:]
    assert sorted(rear) == sorted([-90, -130, -150, -170, 170, 150, 130, 90])


def test_sonar_matches_distance_to_walls_and_robots(tmp_path: Path) -> None:
    world = _world(tmp_path, size=8.0)
    poses = [(2.0, 3.0, 0.0), (3.1, 3.05, 2.0), (6.5, 1.0, -2.5), (1.0, 6.9, 1.2)]
    agents = [ScriptedAgent() for _ in poses]
    for i, (agent, pose) in enumerate(zip(agents, poses, strict=True)):
        world.add_robot(i, agent, pose)
    world.step()
    for i, pose in enumerate(poses):
        others = [p[:2] for j, p in enumerate(poses) if j != i]
        got = agents[i].observations[0]["sonar"]["ranges"]
        want = _expected_ranges(pose, others, 8.0)
        for g, w in zip(got, want, strict=True):
            if w is None:
                assert g is None
            else:
                assert g == pytest.approx(w, abs=1e-9)
    # The robot facing +x at (2, 3) sees the one 1.1 m ahead through its +-10 degree beams,
    # and the side walls exactly: 5 m to y = 8 is beyond range ... 3 - 0.2 m to y = 0.
    ranges = agents[0].observations[0]["sonar"]["ranges"]
    assert ranges[7] == pytest.approx(2.8)
    assert ranges[3] < 1.0 and ranges[4] < 1.0


def test_sonar_limits_min_and_max_range(tmp_path: Path) -> None:
    world = _world(tmp_path, size=11.0)
    agent = ScriptedAgent()
    world.add_robot(0, agent, (0.25, 5.5, 0.0))  # 5 cm from the wall behind it
    world.step()
    ranges = agent.observations[0]["sonar"]["ranges"]
    assert ranges[11] == pytest.approx(0.1) and ranges[12] == pytest.approx(0.1)
    assert ranges[3] is None  # 10.75 m of open floor ahead: no echo within 5 m


def test_sonar_noise_and_missed_echoes(tmp_path: Path) -> None:
    sonar = SonarConfig(noise_std=0.05, miss_prob=0.25, period_steps=1)
    world = _world(tmp_path, WorldConfig(sonar=sonar))
    agent = ScriptedAgent()
    world.add_robot(0, agent, (4.0, 4.0, 0.0))
    world.run(40.0)
    exact = _expected_ranges((4.0, 4.0, 0.0), [], 8.0)
    errors, misses, total = [], 0, 0
    for obs in agent.observations:
        for got, want in zip(obs["sonar"]["ranges"], exact, strict=True):
            total += 1
            if got is None:
                misses += 1
            else:
                assert want is not None
                errors.append(got - want)
    assert misses / total == pytest.approx(0.25, abs=0.03)
    assert float(np.mean(errors)) == pytest.approx(0.0, abs=0.005)
    assert float(np.std(errors)) == pytest.approx(0.05, abs=0.005)


def test_sonar_sweeps_at_its_period(tmp_path: Path) -> None:
    world = _world(tmp_path, WorldConfig(sonar=SonarConfig(period_steps=3)))
    agent = ScriptedAgent([(0.0, {"kind": "drive", "v": 0.5, "w": 0.0}, [])])
    world.add_robot(0, agent, (1.0, 4.0, 0.0))
    world.run(0.7)
    ahead = [obs["sonar"]["ranges"][11] for obs in agent.observations]  # looking back
    assert ahead[0] == ahead[1] == ahead[2] != ahead[3]
    assert ahead[3] == ahead[4] == ahead[5] != ahead[6]


def test_sonar_off_gives_null(tmp_path: Path) -> None:
    world = _world(tmp_path, WorldConfig(sonar=SonarConfig(enabled=False)))
    agent = ScriptedAgent()
    world.add_robot(0, agent, (4.0, 4.0, 0.0))
    world.step()
    assert agent.observations[0]["sonar"] is None


def test_ring_sweep_equals_brute_force_casting() -> None:
    layout = load_layout("hallway_11")
    rng = np.random.default_rng(5)
    ring = RayRing.of(SonarConfig(rays_per_beam=5).ray_offsets())
    for _ in range(10):
        pos = np.array([layout.sample_free_point(rng) for _ in range(12)])
        heading = rng.uniform(-math.pi, math.pi, 12)
        angles = heading[:, None] + ring.offsets[None, :]
        brute = cast_rays(pos, angles, layout.edge_a, layout.edge_b, pos, R, 5.2)
        sweep = cast_ring(pos, heading, ring, layout.edge_a, layout.edge_b, pos, R, 5.2)
        assert np.array_equal(np.isfinite(brute), np.isfinite(sweep))
        finite = np.isfinite(brute)
        assert np.allclose(brute[finite], sweep[finite], rtol=0, atol=1e-12)


def test_segments_blocked_by_a_wall() -> None:
    wall_a = np.array([[1.0, -1.0]])
    wall_b = np.array([[1.0, 1.0]])
    p = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 2.0]])
    q = np.array([[2.0, 0.0], [0.5, 0.0], [2.0, 2.0]])
    assert segments_blocked(p, q, wall_a, wall_b).tolist() == [True, False, False]


# ---------------------------------------------------------------- fiducials


def _office(config: WorldConfig | None = None) -> World:
    return World("office_8", np.random.default_rng(0), config)


def test_peer_behind_a_wall_is_not_seen() -> None:
    # office_8: wall x = 4 from y = 0 to 4 with a door centred at y = 2.
    world = _office()
    a, b = ScriptedAgent(), ScriptedAgent()
    world.add_robot(0, a, (3.0, 0.8, 0.0))
    world.add_robot(1, b, (5.0, 0.8, math.pi))
    world.step()
    assert a.observations[0]["peers"] == [] and b.observations[0]["peers"] == []
    world.place_robot(1, (5.0, 2.0, math.pi))  # now the door lines them up
    world.place_robot(0, (3.0, 2.0, 0.0))
    world.step()
    assert [p["id"] for p in a.observations[1]["peers"]] == [1]
    assert [p["id"] for p in b.observations[1]["peers"]] == [0]


def test_feature_markers_need_line_of_sight_and_range() -> None:
    world = _office(WorldConfig(fiducial=FiducialConfig(feature_range=3.0)))
    agent = ScriptedAgent()
    # Bottom-left room at (1, 1): the door marker F3 (4, 2) is 3.16 m away (out of range);
    # F1 (1.6, 4) is 3.06 m away; at (2, 2.5) both are in range and in sight.
    world.add_robot(0, agent, (1.0, 1.0, 0.0))
    world.step()
    assert agent.observations[-1]["markers"] == []
    world.place_robot(0, (2.0, 2.5, 0.0))
    world.step()
    assert sorted(m["id"] for m in agent.observations[-1]["markers"]) == [1, 3]
    # From the top-right room, F3 in the bottom wall's door is hidden by the walls.
    world.place_robot(0, (6.0, 6.0, 0.0))
    world.step()
    assert 3 not in [m["id"] for m in agent.observations[-1]["markers"]]


def test_goal_is_seen_within_one_metre_only_in_sight() -> None:
    world = _office()
    agent = ScriptedAgent()
    world.place_goal(3.5, 3.0)
    world.add_robot(0, agent, (2.0, 3.0, 0.0))
    world.step()
    assert all(m["kind"] != "goal" for m in agent.observations[-1]["markers"])
    world.place_robot(0, (2.6, 3.0, 0.0))
    world.step()
    goals = [m for m in agent.observations[-1]["markers"] if m["kind"] == "goal"]
    assert [g["id"] for g in goals] == [world.config.goal_marker_id]
    world.place_goal(4.5, 3.0)  # 0.9 m away from (3.6, 3) but behind the wall x = 4
    world.place_robot(0, (3.6, 3.0, 0.0))
    world.step()
    assert all(m["kind"] != "goal" for m in agent.observations[-1]["markers"])


def test_field_of_view_limits_fiducials() -> None:
    world = _office(WorldConfig(fiducial=FiducialConfig(fov=math.pi)))
    a, b = ScriptedAgent(), ScriptedAgent()
    world.add_robot(0, a, (1.0, 1.0, 0.0))  # facing +x, towards robot 1
    world.add_robot(1, b, (2.5, 1.0, 0.0))  # facing away from robot 0
    world.step()
    assert [p["id"] for p in a.observations[0]["peers"]] == [1]
    assert b.observations[0]["peers"] == []


def test_dense_sight_test_matches_the_exact_segment_test() -> None:
    from groundsim.geometry import SightWalls

    layout = load_layout("office_11")
    sight = SightWalls(layout.sight_a, layout.sight_b)
    rng = np.random.default_rng(9)
    p = np.array([layout.sample_free_point(rng) for _ in range(20)])
    q = np.array([layout.sample_free_point(rng) for _ in range(30)])
    dense = sight.blocked(p, sight.tables(p), q, sight.tables(q))
    rows, cols = np.meshgrid(np.arange(20), np.arange(30), indexing="ij")
    exact = segments_blocked(p[rows.ravel()], q[cols.ravel()], layout.sight_a, layout.sight_b)
    assert np.array_equal(dense.ravel(), exact)
    assert 0.2 < exact.mean() < 0.95  # the office hides many pairs, not all


def test_ring_sweep_with_kept_edge_terms_is_the_same_bit_for_bit() -> None:
    from groundsim.geometry import EdgeTerms

    layout = load_layout("office_11")
    rng = np.random.default_rng(11)
    ring = SonarConfig().ring()
    terms = EdgeTerms.of(layout.edge_a, layout.edge_b)
    pos = np.array([layout.sample_free_point(rng) for _ in range(16)])
    heading = rng.uniform(-math.pi, math.pi, 16)
    fresh = cast_ring(pos, heading, ring, layout.edge_a, layout.edge_b, pos, R, 5.2)
    kept = cast_ring(pos, heading, ring, layout.edge_a, layout.edge_b, pos, R, 5.2, terms)
    assert fresh.tobytes() == kept.tobytes()


def test_fiducial_pairs_with_and_without_static_tables_agree() -> None:
    from groundsim.geometry import SightWalls
    from groundsim.sensors import fiducial_pairs

    layout = load_layout("office_11")
    sight = SightWalls(layout.sight_a, layout.sight_b)
    rng = np.random.default_rng(13)
    features = layout.feature_positions()
    config = FiducialConfig()
    for _ in range(5):
        pos = np.array([layout.sample_free_point(rng) for _ in range(12)])
        heading = rng.uniform(-math.pi, math.pi, 12)
        goal = np.array([layout.sample_free_point(rng)])
        targets = np.concatenate([pos, features, goal])
        ranges = np.full(targets.shape[0], 8.0)
        one_pass = fiducial_pairs(config, pos, heading, targets, ranges, sight)
        static = fiducial_pairs(
            config, pos, heading, targets, ranges, sight, sight.tables(features)
        )
        assert np.array_equal(one_pass, static)
        assert np.array_equal(one_pass[:, :12], one_pass[:, :12].T)  # sight is mutual
        assert not one_pass[np.arange(12), np.arange(12)].any()  # no robot reads itself
