"""What the damaged vehicle does after a loss (``mission --on-loss``): the
choice and its default, the targets it flies to in turn, and whether the
state it was really in at the loss was exposed."""

import numpy as np

from ..config import Config
from ..envelope import exposure, swing_library
from ..planning.world import World
from .route import yaw_offset

# What a damaged vehicle does (``mission --on-loss``): return to the world's
# station, go on to the goal, finish the inspection route, or land nearby.
ON_LOSS = ("station", "goal", "continue", "land")
# A plan flown after the loss has LOSS_TIME_FACTOR x its planned duration +
# LOSS_TIME_SLACK_S [s] before the mission gives up on it (no_path).
LOSS_TIME_FACTOR = 2.0
LOSS_TIME_SLACK_S = 20.0


def resolve_on_loss(world: World, on_loss: str | None) -> str:
    """What a damaged vehicle does (:data:`ON_LOSS`): ``on_loss``, or by
    default ``station`` when the world has one, else ``goal``.  Raises
    ValueError naming the bad value."""
    if on_loss is None:
        return "station" if world.station else "goal"
    if on_loss not in ON_LOSS:
        raise ValueError(f"on_loss = {on_loss!r}: must be one of {', '.join(ON_LOSS)}")
    if on_loss == "station" and not world.station:
        raise ValueError(f"on_loss = 'station': world {world.name!r} has no station "
                         "(add station: [x, y] to the world file)")
    return on_loss


def loss_targets(on_loss: str, world: World, seen) -> list:
    """The points [x, y] [m] the damaged vehicle flies to in turn:
    ``station`` the station, ``goal`` the goal, ``continue`` the inspection
    points not visited before the loss (``seen``: their visit times, None
    for not yet) and then the goal; ``land``: none here (the landing spot
    is chosen where the vehicle holds)."""
    if on_loss == "station":
        return [np.asarray(world.station, float)]
    if on_loss == "goal":
        return [np.asarray(world.goal, float)]
    if on_loss == "continue":
        rest = [np.asarray(p, float) for p, v in zip(world.inspection, seen) if v is None]
        return rest + [np.asarray(world.goal, float)]
    return []


def loss_state_exposure(config: Config, world: World, t, x, t_fail: float) -> dict:
    """Was the state the vehicle was really in at the loss exposed?  The
    swing library's worst predicted clearance [m] for a loss of each rotor
    from the flown state at ``t_fail`` [s] (position, velocity, and the
    track heading its yaw implies), beside the route's exposure that was
    reported before the flight: holds, evasions and obstacle replans take
    the vehicle off that route and its timing.  Keys
    ``loss_predicted_clearance_m`` and ``loss_state_exposed`` (below
    ``planner.exposure_margin``); empty before any flown sample."""
    k = int(np.searchsorted(t, t_fail, side="right")) - 1
    if k < 0:
        return {}
    q = x[6:10, k]  # (w, x, y, z)
    yaw = float(np.arctan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] ** 2 + q[3] ** 2)))
    offset = yaw_offset(config)
    h = yaw - (offset or 0.0)
    e = exposure(world, np.array([t_fail]), x[0:3, k][None, :], x[3:5, k][None, :],
                 np.array([h]), swing_library(config), config.vehicle.radius,
                 config.planner.exposure_margin)
    c = float(e["samples"][0][2])
    return {"loss_predicted_clearance_m": c if np.isfinite(c) else None,
            "loss_state_exposed": bool(e["samples"][0][1])}
