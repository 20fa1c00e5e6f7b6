"""The sampled flight controller in one Drake system (issue 23): the
position controller, the detected case's attitude controller and mixer and
the switch, evaluated by one periodic update per sample."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..failure_cases import FailureCase, lost_rotors
from ..params import VehicleParams
from . import attitude_controller as att
from . import mixer as mix
from . import position_controller as pos
from .params import ControllerParams


class FusedController(LeafSystem):
    """What :func:`~rotorloss_drake.builders.build_closed_loop` wires as a
    :class:`~.position_controller.PositionController`, one
    :class:`~.attitude_controller.ReducedAttitudeController` and
    :class:`~.mixer.Mixer` per case, a :class:`~.switch.ControllerSwitch`
    and the zero-order holds of the command and the saturation, as one
    system with one periodic update per controller sample.

    The update calls the systems' own law functions
    (:func:`~.position_controller.demand`, ``sent_demand``,
    ``integral_step``; :func:`~.attitude_controller.case_command`;
    :func:`~.mixer.full_thrusts`, ``rotor_speeds``, ``saturation``), on the
    same designs, in the same order, on the values the separate systems
    read at the same sample instant: the flight is the separate systems'
    flight (``tests/unit/test_fused_controller.py`` flies both).  What it
    saves is Python crossings: a sample costs one update instead of the
    separate systems' output callbacks and updates (docs/control.md,
    section 8).

    .. pydrake_system::

        name: FusedController
        input_ports:
        - state
        - position_velocity
        - position_desired
        - yaw_desired
        - detected_health
        - switch_time
        output_ports:
        - rotor_speed_command
        - saturation

    ``state`` (17) is what the attitude controllers read (the plant state or
    its measurement), ``position_velocity`` (6) the filtered position and
    velocity [m, m/s], ``position_desired`` (3) [m] and ``yaw_desired`` (1)
    [rad] the set-point, ``detected_health`` (4) and ``switch_time`` (1) [s]
    the detector's.  The outputs are discrete state, held between samples:
    the rotor-speed command (4) [rad/s] and the saturation (4, 1.0 per
    clipped rotor) of the last sample.
    """

    def __init__(self, vehicle: VehicleParams, controller: ControllerParams, designs: dict,
                 feasible: dict, compiled: bool = False):
        """``designs``: {lost-rotor tuple: CaseDesign} (() the four-rotor
        one); ``feasible``: {lost-rotor tuple: bool} (position held);
        ``compiled``: the sample by numba from the same source
        (:mod:`.compiled_chain`)."""
        super().__init__()
        self._kernel = None
        if compiled:
            from . import compiled_chain
            self._kernel = compiled_chain.kernel()
            self._kg = compiled_chain.gains_array(controller.position)
            self._kv = compiled_chain.vehicle_array(vehicle)
            self._point_arrays = compiled_chain.point_arrays
            self._points = {}
        period = controller.period
        if not period > 0:
            raise ValueError(f"controller.rate_hz = {controller.rate_hz!r}: the fused controller "
                             "is the sampled-data controller only (rate_hz > 0)")
        self._vp, self._g, self._tp = vehicle, controller.position, controller.transition
        self._period = float(period)
        self.designs = dict(designs)
        self._feasible = {tuple(k): bool(v) for k, v in feasible.items()}
        fmax = vehicle.k_thrust * vehicle.max_rotor_speed ** 2
        self._mixers = {}
        for c, d in self.designs.items():
            M, cc = np.asarray(d.M, dtype=float), np.asarray(d.c, dtype=float)
            active = [bool(np.any(M[i] != 0) or cc[i] != 0) for i in range(4)]
            self._mixers[c] = (np.hstack([M, cc[:, None]]), active, vehicle.k_thrust, fmax)
        self._x = self.DeclareVectorInputPort("state", 17)
        self._pv = self.DeclareVectorInputPort("position_velocity", 6)
        self._goal = self.DeclareVectorInputPort("position_desired", 3)
        self._yaw = self.DeclareVectorInputPort("yaw_desired", 1)
        self._health = self.DeclareVectorInputPort("detected_health", 4)
        self._switch = self.DeclareVectorInputPort("switch_time", 1)
        self._cmd = self.DeclareDiscreteState(4)
        self._sat = self.DeclareDiscreteState(4)
        g = self._g
        self._int = self._owner = self._jerk = None
        if g.has_integral:
            self._int = self.DeclareDiscreteState(3)
            self._owner = self.DeclareDiscreteState(np.full(3, np.nan))
        if g.max_jerk_xy > 0:
            self._jerk = self.DeclareDiscreteState(2)
        # The attitude integral action of each case that has one (held
        # while another case is detected).
        self._att_int = {c: self.DeclareDiscreteState(d.final.K_i.shape[1])
                         for c, d in self.designs.items() if d.final.K_i.shape[1]}
        self.DeclareStateOutputPort("rotor_speed_command", self._cmd)
        self.DeclareStateOutputPort("saturation", self._sat)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    # -- what the separate systems' handles offer --------------------------

    @property
    def has_integral(self) -> bool:
        """Whether the position loop has integral action."""
        return self._int is not None

    def position_feasible(self, failed) -> bool:
        return self._feasible.get(tuple(failed), False)

    def active_case(self, context) -> tuple:
        """The detected lost rotors, as the switch's (RuntimeError when the
        diagram has no controller for them)."""
        case = lost_rotors(self._health.Eval(context).tolist())
        if case not in self.designs:
            known = ", ".join(FailureCase(c).label() for c in self.designs)
            raise RuntimeError(f"no controller for lost rotors {case} in this diagram "
                               f"(it has: {known})")
        return case

    def integral(self, context) -> np.ndarray:
        """The position loop's integrated errors (3) [m s]."""
        if self._int is None:
            return np.zeros(3)
        return context.get_discrete_state(self._int).get_value()

    def attitude_integral(self, context, failed) -> np.ndarray:
        """The attitude integral action (k) of the case ``failed`` (empty: none)."""
        i = self._att_int.get(tuple(failed))
        return np.zeros(0) if i is None else context.get_discrete_state(i).get_value()

    def reset(self, context, z_att=None, z_pos=None, setpoint=None, jerk=None) -> None:
        """Integrals and the jerk limiter's last demand as a fresh flight
        has them (zero, the position integral belonging to no set-point),
        or as given: ``z_att`` {case: (k)}, ``z_pos`` (3) belonging to
        ``setpoint`` (3) [m], ``jerk`` (2) [m/s^2]."""
        z_att = z_att or {}
        for c, i in self._att_int.items():
            k = self.designs[c].final.K_i.shape[1]
            context.SetDiscreteState(i, np.asarray(z_att.get(c, np.zeros(k)), dtype=float))
        if self._int is not None:
            context.SetDiscreteState(self._int, np.zeros(3) if z_pos is None
                                     else np.asarray(z_pos, dtype=float))
            context.SetDiscreteState(self._owner, np.full(3, np.nan) if setpoint is None
                                     else np.asarray(setpoint, dtype=float))
        if self._jerk is not None:
            context.SetDiscreteState(self._jerk, np.zeros(2) if jerk is None
                                     else np.asarray(jerk, dtype=float))

    def prime(self, context) -> None:
        """Hold in ``context`` what the controller computes in it (its first
        sample's command and saturation; the holds of the separate systems
        start so)."""
        cmd, sat, _ = self._sample(context)
        context.SetDiscreteState(self._cmd, np.array(cmd))
        context.SetDiscreteState(self._sat, np.array(sat))

    def force_desired(self, context) -> np.ndarray:
        """F_des [N] in W as the position controller outputs it in ``context``."""
        return np.array(self._force(context)[0])

    def point(self, context):
        """The active case's design point in force in ``context`` (as
        :meth:`~.attitude_controller.ReducedAttitudeController.phase`)."""
        d = self.designs[self.active_case(context)]
        t = context.get_time() - self._switch.Eval(context)[0]
        di = att.design_in_force(d, self._tp, t)
        r = self._x.Eval(context)[12] if di.rate_points else None
        return att.point_in_force(d, di, self._tp, t, r)[1]

    # -- the sample ----------------------------------------------------------

    def _force(self, context):
        """(F_des (3) [N], the detected case): the position controller's output."""
        failed = self.active_case(context)
        pv = self._pv.Eval(context).tolist()
        goal = self._goal.Eval(context).tolist()
        z = self.integral(context).tolist() if self._int is not None else None
        a, _ = pos.demand(self._g, pv, goal, z, self._feasible.get(failed, False), failed)
        if self._jerk is not None:
            prev = context.get_discrete_state(self._jerk).get_value().tolist()
            a = pos.sent_demand(self._g, prev, a, failed, self._period)
        return pos.force_of(self._vp, a), failed

    def _sample(self, context):
        """(command (4) [rad/s], saturation (4), {state index: next value})."""
        failed = self.active_case(context)
        d = self.designs[failed]
        x = self._x.Eval(context).tolist()
        t = context.get_time() - self._switch.Eval(context)[0]
        di, pt = att.case_point(d, self._tp, t, x[12])
        i = self._att_int.get(failed)
        z_att = None
        if i is not None and pt.K_i.shape[1] == d.final.K_i.shape[1]:
            z_att = context.get_discrete_state(i).get_value()
        spin = (d.spinup_L, d.spinup_l) if di is d.spinup else None
        ds = context.get_discrete_state
        z = ds(self._int).get_value().tolist() if self._int is not None else None
        owner = ds(self._owner).get_value().tolist() if self._int is not None else None
        jerk = ds(self._jerk).get_value().tolist() if self._jerk is not None else None
        Mc, active, k, fmax = self._mixers[failed]
        if self._kernel is not None:
            return self._compiled(context, failed, d, di, pt, x, z_att, spin, z, owner, jerk, i)
        cmd, sat, sent, z2, owner2, att_rate = chain_sample(
            self._g, self._vp, self._period, x, self._pv.Eval(context).tolist(),
            self._goal.Eval(context).tolist(), self._health.Eval(context).tolist(), failed,
            self._feasible.get(failed, False), z, owner, jerk,
            pt, pt.n_bar.tolist(), pt.w_bar.tolist(), di.state_idx, spin,
            self._yaw.Eval(context)[0] if 6 in di.state_idx else None, z_att, pt.C_int,
            Mc, active, k, fmax)
        nxt = {}
        if i is not None and att_rate is not None:
            nxt[i] = context.get_discrete_state(i).get_value() + self._period * att_rate
        if z2 is not None:
            nxt[self._int], nxt[self._owner] = np.array(z2), np.array(owner2)
        if jerk is not None:
            nxt[self._jerk] = np.array(sent[0:2])
        return cmd, sat, nxt

    def _compiled(self, context, failed, d, di, pt, x, z_att, spin, z, owner, jerk, i):
        """:meth:`_sample` by the compiled ``chain_sample``."""
        key = id(pt)
        f = self._points.get(key)
        if f is None or f[0] is not pt:
            if len(self._points) > 64:  # scheduled points are made per sample
                self._points.clear()
            f = (pt, self._point_arrays(pt),
                 np.ascontiguousarray(pt.n_bar, dtype=float),
                 np.ascontiguousarray(pt.w_bar, dtype=float), tuple(di.state_idx),
                 None if pt.C_int is None else np.ascontiguousarray(pt.C_int, dtype=float))
            self._points[key] = f
        _, fields, n_bar, w_bar, idx, C_int = f
        Mc, active, k, fmax = self._mixers[failed]
        arr = np.array
        cmd, sat, sent, z2, owner2, att_rate = self._kernel(
            self._kg, self._kv, self._period, arr(x), self._pv.Eval(context),
            self._goal.Eval(context), self._health.Eval(context), failed,
            self._feasible.get(failed, False), None if z is None else arr(z),
            None if owner is None else arr(owner), None if jerk is None else arr(jerk),
            *fields, n_bar, w_bar, idx, spin,
            float(self._yaw.Eval(context)[0]) if 6 in di.state_idx else None,
            z_att, C_int, Mc, tuple(active), k, fmax)
        nxt = {}
        if i is not None and att_rate is not None:
            nxt[i] = context.get_discrete_state(i).get_value() + self._period * att_rate
        if z2 is not None:
            nxt[self._int], nxt[self._owner] = arr(z2), arr(owner2)
        if jerk is not None:
            nxt[self._jerk] = arr(sent[0:2])
        return cmd, sat, nxt

    def _update(self, context, discrete_state):
        cmd, sat, nxt = self._sample(context)
        discrete_state.set_value(self._cmd, np.array(cmd))
        discrete_state.set_value(self._sat, np.array(sat))
        for i, v in nxt.items():
            discrete_state.set_value(i, v)


