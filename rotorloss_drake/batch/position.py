"""N cascaded position controllers in one Drake system (same law source)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from ..control import position_controller as law
from ..control.params import PositionGains
from ..params import VehicleParams
from .switch import code_of, lost_codes


class BatchedPositionController(LeafSystem):
    """N copies of :class:`~rotorloss_drake.control.position_controller.PositionController`,
    sampled every ``period`` s, for one detected case ``failed`` (``feasible``:
    whether that case holds position).  Its integral action restarts with a
    new set-point, as the ordinary system's.

    .. pydrake_system::

        name: BatchedPositionController
        input_ports:
        - position_velocity
        - position_desired
        - saturation (with integral action)
        output_ports:
        - force_desired

    ``position_velocity`` (6 N), ``position_desired`` (3 N) [m],
    ``saturation`` (4 N), ``force_desired`` (3 N) [N] in W; component-major.
    """

    def __init__(self, vehicle: VehicleParams, gains: PositionGains, n: int, failed,
                 feasible: bool, period: float, switched: bool = False, cases=None):
        """``switched``: each vehicle flies the case its ``detected_health``
        input (4 N) says (the single controller's detected case, per
        vehicle; :mod:`.losses`): four rotors, or a lost-rotor set of
        ``cases`` ({lost rotors: feasible}; default {``failed``: ``feasible``})."""
        super().__init__()
        if not period > 0:
            raise ValueError(f"controller period {period!r} s: a batch flies the sampled-data "
                             "controller only (controller.rate_hz > 0)")
        self.n = int(n)
        self._vp, self._g = vehicle, gains
        self._failed = tuple(failed)
        self._feasible = bool(feasible)
        self._period = float(period)
        n = self.n
        self._state = self.DeclareVectorInputPort("position_velocity", 6 * n)
        self._goal = self.DeclareVectorInputPort("position_desired", 3 * n)
        self._sat = self._int = self._goal_state = self._jerk = self._health = None
        self._cases = {}
        if switched:
            cases = {self._failed: self._feasible} if cases is None else cases
            self._cases = {code_of(c): (tuple(sorted(c)), bool(f))
                           for c, f in cases.items() if c}
            self._cases[0] = ((), True)
            self._health = self.DeclareVectorInputPort("detected_health", 4 * n)
        prereq = {self.all_sources_ticket()}
        if gains.has_integral:
            self._sat = self.DeclareVectorInputPort("saturation", 4 * n)
            self._int = self.DeclareDiscreteState(3 * n)
            self._goal_state = self.DeclareDiscreteState(np.full(3 * n, np.nan))
            prereq = {self.all_sources_except_input_ports_ticket(),
                      self.input_port_ticket(self._state.get_index()),
                      self.input_port_ticket(self._goal.get_index())}
            if self._health is not None:
                prereq.add(self.input_port_ticket(self._health.get_index()))
        if gains.max_jerk_xy > 0 and (not self._failed or switched):
            self._jerk = self.DeclareDiscreteState(2 * n)
        if self._int is not None or self._jerk is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._demand_cache = self.DeclareCacheEntry(
            description="demand",
            value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(()),
                                         calc=self._calc_demand),
            prerequisites_of_calc=prereq)
        self.DeclareVectorOutputPort("force_desired", 3 * n, self._calc,
                                     prerequisites_of_calc=prereq)

    def reset(self, context) -> None:
        """Integral zero and belonging to no set-point; jerk limiter steady."""
        n = self.n
        if self._int is not None:
            context.SetDiscreteState(self._int, np.zeros(3 * n))
            context.SetDiscreteState(self._goal_state, np.full(3 * n, np.nan))
        if self._jerk is not None:
            context.SetDiscreteState(self._jerk, np.zeros(2 * n))

    def _rows(self, context, index, k):
        return list(context.get_discrete_state(index).get_value().reshape(k, self.n))

    def _calc_demand(self, context, value):
        n = self.n
        x = list(self._state.Eval(context).reshape(6, n))
        goal = list(self._goal.Eval(context).reshape(3, n))
        z = self._rows(context, self._int, 3) if self._int is not None else None
        if self._health is None:
            a, rate = law.demand(self._g, x, goal, z, self._feasible, self._failed)
            value.set_value((tuple(np.broadcast_to(v, (n,)) for v in a), rate, None))
            return
        code = lost_codes(self._health.Eval(context), n)
        four = code == 0
        a = rate = None
        for c in np.unique(code):  # only the cases some vehicle flies, each on all N
            failed, feasible = self._cases.get(int(c), (None, False))
            if failed is None:
                failed = tuple(i + 1 for i in range(4) if int(c) >> i & 1)
            ac, rc = law.demand(self._g, x, goal, z, feasible, failed)
            ac = tuple(np.broadcast_to(v, (n,)) for v in ac)
            if a is None:
                a, rate = ac, rc
            else:
                js = code == c
                a = tuple(np.where(js, u, v) for u, v in zip(ac, a))
                rate = [np.where(js, u, v) for u, v in zip(rc, rate)]
        value.set_value((a, rate, four))

    def _limited(self, context, a, four=None):
        """The demand sent: jerk-limited while four rotors fly (per vehicle)."""
        if self._jerk is None:
            return a
        lim = law.jerk_limited(self._g, self._rows(context, self._jerk, 2), a, self._period)
        if four is None:
            return lim
        return tuple(np.where(four, u, v) for u, v in zip(lim, a))

    def _update(self, context, discrete_state):
        n = self.n
        a, rate, four = self._demand_cache.Eval(context)
        if self._int is not None:
            goal = self._goal.Eval(context).reshape(3, n)
            q = context.get_discrete_state(self._goal_state).get_value().reshape(3, n)
            same = np.all(goal == q, axis=0)  # NaN: not the same
            z = self._rows(context, self._int, 3)
            saturated = self._sat.Eval(context).reshape(4, n).max(axis=0) > 0.5
            rate = [np.where(saturated, 0.0, r) for r in rate]
            r = law.clamped_rate(self._g, rate, z)
            p = self._period
            znew = np.concatenate([np.where(same, z[i] + p * r[i], 0.0) for i in range(3)])
            discrete_state.set_value(self._int, znew)
            discrete_state.set_value(self._goal_state, goal.ravel())
        if self._jerk is not None:
            ax, ay, _ = self._limited(context, a, four)
            discrete_state.set_value(self._jerk, np.concatenate([ax, ay]))

    def _calc(self, context, output):
        a, _, four = self._demand_cache.Eval(context)
        ax, ay, az = self._limited(context, a, four)
        m = self._vp.mass
        output.SetFromVector(np.concatenate([m * ax, m * ay, m * (az + self._vp.gravity)]))
