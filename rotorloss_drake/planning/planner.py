"""Plan a collision-free way with RRT_FLY for a failure case in a world.

Glue between the pure planner (:mod:`.rrt`), the world (:mod:`.world`) and
the simulator-backed FLY (:mod:`.fly`).
"""

import copy
import dataclasses as dc

import numpy as np

from ..config import Config, KeyedCache, dataclass_key
from ..failure_cases import FailureCase, adjacent_refusal
from ..geometry import densify
from .movers import predicted_clearance, swept_clearance
from .rrt import PlanResult, plan
from .steer import SimulatorSteer
from .world import World, WorldError


@dc.dataclass
class CasePlan:
    result: PlanResult
    steer: SimulatorSteer
    world: World
    failed: tuple
    start: np.ndarray
    goal: np.ndarray

    def to_dict(self, radius: float) -> dict:
        r = self.result
        flight = r.flight() if r.success else np.zeros((0, 4))
        # JSON flight sampled at least every 0.05 s (the FLY steps are finer).
        if len(flight):
            ts = np.arange(flight[0, 0], flight[-1, 0] + 1e-9, 0.05)
            flight = np.column_stack([ts] + [np.interp(ts, flight[:, 0], flight[:, i])
                                             for i in (1, 2, 3)])
        return {
            "success": r.success,
            "message": r.message,
            "failed": list(self.failed),
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "path": r.waypoints.tolist(),
            "flight": np.round(flight, 4).tolist(),
            "nodes": r.tree.n,
            "iterations": r.iterations,
            "edges_simulated": r.edges_simulated,
            "edges_rejected": r.edges_rejected,
            "fly_calls_simulated": self.steer.simulated_calls,
            "fly_calls_library": self.steer.library_calls,
            "planning_time_s": r.planning_time_s,
            "path_length_m": r.path_length_m if r.success else None,
            "delta_m": self.steer.delta,
            "horizon_s": self.steer.horizon,
            "vehicle_radius_m": radius,
            "world": {"bounds": self.world.bounds, "pillars": self.world.pillars,
                      **({"boxes": self.world.boxes} if self.world.boxes else {})},
        }


_STEERS = KeyedCache(16)


def steer_for(config: Config, failed, altitude: float) -> SimulatorSteer:
    """The (cached, calibrated) steering function of a case."""
    case = FailureCase.of(failed) if failed else FailureCase(())
    if case.kind == "three":
        raise ValueError(f"rotors {case.label()} lost: position control is infeasible (thrust "
                         "margin below controller.position.min_thrust_margin); the planner "
                         "cannot steer - use `rotorloss mission` for hover-and-land")
    if case.kind == "two_adjacent":
        raise adjacent_refusal(case, "the planner")
    # A new entry holds a copy: later edits of ``config`` do not leak in.
    st = _STEERS.get((dataclass_key(config), case.failed, float(altitude)),
                     lambda: SimulatorSteer(copy.deepcopy(config), case.failed, float(altitude),
                                            use_library=config.planner.use_library))
    st.simulated_calls = st.library_calls = 0
    return st


def sampler(world: World, radius: float, guides=None, guide_bias: float = 0.0):
    """Uniform free-space samples; with probability ``guide_bias`` one of the
    ``guides`` (e.g. the surviving nodes of a repaired tree)."""
    b = world.bounds
    guides = np.zeros((0, 2)) if guides is None else np.asarray(guides, float).reshape(-1, 2)

    def sample(rng):
        if len(guides) and rng.random() < guide_bias:
            return guides[rng.integers(len(guides))]
        for _ in range(1000):
            xy = rng.uniform([b[0] + radius, b[2] + radius], [b[1] - radius, b[3] - radius])
            if world.clearance(np.array([[xy[0], xy[1], world.altitude]]), radius)[0] >= 0:
                return xy
        return xy
    return sample


def edge_checker(world: World, radius: float, interval: float, margin: float = 0.0):
    """Collision check of a flown edge, the hull inflated by ``margin`` [m]."""
    def edge_free(res):
        return world.segment_free(res.trajectory[:, 1:4], radius + margin, interval)
    return edge_free


def moving_edge_checker(static_free, predictions, radius: float, clearance: float,
                        time_tolerance: float, interval: float):
    """A time-aware check of a flown edge: ``static_free(res)`` and, at each
    sample time of the flight (started at ``t0`` [s]), a clearance of at
    least ``clearance`` [m] beyond the hull of ``radius`` from where each
    predicted mover is within ``time_tolerance`` s of that time
    (:func:`.movers.predicted_clearance`); an edge that starts closer than
    that keeps at least half the clearance it starts with.  ``edge_free(res, t0)``."""

    def edge_free(res, t0):
        if not static_free(res):
            return False
        if not predictions:
            return True
        tr = res.trajectory
        t = t0 + (tr[:, 0] - tr[0, 0])
        pts = densify(np.column_stack([t, tr[:, 1:3]]), interval)  # time rides along
        d = predicted_clearance(predictions, pts[:, 0], pts[:, 1:3], radius, time_tolerance)
        # An edge that starts closer than ``clearance`` (the vehicle is already
        # that close) may leave: it keeps at least half the clearance it starts with.
        d0 = float(d[0])
        return bool(np.all(d >= (clearance if d0 >= clearance else 0.5 * d0) - 1e-9))
    edge_free.static = static_free  # the space-only part (the planner's waits skip its misses)
    return edge_free


