"""Reduced-attitude LQR (paper section VI.C) for one failure case, or the
nominal four-rotor attitude controller."""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from .. import dynamics
from ..failure_cases import lost_rotors
from . import columns as C
from .design import CaseDesign
from .params import TransitionParams


class ReducedAttitudeController(LeafSystem):
    """u = u_bar T_des - K (x - x_bar) on the reduced state of one case.

    The reduced attitude ``n`` is the desired thrust direction
    ``n_des = F_des / |F_des|`` (world) seen in the body frame, ``R_WB^T n_des``;
    x collects (n_x, n_y, [yaw], p, q, [r]) as the case's design says.  The
    desired total thrust is ``T_des = |F_des| / n_z_bar``.

    For one lost rotor the gains and the equilibrium are scheduled on lambda
    (see :class:`TransitionParams`): lambda_start for ``hold_time`` after the
    switch, then a linear ramp to the final lambda over ``ramp_time``.

    .. pydrake_system::

        name: ReducedAttitudeController
        input_ports:
        - state
        - force_desired
        - switch_time
        - yaw_desired (four-rotor controller only)
        output_ports:
        - reduced_command

    ``reduced_command`` (m + 1): the reduced inputs u [N] followed by T_des
    [N], one port so that the mixer reads both with one evaluation.

    With ``period`` > 0 (the sampled-data controller) the integral action
    is discrete state, advanced by forward Euler every ``period`` seconds;
    with 0 it is continuous state.  The law itself is memoryless: the
    diagram's zero-order hold samples it (builders.py).
    """

    def __new__(cls, design: CaseDesign, transition: TransitionParams, period: float = 0.0):
        # Only a controller with continuous state gives Drake a derivative
        # callback: pydrake calls a Python DoCalcTimeDerivatives at every
        # integrator stage of every system whose class defines one, state
        # or none (22 calls per sample with the residual detector's eleven
        # controllers).  Continuous integral action (period 0) is the subclass.
        if (cls is ReducedAttitudeController and not float(period) > 0
                and design.final.K_i.shape[1]):
            cls = _ContinuousIntegralAttitudeController
        return super().__new__(cls)

    def __init__(self, design: CaseDesign, transition: TransitionParams, period: float = 0.0):
        super().__init__()
        self.design = design
        self._tp = transition
        m = design.M.shape[1]
        self._state = self.DeclareVectorInputPort("state", 17)
        self._force = self.DeclareVectorInputPort("force_desired", 3)
        self._switch = self.DeclareVectorInputPort("switch_time", 1)
        # The four-rotor controller also tracks a heading [rad].
        self._yaw_in = (self.DeclareVectorInputPort("yaw_desired", 1)
                        if 6 in design.state_idx else None)
        # Integral action: continuous state, the integral of the first k
        # reduced-state errors, integrated only while this case is detected.
        self._k_int = design.final.K_i.shape[1]
        self._health_in = None
        self._period = float(period)
        self._int_index = None
        if self._k_int:
            self._health_in = self.DeclareVectorInputPort("detected_health", 4)
            if self._period > 0:
                self._int_index = self.DeclareDiscreteState(self._k_int)
                self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._integrate)
            else:
                self.DeclareContinuousState(self._k_int)
        self.DeclareVectorOutputPort("reduced_command", m + 1, self._calc)

    @property
    def has_integral(self) -> bool:
        return self._k_int > 0

    def _integral_rate(self, context) -> np.ndarray:
        """d/dt of the integral action: the integrated errors while this
        case is detected and its point has integral action, else zero."""
        rate = self._active_rate(context)
        return np.zeros(self._k_int) if rate is None else rate

    def _active_rate(self, context):
        """The integrated errors, or None while the integral is held (this
        case not detected, or a spin-up point without integral action)."""
        h = self._health_in.Eval(context).tolist()
        if lost_rotors(h) != self.design.case.failed:
            return None
        return self._sample(context)[2]

    def _integrate(self, context, discrete_state):
        # A held integral is left as it is (Drake starts the update from
        # the current discrete state): the residual detector's diagram
        # holds two integral controllers, at most one of them detected.
        rate = self._active_rate(context)
        if rate is None:
            return EventStatus.DidNothing()
        z = context.get_discrete_state(self._int_index).get_value()
        discrete_state.set_value(self._int_index, z + self._period * rate)
        return EventStatus.Succeeded()

    def integral(self, context) -> np.ndarray:
        """The integral action's state (k) in ``context``."""
        if self._int_index is not None:
            return context.get_discrete_state(self._int_index).get_value()
        return context.get_continuous_state_vector().CopyToVector()

    def reset_integral(self, context, value=None) -> None:
        """Set the integral action in ``context`` to ``value`` (k; default zero)."""
        z = np.zeros(self._k_int) if value is None else np.asarray(value, dtype=float)
        if self._int_index is not None:
            context.SetDiscreteState(self._int_index, z)
        elif self._k_int:
            context.SetContinuousState(z)

    def lam_at(self, t_since_switch: float):
        """The scheduled lambda at a time since the switch [s] (None if unscheduled)."""
        return scheduled_lambda(self.design, self._tp, t_since_switch)

    def phase(self, context):
        """(design, point) in force now: the spin-up design or the schedule."""
        t = context.get_time() - self._switch.Eval(context)[0]
        d = design_in_force(self.design, self._tp, t)
        r = self._state.Eval(context)[12] if d.rate_points else None
        return point_in_force(self.design, d, self._tp, t, r)

    def _calc(self, context, output):
        u, T, _ = self._sample(context)
        v = output.get_mutable_value()
        v[:-1] = u
        v[-1] = T

    def _sample(self, context):
        """:func:`case_command` in ``context``: (u, T_des, the integral's rate or None)."""
        yaw = self._yaw_in.Eval(context)[0] if self._yaw_in is not None else None
        z = self.integral(context) if self._k_int else None
        return case_command(self.design, self._tp,
                            context.get_time() - self._switch.Eval(context)[0],
                            self._state.Eval(context).tolist(),
                            self._force.Eval(context).tolist(), yaw, z)


