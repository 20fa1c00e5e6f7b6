"""Figs. 20-21: the explored RRT_FLY tree, the solution and the obstacles."""

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from ..geometry import box_array, box_corners
from ..mission.segments import join_segments


def draw_obstacles(ax, world, color="black", zorder=1):
    """The world's pillars (circles) and boxes (rotated rectangles) on ``ax``."""
    for x, y, r in world.pillars:
        ax.add_patch(plt.Circle((x, y), r, color=color, zorder=zorder))
    for row in box_array(getattr(world, "boxes", [])):
        ax.add_patch(Polygon(box_corners(row), closed=True, color=color, zorder=zorder))


def _field_axes(world):
    """A square figure with the pillars and boxes (black) drawn in the workspace bounds."""
    fig, ax = plt.subplots(figsize=(6.2, 6.2))
    draw_obstacles(ax, world)
    return fig, ax


def _finish(fig, ax, world, title, path_out):
    """Start and goal markers, bounds, labels, legend; save and close."""
    b = world.bounds
    ax.plot(*world.start, "o", color="tab:blue", ms=8, zorder=5, label="start")
    ax.plot(*world.goal, "*", color="tab:red", ms=14, zorder=5, label="goal")
    if getattr(world, "station", None):
        ax.plot(*world.station, "s", mfc="none", mec="tab:purple", mew=2.0, ms=13, zorder=5,
                label="station")
    for i, p in enumerate(getattr(world, "inspection", None) or []):
        ax.plot(*p, "D", color="tab:cyan", mec="k", ms=7, zorder=5,
                label="inspection point" if i == 0 else None)
        ax.annotate(str(i), p, fontsize=8, xytext=(5, 5), textcoords="offset points", zorder=6)
    ax.set_xlim(b[0], b[1])
    ax.set_ylim(b[2], b[3])
    ax.set_aspect("equal")
    ax.set(xlabel="x_E [m]", ylabel="y_E [m]")
    ax.set_title(title, fontsize=10 if len(title) > 60 else 12)
    handles, labels = ax.get_legend_handles_labels()
    keep = {}
    for h_, l_ in zip(handles, labels):  # one entry per label
        keep.setdefault(l_, h_)
    if len(keep) > 7:  # a long legend goes beside the field, not over it
        fig.set_size_inches(8.8, 6.2)
        ax.legend(list(keep.values()), list(keep), loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  fontsize=7, borderaxespad=0.0)
    else:
        ax.legend(list(keep.values()), list(keep), loc="lower right", fontsize=7,
                  framealpha=0.8)
    ax.grid(alpha=0.2)
    fig.tight_layout()
    fig.savefig(path_out, dpi=120)
    plt.close(fig)
    return path_out


def plot_plan(world, tree, path, path_out, title="", flight=None):
    """Pillars black, explored (flown) edges magenta, solution green.

    ``flight``: an executed flight (N, >=3: t, x, y) drawn dashed blue.
    """
    fig, ax = _field_axes(world)
    for i in range(1, tree.n):
        e = tree.edges[i]
        if e is not None:
            ax.plot(e[:, 1], e[:, 2], color="magenta", lw=0.6, alpha=0.7, zorder=2)
    for i in path[1:]:
        e = tree.edges[i]
        ax.plot(e[:, 1], e[:, 2], color="limegreen", lw=2.4, zorder=3)
    if flight is not None and len(flight):
        ax.plot(flight[:, 1], flight[:, 2], "b--", lw=1.0, zorder=4, label="executed flight")
    ax.plot([], [], color="magenta", label="explored edges (simulated flights)")
    ax.plot([], [], color="limegreen", lw=2.4, label="solution")
    return _finish(fig, ax, world, title, path_out)


def plot_mission(world, segments, path_out, title="", route=None):
    """The mission's flight, coloured by phase: list of (xy (N, 2), label,
    colour); ``route`` (M, 2): the healthy route's waypoints, drawn dotted."""
    fig, ax = _field_axes(world)
    if route is not None and len(route) > 1:
        r = np.asarray(route, float)
        ax.plot(r[:, 0], r[:, 1], ":", color="0.5", lw=1.2, zorder=2, label="planned route")
    for i, m in enumerate(getattr(world, "movers", None) or []):
        loop = np.vstack([m.waypoints, m.waypoints[:1]])
        ax.plot(loop[:, 0], loop[:, 1], "--", color="tab:orange", lw=1.0, zorder=2,
                label="mover path" if i == 0 else None)
    for xy, label, colour in segments:
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=2.0, label=label, zorder=3)
    return _finish(fig, ax, world, title, path_out)


def plot_mission_movers(world, result, path_out, title=""):
    """A mission among moving obstacles: the flight by phase, each mover's
    loop (dashed) and its disc where it was at each replan (numbered), and
    the vehicle at each replan (black cross)."""
    import numpy as np
    from matplotlib.patches import Circle
    fig, ax = _field_axes(world)
    colours = {"route": "tab:blue", "hold": "tab:red", "replanned path (mover)": "tab:purple",
               "replanned path (mover, rotors lost)": "tab:olive",
               "replanned path (rotors lost)": "tab:green"}
    seen = set()
    for label, _t, x in result.segments:
        key = label if label in colours else \
            next((k for k in colours if label.startswith(k)), "route")
        ax.plot(x[0], x[1], color=colours[key], lw=2.0, zorder=3,
                label=None if label in seen else label)
        seen.add(label)
    t_all, x_all = join_segments(result.segments)
    for m in world.movers:
        loop = np.vstack([m.waypoints, m.waypoints[:1]])
        ax.plot(loop[:, 0], loop[:, 1], "--", color="tab:orange", lw=1.0, zorder=2)
    for k, e in enumerate(result.info.get("replans", [])):
        tr = e["time"]
        px, py = np.interp(tr, t_all, x_all[0]), np.interp(tr, t_all, x_all[1])
        ax.plot(px, py, "kx", ms=8, zorder=5)
        ax.annotate(f"{k + 1}: {e['reason']} {tr:.1f} s", (px, py), fontsize=7,
                    xytext=(4, 4), textcoords="offset points", zorder=6)
        for m in world.movers:
            p = m.position(tr)
            if m.size is None:
                ax.add_patch(Circle(p, m.radius, color="tab:orange", alpha=0.5, zorder=4))
            else:
                row = [p[0], p[1], 0.5 * m.size[0], 0.5 * m.size[1], m.heading(tr)[0]]
                ax.add_patch(Polygon(box_corners(row), closed=True, color="tab:orange",
                                     alpha=0.5, zorder=4))
            ax.annotate(str(k + 1), p, fontsize=7, ha="center", va="center", zorder=6)
    return _finish(fig, ax, world, title, path_out)
