"""The end of a run as a PNG: IR-SIM's arena as the world sees it, beside one robot's
own map in its own frame.

Drawn with matplotlib's object API on an Agg canvas: no display, no pyplot state, and
the process's backend is left as it was. The left panel is the objective view from
IR-SIM's geometry (walls and desks, each robot's trajectory and final pose, the feature
markers and the goal) with every robot's groundings carried to the world frame through
its private frame; a label held by several robots at one place is one shared grounding.
The right panel is what one robot knows: its occupancy grid (the reference robot's
``grid``), its trajectory and pose, and its groundings, all in its own frame, which is
why the picture is turned and shifted against the left one.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .host import IrsimHost

__all__ = ["groundings", "render_end_state"]


def groundings(host: IrsimHost, agent_id: int) -> list[dict[str, Any]]:
    """A robot's groundings by the port's ``list_groundings`` hook (PORT-11), each with
    its world position added (``wx``, ``wy``) through the robot's frame."""
    frame = host.frame(agent_id)
    out = []
    for g in host.agent(agent_id).hook({"hook": "list_groundings"})["groundings"]:
        wx, wy = frame.to_world(g["x"], g["y"])
        out.append({**g, "wx": wx, "wy": wy})
    return out


def _colour(label: int) -> tuple[float, float, float, float]:
    from matplotlib import colormaps

    r, g, b, a = colormaps["tab20"]((label * 7) % 20)
    return (float(r), float(g), float(b), float(a))


def _robot_colour(index: int) -> tuple[float, float, float, float]:
    from matplotlib import colormaps

    r, g, b, a = colormaps["tab10"](index % 10)
    return (float(r), float(g), float(b), float(a))


def _draw_geometry(ax: Any, geometry: Any, **style: Any) -> None:
    from matplotlib.patches import Polygon as Patch

    parts = getattr(geometry, "geoms", [geometry])
    for part in parts:
        if part.geom_type == "Polygon":
            ax.add_patch(Patch(np.asarray(part.exterior.coords), closed=True, **style))


def render_end_state(
    host: IrsimHost, map_robot: int, path: str | Path, title: str | None = None
) -> Path:
    """Draw the objective view beside ``map_robot``'s own map; returns the PNG's path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14, 6.2))
    FigureCanvasAgg(fig)
    world_ax, own_ax = fig.subplots(1, 2)
    x0, y0, x1, y1 = host.bounds

    # ---- the objective view (IR-SIM's world frame)
    for obstacle in host.env.obstacle_list:
        _draw_geometry(world_ax, obstacle.geometry, facecolor="0.25", edgecolor="0.25")
    for index, robot_id in enumerate(host.ids):
        colour = _robot_colour(index)
        track = host.trajectory(robot_id)
        world_ax.plot(track[:, 0], track[:, 1], "-", color=colour, lw=0.8, alpha=0.6)
        x, y, theta = host.true_pose(robot_id)
        world_ax.add_patch(_circle((x, y), 0.2, colour))
        world_ax.plot([x, x + 0.3 * math.cos(theta)], [y, y + 0.3 * math.sin(theta)], "k-")
        world_ax.annotate(str(robot_id), (x, y), ha="center", va="center", fontsize=8)
    for marker in host.features:
        world_ax.plot(marker.x, marker.y, "D", color="#1f77b4", ms=6)
        world_ax.annotate(
            f"F{marker.id}",
            (marker.x, marker.y),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=7,
            color="#1f77b4",
        )
    if host.goal is not None:
        world_ax.plot(host.goal.x, host.goal.y, "*", color="gold", mec="k", ms=16)
    first: dict[int, tuple[float, float, int]] = {}  # label -> where first drawn, holders
    for robot_id in host.ids:
        for g in groundings(host, robot_id):
            colour = _colour(g["label"])
            world_ax.plot(g["wx"], g["wy"], "o", ms=9, mfc="none", mec=colour, mew=2)
            x, y, holders = first.get(g["label"], (g["wx"], g["wy"], 0))
            if math.hypot(g["wx"] - x, g["wy"] - y) <= 0.5:  # the same place (KB-5)
                first[g["label"]] = (x, y, holders + 1)
    for label, (x, y, holders) in first.items():
        note = f"{label}" + (f" x{holders}" if holders > 1 else "")
        world_ax.annotate(
            note,
            (x, y),
            xytext=(6, -10),
            textcoords="offset points",
            fontsize=7,
            color=_colour(label),
        )
    world_ax.set_xlim(x0 - 0.3, x1 + 0.3)
    world_ax.set_ylim(y0 - 0.3, y1 + 0.3)
    world_ax.set_aspect("equal")
    world_ax.set_title(f"IR-SIM world at t = {host.t:.0f} s (groundings of all robots)")

    # ---- one robot's own map, in its own frame
    agent = host.agent(map_robot)
    frame = host.frame(map_robot)
    grid = getattr(agent, "grid", None)
    if grid is not None:
        states = np.asarray(grid.states())
        res = float(grid.resolution)
        i0, j0 = grid.origin_cell
        extent = (i0 * res, (i0 + states.shape[0]) * res, j0 * res, (j0 + states.shape[1]) * res)
        shades = np.array([0.75, 1.0, 0.0])[states.T]  # unknown grey, free white, occupied black
        own_ax.imshow(
            shades,
            origin="lower",
            extent=extent,
            cmap="gray",
            vmin=0,
            vmax=1,
            interpolation="nearest",
        )
    track = host.trajectory(map_robot)
    own_track = np.array([frame.to_own(float(x), float(y)) for x, y in track]).reshape(-1, 2)
    colour = _robot_colour(host.ids.index(map_robot))
    own_ax.plot(own_track[:, 0], own_track[:, 1], "-", color=colour, lw=0.8, alpha=0.7)
    ox, oy, otheta = frame.pose_to_own(*host.true_pose(map_robot))
    own_ax.add_patch(_circle((ox, oy), 0.2, colour))
    own_ax.plot([ox, ox + 0.3 * math.cos(otheta)], [oy, oy + 0.3 * math.sin(otheta)], "k-")
    for g in groundings(host, map_robot):
        own_ax.plot(g["x"], g["y"], "o", ms=9, mfc="none", mec=_colour(g["label"]), mew=2)
        own_ax.annotate(
            f"{g['label']} (x{g['refcount']})",
            (g["x"], g["y"]),
            xytext=(6, -10),
            textcoords="offset points",
            fontsize=7,
            color=_colour(g["label"]),
        )
    own_ax.plot(0.0, 0.0, "k+", ms=10)
    own_ax.set_aspect("equal")
    own_ax.set_title(f"robot {map_robot}'s own map and groundings, in its private frame")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    return out


def _circle(centre: tuple[float, float], radius: float, colour: Any) -> Any:
    from matplotlib.patches import Circle

    return Circle(centre, radius, facecolor=colour, edgecolor="k", lw=0.8, alpha=0.9)
