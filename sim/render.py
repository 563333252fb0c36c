"""Objective view of an arena as a PNG (matplotlib, Agg backend).

Figures are drawn with matplotlib's object API on an Agg canvas, so rendering needs
no display, leaves pyplot's global state and the user's backend alone, and matplotlib
is imported only when a picture is drawn.

Draws the walls and obstacles, the door gaps (dashed), the feature markers with
their ids, the robots (body, heading, id), the goal marker with its reading range,
and optionally groundings coloured by label. Groundings come as
``(label, world x, world y)`` so that the renderer needs no agent: a caller maps each
agent's groundings to the world frame with ``World.frame(id).to_world``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .layout import ROBOT_RADIUS, Layout

if TYPE_CHECKING:
    from .world import World

__all__ = ["label_colour", "render_layout", "render_world"]

_FEATURE_STYLE = {
    "doorway": ("D", "#1f77b4"),
    "entrance": ("s", "#17becf"),
    "junction": ("P", "#9467bd"),
    "corridor": ("^", "#8c564b"),
    "landmark": ("o", "#7f7f7f"),
}


def label_colour(label: int) -> tuple[float, float, float, float]:
    """A stable colour for a grounding label (labels near in value get apart colours)."""
    from matplotlib import colormaps

    r, g, b, a = colormaps["tab20"]((label * 7) % 20)
    return (float(r), float(g), float(b), float(a))


def render_layout(
    layout: Layout,
    path: str | Path,
    *,
    robots: Sequence[tuple[int, float, float, float]] = (),
    goal: tuple[float, float] | None = None,
    goal_range: float = 1.0,
    groundings: Sequence[tuple[int, float, float]] = (),
    title: str | None = None,
    robot_radius: float = ROBOT_RADIUS,
    show_spawn: bool = False,
    dpi: int = 100,
) -> Path:
    """Draw ``layout`` with robots ``(id, x, y, theta)``, the goal and groundings.

    Writes a PNG to ``path`` (parent directories are made) and returns the path.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon, Rectangle

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    side = 6.0 * max(layout.width, layout.height) / 8.0
    fig = Figure(figsize=(side, side))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    t = layout.wall_thickness
    ax.set_xlim(-t - 0.1, layout.width + t + 0.1)
    ax.set_ylim(-t - 0.1, layout.height + t + 0.1)
    ax.set_aspect("equal")
    ax.set_facecolor("#fbfbf7")
    if show_spawn:
        for x0, y0, x1, y1 in layout.spawn:
            ax.add_patch(
                Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls=":", lw=0.6, ec="#a0c0a0")
            )
    for solid in layout.solids:
        ax.add_patch(Polygon(solid, closed=True, fc="#3a3a3a", ec="#3a3a3a", lw=0.5))
    for door in layout.doors:
        ax.plot(
            [door.x0, door.x1],
            [door.y0, door.y1],
            ls=(0, (2, 2)),
            lw=1.5,
            color="#c8a060",
            zorder=2,
        )
    for feature in layout.features:
        marker, feature_colour = _FEATURE_STYLE.get(feature.kind, ("o", "#7f7f7f"))
        ax.plot(
            feature.x,
            feature.y,
            marker=marker,
            ms=7,
            color=feature_colour,
            mec="black",
            mew=0.5,
            zorder=4,
        )
        ax.annotate(
            f"F{feature.id}",
            (feature.x, feature.y),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=7,
            color=feature_colour,
            zorder=4,
        )
    for label, gx, gy in groundings:
        colour = label_colour(label)
        ax.plot(gx, gy, marker="x", ms=7, mew=2.0, color=colour, zorder=5)
        ax.annotate(
            str(label),
            (gx, gy),
            xytext=(3, -9),
            textcoords="offset points",
            fontsize=6,
            color=colour,
            zorder=5,
        )
    if goal is not None:
        ax.add_patch(Circle(goal, goal_range, fill=False, ls="--", lw=0.8, ec="#d62728"))
        ax.plot(*goal, marker="*", ms=16, color="#d62728", mec="black", mew=0.5, zorder=6)
    for rid, x, y, theta in robots:
        ax.add_patch(Circle((x, y), robot_radius, fc="#ffbb78", ec="black", lw=0.8, zorder=7))
        ax.plot(
            [x, x + 1.6 * robot_radius * math.cos(theta)],
            [y, y + 1.6 * robot_radius * math.sin(theta)],
            color="black",
            lw=1.2,
            zorder=8,
        )
        ax.text(x, y, str(rid), ha="center", va="center", fontsize=7, zorder=9)
    ax.set_title(title or f"{layout.name}: {layout.width:g} x {layout.height:g} m")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    return out


def render_world(
    world: World,
    path: str | Path,
    groundings: Sequence[tuple[int, float, float]] | None = None,
    title: str | None = None,
) -> Path:
    """Draw a world's current state: its layout, the robots in the arena, the goal."""
    robots = [(rid, *world.true_pose(rid)) for rid in world.active_ids]
    return render_layout(
        world.layout,
        path,
        robots=robots,
        goal=world.goal,
        goal_range=world.config.fiducial.goal_range,
        groundings=groundings or (),
        title=title or f"{world.layout.name} at t = {world.t:.1f} s",
        robot_radius=world.config.robot.radius,
    )
