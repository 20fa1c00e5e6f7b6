"""Mixers (17)-(18), (21)-(22), (25): reduced inputs and thrust to rotor speeds."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from ..params import VehicleParams
from . import columns as C


class Mixer(LeafSystem):
    """Rotor thrusts ``f = M u + c T_des`` [N], then ``Omega = sqrt(f / (h k))``
    saturated to [0, Omega_max] [rad/s], with ``h`` the rotor's detected
    effectiveness (1 when healthy: the paper's mixer).  A lost rotor is
    commanded 0.

    ``reduced_command`` (m + 1) holds u [N] and then T_des [N].
    ``saturation`` reports, per rotor, 1.0 when the thrust asked for was
    outside [0, k Omega_max^2] (and so was clipped) by more than 1e-9 of the
    range (round-off of an exact zero is not saturation), else 0.0:
    saturation is reported, not hidden.

    .. pydrake_system::

        name: Mixer
        input_ports:
        - reduced_command
        - detected_health
        output_ports:
        - rotor_speed_command
        - saturation
    """

    def __init__(self, M: np.ndarray, c: np.ndarray, vehicle: VehicleParams):
        super().__init__()
        self._M = np.asarray(M, dtype=float)
        self._c = np.asarray(c, dtype=float)
        self._active = [bool(np.any(self._M[i] != 0) or self._c[i] != 0) for i in range(4)]
        self._k = vehicle.k_thrust
        self._fmax = vehicle.k_thrust * vehicle.max_rotor_speed ** 2
        self._m = self._M.shape[1]
        # f = [M c] [u; T]: one product per evaluation.
        self._Mc = np.hstack([self._M, self._c[:, None]])
        self._cmd = self.DeclareVectorInputPort("reduced_command", self._m + 1)
        self._health = self.DeclareVectorInputPort("detected_health", 4)
        # Both outputs read the same thrusts: computed once per sample.
        self._thrusts_cache = self.DeclareCacheEntry(
            description="full_thrusts",
            value_producer=ValueProducer(allocate=lambda: AbstractValue.Make([0.0] * 4),
                                         calc=self._calc_full_thrusts),
            prerequisites_of_calc={self.input_port_ticket(self._cmd.get_index()),
                                   self.input_port_ticket(self._health.get_index())})
        self.DeclareVectorOutputPort("rotor_speed_command", 4, self._calc_speeds)
        self.DeclareVectorOutputPort("saturation", 4, self._calc_saturation)

    def thrusts(self, context) -> np.ndarray:
        """The unclipped rotor thrusts asked for [N]."""
        return self._Mc @ self._cmd.Eval(context)

    def _full_thrusts(self, context) -> list:
        """The thrusts asked for, over each rotor's effectiveness: what a
        healthy rotor would have to make [N] (list; cached in ``context``)."""
        return self._thrusts_cache.Eval(context)

    def _calc_full_thrusts(self, context, value):
        value.set_value(full_thrusts(self.thrusts(context).tolist(),
                                     self._health.Eval(context).tolist()))

    def _calc_speeds(self, context, output):
        output.SetFromVector(np.array(rotor_speeds(self._full_thrusts(context), self._active,
                                                   self._k, self._fmax)))

    def _calc_saturation(self, context, output):
        output.SetFromVector(np.array(saturation(self._full_thrusts(context), self._active,
                                                 self._fmax)))


# The mixer, written once on columns (control/columns.py): floats for this
# system, arrays of N vehicles for the batched one (batch/mixer.py).

def full_thrusts(f, health):
    """The thrusts asked for ``f`` (4) [N] over each rotor's detected
    effectiveness ``health`` (4 floats): what a healthy rotor would make."""
    if health[0] != 1.0 or health[1] != 1.0 or health[2] != 1.0 or health[3] != 1.0:
        return [fi / hi if 0.0 < hi < 1.0 else fi for fi, hi in zip(f, health)]
    return f


def rotor_speeds(f, active, k: float, fmax: float):
    """Omega = sqrt(f / k) [rad/s], f clipped to [0, fmax] [N]; 0 for a
    rotor the mixer does not use (``active`` False)."""
    return [C.root_clamped(fi, 0.0, fmax, k) if a else C.zero(fi) for fi, a in zip(f, active)]


def saturation(f, active, fmax: float):
    """1.0 where the thrust asked for is outside [0, fmax] by more than
    1e-9 of the range, else 0.0 (and 0.0 for an unused rotor)."""
    tol = 1e-9 * fmax
    return [C.outside(fi, -tol, fmax + tol) if a else C.zero(fi) for fi, a in zip(f, active)]
