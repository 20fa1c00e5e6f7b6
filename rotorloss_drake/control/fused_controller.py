"""The sampled flight controller in one Drake system (issue 23): the
position controller, the detected case's attitude controller and mixer and
the switch, evaluated by one periodic update per sample."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..failure_cases import FailureCase, lost_rotors
from ..params import VehicleParams
from . import attitude_controller as att
from . import compiled_chain
from . import position_controller as pos
from .chain import chain_sample
from .detector import OracleState, decided, oracle_sample, write_sample
from .params import ControllerParams

# The layout of the one input vector (a C++ Multiplexer in the diagram
# gathers it): (name, size), in order.  With a detector system beside it
# (INPUTS), its decision; with the oracle inside (ORACLE_INPUTS), the true
# rotor health it decides on.
_COMMON = (("state", 17), ("position_velocity", 6), ("position_desired", 3), ("yaw_desired", 1))
INPUTS = _COMMON + (("detected_health", 4), ("switch_time", 1))
ORACLE_INPUTS = _COMMON + (("rotor_health", 4),)


def _slices(layout):
    out, at = {}, 0
    for name, n in layout:
        out[name], at = slice(at, at + n), at + n
    return out


_AT, _AT_ORACLE = _slices(INPUTS), _slices(ORACLE_INPUTS)
X, PV, GOAL, HEALTH = _AT["state"], _AT["position_velocity"], _AT["position_desired"], \
    _AT["detected_health"]
YAW, SWITCH = _AT["yaw_desired"].start, _AT["switch_time"].start
TRUE = _AT_ORACLE["rotor_health"]
R = X.start + 12  # the yaw rate r [rad/s] in the state


class FusedController(OracleState, LeafSystem):
    """What :func:`~rotorloss_drake.builders.build_closed_loop` wires as a
    :class:`~.position_controller.PositionController`, one
    :class:`~.attitude_controller.ReducedAttitudeController` and
    :class:`~.mixer.Mixer` per case, a :class:`~.switch.ControllerSwitch`
    and the zero-order holds of the command and the saturation, as one
    system with one periodic update per controller sample.

    The update calls :func:`.chain.chain_sample`, which calls the systems' own law
    functions (:func:`~.position_controller.demand`, ``sent_demand``,
    ``integral_step``; :func:`~.attitude_controller.point_command`;
    :func:`~.mixer.full_thrusts`, ``rotor_speeds``, ``saturation``) on the
    same designs, in the same order, on the values the separate systems
    read at the same sample instant: the flight is the separate systems'
    flight, bit for bit (``tests/unit/test_fused_controller.py`` flies
    both).  What it saves is Python crossings: one input evaluation, one
    update and two state outputs (evaluated in C++) per sample instead of
    the separate systems' output callbacks and updates (docs/control.md,
    section 8).  With ``compiled`` the same function runs compiled by numba
    (:mod:`.compiled_chain`).  With ``oracle`` the oracle detector's rule
    (:func:`~.detector.oracle_sample`, as ``FailureDetector`` calls it through
    :func:`~.detector.oracle_update`) runs in the same update, after the
    chain, as the separate :class:`~.detector.FailureDetector` would at the
    same instant: the chain reads the decision held from the samples
    before, as it reads the separate detector's state.

    .. pydrake_system::

        name: FusedController
        input_ports:
        - inputs
        output_ports:
        - rotor_speed_command
        - saturation
        - detected_health
        - switch_time
        - estimated_health
        - decision_record

    (the last four with ``oracle`` only, as the detector's).  ``inputs`` (32)
    is :data:`INPUTS` stacked: the state the attitude loop
    reads (17: the plant state or its measurement), the filtered position
    and velocity (6) [m, m/s], the set-point (3) [m] and heading (1) [rad],
    the detector's health (4) and switch time (1) [s]; with ``oracle``
    (31) :data:`ORACLE_INPUTS`, the true rotor health (4) in place of the
    last two.  The outputs are
    discrete state, held between samples: the rotor-speed command (4)
    [rad/s] and the saturation (4, 1.0 per clipped rotor) of the last
    sample.  A third state group holds the loop's memory: the position
    integral (3) [m s] and the set-point it belongs to (3) [m] (with
    integral action), the jerk limiter's last demand (2) [m/s^2], and each
    case's attitude integral action.
    """

    def __init__(self, vehicle: VehicleParams, controller: ControllerParams, designs: dict,
                 feasible: dict, compiled: bool = False, oracle=None):
        """``designs``: {lost-rotor tuple: CaseDesign} (() the four-rotor
        one); ``feasible``: {lost-rotor tuple: bool} (position held);
        ``compiled``: the sample by numba from the same source
        (:mod:`.compiled_chain`); ``oracle``: None (a detector system
        decides) or (delay [s], h*): the oracle detector in this system."""
        super().__init__()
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
            active = tuple(bool(np.any(M[i] != 0) or cc[i] != 0) for i in range(4))
            self._mixers[c] = (np.hstack([M, cc[:, None]]), active, vehicle.k_thrust, fmax)
        self._kernel = None
        if compiled:
            self._kernel = compiled_chain.kernel()
            self._kg = compiled_chain.gains_array(controller.position)
            self._kv = compiled_chain.vehicle_array(vehicle)
            self._point_arrays = compiled_chain.point_arrays
            self._points = {}
        self.oracle = oracle is not None
        layout = ORACLE_INPUTS if self.oracle else INPUTS
        self._in = self.DeclareVectorInputPort("inputs", sum(n for _, n in layout))
        self._cmd = self.DeclareDiscreteState(4)
        self._sat = self.DeclareDiscreteState(4)
        # The memory's layout: slices of one state group.
        g, at, init = self._g, 0, []
        self._z = self._owner = self._jerk = None
        if g.has_integral:
            self._z, self._owner = slice(0, 3), slice(3, 6)
            at, init = 6, [0.0] * 3 + [np.nan] * 3
        if g.max_jerk_xy > 0:
            self._jerk = slice(at, at + 2)
            at, init = at + 2, init + [0.0, 0.0]
        # The attitude integral action of each case that has one (held
        # while another case is detected).
        self._att = {}
        for c, d in self.designs.items():
            k = d.final.K_i.shape[1]
            if k:
                self._att[c] = slice(at, at + k)
                at, init = at + k, init + [0.0] * k
        # With the oracle inside, its working state too (read at every
        # sample with the rest, so one state read serves both): the detected
        # health (4), the switch time [s], the health last reported (4) and
        # the time a change was first seen (NaN: none).  The oracle's output
        # groups (OracleState) are written with it, at each decision.
        self._o = None
        if self.oracle:
            self._o = slice(at, at + 10)
            at, init = at + 10, init + [1.0] * 4 + [OracleState.NEVER] + [1.0] * 4 + [np.nan]
        self._mem = self.DeclareDiscreteState(np.array(init + [0.0]))  # (+1: never empty)
        self._mem_init = np.array(init + [0.0])
        self.DeclareStateOutputPort("rotor_speed_command", self._cmd)
        self.DeclareStateOutputPort("saturation", self._sat)
        if self.oracle:
            self._declare_oracle(*oracle)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    # -- what the separate systems' handles offer --------------------------

    @property
    def has_integral(self) -> bool:
        """Whether the position loop has integral action."""
        return self._z is not None

    def position_feasible(self, failed) -> bool:
        return self._feasible.get(tuple(failed), False)

    def _inputs(self, context) -> list:
        return self._in.Eval(context).tolist()

    def _decision(self, context, ul, mem=None):
        """(the detected health (4, a list), the switch time [s]) the chain
        reads: the oracle's held decision (in the memory ``mem``, read from
        ``context`` if None), or the detector's on the inputs ``ul``."""
        if self.oracle:
            o = (self._memory(context) if mem is None else mem)[self._o].tolist()
            return o[0:4], o[4]
        return ul[HEALTH], ul[SWITCH]

    def set_detected(self, context, health, switch_time=OracleState.NEVER):
        """Start with ``health`` already detected (the oracle's
        :meth:`~.detector.OracleState.set_detected`)."""
        if not self.oracle:
            raise RuntimeError("this fused controller reads a detector system's decision "
                               "(built without oracle): set it on that detector")
        super().set_detected(context, health, switch_time)
        m = self._memory(context).copy()
        m[self._o] = (decided(np.asarray(health, dtype=float).tolist(), self.hstar)
                      + [float(switch_time)] + np.asarray(health, dtype=float).tolist()
                      + [np.nan])
        context.SetDiscreteState(self._mem, m)

    def _oracle_sample(self, context, discrete_state, true, mem) -> None:
        """The oracle's rule (:func:`~.detector.oracle_sample`) after the
        chain: into ``mem`` (the memory after the sample) and, at a decision,
        into the oracle's output groups."""
        o = mem[self._o].tolist()
        if true == o[5:9] and o[9] != o[9]:
            return  # nothing changed, nothing pending
        t = context.get_time()
        pending, detection = oracle_sample(t, true, o[5:9], o[9], o[0:4], self.delay,
                                           self.hstar)
        write_sample(context, discrete_state, self._groups, t, true, pending, detection)
        o[9] = pending  # the memory's copy, read by the next sample
        if detection is not None:
            det, switched = detection
            o[0:4], o[5:9] = det, true
            if switched:
                o[4] = t
        mem[self._o] = o

    def _case(self, health) -> tuple:
        case = lost_rotors(health)
        if case not in self.designs:
            known = ", ".join(FailureCase(c).label() for c in self.designs)
            raise RuntimeError(f"no controller for lost rotors {case} in this diagram "
                               f"(it has: {known})")
        return case

    def active_case(self, context) -> tuple:
        """The detected lost rotors, as the switch's (RuntimeError when the
        diagram has no controller for them)."""
        return self._case(self._decision(context, self._inputs(context))[0])

    def _memory(self, context) -> np.ndarray:
        return context.get_discrete_state(self._mem).get_value()

    def integral(self, context) -> np.ndarray:
        """The position loop's integrated errors (3) [m s]."""
        return np.zeros(3) if self._z is None else self._memory(context)[self._z].copy()

    def attitude_integral(self, context, failed) -> np.ndarray:
        """The attitude integral action (k) of the case ``failed`` (empty: none)."""
        i = self._att.get(tuple(failed))
        return np.zeros(0) if i is None else self._memory(context)[i].copy()

    def reset(self, context, z_att=None, z_pos=None, setpoint=None, jerk=None) -> None:
        """Integrals and the jerk limiter's last demand as a fresh flight
        has them (zero, the position integral belonging to no set-point),
        or as given: ``z_att`` {case: (k)}, ``z_pos`` (3) belonging to
        ``setpoint`` (3) [m], ``jerk`` (2) [m/s^2]."""
        m = self._mem_init.copy()
        if self._o is not None:  # the oracle's state is the detector's: kept
            m[self._o] = self._memory(context)[self._o]
        for c, v in (z_att or {}).items():
            if tuple(c) in self._att:
                m[self._att[tuple(c)]] = v
        if self._z is not None:
            if z_pos is not None:
                m[self._z] = z_pos
            if setpoint is not None:
                m[self._owner] = setpoint
        if self._jerk is not None and jerk is not None:
            m[self._jerk] = jerk
        context.SetDiscreteState(self._mem, m)

    def set_attitude_integral(self, context, failed, z) -> None:
        """Set the attitude integral action (k) of the case ``failed``."""
        m = self._memory(context).copy()
        m[self._att[tuple(failed)]] = z
        context.SetDiscreteState(self._mem, m)

    def set_position_integral(self, context, z, setpoint=None) -> None:
        """Set the position integral (3) [m s], belonging to ``setpoint`` (3)
        [m] (None: to none; the next sample starts it from zero)."""
        m = self._memory(context).copy()
        m[self._z] = z
        m[self._owner] = np.nan if setpoint is None else setpoint
        context.SetDiscreteState(self._mem, m)

    def prime(self, context) -> None:
        """Hold in ``context`` what the controller computes in it (its first
        sample's command and saturation; the holds of the separate systems
        start so)."""
        u = self._in.Eval(context)
        cmd, sat, _ = self._sample(context, u, u.tolist())
        context.SetDiscreteState(self._cmd, np.array(cmd))
        context.SetDiscreteState(self._sat, np.array(sat))

    def force_desired(self, context) -> np.ndarray:
        """F_des [N] in W as the position controller outputs it in ``context``."""
        u = self._inputs(context)
        failed = self._case(self._decision(context, u)[0])
        mem = self._memory(context).tolist()
        z = mem[self._z] if self._z is not None else None
        a, _ = pos.demand(self._g, u[PV], u[GOAL], z, self._feasible.get(failed, False),
                          failed)
        if self._jerk is not None:
            a = pos.sent_demand(self._g, mem[self._jerk], a, failed, self._period)
        return np.array(pos.force_of(self._vp, a))

    def point(self, context):
        """The active case's design point in force in ``context`` (as
        :meth:`~.attitude_controller.ReducedAttitudeController.phase`)."""
        u = self._inputs(context)
        health, switch_time = self._decision(context, u)
        d = self.designs[self._case(health)]
        return att.case_point(d, self._tp, context.get_time() - switch_time, u[R])[1]

    # -- the sample ----------------------------------------------------------

    def _sample(self, context, u, ul):
        """(command (4) [rad/s], saturation (4), the memory after the sample)
        on the inputs ``u`` (``ul`` as a list)."""
        mem = self._memory(context)
        health, switch_time = self._decision(context, ul, mem)
        failed = self._case(health)
        d = self.designs[failed]
        di, pt = att.case_point(d, self._tp, context.get_time() - switch_time, ul[R])
        i = self._att.get(failed)  # the case's attitude integral, read by a point that has one
        use = i is not None and pt.K_i.shape[1] == d.final.K_i.shape[1]
        spin = (d.spinup_L, d.spinup_l) if di is d.spinup else None
        if self._kernel is not None:
            return self._compiled(u, health, failed, di, pt, spin, mem, i, use)
        ml = mem.tolist()
        Mc, active, k, fmax = self._mixers[failed]
        z_att = mem[i] if use else None
        cmd, sat, sent, z2, owner2, att_rate = chain_sample(
            self._g, self._vp, self._period, ul[X], ul[PV], ul[GOAL], health, failed,
            self._feasible.get(failed, False),
            ml[self._z] if self._z is not None else None,
            ml[self._owner] if self._z is not None else None,
            ml[self._jerk] if self._jerk is not None else None,
            pt, pt.n_bar.tolist(), pt.w_bar.tolist(), di.state_idx, spin,
            ul[YAW] if 6 in di.state_idx else None, z_att, pt.C_int, Mc, active, k, fmax)
        return cmd, sat, self._next_memory(mem, i, att_rate, z2, owner2, sent)

    def _next_memory(self, mem, i, att_rate, z2, owner2, sent):
        new = mem.copy()
        if i is not None and att_rate is not None:
            new[i] = mem[i] + self._period * att_rate
        if z2 is not None:
            new[self._z], new[self._owner] = z2, owner2
        if self._jerk is not None:
            new[self._jerk] = sent[0:2]
        return new

    def _compiled(self, u, health, failed, di, pt, spin, mem, i, use):
        """:meth:`_sample` by the compiled ``chain_sample``."""
        f = self._points.get(id(pt))
        if f is None or f[0] is not pt:
            if len(self._points) > 64:  # scheduled points are made per sample
                self._points.clear()
            f = (pt, self._point_arrays(pt),
                 np.ascontiguousarray(pt.n_bar, dtype=float),
                 np.ascontiguousarray(pt.w_bar, dtype=float), tuple(di.state_idx),
                 None if pt.C_int is None else np.ascontiguousarray(pt.C_int, dtype=float))
            self._points[id(pt)] = f
        _, fields, n_bar, w_bar, idx, C_int = f
        Mc, active, k, fmax = self._mixers[failed]
        z = self._z
        cmd, sat, sent, z2, owner2, att_rate = self._kernel(
            self._kg, self._kv, self._period, u[X], u[PV], u[GOAL],
            np.array(health) if self.oracle else u[HEALTH], failed,
            self._feasible.get(failed, False), None if z is None else mem[z],
            None if z is None else mem[self._owner],
            None if self._jerk is None else mem[self._jerk],
            *fields, n_bar, w_bar, idx, spin, float(u[YAW]) if 6 in idx else None,
            mem[i] if use else None, C_int, Mc, active, k, fmax)
        return cmd, sat, self._next_memory(mem, i, att_rate, z2, owner2, sent)

    def _update(self, context, discrete_state):
        u = self._in.Eval(context)
        ul = u.tolist()
        cmd, sat, mem = self._sample(context, u, ul)
        discrete_state.set_value(self._cmd, np.array(cmd))
        discrete_state.set_value(self._sat, np.array(sat))
        if self.oracle:  # after the chain, which read the decision held before
            self._oracle_sample(context, discrete_state, ul[TRUE], mem)
        discrete_state.set_value(self._mem, mem)
