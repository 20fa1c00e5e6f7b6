"""N reduced-attitude controllers of one case in one Drake system (same law source)."""

from typing import Optional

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
    ``period`` s by forward Euler.  Built with ``switch_time=None`` (each
    vehicle switching at its own time, :mod:`.flights`), it also has the
    input ports ``switch_time`` (N) [s] and, with integral action,
    ``detected_health`` (4 N).
    """

    def __init__(self, design: CaseDesign, transition: TransitionParams, n: int,
                 period: float, switch_time: Optional[float] = 0.0, yaw_desired: float = 0.0):
        """``switch_time`` [s]: when every vehicle switched to this case; None:
        each vehicle's own, from the ``switch_time`` input (N) [s], and its
        integral action advances only while the ``detected_health`` input
        (4 N) is this case (as the single controller's)."""
        super().__init__()
        if not period > 0:
            raise ValueError(f"controller period {period!r} s: a batch flies the sampled-data "
                             "controller only (controller.rate_hz > 0)")
        self.design, self._tp = design, transition
        self.n = int(n)
        self._period = float(period)
        self._switch = None if switch_time is None else float(switch_time)
        # The four-rotor heading [rad]: one for all, or (N,) one per vehicle.
        self._yaw = np.asarray(yaw_desired, float).reshape(-1) if np.ndim(yaw_desired) \
            else float(yaw_desired)
        self._m = design.M.shape[1]
        n = self.n
        self._state = self.DeclareVectorInputPort("state", 17 * n)
        self._force = self.DeclareVectorInputPort("force_desired", 3 * n)
        self._sw_in = self._health_in = None
        if self._switch is None:
            self._sw_in = self.DeclareVectorInputPort("switch_time", n)
        self._k_int = design.final.K_i.shape[1]
        self._int = None
        if self._k_int:
            if self._switch is None:
                self._health_in = self.DeclareVectorInputPort("detected_health", 4 * n)
            self._int = self.DeclareDiscreteState(self._k_int * n)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._integrate)
        self.DeclareVectorOutputPort("reduced_command", (self._m + 1) * n, self._calc)

    @property
    def has_integral(self) -> bool:
        return self._k_int > 0

    def reset(self, context) -> None:
        """The integral action to zero."""
        if self._int is not None:
            context.SetDiscreteState(self._int, np.zeros(self._k_int * self.n))

    def _groups(self, context, x):
        """[(design in force, point, vehicle indices)], vehicles on one point
        together (a point between two samples stacked per vehicle:
        :meth:`CaseDesign.at_columns`, :meth:`CaseDesign.at_rate_columns`)."""
        design, tp, n = self.design, self._tp, self.n
        if self._sw_in is None:
            t = context.get_time() - self._switch
            d = law.design_in_force(design, tp, t)
            if not d.rate_points:
                d, pt = law.point_in_force(design, d, tp, t)
                return [(d, pt, slice(None))]
            since = np.full(n, t)
        else:
            since = context.get_time() - self._sw_in.Eval(context)
        spin = since < tp.hold_time if design.spinup is not None else np.zeros(n, bool)
        out = []
        for d, mask in ((design.spinup, spin), (design, ~spin)):
            if d is None or not mask.any():
                continue
            js = np.flatnonzero(mask)
            if not d.rate_points:
                lam = law.scheduled_lambda(design, tp, since[js])
                out.extend((d, pt, js[k]) for k, pt in d.at_columns(lam))
                continue
            members = [(d, js)]
            if d.mirror is not None:  # the member spinning the way the body does
                other = x[12][js] * d.final.w_bar[2] < 0
                members = [(d, js[~other]), (d.mirror, js[other])]
            for dd, jj in members:
                if len(jj):
                    out.extend((dd, pt, jj[k]) for k, pt in dd.at_rate_columns(x[12][jj]))
        return out

    def _errors(self, x, f, d, pt, js):
        xs = [v[js] for v in x]
        fs = [v[js] for v in f]
        yaw = None
        if 6 in d.state_idx:
            yaw = self._yaw[js] if isinstance(self._yaw, np.ndarray) else self._yaw
        err, T = law.reduced_error(xs, fs, _components(pt.n_bar), _components(pt.w_bar),
                                   pt.n_z, d.state_idx, yaw)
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
            zj = z[:, js] if z is not None and pt.K_i.shape[-1] == self._k_int else None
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
        active = None
        if self._health_in is not None:  # only the vehicles of this case detected
            lost = self._health_in.Eval(context).reshape(4, n) <= 0.0
            want = np.zeros((4, 1), bool)
            want[[r - 1 for r in self.design.case.failed]] = True
            active = np.all(lost == want, axis=0)
            if not active.any():
                discrete_state.set_value(self._int, z.ravel())
                return
        for d, pt, js in self._groups(context, x):
            if pt.C_int is None:  # spin-up points: hold the integral
                continue
            err, _ = self._errors(x, f, d, pt, js)
            step = self._period * (pt.C_int @ err)
            if active is not None:
                step = np.where(active[js][None, :], step, 0.0)
            z[:, js] = z[:, js] + step
        discrete_state.set_value(self._int, z.ravel())


def _components(v):
    """A point's vector (3,) as floats, or stacked per vehicle (3, N) as its rows."""
    return v.tolist() if v.ndim == 1 else list(v)
