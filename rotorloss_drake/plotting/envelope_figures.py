"""The transition envelope: measured swings after each single-rotor loss."""

import math

import matplotlib.pyplot as plt
import numpy as np

from ..config import Config
from ..envelope import route_exposure, swing_library
from ..mission.route import prepare_route
from ..planning.world import load_world
from .planning_figures import draw_obstacles


def plot_envelope(lib, path_out, world=None, route=None, exposed=None):
    """Left: the hover swings at heading 0 (body frame, rotor numbers) and
    their axis.  Middle: the swings in the track frame at each measured
    cruise speed.  Right (with ``world``): the route coloured by exposure."""
    n = 3 if world is not None else 2
    fig, axs = plt.subplots(1, n, figsize=(5.2 * n, 5.0))
    colours = {1: "tab:blue", 2: "tab:orange", 3: "tab:green", 4: "tab:red"}
    ax = axs[0]
    for f in lib.hover_flights_yaw0:
        ax.plot(f.d[:, 0], f.d[:, 1], color=colours[f.rotor], label=f"rotor {f.rotor} lost")
        k = int(np.argmax(np.hypot(f.d[:, 0], f.d[:, 1])))
        ax.plot(*f.d[k], "o", color=colours[f.rotor])
    a = lib.hover_axis
    ax.plot([-1.2 * math.cos(a), 1.2 * math.cos(a)], [-1.2 * math.sin(a), 1.2 * math.sin(a)],
            "k--", lw=0.8, label=f"swing axis {math.degrees(a):.1f} deg")
    ax.set(aspect="equal", xlabel="x_B at the loss [m]", ylabel="y_B at the loss [m]",
           title="Hover, heading 0: first 3 s after the loss")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axs[1]
    styles = ["-", "--", ":", "-."]
    for j, s in enumerate(lib.speeds):
        for r in (1, 2, 3, 4):
            f = lib.flights[(r, s)]
            ax.plot(f.d[:, 0], f.d[:, 1], styles[j % 4], color=colours[r],
                    label=f"{s:.2f} m/s" if r == 1 else None)
    ax.set(aspect="equal", xlabel="along the track [m]", ylabel="across the track [m]",
           title="Heading turned along the track, by cruise speed")
    ax.legend(fontsize=8, title="speed (colour: rotor)")
    ax.grid(alpha=0.3)
    if world is not None:
        ax = axs[2]
        draw_obstacles(ax, world, zorder=None)
        if route is not None:
            t, xy, ex = route
            ax.plot(xy[0], xy[1], color="0.7", lw=1)
            ax.scatter(xy[0][ex], xy[1][ex], s=4, color="tab:red", label="exposed")
            ax.scatter(xy[0][~ex], xy[1][~ex], s=4, color="tab:green", label="not exposed")
        b = world.bounds
        ax.set(xlim=(b[0], b[1]), ylim=(b[2], b[3]), aspect="equal", xlabel="x [m]",
               ylabel="y [m]", title="Route exposure (predicted contact after a loss)")
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path_out, dpi=110)
    plt.close(fig)
    return path_out


def write_envelope_figure(path_out, config=None, world=None, seed: int = 0):
    """The envelope figure of ``config`` with the exposure of the route that
    the mission flies on ``world`` (default field) with ``seed``."""
    cfg = config or Config()
    world = world or load_world()
    lib = swing_library(cfg)
    prepared = prepare_route(cfg, world, seed)
    exp = route_exposure(world, prepared.t, prepared.x, lib, cfg.vehicle.radius,
                         cfg.planner.exposure_margin)
    ts = np.array([s[0] for s in exp["samples"]])
    ex = np.array([s[1] for s in exp["samples"]], bool)
    xy = np.array([np.interp(ts, prepared.t, prepared.x[i]) for i in (0, 1)])
    return plot_envelope(lib, path_out, world, (ts, xy, ex)), exp["exposure"]
