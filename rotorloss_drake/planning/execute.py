"""Fly a plan's waypoints in one continuous closed-loop simulation."""

import dataclasses as dc
from typing import Optional, Sequence

import numpy as np

from ..builders import WaypointOptions, build_closed_loop
from ..config import Config
from ..geometry import densify
from ..run import FlightView, advance, arrived, ground_contact, release, resample, start_simulator
from ..simulate import detection_metrics
from .symmetry import NodeState
from .world import World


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
        hold_boxes=world.boxes if hold_on_failure else None,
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
    release(d)
    return Execution(t, x, end, fl.reason == "arrived", fl.reason == "ground contact",
                     bool(np.all(clear >= 0)),
                     float(np.min(pillar)), float(np.linalg.norm(x[0:3, -1] - wps[last])))


class ChunkedFlight:
    """:func:`execute`'s closed loop, advanced in steps on one Simulator and
    context (``AdvanceTo`` again and again), so that the caller can sense
    between steps.  The same set-up and stop rules as :func:`execute`."""

    def __init__(self, config: Config, world: World, failed: Sequence[int], start: NodeState,
                 waypoints_xy, delta: float, speed_bound: Optional[float] = None,
                 failures=(), t0: float = 0.0, hold_on_failure: bool = False,
                 stop_at_goal: bool = True, track_yaw_offset: Optional[float] = None,
                 previous_heading: Optional[float] = None, release=None):
        """``previous_heading`` [rad]: the heading set-point of the flight this
        one goes on from (with ``track_yaw_offset``; see WaypointFollower);
        ``release`` ((N,) [s]): leave waypoint i no earlier than release[i]
        (the plan's waits; None: none)."""
        from pydrake.systems.framework import EventStatus

        sb = config.planner.speed_bound if speed_bound is None else speed_bound
        wps = np.column_stack([np.asarray(waypoints_xy, float).reshape(-1, 2),
                               np.full(len(waypoints_xy), world.altitude)])
        self.waypoints = wps
        self.release = np.full(len(wps), -np.inf) if release is None else \
            np.asarray(release, float).reshape(-1).copy()
        route = WaypointOptions(
            wps, delta, sb, hold_on_failure,
            hold_pillars=world.pillars if hold_on_failure else None,
            hold_boxes=world.boxes if hold_on_failure else None,
            hold_walls=world.bounds if hold_on_failure and config.planner.hold_from_walls
            else None,
            hold_clearance=config.planner.hold_clearance, track_yaw_offset=track_yaw_offset,
            release=self.release)
        self.d, self.h = build_closed_loop(config, failures=failures, initial_failed=failed,
                                           log="state", route=route, name="execute_plan")
        self.sim, self.ctx = start_simulator(config, self.d, self.h, start.x, start.filt, t0)
        self.view = FlightView(self.h, self.ctx)
        self.failures, self.failed = list(failures), tuple(failed)
        if previous_heading is not None:
            self.h.setpoint.set_previous_heading(self.view._sctx, previous_heading)
        stops = [ground_contact()]
        if stop_at_goal:
            stops.append(arrived(wps[-1], delta, sb, last_waypoint=len(wps) - 1))
        self.reason = None  # "arrived", "ground contact" once stopped

        def monitor(_):
            for cond in stops:
                r = cond(self.view)
                if r is not None:
                    self.reason = r
                    return EventStatus.ReachedTermination(self.h.plant, r)
            return EventStatus.DidNothing()
        self.sim.set_monitor(monitor)
        self.sim.Initialize()
        self.t0 = float(t0)
        self.config = config

    @property
    def time(self) -> float:
        return float(self.ctx.get_time())

    def advance_to(self, t: float) -> Optional[str]:
        """Advance to ``t`` [s] unless stopped; returns the stop reason or None."""
        if self.reason is None and t > self.time:
            self.sim.AdvanceTo(t)
        return self.reason

    def preview(self, until: float, hold_xy=None, stop=None, stop_every: float = 0.25):
        """Fly a copy of this flight (a second Simulator from this one's
        context, this one left as it is) on to ``until`` [s] or ground
        contact, holding at ``hold_xy`` [x, y] [m] from now if given.  The
        copy is the same closed loop from the same full state, so what it
        flies is what this flight will fly (the mission's flown candidates).
        ``stop(t, x) -> bool``, asked every ``stop_every`` s of flight with
        the samples recorded since it was last asked: True ends the copy
        there (a candidate that can no longer win).
        Returns (t (N,), x (17, N)) from now."""
        from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
        from pydrake.systems.framework import EventStatus

        now = self.time
        if self.reason is not None or until <= now:
            return np.array([now]), self.view.x[:, None].copy()
        # A new Simulator whose context takes this one's time, state and
        # parameters (a Clone()d context flew differently from its first step).
        sim = Simulator(self.d)
        ApplySimulatorConfig(self.config.simulation.simulator, sim)
        ctx = sim.get_mutable_context()
        ctx.SetTimeStateAndParametersFrom(self.ctx)
        if hold_xy is not None:
            sp = self.h.setpoint.GetMyMutableContextFromRoot(ctx)
            self.h.setpoint.set_hold_point(sp, [hold_xy[0], hold_xy[1], self.waypoints[0, 2]])
        view = FlightView(self.h, ctx)
        period = self.config.simulation.log_period
        ts, xs = [now], [view.x.copy()]
        ground = ground_contact()

        asked = [0, now + stop_every]  # samples already given to ``stop``; when next asked

        # The copy's states are recorded here every log_period.
        def monitor(_):
            tc = ctx.get_time()
            if tc >= ts[-1] + period - 1e-9:
                ts.append(tc)
                xs.append(view.x.copy())
            if ground(view) is not None:
                return EventStatus.ReachedTermination(self.h.plant, "ground contact")
            if stop is not None and tc >= asked[1] - 1e-9:
                i, asked[0], asked[1] = asked[0], len(ts), tc + stop_every
                if stop(np.array(ts[i:]), np.column_stack(xs[i:])):
                    return EventStatus.ReachedTermination(self.h.plant, "stopped")
            return EventStatus.DidNothing()
        sim.set_monitor(monitor)
        sim.Initialize()
        sim.AdvanceTo(until)
        if ctx.get_time() > ts[-1] + 1e-12:
            ts.append(ctx.get_time())
            xs.append(view.x.copy())
        # The monitor (a Python closure over this context) held by the C++
        # Simulator is a cycle the garbage collector cannot see: clear it, or
        # the copy and its log stay in memory (docs/campaigns.md, "Worker memory").
        sim.clear_monitor()
        return np.array(ts), np.column_stack(xs)

    def close(self) -> None:
        """Let this flight's diagram, Simulator, context and log be freed:
        clears the monitor (a Python closure held by the C++ Simulator, a
        cycle the garbage collector cannot see) and the diagram's systems
        (:func:`rotorloss_drake.run.release`; docs/campaigns.md, "Worker
        memory").  The flight cannot advance afterwards; what it returned
        (trajectories, nodes) are copies."""
        if getattr(self, "sim", None) is not None:
            self.sim.clear_monitor()
            release(self.d)
        self.sim = self.ctx = self.view = None
        self.d = self.h = None

    def detection(self) -> dict:
        """What this flight's failure detector has decided so far, against
        its failure schedule (:func:`rotorloss_drake.simulate.detection_metrics`:
        detector, detected rotors, delay [s], false alarms)."""
        return detection_metrics(self.config, self.h, self.ctx, self.failures, self.failed)

    def heading(self) -> float:
        """The four-rotor heading set-point now [rad]."""
        return self.h.setpoint.heading(self.view._sctx)

    def held(self) -> bool:
        """Has a detected failure frozen the set-point (``hold_on_failure``)?"""
        return self.h.setpoint.held(self.view._sctx)

    def hold_point(self) -> np.ndarray:
        """The frozen set-point [x, y] [m] (see :meth:`held`)."""
        return self.h.setpoint.hold_position(self.view._sctx)[0:2]

    def move_hold(self, xy) -> None:
        """Hold at ``xy`` [m] (at the world's altitude) from now on."""
        self.h.setpoint.set_hold_point(self.view._sctx, [xy[0], xy[1], self.waypoints[0, 2]])

    def node(self) -> NodeState:
        """The full state now (plant 17, filter 6)."""
        return NodeState(self.view.x, self.view.filter_state())

    def trajectory(self):
        """Logged (t (N,), x (17, N)), the current state appended if newer."""
        log = self.h.state_log.FindLog(self.ctx)
        t, x = log.sample_times().copy(), log.data().copy()
        if len(t) == 0 or t[-1] < self.time - 1e-12:
            t = np.append(t, self.time)
            x = np.column_stack([x, self.view.x]) if len(t) > 1 else self.view.x[:, None]
        return t, x
