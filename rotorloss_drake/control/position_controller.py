"""Cascaded position controller, paper eqs. (35)-(36)."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from ..failure_cases import lost_rotors
from ..params import VehicleParams
from . import columns as C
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

    Integral action (``ki_xy``, ``ki_z`` > 0; 0 gives the paper's PD): the
    integrals of the horizontal and vertical position errors add
    ``ki * integral``, clamped to ``max_integral_accel_*``, to the PD's
    clipped demand (the integral stands for the force the design model
    lacks, a heavier vehicle's weight, and is not limited by the PD's clip).
    An axis group integrates only while its error is within
    ``integral_radius_xy`` / ``_z`` and not closing at ``integral_speed`` or
    faster (horizontal: nor while the PD's demand is clipped), the active case holds
    position and no rotor saturates (the ``saturation`` input, read by the
    integration alone: it does not feed through).  With ``period`` > 0 the
    integral is discrete state advanced by forward Euler every period,
    else continuous state; it starts at zero with every flight and, sampled,
    with every new set-point (a waypoint, a hold): each leg of a planned
    path then starts as the planner's own flight of that edge started, so
    the vehicle flies what the planner checked.  A fixed set-point (a hover,
    a hold, the goal) gets the whole integral.

    .. pydrake_system::

        name: PositionController
        input_ports:
        - position_velocity
        - position_desired
        - detected_health
        - saturation (with integral action)
        output_ports:
        - force_desired
    """

    def __new__(cls, vehicle: VehicleParams, gains: PositionGains, position_feasible: dict,
                period: float = 0.0):
        # Continuous integral action (period 0) is the subclass with the
        # derivative callback; without continuous state there is none (see
        # ReducedAttitudeController.__new__).
        if cls is PositionController and gains.has_integral and not float(period) > 0:
            cls = _ContinuousIntegralPositionController
        return super().__new__(cls)

    def __init__(self, vehicle: VehicleParams, gains: PositionGains, position_feasible: dict,
                 period: float = 0.0):
        """``position_feasible`` maps a lost-rotor tuple to True/False;
        ``period`` [s] is the controller's sample period (0: continuous)."""
        super().__init__()
        self._vp = vehicle
        self._g = gains
        self._feasible = {tuple(k): bool(v) for k, v in position_feasible.items()}
        self._state = self.DeclareVectorInputPort("position_velocity", 6)
        self._goal = self.DeclareVectorInputPort("position_desired", 3)
        self._health = self.DeclareVectorInputPort("detected_health", 4)
        self._period = float(period)
        self._int_index = None
        self._jerk_index = None
        self._goal_index = None
        self._sat = None
        prereq = {self.all_sources_ticket()}
        if gains.has_integral:
            self._sat = self.DeclareVectorInputPort("saturation", 4)
            if self._period > 0:
                self._int_index = self.DeclareDiscreteState(3)
                # The set-point the integral belongs to [m] (NaN: none yet).
                self._goal_index = self.DeclareDiscreteState(np.full(3, np.nan))
            else:
                self.DeclareContinuousState(3)
        if gains.max_jerk_xy > 0 and self._period > 0:
            # The four-rotor loop's last horizontal demand [m/s^2].
            self._jerk_index = self.DeclareDiscreteState(2)
        if self._int_index is not None or self._jerk_index is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        if self._sat is not None:
            prereq = {self.all_sources_except_input_ports_ticket(),
                      self.input_port_ticket(self._state.get_index()),
                      self.input_port_ticket(self._goal.get_index()),
                      self.input_port_ticket(self._health.get_index())}
        # The demand is read by the output and by the sample's update: once
        # per sample (it depends on what the output depends on).
        self._demand_cache = self.DeclareCacheEntry(
            description="demand",
            value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(()),
                                         calc=self._calc_demand),
            prerequisites_of_calc=prereq)
        self.DeclareVectorOutputPort("force_desired", 3, self._calc,
                                     prerequisites_of_calc=prereq)

    @property
    def has_integral(self) -> bool:
        return self._sat is not None

    def position_feasible(self, failed) -> bool:
        return self._feasible.get(tuple(failed), False)

    def integral(self, context) -> np.ndarray:
        """The integrated position errors (3) [m s] in ``context``."""
        if self._int_index is not None:
            return context.get_discrete_state(self._int_index).get_value()
        if self._sat is not None:
            return context.get_continuous_state_vector().CopyToVector()
        return np.zeros(3)

    def reset_integral(self, context, value=None, setpoint=None) -> None:
        """Set the integral action in ``context`` to ``value`` (3; default
        zero).  Sampled: the integral belongs to ``setpoint`` (3) [m] if
        given (it is kept while that set-point holds), else to none (the
        next sample starts it from zero)."""
        z = np.zeros(3) if value is None else np.asarray(value, dtype=float)
        if self._int_index is not None:
            context.SetDiscreteState(self._int_index, z)
            context.SetDiscreteState(self._goal_index, np.full(3, np.nan) if setpoint is None
                                     else np.asarray(setpoint, dtype=float))
        elif self._sat is not None:
            context.SetContinuousState(z)

    def _demand(self, context):
        """(acceleration [m/s^2] (3), the integral's rate (3) before the
        saturation test, the lost rotors detected, the acceleration sent
        (jerk-limited) (3)); cached in ``context``."""
        return self._demand_cache.Eval(context)

    def _calc_demand(self, context, value):
        value.set_value(self._compute_demand(context))

    def _compute_demand(self, context):
        x = self._state.Eval(context).tolist()
        goal = self._goal.Eval(context).tolist()
        failed = lost_rotors(self._health.Eval(context).tolist())
        z = self.integral(context).tolist() if self._sat is not None else None
        a, rate = demand(self._g, x, goal, z, self._feasible.get(failed, False), failed)
        # The demand sent (jerk-limited): the output and the update read it.
        return a, rate, failed, self._limited(context, a, failed)

    def _integral_rate(self, context, rate=None) -> np.ndarray:
        """d/dt of the integral: the gated errors (``rate``, default from
        the demand), zero while a rotor of the active mixer saturates; held
        at the clamp (no further wind-up)."""
        if rate is None:
            _, rate, _, _ = self._demand(context)
        r = self._gated_rate(context, rate, self.integral(context).tolist())
        return np.zeros(3) if r is None else np.array(r)

    def _gated_rate(self, context, rate, z):
        """The integral's rate (list of 3) from the gated errors ``rate`` and
        the integral ``z`` (list of 3); None when it is zero because nothing
        is integrated or a rotor saturates.  Plain floats: it runs at every
        controller sample."""
        return gated_rate(self._g, rate, z, max(self._sat.Eval(context).tolist()) > 0.5)

    def _update(self, context, discrete_state):
        a, rate, failed, sent = self._demand(context)
        if self._int_index is not None:
            z = context.get_discrete_state(self._int_index).get_value().tolist()
            owner = context.get_discrete_state(self._goal_index).get_value().tolist()
            goal = self._goal.Eval(context).tolist()
            # (read only when something would be integrated: the chain's
            # saturation output is evaluated for nothing otherwise)
            saturated = bool(rate[0] or rate[1] or rate[2]) and \
                max(self._sat.Eval(context).tolist()) > 0.5
            z, owner = integral_step(self._g, self._period, z, owner, goal, rate, saturated)
            discrete_state.set_value(self._int_index, np.array(z))
            discrete_state.set_value(self._goal_index, np.array(owner))
        if self._jerk_index is not None:  # the demand sent
            discrete_state.set_value(self._jerk_index,
                                     np.array(sent[0:2]))

    def _limited(self, context, a, failed):
        """The demand ``a`` [m/s^2] (3), its horizontal part slew-limited to
        ``max_jerk_xy`` while all four rotors fly (the loss can be caught
        from any manoeuvre the loop flies; issue 22)."""
        if self._jerk_index is None:
            return a
        prev = context.get_discrete_state(self._jerk_index).get_value().tolist()
        return sent_demand(self._g, prev, a, failed, self._period)

    def reset_jerk(self, context, value=None) -> None:
        """Set the jerk limiter's last demand (2) [m/s^2] (default zero: a
        steady flight)."""
        if self._jerk_index is not None:
            context.SetDiscreteState(self._jerk_index,
                                     np.zeros(2) if value is None else np.asarray(value, float))

    def _calc(self, context, output):
        output.SetFromVector(np.array(force_of(self._vp, self._demand(context)[3])))


