"""The planner alone, with a fake steer (straight-line flights): seeded,
budgeted, RRT*, and free of pydrake."""

import math
import subprocess
import sys

import numpy as np

from rotorloss_drake.planning.params import PlannerSettings
from rotorloss_drake.planning.rrt import SteerResult, Tree, plan
from rotorloss_drake.planning.world import World, load_world

RADIUS = 0.25


def fake_steer(payload, target):
    """Flies straight to the target, arriving 0.05 m short (like a delta-ball)."""
    p = np.asarray(payload, float)
    d = target - p
    end = target - 0.05 * d / max(np.linalg.norm(d), 1e-9)
    s = np.linspace(0, 1, 30)[:, None]
    xy = p + s * (end - p)
    traj = np.column_stack([s[:, 0], xy, np.full(len(s), 3.0)])
    return SteerResult(True, end, end, traj, float(np.linalg.norm(end - p)), "reached")


def _run(world, seed=0, **kw):
    settings = PlannerSettings(seed=seed, **kw)

    def sample(rng):
        b = world.bounds
        return rng.uniform([b[0], b[2]], [b[1], b[3]])

    return plan(np.array(world.start), np.array(world.start), np.array(world.goal), fake_steer,
                sample, lambda r: world.segment_free(r.trajectory[:, 1:4], RADIUS), settings)


def test_finds_a_collision_free_path_on_the_default_field():
    w = load_world()
    r = _run(w)
    assert r.success and r.path[0] == 0
    assert np.linalg.norm(r.tree.xy[r.path[-1]] - w.goal) <= 0.5
    for i in r.path[1:]:
        assert w.segment_free(r.tree.edges[i][:, 1:4], RADIUS)


def test_same_seed_same_tree_different_seed_different_tree():
    w = load_world()
    a, b, c = _run(w, 3), _run(w, 3), _run(w, 4)
    assert a.tree.n == b.tree.n and np.array_equal(a.tree.xy[:a.tree.n], b.tree.xy[:b.tree.n])
    assert a.tree.n != c.tree.n or not np.array_equal(a.tree.xy[:a.tree.n], c.tree.xy[:c.tree.n])


def test_unreachable_goal_ends_with_no_path_within_budget():
    # The goal is walled in by a ring of pillars.
    ring = [[8 + 1.6 * math.cos(a), 8 + 1.6 * math.sin(a), 0.9]
            for a in np.linspace(0, 2 * math.pi, 10, endpoint=False)]
    w = World(pillars=ring, start=[1.0, 1.0], goal=[8.0, 8.0])
    r = _run(w, max_iterations=400)
    assert not r.success
    assert "no path within budget" in r.message and "iteration budget" in r.message
    assert r.iterations == 400 and r.edges_simulated > 0
    r = _run(w, max_iterations=10 ** 9, max_time=0.3)
    assert not r.success and "wall-time budget" in r.message


def test_a_steering_budget_ends_the_search_at_the_same_point_whatever_the_load():
    """``exhausted`` (the mission's obstacle replans: FLYs simulated
    afresh) stops the search after the same work on any machine."""
    ring = [[8 + 1.6 * math.cos(a), 8 + 1.6 * math.sin(a), 0.9]
            for a in np.linspace(0, 2 * math.pi, 10, endpoint=False)]
    w = World(pillars=ring, start=[1.0, 1.0], goal=[8.0, 8.0])
    calls = []

    def steer(payload, target):
        calls.append(1)
        return fake_steer(payload, target)

    def sample(rng):
        return rng.uniform([0.0, 0.0], [12.0, 12.0])
    runs = []
    for _ in range(2):
        calls.clear()
        r = plan(np.array(w.start), np.array(w.start), np.array(w.goal), steer, sample,
                 lambda r: w.segment_free(r.trajectory[:, 1:4], RADIUS),
                 PlannerSettings(seed=5, max_iterations=10 ** 6),
                 exhausted=lambda: len(calls) >= 25)
        runs.append(r)
        assert not r.success and "steering budget" in r.message
        assert len(calls) == 25 and r.edges_simulated == 25
    assert runs[0].tree.n == runs[1].tree.n


