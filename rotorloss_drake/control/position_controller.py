"""Cascaded position controller, paper eqs. (35)-(36)."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..failure_cases import lost_rotors
from ..params import VehicleParams
from .params import PositionGains


class PositionController(LeafSystem):
    """PD on the position error to a desired acceleration, output as the
    desired force ``F_des = m (a_des + g e3)`` in W [N].

    The attitude controller of the active case turns F_des into the desired
    thrust direction ``n_des = F_des / |F_des|`` and magnitude
    ``T_des = |F_des| / n_z_bar`` (eq. 36).  Horizontal and vertical gains are
    separate.  The loop is slower than the attitude loop (s^2 + kd s + kp
    per axis; the separation from the attitude modes is measured in
    docs/control.md).

    Its input is the position and velocity through a first-order low-pass
    filter (``velocity_filter_time_constant``, built in the diagram from
    Drake's FirstOrderLowPassFilter): a spinning vehicle's tilted thrust
    precesses at |w| = 16-36 rad/s, moving it on a centimetre circle at
    ~0.25 m/s, which the PD must not chase.

    When the active case's thrust margin is below ``min_thrust_margin``
    (``position_feasible`` is False, e.g. three rotors lost), the vertical
    loop only holds or lowers the altitude towards ``position_desired[2]`` at
    no more than ``land_speed`` and the horizontal demand is limited to
    ``land_accel_xy``: hover and land, pulled gently toward the landing spot.

    .. pydrake_system::

        name: PositionController
        input_ports:
        - position_velocity
        - position_desired
        - detected_health
        output_ports:
        - force_desired
    """

    def __init__(self, vehicle: VehicleParams, gains: PositionGains, position_feasible: dict):
        """``position_feasible`` maps a lost-rotor tuple to True/False."""
        super().__init__()
        self._vp = vehicle
        self._g = gains
        self._feasible = {tuple(k): bool(v) for k, v in position_feasible.items()}
        self._state = self.DeclareVectorInputPort("position_velocity", 6)
        self._goal = self.DeclareVectorInputPort("position_desired", 3)
        self._health = self.DeclareVectorInputPort("detected_health", 4)
        self.DeclareVectorOutputPort("force_desired", 3, self._calc)

    def position_feasible(self, failed) -> bool:
        return self._feasible.get(tuple(failed), False)

    def _horizontal(self, goal, x, accel_limit: float, speed_limit: float):
        """The horizontal PD (35) on the carrot-clipped error, in velocity
        form with the commanded speed limited when ``speed_limit`` is finite,
        its acceleration clipped to ``accel_limit`` [m/s^2]."""
        g = self._g
        ex, ey = goal[0] - x[0], goal[1] - x[1]
        e = math.hypot(ex, ey)
        if e > g.max_position_error:
            ex, ey = ex * g.max_position_error / e, ey * g.max_position_error / e
        if math.isfinite(speed_limit):
            # Velocity form of the same PD, the commanded speed limited:
            # a = kd (v_des - v), v_des = kp/kd e, |v_des| <= speed_limit.
            vx, vy = g.kp_xy / g.kd_xy * ex, g.kp_xy / g.kd_xy * ey
            vd = math.hypot(vx, vy)
            if vd > speed_limit:
                vx, vy = vx * speed_limit / vd, vy * speed_limit / vd
            ax, ay = g.kd_xy * (vx - x[3]), g.kd_xy * (vy - x[4])
        else:
            ax = g.kp_xy * ex - g.kd_xy * x[3]
            ay = g.kp_xy * ey - g.kd_xy * x[4]
        a = math.hypot(ax, ay)
        if a > accel_limit:
            ax, ay = ax * accel_limit / a, ay * accel_limit / a
        return ax, ay

    def _calc(self, context, output):
        x = self._state.Eval(context).tolist()
        goal = self._goal.Eval(context).tolist()
        failed = lost_rotors(self._health.Eval(context).tolist())
        g = self._g
        vp = self._vp
        ez = goal[2] - x[2]
        if self._feasible.get(failed, False):
            ax, ay = self._horizontal(goal, x, g.max_accel_xy,
                                      g.cruise_speed if not failed else math.inf)
            ez = max(-g.max_position_error, min(g.max_position_error, ez))
            az = g.kp_z * ez - g.kd_z * x[5]
        else:
            # Hover and land: a speed-limited approach to the desired altitude,
            # and a gentle pull toward the desired landing spot.
            ax = ay = 0.0
            if g.land_accel_xy > 0:
                ax, ay = self._horizontal(goal, x, g.land_accel_xy, math.inf)
            vz_des = max(-g.land_speed, min(g.land_speed, g.kp_z / g.kd_z * ez))
            az = g.kd_z * (vz_des - x[5])
        az = max(-g.max_accel_z, min(g.max_accel_z, az))
        m = vp.mass
        output.SetFromVector(np.array([m * ax, m * ay, m * (az + vp.gravity)]))