class _ContinuousIntegralAttitudeController(ReducedAttitudeController):
    """A :class:`ReducedAttitudeController` whose integral action is
    continuous state (``period`` 0): the same law, with the derivative
    callback that state needs (chosen by the base class's ``__new__``)."""

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(self._integral_rate(context))


def scheduled_lambda(design, transition: TransitionParams, t_since_switch: float):
    """The scheduled lambda of ``design`` at a time since the switch [s]
    (None if unscheduled): lambda_start for ``hold_time`` after the switch
    (with a spin-up design), then a linear ramp over ``ramp_time``; per
    column for an array of times."""
    if not design.scheduled:
        return None
    lo, hi = design.points[0].lam, design.points[-1].lam
    t0 = transition.hold_time if design.spinup is not None else 0.0
    s = (t_since_switch - t0) / max(transition.ramp_time, 1e-9)
    return lo + (hi - lo) * C.clamp(s, 0.0, 1.0)


def design_in_force(design, transition: TransitionParams, t_since_switch: float):
    """The spin-up design for ``hold_time`` after the switch, else ``design``."""
    if design.spinup is not None and t_since_switch < transition.hold_time:
        return design.spinup
    return design


def point_in_force(design, d, transition: TransitionParams, t_since_switch: float, r=None):
    """(design, point) in force, ``d`` being :func:`design_in_force` of
    ``design``: by the measured yaw rate ``r`` [rad/s] for a design with
    rate points (two adjacent: the mirrored member spinning the way the
    body does), else at ``design``'s scheduled lambda."""
    if d.rate_points:
        if d.mirror is not None and r * d.final.w_bar[2] < 0:
            d = d.mirror
        return d, d.at_rate(r)
    return d, d.at(scheduled_lambda(design, transition, t_since_switch))


# The law, written once on columns (control/columns.py): floats for this
# system, arrays of N vehicles for the batched one (batch/attitude.py).