def test_rrt_star_is_not_longer_than_rrt_on_average():
    w = load_world()
    plain = [_run(w, s).path_length_m for s in range(8)]
    star = [_run(w, s, rrt_star=True, star_extra_iterations=100).path_length_m for s in range(8)]
    assert np.mean(star) <= np.mean(plain)


def test_nearest_is_exact():
    rng = np.random.default_rng(1)
    t = Tree.rooted([0.0, 0.0], None, capacity=8)
    pts = rng.uniform(0, 12, (3000, 2))
    for p in pts:
        t.add(p, None, 0, 0.0, None)
    for q in rng.uniform(0, 12, (50, 2)):
        brute = int(np.argmin(np.linalg.norm(t.xy[:t.n] - q, axis=1)))
        assert t.nearest(q) == brute


def test_planner_and_world_import_no_pydrake():
    code = ("import sys, rotorloss_drake.planning.rrt, rotorloss_drake.planning.world; "
            "assert not any(m.startswith('pydrake') for m in sys.modules), 'pydrake imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_tree_repair_prunes_branches_too_close_for_the_damaged_vehicle():
    from rotorloss_drake.planning.planner import prune_tree
    w = World(pillars=[[5.0, 5.0, 1.0]], start=[1.0, 1.0], goal=[11.0, 11.0])

    def edge(a, b):
        s = np.linspace(0, 1, 20)[:, None]
        xy = np.asarray(a) + s * (np.asarray(b) - np.asarray(a))
        return np.column_stack([s[:, 0], xy, np.full(len(s), 3.0)])

    t = Tree.rooted([1.0, 1.0], None)
    a = t.add(np.array([3.0, 1.0]), None, 0, 2.0, edge([1, 1], [3, 1]))  # far from the pillar
    b = t.add(np.array([5.0, 3.5]), None, a, 4.0, edge([3, 1], [5, 3.5]))  # hull 0.25 m clear
    c = t.add(np.array([7.0, 3.0]), None, b, 6.0, edge([5, 3.5], [7, 3]))  # child of b
    kept, pruned = prune_tree(t, w, RADIUS, keep_clearance=0.4, interval=0.05)
    assert pruned == 2 and t.valid[a] and not t.valid[b] and not t.valid[c]
    np.testing.assert_allclose(kept, [[1.0, 1.0], [3.0, 1.0]])
    assert t.nearest(np.array([5.0, 3.5])) in (0, a)  # pruned nodes are never nearest


def test_a_world_is_validated_once_where_it_is_loaded_and_again_only_if_changed(monkeypatch):
    import pytest

    from rotorloss_drake.planning.world import WorldError
    w = load_world(None, 0.2)  # the default field, validated for a 0.2 m hull
    calls = []
    real = World.validate
    monkeypatch.setattr(World, "validate", lambda self, r: (calls.append(r), real(self, r)))
    w.require_valid(0.2)  # what run_mission, prepare_route and plan_path call
    assert calls == []
    w.require_valid(0.3)  # another hull: checked again
    assert calls == [0.3]
    p = w.pillars[0]
    w.start = [p[0], p[1]]  # edited after the load: checked again, and refused
    with pytest.raises(WorldError, match="world start"):
        w.require_valid(0.3)


def fake_wait(payload, duration):
    """Holds where it is for ``duration`` s."""
    p = np.asarray(payload, float)
    ts = np.linspace(0.0, duration, 11)
    traj = np.column_stack([ts, np.repeat(p[None, :], len(ts), axis=0), np.full(len(ts), 3.0)])
    return SteerResult(True, p.copy(), p.copy(), traj, 0.0, "reached")


def test_waiting_as_an_action_lets_a_time_aware_plan_through_a_gate_that_opens_later():
    """A wall across the field with a gate at x = 5 that a mover blocks
    until t = 12 s: the time-aware plan without waits finds no way through in
    its budget of 40 samples (each edge takes 1 s, the gate is 4 edges away); with waits
    it waits before the gate, at the time the check says, and every edge
    of its path - the wait too - passes the check at its own times."""
    w = World(bounds=[0.0, 10.0, 0.0, 10.0], start=[5.0, 1.0], goal=[5.0, 9.0])

    def static(res):
        p = res.trajectory[:, 1:3]
        return bool(np.all((np.abs(p[:, 1] - 5.0) > 0.3) | (np.abs(p[:, 0] - 5.0) < 0.5)))

    def edge_free(res, t0):
        if not static(res):
            return False
        t = t0 + res.trajectory[:, 0] - res.trajectory[0, 0]
        near = np.hypot(res.trajectory[:, 1] - 5.0, res.trajectory[:, 2] - 5.0) < 1.5
        return bool(not np.any(near & (t < 12.0)))
    edge_free.static = static

    def sample(rng):
        return rng.uniform([4.5, 0.5], [5.5, 9.5])  # a narrow corridor

    def run(waits):
        return plan(np.array(w.start), np.array(w.start), np.array(w.goal), fake_steer, sample,
                    edge_free, PlannerSettings(seed=2, max_iterations=40, step=1.0,
                                               goal_bias=0.3),
                    start_time=0.0, wait=fake_wait, waits=waits)

    plain, waited = run(()), run([4.0, 8.0, 16.0])
    assert not plain.success and plain.waits_tried == 0
    assert waited.success and waited.waits_tried > 0
    tr = waited.tree
    kinds = [tr.wait[i] for i in waited.path]
    assert any(kinds)
    for i in waited.path[1:]:
        assert edge_free(SteerResult(True, None, None, tr.edges[i], 0.0), tr.time[tr.parent[i]])
        if tr.wait[i]:
            assert np.allclose(tr.xy[i], tr.xy[tr.parent[i]])
    # The path's clock: each node's time is its parent's plus its edge's duration.
    for i in waited.path[1:]:
        e = tr.edges[i]
        assert math.isclose(tr.time[i], tr.time[tr.parent[i]] + e[-1, 0] - e[0, 0])


def test_waits_need_a_time_aware_plain_rrt():
    w = World(start=[1.0, 1.0], goal=[8.0, 8.0])
    import pytest
    with pytest.raises(ValueError, match="time-aware"):
        plan(np.array(w.start), np.array(w.start), np.array(w.goal), fake_steer,
             lambda rng: rng.uniform(0, 10, 2), lambda r: True, PlannerSettings(),
             wait=fake_wait, waits=[1.0])


class _BatchSteer:
    """fake_steer, with ``many``: what a batched steering function offers."""

    def __init__(self):
        self.rounds = []

    def __call__(self, payload, target):
        return fake_steer(payload, target)

    def many(self, payloads, targets):
        self.rounds.append(len(payloads))
        return [fake_steer(p, w) for p, w in zip(payloads, targets)]


def test_rounds_of_extensions_find_a_collision_free_path_and_count_every_sample():
    w = load_world()
    steer = _BatchSteer()
    b = w.bounds
    r = plan(np.array(w.start), np.array(w.start), np.array(w.goal), steer,
             lambda rng: rng.uniform([b[0], b[2]], [b[1], b[3]]),
             lambda res: w.segment_free(res.trajectory[:, 1:4], RADIUS),
             PlannerSettings(seed=2), per_round=8)
    assert r.success and steer.rounds and max(steer.rounds) <= 8
    assert r.edges_simulated == sum(steer.rounds)
    assert r.iterations >= len(steer.rounds)  # every sample an iteration
    for i in r.path[1:]:
        assert w.segment_free(r.tree.edges[i][:, 1:4], RADIUS)
    # The iteration budget counts samples, not rounds.
    capped = plan(np.array(w.start), np.array(w.start), np.array([11.0, 11.0]), _BatchSteer(),
                  lambda rng: rng.uniform(0, 1, 2), lambda res: True,
                  PlannerSettings(seed=0, max_iterations=20, goal_tolerance=0.01), per_round=8)
    assert not capped.success and capped.iterations == 20


def test_rounds_of_extensions_need_plain_rrt_and_a_batched_steer():
    import pytest

    from rotorloss_drake.planning.params import PlannerParams
    w = World(start=[1.0, 1.0], goal=[8.0, 8.0])
    with pytest.raises(ValueError, match="steering function that flies batches"):
        plan(np.array(w.start), np.array(w.start), np.array(w.goal), fake_steer,
             lambda rng: rng.uniform(0, 10, 2), lambda r: True, PlannerSettings(), per_round=4)
    p = PlannerParams(extensions_per_round=4)
    p.rrt.rrt_star = True
    with pytest.raises(ValueError, match="planner.extensions_per_round = 4"):
        p.validate()
