"""The mission's closed-loop flight phases that are not guarded by movers:
the route with its failures (stop-and-go, hold on detection), the hover
and land of three lost rotors, and where the vehicle settled."""

import numpy as np

from .. import dynamics
from ..builders import build_closed_loop
from ..config import flown_config
from ..failure_cases import FailureCase
from ..planning.execute import ChunkedFlight
from ..planning.symmetry import NodeState
from ..planning.world import World
from ..run import advance, ground_contact, release, start_simulator
from .manoeuvres import transition_hold


def route_phase(config, world, route_xy, failures, radius_wp, duration, yaw_offset):
    """The healthy route with the failures: one closed-loop flight that holds
    where the vehicle is once a failure is detected (then runs to
    ``duration`` [s]).  At the detection the hold point is the flown choice
    of :func:`manoeuvres.transition_hold`.  Returns (t, x, end NodeState,
    flags {crashed, done}, end time [s], the transition's record or None)."""
    x0 = np.array(dynamics.hover_state(config.vehicle,
                                       (route_xy[0][0], route_xy[0][1], world.altitude)))
    fl = ChunkedFlight(flown_config(config), world, (), NodeState(x0, x0[0:6].copy()), route_xy,
                       radius_wp,
                       failures=failures, hold_on_failure=True, stop_at_goal=not failures,
                       track_yaw_offset=yaw_offset)
    rec = None
    reason = None
    if failures and config.planner.transition_candidates > 0:
        t_first = min(f.time for f in failures)
        reason = fl.advance_to(min(duration, t_first + config.controller.detection_delay))
        while reason is None and not fl.held() and fl.time < duration - 1e-9:
            reason = fl.advance_to(min(duration, fl.time + 0.05))
        if reason is None and fl.held():
            rec = transition_hold(fl, world, (), config)
    if reason is None:
        reason = fl.advance_to(duration)
    t, x = fl.trajectory()
    flags = {"crashed": reason == "ground contact", "done": reason == "arrived"}
    if failures:
        flags["detection"] = fl.detection()
    end = fl.node()
    fl.close()
    return t, x, end, flags, float(t[-1]), rec


def landing_spot(world: World, xy, radius: float, clearance: float, search: float):
    """The nearest point within ``search`` m of ``xy`` whose hull keeps
    ``clearance`` [m] from every pillar and wall (0.1 m grid), or failing
    that the point of largest clearance."""
    g = np.arange(-search, search + 1e-9, 0.1)
    gx, gy = np.meshgrid(g, g)
    keep = gx ** 2 + gy ** 2 <= search ** 2 + 1e-9
    c = np.column_stack([xy[0] + gx[keep], xy[1] + gy[keep], np.full(keep.sum(), world.altitude)])
    clear = world.clearance(c, radius)
    dist = np.hypot(gx[keep], gy[keep])
    ok = clear >= clearance
    k = int(np.argmin(np.where(ok, dist, np.inf))) if np.any(ok) else int(np.argmax(clear))
    return c[k, 0:2].copy(), float(clear[k])


# With position control (one rotor or two opposing lost) the landing's
# set-point lies this far below the height at which the hull touches the
# ground [m]: the altitude loop slows the descent to ~kp_z/kd_z x this at
# contact instead of arriving at its full speed.
LAND_SINK_M = 0.1


def land_phase(config, world, lost, start: NodeState, t0, spot):
    """Descend at ``spot`` [x, y] to ground contact.  Returns (t, x, the
    velocity at contact [m/s] or None).  Three lost rotors (no position
    control): the set-point far below the ground keeps the descent at
    ``land_speed`` down to contact (the altitude loop's speed limit).
    Otherwise the set-point is ``LAND_SINK_M`` below the touch height."""
    z = -100.0 if FailureCase.of(lost).kind == "three" else \
        config.vehicle.radius - LAND_SINK_M
    fc = flown_config(config)
    d, h = build_closed_loop(fc, initial_failed=lost, log="state",
                             goal=(spot[0], spot[1], z), name="mission_land")
    sim, _ = start_simulator(fc, d, h, start.x, start.filt, t0)
    fl = advance(sim, h, t0 + config.planner.max_land_time, [ground_contact()])
    v = fl.x_end[3:6].copy() if fl.reason == "ground contact" else None
    release(d)
    return fl.trajectory.t, fl.trajectory.x, v


def hold_point(t, x, window: float = 1.0):
    """The hover centre the vehicle settled on: the time-mean position over
    the last ``window`` s (the precession circle averages out) [m]."""
    i = t >= t[-1] - window
    if np.count_nonzero(i) < 2:
        return x[0:2, -1].copy()
    dt = np.diff(t[i])
    return (x[0:2, i][:, :-1] * dt).sum(axis=1) / dt.sum()
