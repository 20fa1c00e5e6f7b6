"""N mixers of one failure case in one Drake system (same mixer source)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from ..control import mixer
from ..params import VehicleParams


class BatchedMixer(LeafSystem):
    """N copies of :class:`~rotorloss_drake.control.mixer.Mixer` for a fixed
    detected ``health`` (4): ``reduced_command`` ((m + 1) N) to
    ``rotor_speed_command`` and ``saturation`` (4 N each), component-major.

    .. pydrake_system::

        name: BatchedMixer
        input_ports:
        - reduced_command
        output_ports:
        - rotor_speed_command
        - saturation
    """

    def __init__(self, M, c, vehicle: VehicleParams, n: int, health):
        super().__init__()
        self.n = int(n)
        self._M = np.asarray(M, dtype=float)
        self._c = np.asarray(c, dtype=float)
        self._Mc = np.hstack([self._M, self._c[:, None]])
        self._active = [bool(np.any(self._M[i] != 0) or self._c[i] != 0) for i in range(4)]
        self._k = vehicle.k_thrust
        self._fmax = vehicle.k_thrust * vehicle.max_rotor_speed ** 2
        self._health = [float(h) for h in health]
        m1 = self._M.shape[1] + 1
        self._cmd = self.DeclareVectorInputPort("reduced_command", m1 * self.n)
        self._thrusts = self.DeclareCacheEntry(
            description="full_thrusts",
            value_producer=ValueProducer(allocate=lambda: AbstractValue.Make([0.0] * 4),
                                         calc=self._calc_thrusts),
            prerequisites_of_calc={self.input_port_ticket(self._cmd.get_index())})
        self.DeclareVectorOutputPort("rotor_speed_command", 4 * self.n, self._calc_speeds)
        self.DeclareVectorOutputPort("saturation", 4 * self.n, self._calc_saturation)

    def _calc_thrusts(self, context, value):
        f = self._Mc @ self._cmd.Eval(context).reshape(-1, self.n)
        value.set_value(mixer.full_thrusts(list(f), self._health))

    def _calc_speeds(self, context, output):
        f = self._thrusts.Eval(context)
        output.SetFromVector(np.concatenate(mixer.rotor_speeds(f, self._active, self._k,
                                                               self._fmax)))

    def _calc_saturation(self, context, output):
        f = self._thrusts.Eval(context)
        output.SetFromVector(np.concatenate(mixer.saturation(f, self._active, self._fmax)))
