"""Batched flights (rotorloss_drake.batch, planning/batched_flyer.py): N closed
loops in one diagram fly, flight by flight, what the ordinary diagram flies one
at a time."""

import dataclasses as dc
import math

import numpy as np
import pytest

from rotorloss_drake import cache, dynamics
from rotorloss_drake.config import Config
from rotorloss_drake.params import VehicleParams
from rotorloss_drake.planning.batched_flyer import BatchedFlyer
from rotorloss_drake.planning.flyer import ClosedLoopFlyer
from rotorloss_drake.planning.steer import FlyLibrary

# Round-off: numpy's elementwise functions against math's, summed over a
# few thousand steps (measured: at most 5e-13 m).
TOL_M = 1e-9


def test_the_dynamics_on_arrays_is_the_dynamics_of_each_vehicle():
    vp = VehicleParams()
    rng = np.random.default_rng(7)
    X = rng.normal(size=(17, 6))
    X[6] += 2.0
    X[13:] = rng.uniform(0.0, 900.0, (4, 6))
    U = rng.uniform(-50.0, 1100.0, (4, 6))  # outside [0, max] too: the motors clip
    H = rng.choice([0.0, 0.6, 1.0], size=(4, 6))
    xb = dynamics.plant_derivatives(list(X), list(U), list(H), vp)
    for j in range(6):
        xs = dynamics.plant_derivatives(X[:, j].tolist(), U[:, j].tolist(), H[:, j].tolist(), vp)
        assert np.array_equal(np.array([v[j] for v in xb]), np.array(xs))


@pytest.mark.parametrize("failed", [(), (4,), (2, 4), (1, 2), (2, 3, 4)])
def test_a_batch_flies_each_flight_as_the_single_diagram_does(failed):
    """Four rotors (jerk limit, heading), one lost (lambda schedule), two
    opposing (rate points, integral action), two adjacent (mirrored
    members), three lost (hover and land): statuses, stop times and end
    states of a batch of 4 equal the single flights'."""
    cfg = Config()
    single = ClosedLoopFlyer(cfg, failed)
    _, _, start = single.simulate(single.hover_node((0.0, 0.0)), (0.0, 0.0), 2.0)
    steps = [(1.0, 0.0), (-0.5, 0.8), (0.2, -1.0)]
    want = [single.simulate(start, w, 3.0, stop=(0.15, 0.3)) for w in steps]
    got = BatchedFlyer(cfg, failed, n=4).simulate([start] * 3, steps, 3.0, stop=(0.15, 0.3))
    assert len(got) == 3
    for (s1, tr1, end1), (s2, tr2, end2) in zip(want, got):
        assert s1 == s2
        assert tr1.shape == tr2.shape  # the same stop time
        assert np.max(np.abs(tr1 - tr2)) < TOL_M
        assert np.max(np.abs(end1.x - end2.x)) < TOL_M
        assert np.max(np.abs(end1.filt - end2.filt)) < TOL_M


def test_each_vehicle_stops_on_its_own_and_the_others_fly_on():
    cfg = Config()
    single = ClosedLoopFlyer(cfg, (4,))
    start = single.hover_node((0.0, 0.0))
    near, far = (0.05, 0.0), (1.0, 0.0)  # the first is inside its ball at once
    (s1, tr1, _), (s2, tr2, _) = BatchedFlyer(cfg, (4,), n=2).simulate(
        [start, start], [near, far], 3.0, stop=(0.5, 10.0))
    assert s1 == "reached" and tr1[-1, 0] == 0.0
    assert s2 == "reached" and tr2[-1, 0] > 0.1
    (s3, tr3, _), = BatchedFlyer(cfg, (4,), n=1).simulate([start], [far], 0.5)
    assert s3 == "done" and abs(tr3[-1, 0] - 0.5) < 1e-9


