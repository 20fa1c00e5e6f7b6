"""Meshcat visualisation (opt-in: nothing else in the package imports this).

The vehicle, the world and the plan are built from Meshcat primitives in code
(no downloaded models).  The modules: :mod:`.style` (paths, colours,
sizes), :mod:`.vehicle` (the vehicle drawer and the live visualiser
system), :mod:`.scene` (world, tree, path, delta-ball) and :mod:`.replay`
(replays of logged flights, self-contained HTML).
"""

from .replay import replay_flight, wait_for_connection, write_replay
from .scene import (
    draw_delta_ball,
    draw_path,
    draw_tree,
    draw_world,
    frame_points,
    frame_world,
    light_world,
)
from .server import create_meshcat
from .style import PREFIX, VisualStyle
from .vehicle import QuadrotorVisualizer, VehicleDrawer, add_visualizer

__all__ = [
    "create_meshcat",
    "PREFIX",
    "QuadrotorVisualizer",
    "VehicleDrawer",
    "VisualStyle",
    "add_visualizer",
    "draw_delta_ball",
    "draw_path",
    "draw_tree",
    "draw_world",
    "frame_points",
    "frame_world",
    "light_world",
    "replay_flight",
    "wait_for_connection",
    "write_replay",
]
