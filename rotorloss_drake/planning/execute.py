"""Fly a plan's waypoints in one continuous closed-loop simulation."""

import dataclasses as dc
from typing import Optional, Sequence

import numpy as np

from ..builders import WaypointOptions, build_closed_loop
from ..config import Config
from ..run import advance, arrived, ground_contact, resample, start_simulator
from .symmetry import NodeState
from .world import World, densify


@dc.dataclass
class Execution:
    t: np.ndarray  # [s]
    x: np.ndarray  # plant state (17, N)
    end: NodeState
    reached_goal: bool
    crashed: bool
    collision_free: bool
    min_clearance_m: float  # closest approach of the hull to any pillar [m]
    goal_error_m: float

    def flight(self, dt: float = 0.05) -> np.ndarray:
        """(t, x, y, z) rows every ``dt`` s."""
        return resample(self.t, self.x[0:3], dt)


def execute(config: Config, world: World, failed: Sequence[int], start: NodeState,
            waypoints_xy, delta: float, duration: float, speed_bound: Optional[float] = None,
            failures=(), t0: float = 0.0, hold_on_failure: bool = False,
            stop_at_goal: bool = True, track_yaw_offset: Optional[float] = None) -> Execution:
    """Follow ``waypoints_xy`` at the world's altitude, stop-and-go: the next
    waypoint once within ``delta`` with a filtered speed below the bound.

    Ends when the last waypoint is reached (same rule; unless not
    ``stop_at_goal``), on ground contact, or after ``duration`` [s].
    ``failures`` strike during the flight; ``hold_on_failure`` freezes the
    set-point where the vehicle is when one is detected (retreating from the
    pillars and walls); ``track_yaw_offset`` [rad] turns the four-rotor
    heading with each leg (see WaypointFollower).
    """
    sb = config.planner.speed_bound if speed_bound is None else speed_bound
    wps = np.column_stack([np.asarray(waypoints_xy, float),
                           np.full(len(waypoints_xy), world.altitude)])
    route = WaypointOptions(
        wps, delta, sb, hold_on_failure,
        hold_pillars=world.pillars if hold_on_failure else None,
        hold_walls=world.bounds if hold_on_failure and config.planner.hold_from_walls else None,
        hold_clearance=config.planner.hold_clearance, track_yaw_offset=track_yaw_offset)
    d, h = build_closed_loop(config, failures=failures, initial_failed=failed, log="state",
                             route=route, name="execute_plan")
    sim, ctx = start_simulator(config, d, h, start.x, start.filt, t0)
    last = len(wps) - 1
    stops = [ground_contact()]
    if stop_at_goal:
        stops.append(arrived(wps[last], delta, sb, last_waypoint=last))
    fl = advance(sim, h, t0 + duration, stops)
    t, x = fl.trajectory.t, fl.trajectory.x
    radius = config.vehicle.radius
    pts = densify(x[0:3].T, config.planner.check_interval)
    clear = world.clearance(pts, radius)
    pillar = world.pillar_clearance(pts, radius)
    end = NodeState(fl.x_end, fl.filt_end)
    return Execution(t, x, end, fl.reason == "arrived", fl.reason == "ground contact",
                     bool(np.all(clear >= 0)),
                     float(np.min(pillar)), float(np.linalg.norm(x[0:3, -1] - wps[last])))
