"""A live flight: the closed loop in real time in Meshcat, steered from the browser.

:class:`LiveSession` builds the closed loop with the Meshcat visualiser
(vehicle, spinning rotors that turn red when lost, trail) and controllers
for every lost-rotor set that has one (:data:`CONTROLLABLE_CASES`), draws
the world, adds the controls (:class:`~.controls.LiveControls`) and runs the
Drake ``Simulator`` at a target real-time rate in short increments.  Between
increments it reads the browser's controls and applies what they ask:

- "Fail rotor k": rotor k is lost at the simulation time of the click (the
  failure schedule's discrete health is written in the root context, exactly
  as its own events would); the detector sees it and switches after
  ``controller.detection_delay``.  All four rotors, and two adjacent
  rotors (not flown here: no recovery at the live view's altitude), are
  refused, with the reason in the readout;
- the goal sliders move the goal marker; "Fly to goal" moves the position
  set-point there (a straight flight, as ``simulate --goal``);
- "Plan to goal": RRT_FLY from the current closed-loop state to the goal's
  (x, y) at the world's altitude, for the lost rotors, computed in a second
  process (:class:`~.live_plan.PlanWorker`) while the vehicle keeps
  hovering in real time.  The tree and the path are drawn and the
  set-point then steps through the plan's waypoints, stop-and-go, with the
  rule of the planner's own waypoint follower (within delta, filtered speed
  below ``planner.speed_bound``).  A rotor lost on the way aborts the plan:
  the set-point holds where the vehicle was, ready to plan again;
- "Reset": the vehicle back at the start, hovering on four rotors;
- "Stop": the session ends as if its duration had run out.

Scripted failures (``failures``) are the same events at given times.  On
ground contact the flight stops ("landed" at a touchdown speed up to
``planner.safe_touchdown_speed``, else "crashed") until "Reset"; the session
clock keeps running.

Why the runner and not a system reads the browser: Drake's pattern for
Meshcat input is a system whose output port carries it (``JointSliders``),
but the closed loop's ``rotor_health`` comes from its FailureSchedule,
wired inside :func:`~rotorloss_drake.builders.build_closed_loop`.  So, as in
manipulation's ``while meshcat.GetButtonClicks("Stop Simulation") < 1``
loops, the runner changes the context between ``AdvanceTo`` calls: the
schedule's health, the set-point's position.  The diagram itself is the
one every other command flies.

The controls are :mod:`.controls`, the planning process :mod:`.live_plan`,
the events and measures :mod:`.live_result`.
"""

from __future__ import annotations

import itertools
import math
import time as _time
from typing import List, Optional, Sequence

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import EventStatus

from ..builders import build_closed_loop, set_initial_conditions
from ..failure import RotorFailure
from ..failure_cases import FailureCase
from ..run import FlightView, arrived, start_simulator
from ..simulate import start_state
from .controls import LiveControls
from .live_result import LiveEvent, LiveResult, flight_measures
from .scene import draw_delta_ball, draw_movers, draw_tree, draw_world
from .style import PLAN_PATH, PREFIX, VisualStyle, _color

LIVE_PATH = PREFIX + "/live"
GOAL_MARKER_PATH = LIVE_PATH + "/goal"
# A goal on the ground lands: the set-point goes this far below it [m], so
# that the descent ends in a touchdown (at the altitude loop's speed there,
# ~0.2 m/s) rather than in a hover just above the ground.
TOUCHDOWN_DEPTH = 0.2
# The camera starts this far behind the start [m] (horizontally, on the side
# away from the field's centre) and this high above it: close enough that a
# rotor disc is tens of pixels wide, with the field behind the vehicle.
CAMERA_BACK, CAMERA_UP = 2.4, 1.1


def _all_sets():
    for n in range(4):
        yield from itertools.combinations((1, 2, 3, 4), n)


def refusal(failed) -> Optional[str]:
    """Why the live view does not fly the lost-rotor set ``failed``, or None if it does."""
    failed = tuple(sorted(set(failed)))
    if len(failed) == 4:
        return "all four rotors lost: nothing can fly"
    case = FailureCase(failed)
    if case.kind == "two_adjacent":
        return (f"rotors {case.label()} are adjacent: the live view does not fly two "
                "adjacent lost rotors (no recovery at its altitude; docs/control.md "
                "section 13)")
    return None


