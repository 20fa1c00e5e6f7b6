"""The mission's healthy route, known before any loss: failure-aware
RRT_FLY tiers, candidates ranked by exposure, and the route flown once
without failures for its exposure (step 0 of :mod:`rotorloss_drake.mission`)."""

import dataclasses as dc

import numpy as np

from .. import cache, dynamics
from ..config import Config, dataclass_key
from ..envelope import planned_exposure, route_exposure, swing_library
from ..planning.execute import execute
from ..planning.planner import plan_case, waypoint_targets
from ..planning.rrt import Tree
from ..planning.symmetry import NodeState
from ..planning.world import World
from .report import MissionReport


def yaw_offset(config: Config):
    """The four-rotor heading offset from the track [rad] (None: fixed heading)."""
    return swing_library(config).track_yaw_offset if config.planner.track_yaw else None


def _tiered_plan(config: Config, world: World, seed, lateral: float):
    """RRT_FLY on four rotors whose edges keep ``lateral`` [m] (the measured
    sideways swing), then half of it, then the plain
    ``planner.clearance_margin``, beyond the hull: the first tier that finds
    a path within ``planner.route_tier_time`` s.  Returns (plan, margin)."""
    planner = config.planner
    base = planner.clearance_margin
    tiers = [m for m in (base + lateral, base + 0.5 * lateral) if m > base] + [base]
    last = None
    for k, m in enumerate(tiers):
        cfg = config
        if k < len(tiers) - 1:  # the last tier has the full budget
            cfg = dc.replace(config, planner=dc.replace(planner, rrt=dc.replace(
                planner.rrt, max_time=min(planner.rrt.max_time, planner.route_tier_time))))
        last = plan_case(cfg, world, (), seed=seed, margin=m)
        if last.result.success:
            return last, m
    return last, None


def healthy_route(config: Config, world: World, seed, lateral: float, library=None):
    """The failure-aware healthy route: of ``planner.route_candidates``
    tiered plans (planner seeds derived from ``seed``), the one of least
    exposure estimated on its planned flight (ties: the shorter).  Returns
    (route (N, 2), tree, margin used [m], candidates [(seed, margin,
    exposure, length)])."""
    planner = config.planner
    best, table, last = None, [], None
    for k in range(max(1, planner.route_candidates)):
        s = seed if k == 0 else int(np.random.default_rng([seed, k]).integers(0, 2 ** 31))
        hp, m = _tiered_plan(config, world, s, lateral)
        last = hp
        if m is None:
            continue
        e = (planned_exposure(world, hp.result.flight(), library, config.vehicle.radius,
                              planner.exposure_margin)["exposure"] if library is not None else 0.0)
        table.append({"seed": s, "margin_m": m, "planned_exposure": e,
                      "length_m": hp.result.path_length_m})
        if best is None or (e, hp.result.path_length_m) < (best[2], best[0].result.path_length_m):
            best = (hp, m, e)
    if best is None:
        raise ValueError(f"no healthy route within budget: {last.result.message}")
    hp, m, _ = best
    return np.vstack([hp.start, waypoint_targets(hp)]), hp.result.tree, m, table


def inspection_route(config: Config, world: World, seed, lateral: float, library=None):
    """The healthy route through ``world.inspection`` (issue 25): one
    failure-aware :func:`healthy_route` per leg, start -> point 1 -> ... ->
    goal, each leg starting where the last one's set-points ended (its last
    RRT_FLY node, within the goal tolerance of the point).  Planner seeds
    per leg derived from ``seed``.  Returns (route (N, 2), the last leg's
    tree, the least margin used [m], candidates per leg, leg ends: the
    route index of each leg's last waypoint)."""
    points = [np.asarray(world.start, float)] + \
        [np.asarray(p, float) for p in world.inspection] + [np.asarray(world.goal, float)]
    route, ends, table, margins, tree = [points[0]], [], [], [], None
    a = points[0]
    for i, b in enumerate(points[1:]):
        leg_world = dc.replace(world, start=[float(a[0]), float(a[1])],
                               goal=[float(b[0]), float(b[1])], inspection=[])
        s = seed if i == 0 else int(np.random.default_rng([seed, 29, i]).integers(0, 2 ** 31))
        try:
            r, tree, m, cands = healthy_route(config, leg_world, s, lateral, library)
        except ValueError as e:
            to = "the goal" if i == len(points) - 2 else f"inspection point {i}"
            raise ValueError(f"inspection leg {i} ({a[0]:g}, {a[1]:g}) -> {to} "
                             f"({b[0]:g}, {b[1]:g}): {e}") from None
        route.extend(r[1:])
        ends.append(len(route) - 1)
        table.append(cands)
        margins.append(m)
        a = r[-1]
    return np.array(route, float), tree, min(margins), table, ends


def visits(points, t, x, tolerance: float, start_index: int = 0):
    """When the flight (t (N,) [s], x (>=2, N) [m]) first came within
    ``tolerance`` [m] of each of ``points`` (M, 2), in order (each after the
    one before): a list of times [s], None from the first point never
    reached."""
    t = np.asarray(t, float)
    out, k = [], int(start_index)
    for p in np.asarray(points, float).reshape(-1, 2):
        if k is None or k >= len(t):
            out.append(None)
            k = None
            continue
        d = np.hypot(x[0, k:] - p[0], x[1, k:] - p[1])
        hit = np.flatnonzero(d <= tolerance)
        if len(hit) == 0:
            out.append(None)
            k = None
            continue
        k = k + int(hit[0])
        out.append(float(t[k]))
    return out


