"""FLY on the closed-loop Simulator, reuse by symmetry, plans on the default
field, their execution, and the mission."""

import json
import math

import numpy as np
import pytest

from rotorloss_drake.cli import main
from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.mission import run_mission
from rotorloss_drake.planning.execute import execute
from rotorloss_drake.planning.planner import plan_case, steer_for, waypoint_targets
from rotorloss_drake.planning.symmetry import NodeState, relative_yaw, transform_state
from rotorloss_drake.planning.world import load_world


@pytest.mark.parametrize("failed", [(4,), (2, 4)])
def test_reused_flight_equals_a_fresh_simulation(failed):
    """Exact extension directions: a reused FLY is a hold of k controller
    periods (the spinning hover turning on its own) and then a library
    flight; simulated afresh, hold and step, it ends where the reuse says."""
    cfg = Config()
    cfg.planner.exact_directions = True
    st = steer_for(cfg, failed, 3.0)
    lib = st.library
    center, psi = (4.0, 7.0), 0.7
    x, f = transform_state(lib.canonical.x, lib.canonical.filt, center, psi)
    node = NodeState(x, f, (center, psi))
    bearing = 1.2
    target = (center[0] + math.cos(bearing), center[1] + math.sin(bearing))
    reused = lib.reuse(node, target)
    j, k = lib.aim(node, target)
    h = cfg.controller.period
    # The direction flown is the bearing asked for, to half a period's yaw advance.
    flown = psi + lib.yaw_rate * k * h + lib.angles[j]
    assert abs(math.remainder(flown - bearing, 2 * math.pi)) <= abs(lib.yaw_rate) * h / 2 + 1e-9
    assert 0 <= k <= lib.max_hold and lib.max_hold * abs(lib.yaw_rate) * h < 0.5  # <= one step
    # Afresh: hold at the node for k periods, then the library step, moved.
    _, hold, mid = st.flyer.simulate(NodeState(x, f), center, k * h)
    w = lib.flights[j][0]
    rot = psi + lib.yaw_rate * k * h
    c, s = math.cos(rot), math.sin(rot)
    tgt = (center[0] + c * w[0] - s * w[1], center[1] + s * w[0] + c * w[1])
    _, traj, end = st.flyer.simulate(mid, tgt, st.horizon)
    # Measured: within 2.6e-6 m over 8 bearings (the hold is a relative
    # equilibrium of the sampled closed loop to integration round-off).
    assert np.linalg.norm(end.x[0:3] - reused.payload.x[0:3]) < 1e-3
    assert reused.trajectory[-1, 0] == pytest.approx(k * h + st.horizon, abs=1e-6)
    assert abs(reused.payload.frame[1] - rot - lib.end_yaw[j]) < 1e-12


@pytest.mark.parametrize("failed", [(4,), ()])
def test_a_wait_from_the_converged_hover_equals_a_simulated_wait(failed):
    """The planner's wait (waiting as an action among movers) from the
    converged hover is the relative equilibrium, turned: simulated afresh
    for the same time it ends in the same state and flies the same track,
    to the centimetre (rotor 4 lost: 0.3-1.0 cm measured over 0.5-4 s, the
    spinning hover's own orbit, ~1.4 cm across; four rotors: exact)."""
    cfg = Config()
    st = steer_for(cfg, failed, 3.0)
    lib = st.library
    center, psi = (4.0, 7.0), (0.7 if lib.rotations else 0.0)
    x, f = transform_state(lib.canonical.x, lib.canonical.filt, center, psi)
    waited = st.wait(NodeState(x, f, (center, psi)), 4.0)
    assert waited.reached and waited.payload.frame is not None
    _, traj, end = st.flyer.simulate(NodeState(x, f), center, waited.trajectory[-1, 0])
    tol = 0.015 if lib.rotations else 1e-6
    assert np.linalg.norm(end.x[0:3] - waited.payload.x[0:3]) < tol
    assert abs(relative_yaw(waited.payload.x[6:10], end.x[6:10])) < (0.01 if failed else 1e-6)
    track = np.column_stack([np.interp(waited.trajectory[:, 0], traj[:, 0], traj[:, i])
                             for i in (1, 2, 3)])
    assert np.max(np.hypot(*(track - waited.trajectory[:, 1:4])[:, 0:2].T)) < tol
    # From a state that is not the converged hover the wait is simulated.
    calls = st.simulated_calls
    moving = NodeState(x + np.r_[np.zeros(3), 0.3, 0.0, 0.0, np.zeros(11)], f)
    w2 = st.wait(moving, 2.0)
    assert st.simulated_calls == calls + 1 and w2.trajectory[-1, 0] == pytest.approx(2.0)


def test_four_rotor_reuse_is_translation_only_and_exact_directions_is_opt_in():
    cfg = Config()
    assert not cfg.planner.exact_directions
    assert steer_for(cfg, (4,), 3.0).library.max_hold == 0  # the default: no holds
    cfg.planner.exact_directions = True
    lib = steer_for(cfg, (), 3.0).library
    assert not lib.rotations and lib.max_hold == 0