# Every lost-rotor set with a controller: none, each single rotor, both
# opposing pairs and the four triples (not two adjacent rotors, not all four).
CONTROLLABLE_CASES = tuple(c for c in _all_sets() if refusal(c) is None)


def camera_position(world, target) -> np.ndarray:
    """Where the live view's camera starts, looking at ``target`` (3,) [m]:
    :data:`CAMERA_BACK` behind it, away from the field's centre, and
    :data:`CAMERA_UP` above it."""
    b = world.bounds
    d = np.array([0.5 * (b[0] + b[1]) - target[0], 0.5 * (b[2] + b[3]) - target[1]])
    n = float(np.linalg.norm(d))
    d = d / n if n > 1e-9 else np.array([0.0, 1.0])
    return np.asarray(target, dtype=float) + np.array([-CAMERA_BACK * d[0],
                                                       -CAMERA_BACK * d[1], CAMERA_UP])


def case_text(failed) -> str:
    """"four rotors", "rotor 3 lost", "rotors 2,4 lost"."""
    failed = tuple(failed)
    if not failed:
        return "four rotors"
    return f"rotor{'s' if len(failed) > 1 else ''} {','.join(map(str, failed))} lost"


class LiveSession:
    """The live flight (see the module docstring).

    Args:
      config: the Config.  world: the World drawn and planned in; the
        vehicle starts hovering over its start at its altitude.
      meshcat: the pydrake Meshcat to fly in.
      failures: scripted RotorFailure events (times [s] from the start).
      realtime_rate: the Simulator's target real-time rate (1 = real time;
        0 = as fast as possible, for tests).
      increment: simulated time between two reads of the controls [s].
      record: record the flight for :meth:`write_html`.
      plan_worker: the planner process (default a new
        :class:`~.live_plan.PlanWorker`, started on the first plan).
      readout_period: wall time between updates of the real-time factor [s].
    """

    def __init__(self, config, world, meshcat, *, failures: Sequence[RotorFailure] = (),
                 realtime_rate: float = 1.0, increment: float = 0.05, record: bool = False,
                 plan_worker=None, readout_period: float = 1.0,
                 style: VisualStyle | None = None):
        if not (increment > 0 and math.isfinite(increment)):
            raise ValueError(f"increment {increment!r} s: must be a finite number > 0")
        if not (realtime_rate >= 0 and math.isfinite(realtime_rate)):
            raise ValueError(f"realtime_rate {realtime_rate!r}: must be a finite number >= 0")
        self.config, self.world, self.meshcat = config, world, meshcat
        self.style = style if style is not None else VisualStyle()
        world.validate(config.vehicle.radius)
        self.scripted = sorted((RotorFailure(list(f.rotors), float(f.time), float(f.health))
                                for f in failures), key=lambda f: f.time)
        lost = set()
        for f in self.scripted:
            lost |= set(f.rotors)
            why = refusal(lost)
            if why:
                raise ValueError(f"scripted failure at {f.time:g} s: {why}")
        self.realtime_rate, self.increment = float(realtime_rate), float(increment)
        self.record, self.readout_period = record, float(readout_period)
        self.start_position = np.array([world.start[0], world.start[1], world.altitude])
        self.diagram, self.h = build_closed_loop(
            config, extra_cases=CONTROLLABLE_CASES, goal=self.start_position, log=True,
            meshcat=meshcat, name="rotorloss_live")
        self.controls = LiveControls(
            meshcat, (world.goal[0], world.goal[1], world.altitude),
            [world.bounds[0], world.bounds[1], world.bounds[2], world.bounds[3],
             world.bounds[4], world.bounds[5]])
        if plan_worker is None:
            from .live_plan import PlanWorker
            plan_worker = PlanWorker(config, world)
        self.planner = plan_worker
        self.events: List[LiveEvent] = []
        self.message = ""
        self.sim = self.ctx = None
        self._started = self._shown = False

    # -- contexts ----------------------------------------------------------------
    def _sub(self, system):
        return system.GetMyMutableContextFromRoot(self.ctx)

    @property
    def time(self) -> float:
        """The simulation time [s]."""
        return self.ctx.get_time()

    @property
    def health(self) -> np.ndarray:
        """The true rotor health (4), as the plant sees it."""
        s = self.h.failure_schedule
        return s.GetOutputPort("rotor_health").Eval(self._sub(s)).copy()

    @property
    def lost(self) -> tuple:
        return FailureCase.from_health(self.health).failed

    @property
    def detected(self) -> tuple:
        """The lost rotors the detector reports."""
        d = self.h.detector
        return FailureCase.from_health(d.GetOutputPort("detected_health").Eval(self._sub(d))).failed

    @property
    def active_case(self) -> tuple:
        sw = self.h.switch
        return tuple(sw.active_case(self._sub(sw)))

    @property
    def setpoint(self) -> np.ndarray:
        sp = self.h.setpoint
        return sp.GetOutputPort("position_desired").Eval(self._sub(sp)).copy()

    @property
    def planning(self) -> bool:
        """True while a plan is being computed (also one a reset has dropped)."""
        return self.planner.busy

    @property
    def session_time(self) -> float:
        """Simulated time plus the wall time spent on the ground [s]."""
        return self.time + self._idle

    # -- starting ------------------------------------------------------------------
    def show(self) -> None:
        """Draw the world and the goal, frame the start and add the controls
        (the vehicle appears when the clock starts)."""
        if self._shown:
            return
        m, s = self.meshcat, self.style
        draw_world(m, self.world, s, camera=False)
        # Moving obstacles move with the clock (shown, not avoided, in the live view).
        draw_movers(m, self.world, 0.0, self.start_position[0:2], setup=True)
        p = self.start_position
        m.SetCameraPose(camera_position(self.world, p), p)
        m.Delete(PLAN_PATH)
        self.controls.setup()
        self._draw_goal(self.controls.goal)
        self._shown = True

    def start(self) -> None:
        """:meth:`show`, then start the simulator and the clock."""
        self.show()
        m = self.meshcat
        p = self.start_position
        if self.record:
            m.StartRecording(1.0 / self.h.visualizer.publish_period, True)
        x0 = start_state(self.config, p)
        self.sim, self.ctx = start_simulator(self.config, self.diagram, self.h, x0)
        self.sim.set_target_realtime_rate(self.realtime_rate)
        self.sim.set_monitor(self._monitor)
        self._view = FlightView(self.h, self.ctx)
        self._ground = None  # (time [s], speed [m/s], landed) of a ground contact
        self._idle = 0.0
        self._flight_t0 = 0.0
        self._flight_failures: List[RotorFailure] = []
        self._resets = 0
        self._route = None  # {"targets": (K, 3), "k": int, "delta": float}
        self._plan_request = None  # (id, lost rotors, flight number)
        self._flight = 0
        self._next_script = 0
        self._switch_seen = self._switch_time()
        self._stop = False
        self.sim.Initialize()
        self._wall0 = _time.perf_counter()
        self._started_wall = _time.time()
        self._last_wall = self._wall0
        self._flying_wall = 0.0
        self._flying_sim = 0.0
        self._rtf_window = [self._wall0, self.time]
        self._rtf_text = self._rtf_line(None)
        self.message = "click Fail rotor k, or move the goal"
        self._started = True
        self._readout()

    def _monitor(self, _context):
        if self._view.hull_bottom() < 0.0:
            return EventStatus.ReachedTermination(self.h.plant, "ground contact")
        return EventStatus.DidNothing()

    def _switch_time(self) -> float:
        d = self.h.detector
        return float(d.GetOutputPort("switch_time").Eval(self._sub(d))[0])

    # -- events ----------------------------------------------------------------------
    def _event(self, kind, source, rotors=(), message="", **data) -> LiveEvent:
        e = LiveEvent(self.time, kind, source, [int(r) for r in rotors], message, _time.time(),
                      data)
        self.events.append(e)
        return e

    def fail(self, rotors, source: str = "button") -> bool:
        """Lose ``rotors`` now (if the resulting set has a controller)."""
        rotors = sorted(set(int(r) for r in rotors))
        lost = set(self.lost)
        if self._ground is not None:
            self.message = "on the ground: Reset first"
            self._event("ignored", source, rotors, self.message)
            return False
        if set(rotors) <= lost:
            self.message = f"{case_text(rotors).replace(' lost', '')} already lost"
            self._event("ignored", source, rotors, self.message)
            return False
        why = refusal(lost | set(rotors))
        if why:
            union = sorted(lost | set(rotors))
            self.message = ("refused: all four lost" if len(union) == 4 else
                            f"refused: {','.join(map(str, union))} adjacent, not flown here")
            self._event("refused", source, rotors, why)
            return False
        h = self.health
        for r in rotors:
            h[r - 1] = 0.0
        self._sub(self.h.failure_schedule).get_mutable_discrete_state_vector().SetFromVector(h)
        self._flight_failures.append(RotorFailure(rotors, self.time))
        self.message = f"{case_text(rotors)} at {self.time:.2f} s"
        self._event("fail", source, rotors, self.message)
        if self._route is not None:
            self._abort_route(f"plan aborted ({case_text(rotors)}): holding")
        return True

    def set_goal_position(self, xyz, source="button") -> None:
        """Fly straight to ``xyz`` [m] (the position set-point); a goal at or
        below the ground lands (:data:`TOUCHDOWN_DEPTH`)."""
        if self._route is not None:
            self._route = None
            self.meshcat.Delete(PLAN_PATH)
        xyz = np.asarray(xyz, dtype=float)
        ground = float(self.world.bounds[4])
        land = xyz[2] <= ground + 1e-9
        target = np.array([xyz[0], xyz[1], ground - TOUCHDOWN_DEPTH]) if land else xyz
        self.h.setpoint.set_position(self._sub(self.h.setpoint), target)
        self.message = f"{'landing at' if land else 'flying to'} ({xyz[0]:.1f}, {xyz[1]:.1f}" + \
            ("" if land else f", {xyz[2]:.1f}") + ")"
        self._event("fly_to_goal", source, message=self.message, goal=xyz.tolist(),
                    setpoint=target.tolist(), land=bool(land))

    def _abort_route(self, message):
        self._route = None
        self.meshcat.Delete(PLAN_PATH + "/delta_ball")
        hold = self._view.x[0:3]
        self.h.setpoint.set_position(self._sub(self.h.setpoint), hold)
        self.message = message
        self._event("plan_aborted", "system", self.lost, message, hold=hold.tolist())

    def reset(self, source: str = "button") -> None:
        """Back at the start, hovering on four rotors; the plan is dropped."""
        s = self.h.failure_schedule
        self._sub(s).get_mutable_discrete_state_vector().SetFromVector(np.ones(4))
        self.h.detector.set_detected(self._sub(self.h.detector), np.ones(4))
        set_initial_conditions(self.diagram, self.h, self.ctx,
                               start_state(self.config, self.start_position),
                               goal=self.start_position)
        self._route = None
        self._plan_request = None  # a reply still coming is dropped
        self.meshcat.Delete(PLAN_PATH)
        self._ground = None
        self._flight += 1
        self._flight_t0 = self.time
        self._flight_failures = []
        self._resets += 1
        self.sim.Initialize()  # redraws the vehicle, clears the trail, re-anchors the clock
        self._switch_seen = self._switch_time()
        self._rtf_window = [_time.perf_counter(), self.time]
        self.message = "reset: hovering at the start"
        self._event("reset", source, message="back at the start, hovering on four rotors")

    def request_plan(self, source: str = "button") -> bool:
        """Start RRT_FLY to the goal's (x, y) for the lost rotors."""
        lost, goal = self.lost, self.controls.goal
        why = None
        if self._ground is not None:
            why = "on the ground: Reset first"
        elif self.planning:
            why = "already planning"
        elif self.detected != lost:
            why = "wait: the loss is not yet detected"
        elif FailureCase(lost).kind == "three":
            why = ("three rotors lost: position control is infeasible, no plan; set goal z = 0 "
                   "and Fly to goal to land")
        if why:
            self.message = why if len(why) <= 40 else "3 rotors lost: no plan; land: z = 0"
            self._event("plan_failed", source, lost, why)
            return False
        x, filt = self._view.x, self._view.filter_state()
        rid = self.planner.submit(lost, x[0:2], goal[0:2], x, filt, self.setpoint[0:2],
                                  self.config.planner.rrt.seed)
        self._plan_request = (rid, lost, self._flight)
        self.message = f"planning to ({goal[0]:.1f}, {goal[1]:.1f}) ..."
        self._event("plan_requested", source, lost,
                    f"RRT_FLY to ({goal[0]:.2f}, {goal[1]:.2f}) with {case_text(lost)}",
                    goal=list(goal[0:2]))
        return True

    def _take_plan(self, reply) -> None:
        if self._plan_request is None:  # asked before a reset: dropped
            self._event("plan_discarded", "system", reply.get("failed", ()),
                        "the plan was asked for before the reset")
            return
        rid, lost, flight = self._plan_request
        self._plan_request = None
        if reply.get("id") != rid or flight != self._flight or self.lost != lost:
            self.message = "plan dropped: rotors changed; Plan again"
            self._event("plan_discarded", "system", lost, "the lost rotors changed while "
                        "planning")
            return
        if not reply.get("success"):
            self.message = f"no plan: {reply.get('message', '')}"
            self._event("plan_failed", "system", lost, reply.get("message", ""))
            return
        alt = self.world.altitude
        targets = np.column_stack([reply["targets"], np.full(len(reply["targets"]), alt)])
        draw_tree(self.meshcat, reply["edges"], reply["waypoints"], self.style, altitude=alt)
        if len(targets) == 0:
            self.message = "already at the goal"
            self._event("arrived", "system", lost, self.message)
            return
        self._route = {"targets": targets, "k": 0, "delta": float(reply["delta"])}
        self._goto_waypoint()
        self.message = f"flying the plan: {len(targets)} waypoints"
        self._event("plan_ready", "system", lost, self.message, nodes=reply.get("nodes"),
                    delta=float(reply["delta"]),
                    waypoints=np.round(reply["waypoints"], 4).tolist(),
                    calibration_time_s=reply.get("calibration_time_s"),
                    planning_time_s=reply.get("planning_time_s"))

    def _goto_waypoint(self):
        r = self._route
        wp = r["targets"][r["k"]]
        self.h.setpoint.set_position(self._sub(self.h.setpoint), wp)
        draw_delta_ball(self.meshcat, wp, r["delta"], None, self.style)

    def _follow_route(self):
        r = self._route
        wp = r["targets"][r["k"]]
        x = self._view.x
        # The planner's own stop rule (run.arrived): within delta, filtered
        # speed below planner.speed_bound.
        if arrived(wp, r["delta"], self.config.planner.speed_bound)(self._view) is not None:
            r["k"] += 1
            if r["k"] == len(r["targets"]):
                self._route = None
                self.meshcat.Delete(PLAN_PATH + "/delta_ball")
                self.message = "arrived at the goal"
                self._event("arrived", "system", self.lost, self.message,
                            position=x[0:3].tolist())
                return
            self._event("waypoint", "system", self.lost, f"waypoint {r['k']}",
                        index=r["k"])
            self._goto_waypoint()

    def _draw_goal(self, goal):
        m, s = self.meshcat, self.style
        if not m.HasPath(GOAL_MARKER_PATH):
            m.SetObject(GOAL_MARKER_PATH, Sphere(1.2 * s.goal_radius),
                        _color([s.goal_rgba[0], s.goal_rgba[1], s.goal_rgba[2], 0.45]))
        m.SetTransform(GOAL_MARKER_PATH, RigidTransform(np.asarray(goal, dtype=float)))

    # -- the loop ------------------------------------------------------------------
    def handle(self, actions) -> None:
        """Apply the browser's actions (see :meth:`LiveControls.poll`)."""
        for a in actions:
            if a.kind == "fail":
                self.fail([a.rotor])
            elif a.kind == "goal":
                self._draw_goal(a.goal)
            elif a.kind == "fly":
                if self._ground is None:
                    self.set_goal_position(self.controls.goal)
            elif a.kind == "plan":
                self.request_plan()
            elif a.kind == "reset":
                self.reset()
            elif a.kind == "stop":
                self._stop = True
                self._event("stop", "button", message="stopped from the browser")

    def step(self, until: float | None = None) -> bool:
        """One increment: read the controls, advance (or wait on the ground),
        apply what is due.  ``until``: the session's end (session time
        [s]; None: none).  Returns False when the session is over."""
        if not self._started:
            self.start()
        if self._stop or (until is not None and self.session_time >= until - 1e-9):
            return False
        self.handle(self.controls.poll())
        reply = self.planner.poll() if self.planner.busy else None
        if reply is not None:
            self._take_plan(reply)
        if self._stop:
            return False
        t = self.time
        if self._ground is not None:  # on the ground: the clock runs, the flight waits
            wait = self.increment if until is None else min(self.increment,
                                                            until - self.session_time)
            _time.sleep(max(wait, 0.0) / max(self.realtime_rate, 1e-9)
                        if self.realtime_rate > 0 else 0.0)
            self._idle += max(wait, 0.0)
            self._last_wall = _time.perf_counter()
            self._readout()
            return True
        # On a grid of increments, so that click times are round numbers.
        t_next = (math.floor(t / self.increment + 1e-6) + 1) * self.increment
        if until is not None:
            t_next = min(t_next, until - self._idle)
        if self._next_script < len(self.scripted):
            t_next = min(t_next, max(self.scripted[self._next_script].time, t))
        if t_next > t:
            self.sim.AdvanceTo(t_next)
        now = _time.perf_counter()
        self._flying_wall += now - self._last_wall
        self._flying_sim += self.time - t
        self._last_wall = now
        while self._next_script < len(self.scripted) and \
                self.scripted[self._next_script].time <= self.time + 1e-12:
            self.fail(self.scripted[self._next_script].rotors, "script")
            self._next_script += 1
        if self._view.hull_bottom() < 0.0 and self._ground is None:
            v = self._view.x[3:6]
            speed = float(np.linalg.norm(v))
            landed = speed <= self.config.planner.safe_touchdown_speed
            self._ground = (self.time, speed, landed)
            self._route = None
            self.message = f"{'landed' if landed else 'crashed'} at {speed:.1f} m/s: Reset"
            self._event("ground_contact", "system", self.lost, self.message,
                        touchdown_speed_m_s=speed, landed=landed)
        sw = self._switch_time()
        if sw != self._switch_seen:
            self._switch_seen = sw
            det = self.detected
            e = self._event("detected", "system", det,
                            f"controller switched to {case_text(det)}")
            e.time = sw
        if self._route is not None:
            self._follow_route()
        if self.world.moving_obstacles:
            draw_movers(self.meshcat, self.world, self.time, self._view.x[0:2])
        self._readout()
        return True

    def run(self, duration: float | None = None) -> LiveResult:
        """Fly until ``duration`` [s] of session time, "Stop", or Ctrl-C
        (KeyboardInterrupt, after closing the planner process)."""
        try:
            while self.step(duration):
                pass
        finally:
            self.planner.close()
        return self.result()

    def close(self) -> None:
        self.planner.close()

    # -- the readout ---------------------------------------------------------------------
    def _rtf_line(self, rtf) -> str:
        head = "real time" if rtf is None else f"real time x{rtf:.2f}"
        return f"{head}, t = {self.session_time:.1f} s"

    def _readout(self) -> None:
        now = _time.perf_counter()
        if now - self._rtf_window[0] >= self.readout_period:
            dw = now - self._rtf_window[0]
            ds = self.time - self._rtf_window[1]
            rtf = ds / dw if self._ground is None else None
            self._rtf_window = [now, self.time]
            self._rtf_text = self._rtf_line(rtf)
            if rtf is not None:
                self.meshcat.SetRealtimeRate(rtf)
        lost, det = self.lost, self.detected
        if lost == det:
            detection = "detection: healthy" if not lost else \
                f"detection: {','.join(map(str, det))} lost, switched"
        else:
            detection = f"detection: {','.join(map(str, lost))} lost, pending"
        self.controls.show([f"controller: {case_text(self.active_case)}", detection,
                            self._rtf_text, self.message or " "])

    # -- results ------------------------------------------------------------------------
    def realtime_factor(self) -> float:
        """Simulated over wall time while flying (not on the ground) [-]."""
        return self._flying_sim / self._flying_wall if self._flying_wall > 0 else 0.0

    def result(self) -> LiveResult:
        """What was flown (the last flight's measures, every event)."""
        log = self.h.state_log.FindLog(self.ctx)
        t, x = log.sample_times(), log.data()
        keep = t >= self._flight_t0 - 1e-12
        t, x = t[keep].copy(), x[:, keep].copy()
        xe = self._view.x
        if len(t) == 0 or t[-1] < self.time - 1e-12:
            t = np.append(t, self.time)
            x = np.column_stack([x, xe]) if x.size else xe[:, None]
        sat_log = self.h.saturation_log.FindLog(self.ctx)
        ts, sat = sat_log.sample_times(), sat_log.data()
        sat = sat[:, ts >= self._flight_t0 - 1e-12]
        ts = ts[ts >= self._flight_t0 - 1e-12]
        metrics = flight_measures(self.h, self.ctx, t, x, ts, sat, self._flight_failures,
                                  self._ground, self.start_position)
        return LiveResult(t, x, list(self._flight_failures), list(self.events), metrics,
                          self.realtime_factor(), _time.perf_counter() - self._wall0,
                          self._started_wall, self.session_time, self._resets)

    def write_html(self, path) -> str:
        """Save what was recorded (``record``) as the self-contained replay."""
        from .replay import write_replay
        if not self.record:
            raise ValueError("the session was not recorded (record=False)")
        return write_replay(self.meshcat, path)