def chain_sample(g, vehicle, period, x, pv, goal, health, failed, feasible, z, owner, jerk,
                 pt, n_bar, w_bar, state_idx, spin, yaw, z_att, C_int, Mc, active, k, fmax):
    """One sample of the sampled flight controller, by the systems' own law
    functions in the separate systems' order: (rotor-speed command (4)
    [rad/s], saturation (4), the demand sent (3) [m/s^2], the position
    integral and its set-point after the sample (None without integral
    action), the attitude integral's rate or None).

    ``x`` (17) the state the attitude loop reads, ``pv`` (6) the filtered
    position/velocity, ``goal`` (3) [m], ``health`` (4) the detected health
    and ``failed`` its lost rotors (``feasible``: they hold position);
    ``z``/``owner`` (3 each) the position integral and its set-point, or
    None; ``jerk`` (2) the last demand sent, or None; ``pt``, ``n_bar``,
    ``w_bar``, ``state_idx``, ``spin``, ``yaw``, ``z_att``, ``C_int`` the
    attitude point in force (:func:`~.attitude_controller.point_command`);
    ``Mc`` (4, m + 1), ``active`` (4), ``k``, ``fmax`` the case's mixer.
    Plain Python on lists here; numba compiles the same function
    (:mod:`.compiled_chain`)."""
    a, rate = pos.demand(g, pv, goal, z, feasible, failed)
    if jerk is not None:
        a = pos.sent_demand(g, jerk, a, failed, period)
    f = pos.force_of(vehicle, a)
    u, T, att_rate = att.point_command(pt, n_bar, w_bar, state_idx, spin, x, f, yaw, z_att,
                                       C_int)
    th = Mc @ np.append(u, T)
    full = mix.full_thrusts([th[0], th[1], th[2], th[3]], health)
    cmd = mix.rotor_speeds(full, active, k, fmax)
    sat = mix.saturation(full, active, fmax)
    if z is None:
        return cmd, sat, a, None, None, att_rate
    z2, owner2 = pos.integral_step(g, period, z, owner, goal, rate, max(sat) > 0.5)
    return cmd, sat, a, z2, owner2, att_rate