def test_the_fly_library_batched_is_the_library_flown_one_by_one():
    base = Config()
    libs = []
    with cache.disabled():
        for size in (1, 16):
            cfg = dc.replace(base, simulation=dc.replace(base.simulation, batch_size=size))
            flyer = ClosedLoopFlyer(cfg, (4,))
            p = cfg.planner
            libs.append(FlyLibrary(flyer, p.rrt.step, p.directions, p.calibration_time))
    one, batched = libs
    assert math.isclose(one.calibration.delta, batched.calibration.delta, abs_tol=TOL_M)
    assert one.calibration.horizon == batched.calibration.horizon
    for (w1, tr1, e1), (w2, tr2, e2) in zip(one.flights, batched.flights):
        assert np.array_equal(w1, w2) and tr1.shape == tr2.shape
        assert np.max(np.abs(tr1 - tr2)) < TOL_M and np.max(np.abs(e1.x - e2.x)) < TOL_M


def test_what_a_batch_cannot_fly_is_refused_by_name():
    cfg = Config()
    cont = dc.replace(cfg, controller=dc.replace(cfg.controller, rate_hz=0.0))
    with pytest.raises(ValueError, match="rate_hz = 0"):
        BatchedFlyer(cont, (4,), n=2)
    res = dc.replace(cfg, controller=dc.replace(cfg.controller, detector="residual"))
    assert "controller.detector" in BatchedFlyer.unsupported(res)
    with pytest.raises(ValueError, match="batch size 0"):
        BatchedFlyer(cfg, (4,), n=0)
    fb = BatchedFlyer(cfg, (4,), n=2)
    node = ClosedLoopFlyer(cfg, (4,)).hover_node((0.0, 0.0))
    with pytest.raises(ValueError, match="3 flights for a batch of 2"):
        fb.simulate([node] * 3, [(1.0, 0.0)] * 3, 1.0)
    with pytest.raises(ValueError, match="2 targets for 1 nodes"):
        fb.simulate([node], [(1.0, 0.0)] * 2, 1.0)
    bad = dc.replace(cfg, simulation=dc.replace(cfg.simulation, batch_size=0))
    with pytest.raises(ValueError, match="simulation.batch_size"):
        bad.validate()


def test_the_steering_function_flies_a_round_as_it_flies_each_extension():
    """SimulatorSteer.many: library flights where they apply, the rest one
    batch; each result the one its own call gives."""
    from rotorloss_drake.planning.planner import steer_for
    st = steer_for(Config(), (4,), 3.0)
    root = st.root((2.0, 2.0))
    moving = st(root, np.array([3.0, 2.0]))  # a flight's end: not the converged hover
    nodes = [root, moving.payload, moving.payload]
    targets = [np.array([2.0, 3.0]), np.array([3.5, 2.5]), np.array([3.0, 1.2])]
    before = st.simulated_calls
    got = st.many(nodes, targets)
    assert st.simulated_calls - before == 2  # the root's extension reuses the library
    for node, w, g in zip(nodes, targets, got):
        want = st(node, w)
        assert g.reached == want.reached and g.trajectory.shape == want.trajectory.shape
        assert np.max(np.abs(g.trajectory - want.trajectory)) < TOL_M
        assert np.max(np.abs(g.payload.x - want.payload.x)) < TOL_M


def test_a_ground_contact_in_a_batch_ends_that_flight_as_the_single_diagram_does():
    cfg = Config()
    single = ClosedLoopFlyer(cfg, (4,), altitude=0.2)  # a set-point below the hull
    node = single.hover_node((0.0, 0.0))
    node.x[2] = node.filt[2] = 1.0
    s1, tr1, end1 = single.simulate(node, (0.5, 0.0), 4.0, stop=(0.1, 0.3))
    (s2, tr2, end2), _ = BatchedFlyer(cfg, (4,), altitude=0.2, n=2).simulate(
        [node, node], [(0.5, 0.0), (0.0, 0.5)], 4.0, stop=(0.1, 0.3))
    assert s1 == s2 == "crashed" and tr1.shape == tr2.shape
    assert tr2[-1, 3] < cfg.vehicle.radius and tr2[-1, 0] < 4.0
    assert np.max(np.abs(end1.x - end2.x)) < TOL_M
