"""Meshcat visualisation (opt-in: nothing else in the package imports this).

The vehicle, the world and the plan are built from Meshcat primitives in code
(no downloaded models).  See :mod:`.meshcat_vis`.
"""

from .meshcat_vis import (
    PREFIX,
    QuadrotorVisualizer,
    VehicleDrawer,
    VisualStyle,
    add_visualizer,
    draw_delta_ball,
    draw_path,
    draw_tree,
    draw_world,
    frame_points,
    frame_world,
    light_world,
    replay_flight,
    wait_for_connection,
    write_replay,
)

__all__ = [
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
