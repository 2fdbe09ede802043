"""Matplotlib rendering of a match: field, true positions, view cones, believed positions."""

from __future__ import annotations

import math

import numpy as np

from ..core.constants import COUNT_MAX
from ..core.match import Match
from ..core.sensor import half_cone_rad

__all__ = ["FieldRenderer", "draw_match"]


def _mpl():
    try:
        import matplotlib

        if matplotlib.get_backend().lower() not in ("agg",) and not _has_display():
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - dependency hint
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled('rendering needs matplotlib: pip install "ss2d-vision[render]"') from exc
    return plt


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def draw_match(ax, match: Match, agent: int, *, all_cones: bool = False) -> None:
    """Draw the pitch, the 23 true objects, view cones and ``agent``'s believed positions."""
    from matplotlib.patches import Rectangle, Wedge

    ax.clear()
    ax.add_patch(Rectangle((-52.5, -34), 105, 68, fc="#3a7d3a", ec="white", lw=1.5))
    ax.plot([0, 0], [-34, 34], color="white", lw=1)
    ax.add_patch(Rectangle((-52.5, -20.16), 16.5, 40.32, fill=False, ec="white", lw=1))
    ax.add_patch(Rectangle((36.0, -20.16), 16.5, 40.32, fill=False, ec="white", lw=1))
    ax.add_patch(Rectangle((-54.5, -7.01), 2, 14.02, fc="#dddddd", ec="white"))
    ax.add_patch(Rectangle((52.5, -7.01), 2, 14.02, fc="#dddddd", ec="white"))
    f = match.field
    cones = range(1, 23) if all_cones else [agent]
    for i in cones:
        half = math.degrees(half_cone_rad(int(match.view_width[i]), match.params))
        head = np.rad2deg(f.body[i] + f.neck[i])
        ax.add_patch(Wedge(tuple(f.pos[i]), 40.0 if i == agent else 12.0, head - half, head + half,
                           fc="yellow", alpha=0.18 if i == agent else 0.05, ec="none"))
    ax.scatter(f.pos[1:12, 0], f.pos[1:12, 1], s=40, c="#ffdd00", ec="k", zorder=3, label="left (true)")
    ax.scatter(f.pos[12:, 0], f.pos[12:, 1], s=40, c="#e03030", ec="k", zorder=3, label="right (true)")
    ax.scatter([f.pos[0, 0]], [f.pos[0, 1]], s=25, c="white", ec="k", zorder=4, label="ball")
    ax.scatter([f.pos[agent, 0]], [f.pos[agent, 1]], s=120, facecolors="none", ec="cyan", lw=2, zorder=5)
    tr = match.tracker
    row = agent - 1
    known = tr.pos_count[row] < COUNT_MAX
    known[agent] = False
    bp = tr.pos[row][known]
    ax.scatter(bp[:, 0], bp[:, 1], s=30, marker="x", c="cyan", zorder=6, label=f"believed by {agent}")
    for j in np.nonzero(known)[0]:
        ax.plot([tr.pos[row, j, 0], f.pos[j, 0]], [tr.pos[row, j, 1], f.pos[j, 1]], color="cyan", lw=0.5, alpha=0.6)
    ax.set_xlim(-56, 56)
    ax.set_ylim(37, -37)  # y grows downwards as on the rcssserver monitor
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    score = match.referee.score
    ax.set_title(f"cycle {match.cycle}  {match.referee.play_mode}  {score[0]}:{score[1]}", fontsize=9)
    ax.legend(loc="lower left", fontsize=6, framealpha=0.6)


class FieldRenderer:
    """Reusable figure; ``draw`` returns an (H, W, 3) uint8 array."""

    def __init__(self, *, human: bool = False) -> None:
        self.plt = _mpl()
        self.human = human
        self.fig, self.ax = self.plt.subplots(figsize=(7, 4.6), dpi=90)

    def draw(self, match: Match, agent: int, *, all_cones: bool = False) -> np.ndarray:
        """Render the current cycle."""
        draw_match(self.ax, match, agent, all_cones=all_cones)
        self.fig.canvas.draw()
        frame = np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()
        if self.human:
            self.plt.pause(0.001)
        return frame

    def close(self) -> None:
        """Close the figure (idempotent)."""
        if self.fig is not None:
            self.plt.close(self.fig)
            self.fig = None