@pytest.mark.parametrize("failed", [(4,), (2, 4)])
def test_calibration_holds_on_an_unseen_flight(failed):
    """delta and T are measured on epsilon-steps in 4 directions; an
    epsilon-step in a direction the calibration never flew (22.5 deg), by a
    different path (a fresh closed loop with a fixed set-point), must enter
    the delta-ball within T and then stay in it, and its residual over the
    last 2 s of 8 s must lie well inside delta."""
    from rotorloss_drake.simulate import simulate_flight
    cfg = Config()
    st = steer_for(cfg, failed, 3.0)
    node = st.root((0.0, 0.0))
    a = math.radians(22.5)
    goal = (cfg.planner.rrt.step * math.cos(a), cfg.planner.rrt.step * math.sin(a), 3.0)
    res = simulate_flight(cfg, goal=goal, x0=node.x, initial_failed=failed, duration=8.0)
    err = np.linalg.norm(res.x[0:3] - np.array(goal)[:, None], axis=0)
    outside = np.flatnonzero(err > st.delta)
    assert len(outside) and res.t[outside[-1]] <= st.horizon  # settled into delta within T
    assert np.max(err[res.t >= 6.0]) < 0.5 * st.delta


@pytest.mark.parametrize("failed", [(4,), (2, 4)])
def test_plan_and_fly_it_collision_free_to_the_goal(failed):
    cfg = Config()
    w = load_world()
    cp = plan_case(cfg, w, failed, seed=0)
    r = cp.result
    assert r.success, r.message
    flight = r.flight()
    assert w.segment_free(flight[:, 1:4], cfg.vehicle.radius)
    ex = execute(cfg, w, failed, r.tree.payload[0], waypoint_targets(cp), cp.steer.delta,
                 duration=2 * flight[-1, 0] + 20)
    assert ex.collision_free and not ex.crashed
    assert ex.reached_goal and ex.goal_error_m < cp.steer.delta
    assert np.linalg.norm(ex.x[0:2, -1] - w.goal) < cp.steer.delta + 0.3


def test_plan_cli_json(capsys, tmp_path):
    rc = main(["plan", "--failed", "4", "--seed", "2", "--json", "--plot",
               str(tmp_path / "fig20.png")])
    r = json.loads(capsys.readouterr().out)
    assert rc == 0 and r["success"]
    for k in ("path", "flight", "nodes", "edges_simulated", "edges_rejected", "planning_time_s",
              "path_length_m", "delta_m", "vehicle_radius_m", "world"):
        assert k in r
    t = np.array(r["flight"])[:, 0]
    assert np.max(np.diff(t)) <= 0.05 + 1e-9
    # Anyone can re-check the flight against the world.
    from rotorloss_drake.planning.world import World
    world = World(bounds=r["world"]["bounds"], pillars=r["world"]["pillars"])
    assert world.segment_free(np.array(r["flight"])[:, 1:4], r["vehicle_radius_m"])
    assert (tmp_path / "fig20.png").stat().st_size > 20_000


@pytest.mark.parametrize("args, fragment", [
    (["plan", "--start", "3", "2.2"], "inside pillar"),
    (["plan", "--goal", "13", "1"], "outside the workspace"),
    (["plan", "--failed", "2,3,4"], "infeasible"),
    (["plan", "--failed", "3,4"], "adjacent"),
    (["mission", "--failed", "4", "--failure-time", "-1"], ">= 0"),
])
def test_plan_bad_input(capsys, args, fragment):
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2 and fragment in err and err.count("\n") == 1, err


@pytest.mark.parametrize("text, fragment", [
    ("", "empty"), ("pillars: [[1, 2]]", "malformed"), ("pilars: []", "unknown key"),
    ("pillars: [[5, 5, 1]]\nstart: [5, 5]", "inside pillar"),
    ("pillars: []\naltitude: -1", "altitude"),
])
def test_bad_world_files(capsys, tmp_path, text, fragment):
    p = tmp_path / "w.yaml"
    p.write_text(text)
    rc = main(["plan", "--world", str(p)])
    err = capsys.readouterr().err
    assert rc == 2 and fragment in err, err


def test_mission_one_rotor_reaches_the_goal():
    cfg = Config()
    r = run_mission(cfg, load_world(), [RotorFailure([4], 15.0)], seed=0)
    assert r.outcome == "reached_goal" and r.success
    assert r.info["root_matches_converged_hover"]["matched"]
    assert r.min_clearance_m > 0 and not r.info["collision"]


def test_mission_three_lost_hovers_and_lands(capsys):
    rc = main(["mission", "--failed", "2,4", "--failure-time", "10", "--failed", "3",
               "--failure-time", "20", "--json"])
    r = json.loads(capsys.readouterr().out)
    assert rc == 0
    for k in ("success", "outcome", "crashed", "failure_time", "replan_time_s",
              "min_clearance_m", "flight", "world"):
        assert k in r
    assert r["outcome"] == "landed" and r["success"] and not r["crashed"]
    # Descent at controller.position.land_speed = 0.5 m/s to contact.
    assert abs(r["touchdown_vertical_speed_m_s"] - 0.5) < 0.1