def waypoint_targets(case_plan: "CasePlan") -> np.ndarray:
    """The set-points the solution's FLYs flew to (the node's hover centre for
    a reused flight, else the node's position), root excluded."""
    t = case_plan.result.tree
    return np.array([t.payload[i].frame[0] if t.payload[i].frame is not None else t.xy[i]
                     for i in case_plan.result.path[1:]], dtype=float).reshape(-1, 2)


def waypoint_releases(case_plan: "CasePlan") -> np.ndarray:
    """For each of :func:`waypoint_targets`: the time [s] before which the
    vehicle may not leave it - the end of a planned wait (the tree's times:
    the mission's clock in a time-aware plan) - or -inf."""
    t = case_plan.result.tree
    return np.array([t.time[i] if t.wait[i] else -np.inf for i in case_plan.result.path[1:]],
                    dtype=float)


def plan_waits(case_plan: "CasePlan"):
    """The plan's waits as [(start, end)] [s] on the tree's clock (the
    mission's, for a time-aware plan)."""
    tree, path = case_plan.result.tree, case_plan.result.path
    return [(tree.time[tree.parent[i]], tree.time[i]) for i in path[1:] if tree.wait[i]]


def prune_tree(tree, world, radius, keep_clearance, interval, sweeps=()):
    """Invalidate healthy-tree nodes whose edge (or an ancestor's) comes
    closer than ``keep_clearance`` to an obstacle - a pillar, box or wall, or the
    capsule a predicted mover sweeps over its horizon (``sweeps``: a list of
    :class:`.movers.Prediction`; space only).  Returns surviving xy and the
    number pruned."""
    bad = set()
    for i in range(1, tree.n):
        e = tree.edges[i]
        if i in bad or e is None:
            continue
        if not world.segment_free(e[:, 1:4], radius + keep_clearance, interval) or (
                sweeps and np.any(swept_clearance(sweeps, densify(e[:, 1:3], interval),
                                                  radius + keep_clearance) < 0)):
            bad.update(tree.descendants(i))
    for i in bad:
        tree.valid[i] = False
    return np.array([tree.xy[i] for i in range(tree.n) if tree.valid[i]]).reshape(-1, 2), len(bad)


def plan_case(config: Config, world: World, failed=(), start=None, goal=None, seed=None,
              root=None, tree=None, progress=None, guides=None,
              margin: float | None = None, predictions=None,
              start_time: float | None = None,
              flight_budget: int | None = None, waits=None) -> CasePlan:
    """RRT_FLY for ``failed`` from ``start`` (converged hover there) or the
    NodeState ``root``, to ``goal``; edges keep ``margin`` [m] (default
    ``planner.clearance_margin``) beyond the hull; ``seed`` (default
    ``planner.rrt.seed``) seeds the planner.  With ``start_time`` [s] (the
    root's mission time) the edges are checked, time-aware, against the
    predicted movers ``predictions`` too (the case's delta +
    ``planner.mover_margin`` beyond the hull, ``planner.mover_time_tolerance``
    s either side).  ``flight_budget``: at most this many FLYs simulated
    afresh (reused library flights are not counted), a budget that does
    not depend on the machine's load.  ``waits`` [s]: waiting as an action
    (time-aware plans; :mod:`.rrt`; the plan's waits are
    :func:`waypoint_releases`).  Raises WorldError for a bad start/goal."""
    seed = config.planner.rrt.seed if seed is None else int(seed)
    radius = config.vehicle.radius
    world.require_valid(radius)
    start = np.asarray(start if start is not None else world.start, float)
    goal = np.asarray(goal if goal is not None else world.goal, float)
    world.check_point(start, radius, "start")
    world.check_point(goal, radius, "goal")
    st = steer_for(config, failed, world.altitude)
    if root is None:
        root = st.root(start)
    planning = config.planner
    settings = planning.rrt_settings(seed, max(planning.rrt.goal_tolerance, st.delta))
    free = edge_checker(world, radius, planning.check_interval,
                        planning.clearance_margin if margin is None else margin)
    if start_time is not None:
        free = moving_edge_checker(free, list(predictions or []), radius,
                                   st.delta + planning.mover_margin, planning.mover_time_tolerance,
                                   planning.check_interval)
    exhausted = None
    if flight_budget is not None:
        first = st.simulated_calls

        def exhausted():
            return st.simulated_calls - first >= flight_budget
    res = plan(start, root, goal, st, sampler(world, radius, guides, planning.guide_bias), free,
               settings, tree=tree, progress=progress, start_time=start_time,
               exhausted=exhausted, per_round=planning.extensions_per_round,
               **({"wait": st.wait, "waits": list(waits)}
                  if waits and start_time is not None else {}))
    return CasePlan(res, st, world, tuple(sorted(failed)), start, goal)


__all__ = ["plan_case", "plan_waits", "prune_tree", "steer_for", "waypoint_releases", "CasePlan",
           "WorldError"]
