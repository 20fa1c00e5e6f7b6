"""One sample of the sampled flight controller, by the systems' own law
functions: the body of :class:`.fused_controller.FusedController`'s update,
and what numba compiles (:mod:`.compiled_chain`)."""

import numpy as np

from . import attitude_controller as att
from . import mixer as mix
from . import position_controller as pos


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
