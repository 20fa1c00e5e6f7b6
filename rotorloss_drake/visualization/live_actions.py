"""What the browser's actions (and the scripted failures) do to a live
flight: a rotor lost, the goal moved or flown to, a reset, a stop
(:mod:`rotorloss_drake.visualization.live`).

:class:`LiveActions` is a part of
:class:`~rotorloss_drake.visualization.live.LiveSession`: it sets the
commands on the closed loop's input ports between ``AdvanceTo`` calls
(the rotor health, the position set-point: :meth:`LiveActions.command`; a
reset re-initialises the state) and records each action as an event.
"""

from __future__ import annotations

import time as _time

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform

from ..builders import set_initial_conditions
from ..failure import RotorFailure
from ..simulate import start_state
from .live_cases import case_text, refusal
from .style import PLAN_PATH, PREFIX, _color

LIVE_PATH = PREFIX + "/live"
GOAL_MARKER_PATH = LIVE_PATH + "/goal"
# A goal on the ground lands: the set-point goes this far below it [m], so
# that the descent ends in a touchdown (at the altitude loop's speed there,
# ~0.2 m/s) rather than in a hover just above the ground.
TOUCHDOWN_DEPTH = 0.2


class LiveActions:
    """The actions of a live session (see the module doc)."""

    def command(self, health=None, position=None) -> None:
        """Feed the flight through the closed loop's input ports: the rotor
        health command (4, in [0, 1]; the plant flies the minimum of it and
        the schedule) and the position set-point p_W (3) [m].  The value is
        fixed on the port between ``AdvanceTo`` calls; Drake invalidates what
        depends on it, so the next step flies it."""
        if health is not None:
            self._health_command = np.clip(np.asarray(health, dtype=float), 0.0, 1.0)
            self.diagram.GetInputPort("health_command").FixValue(self.ctx, self._health_command)
        if position is not None:
            self._position_command = np.asarray(position, dtype=float).copy()
            self.diagram.GetInputPort("position_command").FixValue(self.ctx,
                                                                   self._position_command)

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
        self.command(health=h)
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
        self.command(position=target)
        self.message = f"{'landing at' if land else 'flying to'} ({xyz[0]:.1f}, {xyz[1]:.1f}" + \
            ("" if land else f", {xyz[2]:.1f}") + ")"
        self._event("fly_to_goal", source, message=self.message, goal=xyz.tolist(),
                    setpoint=target.tolist(), land=bool(land))

    def reset(self, source: str = "button") -> None:
        """Back at the start, hovering on four rotors; the plan is dropped."""
        self.command(health=np.ones(4), position=self.start_position)
        self.h.detector.set_detected(self._sub(self.h.detector), np.ones(4))
        set_initial_conditions(self.diagram, self.h, self.ctx,
                               start_state(self.config, self.start_position))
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

    def _draw_goal(self, goal):
        m, s = self.meshcat, self.style
        if not m.HasPath(GOAL_MARKER_PATH):
            m.SetObject(GOAL_MARKER_PATH, Sphere(1.2 * s.goal_radius),
                        _color([s.goal_rgba[0], s.goal_rgba[1], s.goal_rgba[2], 0.45]))
        m.SetTransform(GOAL_MARKER_PATH, RigidTransform(np.asarray(goal, dtype=float)))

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
