"""A live flight: the closed loop in real time in Meshcat, steered from the browser.

:class:`LiveSession` builds the closed loop with the Meshcat visualiser
(vehicle, spinning rotors that turn red when lost, trail) and controllers
for every lost-rotor set that has one (:data:`CONTROLLABLE_CASES`), draws
the world, adds the controls (:class:`~.controls.LiveControls`) and runs the
Drake ``Simulator`` at a target real-time rate in short increments.  Between
increments it reads the browser's controls and applies what they ask:

- "Fail rotor k": rotor k is lost at the simulation time of the click
  (through the closed loop's ``health_command`` input port); the detector
  sees it and switches after
  ``controller.detection_delay``.  All four rotors, and two adjacent
  rotors (not flown here: no recovery at the live view's altitude), are
  refused, with the reason in the readout;
- the goal sliders move the goal marker; "Fly to goal" moves the position
  set-point there (the ``position_command`` input port: a straight flight,
  as ``simulate --goal``);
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

How the browser reaches the flight: through two input ports of the closed
loop (``build_closed_loop(..., command_inputs=True)``): ``health_command``
into the failure schedule and ``position_command`` into the set-point.  The
runner reads the controls between ``AdvanceTo`` calls and fixes the ports'
values (:meth:`~.live_actions.LiveActions.command`), as a loop that drives a
diagram from outside does; Drake invalidates what depends on a fixed value,
so the next step flies it.  The controls are not read inside a system (as
``JointSliders`` reads its sliders in an output's Calc) because a click is
an event with rules (a refused rotor set, a plan aborted, a reset) that the
session records, and the plan follower shares the set-point; what enters
the flight is still only what the ports carry.  A "Reset" re-initialises
the state, as a new flight does.  The diagram is the one every other
command flies, with the two ports added.

The controls are :mod:`.controls`, what their actions do :mod:`.live_actions`,
the planning process :mod:`.live_plan`, the plan followed :mod:`.live_route`,
the lost-rotor sets flown :mod:`.live_cases`, the events and measures
:mod:`.live_result`.
"""

from __future__ import annotations

import math
import time as _time
from typing import List, Sequence

import numpy as np
from pydrake.systems.framework import EventStatus

from ..builders import build_closed_loop
from ..failure import RotorFailure
from ..failure_cases import FailureCase
from ..run import FlightView, start_simulator
from ..simulate import start_state
from .controls import LiveControls
from .live_actions import LiveActions
from .live_cases import CONTROLLABLE_CASES, camera_position, case_text, refusal
from .live_plan import PlanWorker
from .live_result import LiveEvent, LiveResult, flight_measures
from .live_route import LivePlanning
from .replay import write_replay
from .scene import draw_movers, draw_world
from .style import PLAN_PATH, VisualStyle

# The camera starts this far behind the start [m] (horizontally, on the side
# away from the field's centre) and this high above it: close enough that a
# rotor disc is tens of pixels wide, with the field behind the vehicle.
CAMERA_BACK, CAMERA_UP = 2.4, 1.1


class LiveSession(LiveActions, LivePlanning):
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
        world.require_valid(config.vehicle.radius)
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
            meshcat=meshcat, name="rotorloss_live", command_inputs=True)
        self.controls = LiveControls(
            meshcat, (world.goal[0], world.goal[1], world.altitude),
            [world.bounds[0], world.bounds[1], world.bounds[2], world.bounds[3],
             world.bounds[4], world.bounds[5]])
        if plan_worker is None:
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
        self.command(health=np.ones(4), position=p)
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

    # -- the loop ------------------------------------------------------------------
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
        if not self.record:
            raise ValueError("the session was not recorded (record=False)")
        return write_replay(self.meshcat, path)