class _ContinuousIntegralPositionController(PositionController):
    """A :class:`PositionController` whose integral action is continuous
    state (``period`` 0): the same law, with the derivative callback that
    state needs (chosen by the base class's ``__new__``)."""

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(self._integral_rate(context))


# The law, written once on columns (control/columns.py): floats for this
# system, arrays of N vehicles for the batched one (batch/position.py).

def horizontal_raw(g: PositionGains, goal, x, speed_limit: float):
    """The unclipped horizontal demand [m/s^2], and the error's length [m].
    The carrot is max_position_error long, or with a finite ``speed_limit``
    at least long enough to command that speed (speed_limit kd/kp: a cruise
    limit above kp/kd max_position_error, 1.02 m/s by default, is reached;
    the default 0.4 m/s is not affected)."""
    ex, ey = goal[0] - x[0], goal[1] - x[1]
    e = C.hypot(ex, ey)
    carrot = g.max_position_error
    if math.isfinite(speed_limit):
        carrot = max(carrot, speed_limit * g.kd_xy / g.kp_xy)
    ex, ey = C.shorten(ex, ey, e, carrot)
    if math.isfinite(speed_limit):
        # Velocity form of the same PD, the commanded speed limited:
        # a = kd (v_des - v), v_des = kp/kd e, |v_des| <= speed_limit.
        vx, vy, _ = C.clip2(g.kp_xy / g.kd_xy * ex, g.kp_xy / g.kd_xy * ey, speed_limit)
        ax, ay = g.kd_xy * (vx - x[3]), g.kd_xy * (vy - x[4])
    else:
        ax = g.kp_xy * ex - g.kd_xy * x[3]
        ay = g.kp_xy * ey - g.kd_xy * x[4]
    return ax, ay, e


