"""RRT_FLY (paper Algorithm 1) and an RRT* variant.

The planner knows nothing of physics: it is given

- ``steer(node_payload, target_xy) -> SteerResult``: the two-point BVP
  solver.  Here: fly the closed loop toward ``target_xy`` (see
  :mod:`rotorloss_drake.planning.steer`); the new node is the state actually
  reached, not the target.
- ``sample(rng) -> xy``: a free-space sampler (goal bias is the planner's).
- ``edge_free(result) -> bool``: collision check of the flown segment; with
  a ``start_time`` (a time-aware check, e.g. against predicted moving
  obstacles) ``edge_free(result, t0) -> bool``, where ``t0`` [s] is the
  time the flight leaves its parent node: the root is at ``start_time``
  and each node's time is its parent's plus its edge's duration.
- ``wait(node_payload, duration) -> SteerResult`` (time-aware plans only,
  optional): waiting as an action.  An extension that is flown and reached
  but fails the time-aware check is tried again after a wait at its parent
  of each of ``waits`` s in turn: the wait (the vehicle holding there) and
  the extension flown from the state the wait ends in are both checked at
  their own times, and the first pair that passes enters the tree as a
  wait node (same place, later time) and its child.  An extension that
  fails ``edge_free.static(result)`` (the space-only part of the check,
  where the checker has one) is not tried again: no wait clears a pillar.

Seeded (``numpy.random.Generator``), budgeted (iterations and wall time):
it never hangs and reports "no path within budget" with its statistics.
"""

import dataclasses as dc
import math
import time
from typing import Any, Callable, List, Optional

import numpy as np

from .params import PlannerSettings


@dc.dataclass
class SteerResult:
    """What a FLY returns."""

    reached: bool  # entered the delta-ball of the target (with the speed bound)
    xy: np.ndarray  # position reached [m]
    payload: Any  # the full state reached, for the next FLY
    trajectory: np.ndarray  # (N, 4) rows t, x, y, z of the flight [s, m]
    cost: float  # edge cost: straight node-to-node length [m]
    status: str = ""  # "reached", "timeout", "crashed"


@dc.dataclass
class Tree:
    """Nodes (positions, payloads, parents, costs) and the explored edges."""

    xy: np.ndarray  # (capacity, 2)
    n: int
    parent: List[int]
    cost: List[float]
    payload: List[Any]
    edges: List[np.ndarray]  # trajectory (N, 4) of the edge into node i (None for roots)
    valid: List[bool]
    # Arrival time of each node [s] (the root's start time + the edge durations).
    time: List[float] = dc.field(default_factory=list)
    # Is node i a wait (its edge a hold at its parent's place)?
    wait: List[bool] = dc.field(default_factory=list)

    @staticmethod
    def rooted(xy, payload, capacity=1024, t0: float = 0.0) -> "Tree":
        t = Tree(np.zeros((capacity, 2)), 0, [], [], [], [], [])
        t.add(np.asarray(xy, float), payload, -1, 0.0, None, t0)
        return t

    def add(self, xy, payload, parent, cost, edge, t=None, wait: bool = False) -> int:
        if self.n == len(self.xy):
            self.xy = np.vstack([self.xy, np.zeros_like(self.xy)])
        self.xy[self.n] = xy
        self.parent.append(parent)
        self.cost.append(cost)
        self.payload.append(payload)
        self.edges.append(edge)
        self.valid.append(True)
        if t is None:
            t = (self.time[parent] + float(edge[-1, 0] - edge[0, 0])
                 if parent >= 0 and edge is not None and len(edge) else 0.0)
        self.time.append(float(t))
        self.wait.append(bool(wait))
        self.n += 1
        return self.n - 1

    def nearest(self, xy) -> int:
        """Index of the nearest valid node (vectorised L2 over all nodes)."""
        d = np.sum((self.xy[:self.n] - xy) ** 2, axis=1)
        if not all(self.valid):
            d[~np.array(self.valid)] = np.inf
        return int(np.argmin(d))

    def near(self, xy, radius) -> np.ndarray:
        d = np.sum((self.xy[:self.n] - xy) ** 2, axis=1)
        ok = d <= radius * radius
        if not all(self.valid):
            ok &= np.array(self.valid)
        return np.flatnonzero(ok)

    def path_to(self, i) -> List[int]:
        out = []
        while i >= 0:
            out.append(i)
            i = self.parent[i]
        return out[::-1]

    def descendants(self, i) -> List[int]:
        children = {}
        for j in range(self.n):
            children.setdefault(self.parent[j], []).append(j)
        out, stack = [], [i]
        while stack:
            k = stack.pop()
            out.append(k)
            stack.extend(children.get(k, []))
        return out


