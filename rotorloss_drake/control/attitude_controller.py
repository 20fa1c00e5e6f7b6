"""Reduced-attitude LQR (paper section VI.C) for one failure case, or the
nominal four-rotor attitude controller."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from .. import dynamics
from ..failure_cases import lost_rotors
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
    """

    def __init__(self, design: CaseDesign, transition: TransitionParams):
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
        if self._k_int:
            self._health_in = self.DeclareVectorInputPort("detected_health", 4)
            self.DeclareContinuousState(self._k_int)
        self.DeclareVectorOutputPort("reduced_command", m + 1, self._calc)

    @property
    def has_integral(self) -> bool:
        return self._k_int > 0

    def DoCalcTimeDerivatives(self, context, derivatives):
        if not self._k_int:
            return
        h = self._health_in.Eval(context).tolist()
        if lost_rotors(h) != self.design.case.failed:
            derivatives.get_mutable_vector().SetFromVector(np.zeros(self._k_int))
            return
        d, pt = self.phase(context)
        if pt.C_int is None:  # spin-up points: hold the integral
            derivatives.get_mutable_vector().SetFromVector(np.zeros(self._k_int))
            return
        err = self._error(context, d, pt)[0]
        derivatives.get_mutable_vector().SetFromVector(pt.C_int @ err)

    def lam_at(self, t_since_switch: float):
        """The scheduled lambda at a time since the switch [s] (None if unscheduled)."""
        d = self.design
        if not d.scheduled:
            return None
        tp = self._tp
        lo, hi = d.points[0].lam, d.points[-1].lam
        t0 = tp.hold_time if d.spinup is not None else 0.0
        s = (t_since_switch - t0) / max(tp.ramp_time, 1e-9)
        return lo + (hi - lo) * min(1.0, max(0.0, s))

    def phase(self, context):
        """(design, point) in force now: the spin-up design or the schedule."""
        t = context.get_time() - self._switch.Eval(context)[0]
        d = self.design
        if d.spinup is not None and t < self._tp.hold_time:
            d = d.spinup
        if d.rate_points:
            return d, d.at_rate(self._state.Eval(context)[12])
        return d, d.at(self.lam_at(t))

    def _calc(self, context, output):
        d, pt = self.phase(context)
        u, T = self._law(context, d, pt)
        if d is not self.design:  # spin-up: map into this case's inputs
            u = self.design.spinup_L @ u + self.design.spinup_l * T
        output.SetFromVector(np.append(u, T))

    def _law(self, context, d, pt):
        err, T = self._error(context, d, pt)
        u = pt.u_rel * T - pt.K @ err
        if self._k_int and pt.K_i.shape[1] == self._k_int:
            u = u - pt.K_i @ context.get_continuous_state_vector().CopyToVector()
        return u, T

    def _error(self, context, d, pt):
        """(reduced-state error x - x_bar, T_des [N])."""
        x = self._state.Eval(context).tolist()
        F = self._force.Eval(context).tolist()
        Fn = math.sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2])
        nd = [F[0] / Fn, F[1] / Fn, F[2] / Fn]
        R = dynamics.rotation_matrix(x[6:10])
        n = [R[0][j] * nd[0] + R[1][j] * nd[1] + R[2][j] * nd[2] for j in range(3)]
        full = [n[0] - pt.n_bar[0], n[1] - pt.n_bar[1], n[2] - pt.n_bar[2],
                x[10] - pt.w_bar[0], x[11] - pt.w_bar[1], x[12] - pt.w_bar[2], 0.0]
        if 6 in d.state_idx:
            yaw = math.atan2(R[1][0], R[0][0]) - self._yaw_in.Eval(context)[0]
            full[6] = math.atan2(math.sin(yaw), math.cos(yaw))
        err = np.array([full[i] for i in d.state_idx])
        return err, Fn / pt.n_z
