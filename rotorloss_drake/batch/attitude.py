"""N reduced-attitude controllers of one case in one Drake system (same law source)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..control import attitude_controller as law
from ..control.design import CaseDesign
from ..control.params import TransitionParams


class BatchedAttitudeController(LeafSystem):
    """N copies of :class:`~rotorloss_drake.control.attitude_controller.ReducedAttitudeController`
    for one design, its case detected since ``switch_time`` [s] (a fixed
    time: every vehicle of the batch switched then).  The point in force is
    chosen per vehicle (a design with rate points reads each vehicle's yaw
    rate); vehicles on the same point share one matrix product.

    .. pydrake_system::

        name: BatchedAttitudeController
        input_ports:
        - state
        - force_desired
        output_ports:
        - reduced_command

    ``state`` (17 N), ``force_desired`` (3 N) [N], ``reduced_command``
    ((m + 1) N: u then T_des per vehicle); component-major.  The integral
    action (a design with ``Q_integral``) is discrete state advanced every
    ``period`` s by forward Euler.
    """

    def __init__(self, design: CaseDesign, transition: TransitionParams, n: int,
                 period: float, switch_time: float, yaw_desired: float = 0.0):
        super().__init__()
        if not period > 0:
            raise ValueError(f"controller period {period!r} s: a batch flies the sampled-data "
                             "controller only (controller.rate_hz > 0)")
        self.design, self._tp = design, transition
        self.n = int(n)
        self._period = float(period)
        self._switch = float(switch_time)
        self._yaw = float(yaw_desired)
        self._m = design.M.shape[1]
        n = self.n
        self._state = self.DeclareVectorInputPort("state", 17 * n)
        self._force = self.DeclareVectorInputPort("force_desired", 3 * n)
        self._k_int = design.final.K_i.shape[1]
        self._int = None
        if self._k_int:
            self._int = self.DeclareDiscreteState(self._k_int * n)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._integrate)
        self.DeclareVectorOutputPort("reduced_command", (self._m + 1) * n, self._calc)

    def reset(self, context) -> None:
        """The integral action to zero."""
        if self._int is not None:
            context.SetDiscreteState(self._int, np.zeros(self._k_int * self.n))

    def _groups(self, context, x):
        """[(design in force, point, vehicle indices)], vehicles on one point together."""
        t = context.get_time() - self._switch
        d = law.design_in_force(self.design, self._tp, t)
        if not d.rate_points:
            d, pt = law.point_in_force(self.design, d, self._tp, t)
            return [(d, pt, slice(None))]
        groups = {}
        for j, r in enumerate(x[12].tolist()):
            dj, pt = law.point_in_force(self.design, d, self._tp, t, r)
            groups.setdefault(id(pt), (dj, pt, []))[2].append(j)
        return [(dj, pt, np.array(js)) for dj, pt, js in groups.values()]

    def _errors(self, x, f, d, pt, js):
        xs = [v[js] for v in x]
        fs = [v[js] for v in f]
        yaw = self._yaw if 6 in d.state_idx else None
        err, T = law.reduced_error(xs, fs, pt.n_bar.tolist(), pt.w_bar.tolist(), pt.n_z,
                                   d.state_idx, yaw)
        return np.array(err), T

    def _inputs(self, context):
        n = self.n
        x = list(self._state.Eval(context).reshape(17, n))
        f = list(self._force.Eval(context).reshape(3, n))
        z = context.get_discrete_state(self._int).get_value().reshape(self._k_int, n) \
            if self._int is not None else None
        out = np.empty((self._m + 1, n))
        for d, pt, js in self._groups(context, x):
            err, T = self._errors(x, f, d, pt, js)
            zj = z[:, js] if z is not None and pt.K_i.shape[1] == self._k_int else None
            u = law.reduced_inputs(pt, err, T, zj)
            if d is self.design.spinup:
                u = law.spinup_inputs(self.design, u, T)
            out[:-1, js] = u
            out[-1, js] = T
        return out

    def _calc(self, context, output):
        output.SetFromVector(self._inputs(context).ravel())

    def _integrate(self, context, discrete_state):
        n = self.n
        x = list(self._state.Eval(context).reshape(17, n))
        f = list(self._force.Eval(context).reshape(3, n))
        z = context.get_discrete_state(self._int).get_value().reshape(self._k_int, n).copy()
        for d, pt, js in self._groups(context, x):
            if pt.C_int is None:  # spin-up points: hold the integral
                continue
            err, _ = self._errors(x, f, d, pt, js)
            z[:, js] = z[:, js] + self._period * (pt.C_int @ err)
        discrete_state.set_value(self._int, z.ravel())
