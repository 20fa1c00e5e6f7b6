"""The live view's "Plan to goal": RRT_FLY asked of the planner process for
the lost rotors, and its plan followed stop-and-go with the planner's own
stop rule (:mod:`rotorloss_drake.visualization.live`).

:class:`LivePlanning` is a part of
:class:`~rotorloss_drake.visualization.live.LiveSession`: it uses the
session's closed loop (``h``, ``_sub``, ``_view``), Meshcat, planner
process, controls, events and message, and keeps the plan being followed
(``_route``) and the request out (``_plan_request``).
"""

from __future__ import annotations

import numpy as np

from ..failure_cases import FailureCase
from ..run import arrived
from .live_cases import case_text
from .scene import draw_delta_ball, draw_tree
from .style import PLAN_PATH


class LivePlanning:
    """Planning and plan following of a live session (see the module doc)."""

    _route = None  # {"targets": (K, 3), "k": int, "delta": float}
    _plan_request = None  # (id, lost rotors, flight number)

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
        self.command(position=wp)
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

    def _abort_route(self, message):
        self._route = None
        self.meshcat.Delete(PLAN_PATH + "/delta_ball")
        hold = self._view.x[0:3]
        self.command(position=hold)
        self.message = message
        self._event("plan_aborted", "system", self.lost, message, hold=hold.tolist())