def reduced_error(x, f, n_bar, w_bar, n_z, state_idx, yaw_desired=None):
    """The reduced-state error x - x_bar (list, in ``state_idx`` order) and
    T_des = |F_des| / n_z [N] of the state ``x`` (17) and the desired force
    ``f`` (3) [N] in W, about a point of thrust direction ``n_bar`` and
    rates ``w_bar`` (3 each, in B); the yaw error [rad] wrapped to (-pi, pi]
    when the point has a heading (index 6) and ``yaw_desired`` is given."""
    f0, f1, f2 = f
    Fn = C.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    r0, r1, r2 = dynamics.rotation_matrix(x[6:10])
    full = [(r0[0] * f0 + r1[0] * f1 + r2[0] * f2) / Fn - n_bar[0],
            (r0[1] * f0 + r1[1] * f1 + r2[1] * f2) / Fn - n_bar[1],
            (r0[2] * f0 + r1[2] * f1 + r2[2] * f2) / Fn - n_bar[2],
            x[10] - w_bar[0], x[11] - w_bar[1], x[12] - w_bar[2], 0.0]
    if yaw_desired is not None and 6 in state_idx:
        yaw = C.atan2(r1[0], r0[0]) - yaw_desired
        full[6] = C.atan2(C.sin(yaw), C.cos(yaw))
    return [full[i] for i in state_idx], Fn / n_z


def case_command(design, transition: TransitionParams, t_since_switch: float, x, f,
                 yaw_desired=None, z=None):
    """One sample of a case's attitude law: (reduced inputs u [N] in
    ``design``'s inputs, T_des [N], the integral action's rate (k) or None
    while it is held) from the state ``x`` (17, list), the desired force
    ``f`` (3, list) [N] in W and the time since the switch [s]; the point in
    force by :func:`point_in_force`; ``yaw_desired`` [rad] for a point with
    a heading; ``z`` the integral action (k) or None."""
    d, pt = case_point(design, transition, t_since_switch, x[12])
    spin = (design.spinup_L, design.spinup_l) if d is design.spinup else None
    return point_command(pt, pt.n_bar.tolist(), pt.w_bar.tolist(), d.state_idx, spin, x, f,
                         yaw_desired if 6 in d.state_idx else None,
                         z if z is not None and pt.K_i.shape[1] == len(z) else None,
                         pt.C_int)


def case_point(design, transition: TransitionParams, t_since_switch: float, r: float):
    """(design, point) in force ``t_since_switch`` [s] after the switch at
    the measured yaw rate ``r`` [rad/s] (:func:`design_in_force`,
    :func:`point_in_force`)."""
    d = design_in_force(design, transition, t_since_switch)
    return point_in_force(design, d, transition, t_since_switch, r if d.rate_points else None)


def point_command(pt, n_bar, w_bar, state_idx, spin, x, f, yaw_desired, z, C_int):
    """The attitude law at one design point ``pt`` (fields ``u_rel``, ``K``,
    ``K_i``, ``n_z``; its ``n_bar``, ``w_bar`` given (3 each)) over the
    reduced states ``state_idx``: (u [N], T_des [N], ``C_int`` times the error (the
    integral's rate) or None without ``C_int``); ``spin`` None, or the
    spin-up map (L, l) into the case's inputs; ``z`` the integral action or
    None.  Numba compiles this function as it stands (compiled_chain)."""
    err, T = reduced_error(x, f, n_bar, w_bar, pt.n_z, state_idx, yaw_desired)
    err = np.array(err)
    u = reduced_inputs(pt, err, T, z)
    if spin is not None:  # spin-up: map into this case's inputs
        u = spinup_map(spin[0], spin[1], u, T)
    if C_int is None:
        return u, T, None
    return u, T, C_int @ err


def reduced_inputs(pt, err, T, z=None):
    """u = u_bar T_des - K (x - x_bar) [- K_i z] [N]: ``err`` (k) or (k, N),
    ``T`` a column, ``z`` the integral action (or None); the point's
    fields may be stacked per column (:meth:`CaseDesign.at_columns`)."""
    u = C.scale(pt.u_rel, T) - C.matvec(pt.K, err)
    if z is not None:
        u = u - C.matvec(pt.K_i, z)
    return u


def spinup_inputs(design, u, T):
    """The spin-up design's inputs ``u`` mapped into ``design``'s:
    L u + l T_des."""
    return spinup_map(design.spinup_L, design.spinup_l, u, T)


def spinup_map(L, l, u, T):
    """L u + l T_des: spin-up inputs ``u`` into a case's (``L`` (m, m'), ``l`` (m,))."""
    return C.matvec(L, u) + C.scale(l, T)
