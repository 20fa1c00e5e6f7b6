"""Certified regions of attraction of the reduced-attitude loops and of the
position loops (issue 26).

The modules: :mod:`.model` (the polynomial closed loop), :mod:`.lyapunov`
(V and the SOS level), :mod:`.flights` (sampled states flown),
:mod:`.certify` (one case end to end); the docs' table and figure are
:mod:`rotorloss_drake.studies.roa`.  The position loop (the planner's
certified delta): :mod:`.position` (its model in body-frame coordinates,
the caps), :mod:`.series` (truncated Taylor series the plant's equations run
on), :mod:`.gram` (the SOS level as one sparse Gram program),
:mod:`.position_certify` (the certificate, its flights, the FLY's stop);
the docs' tables and figure are :mod:`rotorloss_drake.studies.roa_position`
and :mod:`rotorloss_drake.studies.certified_delta`.

The rest of this docstring is the attitude certificate.

For one failure case, about its relaxed hover (or the level hover with four
rotors), this module builds

1. a **polynomial model** of the reduced-attitude closed loop: the plant's
   own scalar-generic equations (:func:`rotorloss_drake.dynamics.reduced_attitude_derivatives`)
   evaluated on ``pydrake.symbolic`` expressions of the case's controller
   (:class:`~rotorloss_drake.control.attitude_controller.ReducedAttitudeController`'s
   law with the final design point, the mixer ``f = M u + c T``,
   ``Omega = sqrt(f / k)``), Taylor-expanded (``symbolic.TaylorExpand``) to
   ``order`` about the equilibrium.  Stated modelling choices:

   - the desired force is the hover's ``F_des = m g e3`` (the position loop
     is left out), so ``T_des = m g / n_z_bar`` is constant and ``n`` is the
     world vertical seen in the body;
   - the **motors are instantaneous** (``Omega = Omega_cmd``: the 15 ms lag
     is left out, as in the design model);
   - **no saturation inside the set**: the rotor thrusts asked for are affine
     in the state, and the certified level is capped (``level_saturation``)
     so that no thrust leaves ``[0, k Omega_max^2]`` anywhere in it; inside,
     the saturating mixer equals the model;
   - the controller is continuous (the flown one is sampled at
     ``controller.rate_hz``);
   - the Taylor remainder (of ``n_z = sqrt(1 - n_x^2 - n_y^2)``, of
     ``Omega = sqrt(f / k)`` in the gyroscopic term and of the yaw rate)
     is not bounded: the certificate is exact for the polynomial model,
     and the flights of :func:`sample_and_fly` check the true closed loop.

2. a **Lyapunov function** ``V = x~^T S x~``: S is the Riccati solution of
   the case's LQR (Drake's ``LinearQuadraticRegulator`` on the design's own
   (A, B, Q, R), integral state included); a state the design leaves out
   (the yaw rate r of two opposing and three lost rotors, decoupled to first
   order or only driven) gets the diagonal weight that maximises the
   linearised decay rate.

3. the **largest certified sublevel set** ``V <= level`` by Drake's
   ``RegionOfAttraction`` (an SOS program solved by an open-source solver
   of the pip wheel), capped by the saturation level.

State coordinates are errors from the equilibrium, named in
``coordinates``: ``n_x, n_y`` [-], ``yaw`` [rad] (four rotors), ``p, q, r``
[rad/s], ``z_n`` [s] (the integral of the integrated attitude error,
two opposing rotors).
"""

from .certify import RoaResult, certify, slice_data
from .flights import (
    FullLoopFlights,
    converged_batch,
    flight_duration,
    is_converged,
    reduced_derivatives,
    sample_in_set,
    simulate_batch,
    simulated_level,
)
from .lyapunov import (
    Lyapunov,
    available_solvers,
    decay_rate,
    lyapunov_candidates,
    saturation_level,
    sos_level,
    whitened,
)
from .model import (
    CASES,
    DEFAULT_ORDER,
    DEFAULT_SAMPLES,
    SOLVERS,
    ClosedLoopModel,
    closed_loop_model,
)

__all__ = ["CASES", "DEFAULT_ORDER", "DEFAULT_SAMPLES", "SOLVERS", "ClosedLoopModel",
           "FullLoopFlights", "Lyapunov", "RoaResult", "available_solvers", "certify",
           "closed_loop_model", "converged_batch", "decay_rate", "flight_duration",
           "is_converged", "lyapunov_candidates", "reduced_derivatives", "sample_in_set",
           "saturation_level", "simulate_batch", "simulated_level", "slice_data", "sos_level",
           "whitened"]