def demand(g: PositionGains, x, goal, z, feasible: bool, failed):
    """The position law (35)-(36) before the jerk limit: (acceleration
    demand (ax, ay, az) [m/s^2], the integral's rate [ex, ey, ez] before the
    saturation test) from the filtered position and velocity ``x`` (6), the
    set-point ``goal`` (3) and the integral ``z`` (3, None: no integral
    action).  ``feasible``: the active case holds position; ``failed``: its
    lost rotors (four rotors: () and the cruise-speed limit)."""
    ez = goal[2] - x[2]
    rate = [0.0, 0.0, 0.0]
    if feasible:
        bx = by = bz = 0.0
        if z is not None:
            bx, by, _ = C.clip2(g.ki_xy * z[0], g.ki_xy * z[1], g.max_integral_accel_xy)
            bz = C.clamp(g.ki_z * z[2], -g.max_integral_accel_z, g.max_integral_accel_z)
        # The PD's demand is clipped; the integral (an estimate of the
        # standing force the design model lacks) is added after the clip.
        ax, ay, e = horizontal_raw(g, goal, x, g.cruise_speed if not failed else math.inf)
        ax, ay, clipped_xy = C.clip2(ax, ay, g.max_accel_xy)
        ezc = C.clamp(ez, -g.max_position_error, g.max_position_error)
        az = g.kp_z * ezc - g.kd_z * x[5]
        az = C.clamp(az, -g.max_accel_z, g.max_accel_z) + bz
        ax, ay = ax + bx, ay + by
        if z is not None:
            # Not while the error closes at integral_speed or faster
            # (a transient the PD is already taking out).
            vg = g.integral_speed
            exy, eyy = goal[0] - x[0], goal[1] - x[1]
            if g.ki_xy > 0:
                closing = C.both(exy * x[3] + eyy * x[4] > 0,
                                 x[3] * x[3] + x[4] * x[4] >= vg * vg)
                on = C.both(e < g.integral_radius_xy, C.neither(clipped_xy, closing))
                rate[0], rate[1] = C.select(on, exy, 0.0), C.select(on, eyy, 0.0)
            # The altitude integral ignores the PD's clip, which it
            # bypasses: a heavy vehicle's sag clips the PD, and only the
            # integral can take it out (the rotors' saturation still
            # stops it).
            if g.ki_z > 0:
                on = C.both(abs(ez) < g.integral_radius_z,
                            C.negate(C.both(ez * x[5] > 0, abs(x[5]) >= vg)))
                rate[2] = C.select(on, ez, 0.0)
    else:
        # Hover and land: a speed-limited approach to the desired altitude,
        # and a gentle pull toward the desired landing spot.
        ax = ay = 0.0
        if g.land_accel_xy > 0:
            ax, ay, _ = horizontal_raw(g, goal, x, math.inf)
            ax, ay, _ = C.clip2(ax, ay, g.land_accel_xy)
        vz_des = C.clamp(g.kp_z / g.kd_z * ez, -g.land_speed, g.land_speed)
        az = C.clamp(g.kd_z * (vz_des - x[5]), -g.max_accel_z, g.max_accel_z)
    return (ax, ay, az), rate