@dc.dataclass
class RoutePlan:
    """The healthy route of a mission and what is known of it before a loss."""

    route: np.ndarray  # (N, 2) waypoints [m], the start first
    tree: object  # the healthy RRT_FLY tree (None for a given world.route)
    info: MissionReport  # the route's part of the report: margin, exposure, route time, ...
    t: np.ndarray  # the route flown without failures: times [s] (N,)
    x: np.ndarray  # ... and plant states (17, N)
    # (M, 2): sample time [s] and the worst predicted clearance of a loss there [m]
    predicted: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 2)))
    # The route index of each leg's last waypoint (one leg, the whole route,
    # without inspection points).
    leg_ends: list = dc.field(default_factory=list)
    # When the route flown without failures reached each leg's end [s].
    leg_times: list = dc.field(default_factory=list)


# What a prepared route reads of its world (not the movers, the station or
# the sensing range: the healthy route is planned before any is known).
_ROUTE_WORLD_FIELDS = ("bounds", "pillars", "boxes", "start", "goal", "altitude", "route",
                       "inspection")
# RoutePlan's fields, as kept in the persistent cache (info as a plain dict).
_ROUTE_STATE = ("route", "tree", "info", "t", "x", "predicted", "leg_ends", "leg_times")


def prepare_route(config: Config, world: World, seed=None) -> RoutePlan:
    """Plan the failure-aware healthy route, fly it without failures and
    compute its exposure (step 0 of the module docstring); ``seed`` defaults
    to ``planner.rrt.seed``.

    The result reads only the configuration, the world's static field and
    the seed, so it is kept in the persistent cache (:mod:`rotorloss_drake.cache`,
    kind ``route_plan``): a warm run flies the same route without planning
    or flying it again.  The route tiers' planning has a wall-time budget
    (``planner.route_tier_time``), so a cold run on a loaded machine may
    plan another route; the cache keeps the first one it made."""
    seed = config.planner.rrt.seed if seed is None else int(seed)
    world.require_valid(config.vehicle.radius)
    material = (dataclass_key(config), seed,
                tuple((k, dataclass_key(getattr(world, k))) for k in _ROUTE_WORLD_FIELDS))

    def compute():
        plan = _prepare_route(config, world, seed)
        state = {k: getattr(plan, k) for k in _ROUTE_STATE}
        state["info"] = plan.info.to_dict()
        return state
    state = cache.fetch("route_plan", material, compute, types=(Tree, NodeState))
    state = dict(state)
    state["info"] = MissionReport(state["info"])
    return RoutePlan(**state)


def _prepare_route(config: Config, world: World, seed: int) -> RoutePlan:
    radius = config.vehicle.radius
    planner, controller = config.planner, config.controller
    info = MissionReport()
    lib = swing_library(config)
    info["swing_library"] = {"track_yaw_offset_deg": float(np.degrees(lib.track_yaw_offset)),
                             "hover_excursion_m": lib.hover_excursion_m(),
                             "lateral_m": lib.lateral_m(), "excursion_m": lib.excursion_m()}
    tree = None
    ends = None
    if world.route:
        route = np.asarray(world.route, float)
        info["route_margin_m"] = None
    elif world.inspection:
        lateral = (lib.lateral_at(controller.position.cruise_speed)
                   if planner.failure_aware_route else 0.0)
        route, tree, margin, cands, ends = inspection_route(config, world, seed, lateral, lib)
        info["route_candidates"] = cands
        info["healthy_plan_nodes"] = tree.n
        info["route_margin_m"] = margin
        info["inspection"] = [list(map(float, p)) for p in world.inspection]
    else:
        lateral = (lib.lateral_at(controller.position.cruise_speed)
                   if planner.failure_aware_route else 0.0)
        route, tree, margin, cands = healthy_route(config, world, seed, lateral, lib)
        info["route_candidates"] = cands
        info["healthy_plan_nodes"] = tree.n
        info["route_margin_m"] = margin
    info["route"] = route.tolist()
    x0 = np.array(dynamics.hover_state(config.vehicle, (route[0][0], route[0][1],
                                                        world.altitude)))
    free = execute(config, world, (), NodeState(x0, x0[0:6].copy()), route, planner.min_delta,
                   planner.max_route_time, track_yaw_offset=yaw_offset(config))
    exp = route_exposure(world, free.t, free.x, lib, radius, planner.exposure_margin,
                         track_yaw_offset=yaw_offset(config))
    info["exposure"] = exp["exposure"]
    info["exposed_intervals_s"] = [[round(a, 2), round(b, 2)] for a, b in exp["intervals"]]
    info["route_time_s"] = float(free.t[-1])
    info["route_reached_goal"] = free.reached_goal
    info["route_min_clearance_m"] = free.min_clearance_m
    pred = np.array([(r[0], r[2]) for r in exp["samples"]]).reshape(-1, 2)
    ends = [len(route) - 1] if ends is None else ends
    times = visits(route[ends], free.t, free.x, leg_tolerance(config))
    info["route_leg_times_s"] = times
    return RoutePlan(route, tree, info, free.t, free.x, pred, ends, times)


def leg_tolerance(config: Config) -> float:
    """How close [m] the vehicle must come to an inspection point (or the
    end of a leg) for it to count as visited: the planner's goal tolerance
    (where the leg's last node may lie) plus ``planner.min_delta`` (where
    the vehicle settles about that node's set-point)."""
    return float(config.planner.rrt.goal_tolerance + config.planner.min_delta)