@dc.dataclass
class PlanResult:
    success: bool
    message: str
    path: List[int]  # node indices root -> goal
    tree: Tree
    iterations: int
    edges_simulated: int
    edges_rejected: int
    planning_time_s: float
    waits_tried: int = 0  # extensions tried again after a wait [-]

    @property
    def waypoints(self) -> np.ndarray:
        return self.tree.xy[self.path] if self.path else np.zeros((0, 2))

    @property
    def path_length_m(self) -> float:
        return float(self.tree.cost[self.path[-1]]) if self.path else float("nan")

    def flight(self) -> np.ndarray:
        """The simulated flight of the solution: its edges' samples joined,
        times made continuous (N, 4: t, x, y, z)."""
        parts, t0 = [], 0.0
        for i in self.path[1:]:
            e = self.tree.edges[i].copy()
            e[:, 0] += t0 - e[0, 0]
            t0 = e[-1, 0]
            parts.append(e if not parts else e[1:])
        return np.vstack(parts) if parts else np.zeros((0, 4))


def extend(v_xy, u_xy, step):
    d = u_xy - v_xy
    dist = math.hypot(d[0], d[1])
    if dist <= step:
        return u_xy.copy()
    return v_xy + d * (step / dist)


def plan(start_xy, start_payload, goal_xy, steer: Callable, sample: Callable,
         edge_free: Callable, settings: PlannerSettings, tree: Optional[Tree] = None,
         progress: Optional[Callable] = None,
         start_time: Optional[float] = None,
         exhausted: Optional[Callable[[], bool]] = None,
         wait: Optional[Callable] = None, waits=(), per_round: int = 1) -> PlanResult:
    """RRT_FLY from ``start`` to ``goal``; RRT* when ``settings.rrt_star``.

    ``tree``: continue from an existing (repaired) tree whose root is the
    start (tree repair).  ``progress(i, n_iter)`` is called per iteration.
    ``start_time`` [s]: the root's time; edges are then checked by
    ``edge_free(result, t_parent)`` (time-aware).  RRT*'s rewiring moves a
    subtree's times without re-checking it: use plain RRT_FLY there.
    ``exhausted()``: True ends the search (a budget of the steering
    function's own work, e.g. its simulated flights: the same result on an
    idle or a loaded machine, unlike ``settings.max_time``).  ``wait`` and
    ``waits`` [s]: waiting as an action (module doc; time-aware plain
    RRT_FLY only).  ``per_round`` > 1 (plain RRT_FLY, no waits, a
    ``steer.many(nodes, targets)``): each round draws that many samples
    against the tree as it stands and flies their extensions together
    (batched FLYs), then adds the ones that pass in the order drawn; every
    sample counts as an iteration, and a budget is checked between rounds.
    """
    s = settings
    per_round = int(per_round)
    if per_round > 1 and (s.rrt_star or waits or not hasattr(steer, "many")):
        raise ValueError("extensions per round > 1 need plain RRT_FLY (planner.rrt.rrt_star "
                         "false), no waits, and a steering function that flies batches")
    waits = sorted(float(w) for w in waits) if wait is not None else []
    if waits and (start_time is None or s.rrt_star):
        raise ValueError("waiting as an action needs a time-aware plan (start_time) and plain "
                         "RRT_FLY (planner.rrt.rrt_star false)")
    rng = np.random.default_rng(s.seed)
    goal = np.asarray(goal_xy, float)
    tree = tree or Tree.rooted(start_xy, start_payload,
                               t0=0.0 if start_time is None else float(start_time))
    if start_time is None:
        def free(res, j):
            return edge_free(res)
    else:
        def free(res, j):
            return edge_free(res, tree.time[j])
    static = getattr(edge_free, "static", None)  # the check's space-only part, if any
    t_start = time.perf_counter()
    simulated = rejected = waited = 0
    best_goal = None
    extra_left = s.star_extra_iterations

    def goal_node():
        d = np.hypot(*(tree.xy[:tree.n] - goal).T)
        ok = [i for i in np.flatnonzero(d <= s.goal_tolerance) if tree.valid[i]]
        return min(ok, key=lambda i: tree.cost[i]) if ok else None

    best_goal = goal_node()

    def propose():
        """(nearest node, extension target), or None for a sample at a node."""
        to_goal = rng.random() < s.goal_bias
        u = goal if to_goal else np.asarray(sample(rng), float)
        v = tree.nearest(u)
        # A full step toward a sample (even one nearer than epsilon, which
        # keeps FLYs reusable); the goal itself is approached exactly.
        w = extend(tree.xy[v], u, s.step) if to_goal else \
            tree.xy[v] + s.step * (u - tree.xy[v]) / max(math.hypot(*(u - tree.xy[v])), 1e-12)
        return None if math.hypot(*(w - tree.xy[v])) < 1e-6 else (v, w)

    it = 0
    while it < s.max_iterations:
        it += 1
        if progress:
            progress(it, s.max_iterations)
        if time.perf_counter() - t_start > s.max_time or (exhausted is not None and exhausted()):
            it -= 1
            break
        if best_goal is not None and (not s.rrt_star or extra_left <= 0):
            break
        if per_round > 1:  # a round of extensions flown together
            props = [propose() for _ in range(min(per_round, s.max_iterations - it + 1))]
            it += len(props) - 1
            props = [p for p in props if p is not None]
            results = steer.many([tree.payload[v] for v, _ in props], [w for _, w in props])
            simulated += len(props)
            for (v, _), res in zip(props, results):
                if not (res.reached and free(res, v)):
                    rejected += 1
                    continue
                k = tree.add(res.xy, res.payload, v, tree.cost[v] + res.cost, res.trajectory)
                if math.hypot(*(res.xy - goal)) <= s.goal_tolerance and (
                        best_goal is None or tree.cost[k] < tree.cost[best_goal]):
                    best_goal = k
            continue
        p = propose()
        if p is None:
            continue
        v, w = p
        res = steer(tree.payload[v], w)
        simulated += 1
        if not (res.reached and free(res, v)):
            rejected += 1
            if not (res.reached and waits) or (static is not None and not static(res)):
                continue
            # Waiting as an action: the same extension after a wait at v.
            found = None
            for dt in waits:
                if exhausted is not None and exhausted():
                    break
                waited += 1
                hold = wait(tree.payload[v], dt)
                simulated += 1
                if not (hold.reached and free(hold, v)):
                    break  # a longer wait holds through the same conflict
                t_go = tree.time[v] + float(hold.trajectory[-1, 0] - hold.trajectory[0, 0])
                r2 = steer(hold.payload, w)
                simulated += 1
                if r2.reached and edge_free(r2, t_go):
                    found = (hold, r2, t_go)
                    break
            if found is None:
                continue
            hold, res, t_go = found
            v = tree.add(hold.xy, hold.payload, v, tree.cost[v], hold.trajectory, t_go, wait=True)
        parent, cost, edge, payload, xy = v, tree.cost[v] + res.cost, res.trajectory, \
            res.payload, res.xy
        if s.rrt_star:
            # Choose the cheapest parent among near nodes by a flown edge to w.
            for j in tree.near(w, s.star_radius):
                if j == v or tree.cost[j] + math.hypot(*(w - tree.xy[j])) >= cost:
                    continue
                r2 = steer(tree.payload[j], w)
                simulated += 1
                if r2.reached and free(r2, j) and tree.cost[j] + r2.cost < cost:
                    parent, cost, edge, payload, xy = j, tree.cost[j] + r2.cost, \
                        r2.trajectory, r2.payload, r2.xy
                elif not (r2.reached and free(r2, j)):
                    rejected += 1
        k = tree.add(xy, payload, parent, cost, edge)
        if s.rrt_star:
            # Rewire: near nodes reached more cheaply through k (flown edges).
            for j in tree.near(xy, s.star_radius):
                if j == k or j == parent or tree.cost[k] + math.hypot(
                        *(tree.xy[j] - xy)) >= tree.cost[j]:
                    continue
                r3 = steer(tree.payload[k], tree.xy[j])
                simulated += 1
                if r3.reached and free(r3, k) and tree.cost[k] + r3.cost < tree.cost[j]:
                    delta = tree.cost[k] + r3.cost - tree.cost[j]
                    dt = (tree.time[k] + float(r3.trajectory[-1, 0] - r3.trajectory[0, 0])
                          - tree.time[j])
                    tree.parent[j] = k
                    tree.edges[j] = r3.trajectory
                    for m in tree.descendants(j):
                        tree.cost[m] += delta
                        tree.time[m] += dt
                elif not (r3.reached and free(r3, k)):
                    rejected += 1
        if math.hypot(*(xy - goal)) <= s.goal_tolerance:
            if best_goal is None or cost < tree.cost[best_goal]:
                best_goal = k
        if best_goal is not None and s.rrt_star:
            extra_left -= 1
    elapsed = time.perf_counter() - t_start
    if best_goal is None:
        why = ("wall-time budget" if elapsed > s.max_time else
               "steering budget" if exhausted is not None and exhausted() else
               "iteration budget")
        return PlanResult(False, f"no path within budget ({why}: {it} iterations, "
                                 f"{elapsed:.1f} s, {tree.n} nodes)", [], tree, it, simulated,
                          rejected, elapsed, waited)
    return PlanResult(True, "reached goal", tree.path_to(best_goal), tree, it, simulated,
                      rejected, elapsed, waited)