def clamped_rate(g: PositionGains, rate, z):
    """The integral's rate ``rate`` (3) with an axis group at its clamp
    stopped from winding further (``z``: the integral (3))."""
    full_xy = C.both(g.ki_xy * C.hypot(z[0], z[1]) >= g.max_integral_accel_xy,
                     rate[0] * z[0] + rate[1] * z[1] > 0)
    full_z = C.both(g.ki_z * abs(z[2]) >= g.max_integral_accel_z, rate[2] * z[2] > 0)
    return [C.select(full_xy, 0.0, rate[0]), C.select(full_xy, 0.0, rate[1]),
            C.select(full_z, 0.0, rate[2])]


def jerk_limited(g: PositionGains, prev, a, period: float):
    """The demand ``a`` (3) [m/s^2] with its horizontal part moved from the
    last one sent, ``prev`` (2), by at most ``max_jerk_xy`` ``period``."""
    ax, ay, az = a
    dx, dy, _ = C.clip2(ax - prev[0], ay - prev[1], g.max_jerk_xy * period)
    return prev[0] + dx, prev[1] + dy, az


def sent_demand(g: PositionGains, prev, a, failed, period: float):
    """The demand sent: ``a`` (3) [m/s^2] jerk-limited from ``prev`` (2)
    while all four rotors fly (``failed`` empty), else ``a`` itself."""
    return a if failed else jerk_limited(g, prev, a, period)


def force_of(vehicle: VehicleParams, a):
    """The desired force F_des = m (a + g e3) [N] in W of a demand ``a`` (3)
    [m/s^2] (``vehicle``: anything with ``mass`` [kg] and ``gravity`` [m/s^2])."""
    m = vehicle.mass
    return [m * a[0], m * a[1], m * (a[2] + vehicle.gravity)]


def gated_rate(g: PositionGains, rate, z, saturated: bool):
    """The sampled integral's rate (3) from the gated errors ``rate`` (3)
    and the integral ``z`` (3); None when nothing is integrated or a rotor
    of the active mixer ``saturated``."""
    if not (rate[0] or rate[1] or rate[2]) or saturated:
        return None
    return clamped_rate(g, rate, z)


def integral_step(g: PositionGains, period: float, z, owner, goal, rate, saturated: bool):
    """One sample of the sampled integral action: (integral (3) [m s], the
    set-point it belongs to (3) [m]), lists, after a sample with integral
    ``z`` belonging to ``owner`` (NaN: none), set-point ``goal`` (3), gated
    errors ``rate`` (3) and rotor saturation ``saturated``.  A new set-point
    starts its integral from zero; otherwise forward Euler over ``period``
    [s] at :func:`gated_rate` (unchanged while that is None)."""
    if goal[0] == owner[0] and goal[1] == owner[1] and goal[2] == owner[2]:  # (NaN: not)
        r = gated_rate(g, rate, z, saturated)
        if r is None:
            return [z[0], z[1], z[2]], [owner[0], owner[1], owner[2]]
        return ([z[0] + period * r[0], z[1] + period * r[1], z[2] + period * r[2]],
                [owner[0], owner[1], owner[2]])
    return [0.0, 0.0, 0.0], [goal[0], goal[1], goal[2]]
