"""Moving obstacles (issue 13): the motion model, the world file's checks,
sensing, the time-aware edge check, and missions that replan around movers."""

import dataclasses as dc
import json
import math

import numpy as np
import pytest

from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.mission import run_mission
from rotorloss_drake.mission.evasion import approach_clearance, evasion_target
from rotorloss_drake.planning.movers import (
    Mover,
    Prediction,
    predicted_clearance,
    remembered,
    sense,
    true_clearance,
)
from rotorloss_drake.planning.planner import moving_edge_checker
from rotorloss_drake.planning.rrt import SteerResult
from rotorloss_drake.planning.world import World, WorldError, load_world
from rotorloss_drake.plotting.planning_figures import plot_mission_movers


def test_motion_model_against_hand_computed_positions():
    # A 3 m x 4 m rectangle's corners at 0.5 m/s: perimeter 14 m, 28 s a loop.
    m = Mover(0.3, 0.5, [[0, 0], [3, 0], [3, 4], [0, 4]])
    assert m.perimeter == pytest.approx(14.0)
    t = [0.0, 2.0, 6.0, 10.0, 15.0, 26.0, 28.0, 30.0]
    want = [[0, 0], [1, 0], [3, 0], [3, 2], [2.5, 4], [0, 1], [0, 0], [1, 0]]
    np.testing.assert_allclose(m.position(t), want, atol=1e-12)
    np.testing.assert_allclose(m.velocity([1.0, 7.0, 15.0, 27.0]),
                               [[0.5, 0], [0, 0.5], [-0.5, 0], [0, -0.5]], atol=1e-12)
    # A scalar time gives one point; a shuttle (two waypoints) turns back.
    s = Mover(0.3, 1.0, [[1, 1], [4, 1]])
    np.testing.assert_allclose(s.position(4.0), [3, 1])
    np.testing.assert_allclose(s.velocity(4.0), [-1, 0])
    # One waypoint (or speed 0): standing still.
    for still in (Mover(0.3, 1.0, [[2, 2]]), Mover(0.3, 0.0, [[2, 2], [5, 5]])):
        np.testing.assert_allclose(still.position([0.0, 7.0]), [[2, 2], [2, 2]])
        np.testing.assert_allclose(still.velocity(3.0), [0, 0])


def test_sensing_range_and_constant_velocity_prediction():
    m = Mover(0.5, 1.0, [[0, 5], [10, 5]])  # at (2, 5) at t = 2, moving +x
    # Surface within 3 m of the vehicle: known; 3.01 m: not.
    assert [p.index for p in sense([m], (2.0, 1.5), 2.0, 3.0, 10.0)] == [0]
    assert sense([m], (2.0, 1.49), 2.0, 3.0, 10.0) == []
    (p,) = sense([m], (2.0, 1.5), 2.0, 3.0, 10.0)
    np.testing.assert_allclose(p.at([2.0, 5.0]), [[2, 5], [5, 5]])
    # Clearance of a hull (0.25) at (5, 6) at t = 5: 1 m - 0.5 - 0.25; with a
    # 1 s time tolerance the mover may be anywhere from (4, 5) to (6, 5) -
    # still 1 m; at (7, 5) the tolerance brings it to 1 m away instead of 2.
    c = predicted_clearance([p], [5.0, 5.0, 5.0], [[5, 6], [7, 5], [7, 5]], 0.25, 0.0)
    np.testing.assert_allclose(c, [0.25, 1.25, 1.25])
    c = predicted_clearance([p], [5.0], [[7, 5]], 0.25, 1.0)
    np.testing.assert_allclose(c, [0.25])
    # Beyond the horizon the prediction is not used.
    assert predicted_clearance([p], [13.0], [[13, 5]], 0.25, 0.0)[0] == math.inf
    # The truth: where the mover really is.
    np.testing.assert_allclose(true_clearance([m], [2.0], [[2, 6]], 0.25), [0.25])


def test_a_mover_out_of_sight_is_remembered_widened_and_absent_near_the_vehicle():
    """Issue 21: a shuttle seen leaving at 1 m/s is kept, its radius growing
    by growth x speed per second since it was last seen; where the vehicle
    was at the check that no longer saw it, it cannot be sooner than its
    speed allows.  A reversal out of sight stays inside the region."""
    m = Mover(0.4, 1.0, [[4, 2], [4, 8]])  # at (4, 3) at t = 1, moving +y; turns at t = 6
    memory = {}
    seen = sense([m], (4.0, 0.0), 1.0, 3.0, 10.0)
    assert [p.index for p in seen] == [0]
    assert remembered(memory, seen, (4.0, 0.0), 1.0, 3.0, 1.0) == []
    # At t = 2 it is 4 m away, its surface 3.6 m: out of range, remembered.
    assert sense([m], (4.0, 0.0), 2.0, 3.0, 10.0) == []
    (r,) = remembered(memory, [], (4.0, 0.0), 2.0, 3.0, 1.0)
    assert not r.seen and r.t == 1.0 and r.growth == pytest.approx(1.0)
    np.testing.assert_allclose(r.radius_at([1.0, 4.0]), [0.4, 3.4])
    # The true position after the turn, at t = 9 (back at y = 6), lies in the
    # widened region with growth 2 (every path), not in the bare prediction.
    (r2,) = remembered(dict(memory), [], (4.0, 0.0), 2.0, 3.0, 2.0)
    truth = m.position(9.0)
    assert np.hypot(*(truth - r2.at(9.0)[0])) <= r2.radius_at(9.0)[0]
    bare = dc.replace(r, growth=0.0, unseen_xy=None)
    assert predicted_clearance([bare], [9.0], [truth], 0.0)[0] > 0
    assert predicted_clearance([r2], [9.0], [truth], 0.0)[0] < 0
    # Near the vehicle the absence bound holds: at the vehicle's own
    # position 2 s after the check, the disc grown at 2 m/s (radius 6.4 m
    # around (4, 6) at t = 4) would say -0.4 m beyond a 0.1 m hull; the
    # mover's surface was > 3 m away at t = 2 and it moves at 1 m/s, so the
    # clearance is at least 3 - 2 - 0 - 0.1.
    c = predicted_clearance([r2], [4.0], [[4.0, 0.0]], 0.1)[0]
    assert c == pytest.approx(3.0 - 2.0 - 0.1)
    # Forgotten when its horizon from the last sighting ends.
    assert remembered(memory, [], (4.0, 0.0), 11.5, 3.0, 1.0) == []
    # Seen again: the fresh prediction replaces it.
    again = sense([m], (4.0, 4.0), 12.0, 3.0, 10.0)
    assert remembered(memory, again, (4.0, 4.0), 12.0, 3.0, 1.0) == []
    assert memory[0].t == 12.0


def test_time_aware_edge_check_sees_the_mover_when_the_flight_passes():
    # An edge from (0, 0) to (4, 0) in 4 s; a mover crossing x = 2 upward,
    # at (2, 0) at t = 12.  Started at t0 = 10 the flight is at x = 2 at
    # t = 12: blocked; started at t0 = 0 it passed long before: free.  A
    # frozen snapshot at the sensing time (t = 0, mover at y = -12) would
    # call both free.
    pred = Prediction(0, 0.0, np.array([2.0, -12.0]), np.array([0.0, 1.0]), 0.3, 20.0)
    tt = np.linspace(0.0, 4.0, 81)
    traj = np.column_stack([tt, tt, 0 * tt, 3 + 0 * tt])
    res = SteerResult(True, traj[-1, 1:3], None, traj, 4.0)
    free = moving_edge_checker(lambda r: True, [pred], 0.25, 0.2, 0.5, 0.05)
    assert not free(res, 10.0)
    assert free(res, 0.0)
    assert free(res, 20.0)


@pytest.mark.parametrize("text, fragment", [
    ("moving_obstacles: [{radius: -0.3, speed: 1, waypoints: [[1, 1]]}]",
     "moving_obstacles[0].radius = -0.3"),
    ("moving_obstacles: [{radius: 0.3, speed: -1, waypoints: [[1, 1]]}]",
     "moving_obstacles[0].speed = -1"),
    ("moving_obstacles: [{radius: 0.3, speed: .nan, waypoints: [[1, 1]]}]",
     "moving_obstacles[0].speed = nan"),
    ("moving_obstacles: [{radius: 0.3, speed: 1, waypoints: []}]",
     "moving_obstacles[0].waypoints = []"),
    ("moving_obstacles: [{radius: 0.3, speed: 1, waypoints: [[1, 1], [13, 2]]}]",
     "moving_obstacles[0].waypoints[1] (13, 2) is outside the workspace"),
    ("moving_obstacles: [{radius: 0.3, speed: 1, waypoints: [[1, .nan]]}]",
     "moving_obstacles[0].waypoints[0] = [1, nan]"),
    ("moving_obstacles: [{radius: 0.3, speed: 1}]", "has no 'waypoints'"),
    ("moving_obstacles: [{radius: 0.3, speed: 1, waypoints: [[1, 1]], colour: red}]",
     "unknown key 'colour'"),
    ("sensing_range: -1", "sensing_range = -1"),
])
def test_bad_mover_definitions_are_one_line_errors_exit_2(tmp_path, capsys, text, fragment):
    from rotorloss_drake.cli import main
    path = tmp_path / "w.yaml"
    path.write_text("pillars: []\n" + text + "\n")
    with pytest.raises(WorldError) as e:
        load_world(path).validate(0.25)
    assert fragment in str(e.value) and "\n" not in str(e.value)
    assert main(["mission", "--world", str(path), "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1


def test_evasion_target_leaves_the_predicted_sweep():
    # A mover 3 m away coming straight at a vehicle that holds at (2, 2), at
    # 0.5 m/s: holding meets it; an evasion at 0.4 m/s sideways does not.
    p = Prediction(0, 0.0, np.array([5.0, 2.0]), np.array([-0.5, 0.0]), 0.4, 10.0)
    args = dict(t=0.0, speed=0.4, look=4.5, radius=0.65, time_tolerance=1.5)
    stay = approach_clearance([p], (2.0, 2.0), [(2.0, 2.0)], **args)
    assert stay[0] < 0
    tg, sc = evasion_target([p], (2.0, 2.0), distance=2.5, static_free=lambda a, b: True,
                            **args)
    assert sc >= 0 and abs(tg[1] - 2.0) >= 1.0  # off the sweep, sideways
    assert approach_clearance([p], (2.0, 2.0), [tg], **args)[0] == pytest.approx(sc)
    # Nearest safe point first: nothing nearer is safe.
    a = 2 * np.pi * np.arange(16) / 16
    ring = np.vstack([(2.0, 2.0) + r * np.column_stack([np.cos(a), np.sin(a)])
                      for r in np.arange(0.5, np.hypot(*(tg - 2.0)) - 1e-6, 0.5)])
    assert np.all(approach_clearance([p], (2.0, 2.0), ring, **args) < 0)
    # A static check forbidding y > 2 (a wall): it evades the other way.
    tg2, sc2 = evasion_target([p], (2.0, 2.0), distance=2.5,
                              static_free=lambda a, b: b[1] <= 2.0, **args)
    assert sc2 >= 0 and tg2[1] <= 1.0
    # Nothing free: it stays, with the best score it has.
    tg3, sc3 = evasion_target([p], (2.0, 2.0), distance=2.5,
                              static_free=lambda a, b: False, **args)
    np.testing.assert_allclose(tg3, [2.0, 2.0])
    assert sc3 == pytest.approx(stay[0])


def test_example_world_has_two_crossing_movers():
    w = load_world("rotorloss_drake/worlds/movers.yaml")
    w.validate(0.25)
    assert len(w.movers) == 2 and w.sensing_range == 3.0


def _world(movers, **kw):
    return World(bounds=[0, 8, 0, 5, 0, 6], pillars=[[4.0, 4.3, 0.5]], start=[1.0, 2.0],
                 goal=[7.0, 2.0], route=[[1.0, 2.0], [7.0, 2.0]], moving_obstacles=movers,
                 sensing_range=3.0, name="movers_test", **kw)


def test_a_blocked_route_triggers_an_obstacle_replan(capsys, tmp_path):
    # A mover standing still on the route, unknown until sensed: the vehicle
    # holds, replans around it and reaches the goal; the loss comes late.
    w = _world([{"radius": 0.4, "speed": 0.0, "waypoints": [[4.0, 2.0]]}])
    r = run_mission(Config(), w, [RotorFailure([4], 30.0)], seed=0)
    reasons = [e["reason"] for e in r.info["replans"]]
    assert "obstacle" in reasons
    assert r.info["sensed"][0]["mover"] == 0
    assert r.outcome == "reached_goal", r.info.get("strike_with")
    assert r.info["min_clearance_moving_m"] > 0


def test_two_crossing_movers_and_a_rotor_loss_reach_the_goal(capsys, tmp_path):
    w = _world([{"radius": 0.3, "speed": 0.3, "waypoints": [[3.0, 0.6], [3.0, 3.6]]},
                {"radius": 0.3, "speed": 0.3, "waypoints": [[5.5, 3.6], [5.5, 0.6]]}])
    r = run_mission(Config(), w, [RotorFailure([4], 6.0)], seed=0)
    assert [e["reason"] for e in r.info["replans"]].count("rotor_loss") == 1
    assert r.outcome == "reached_goal", (r.outcome, r.info.get("replan_message"))
    assert r.min_clearance_m > 0 and r.info["min_clearance_moving_m"] > 0
    assert r.info["strike_time_s"] is None
    # The flight of examples/movers_figure.py (docs/figures/mission_movers.png), drawn.
    png = tmp_path / "mission_movers.png"
    plot_mission_movers(w, r, str(png), "rotor 4 lost at 6 s, two movers")
    assert png.stat().st_size > 10_000


def test_without_replans_the_vehicle_still_waits_for_a_mover_and_resumes():
    # No obstacle replans allowed: a long shuttle crosses the route at
    # 0.5 m/s, down at t = 6 s and up at 12 s, then is away for half a
    # minute.  The mission never flies on blind: it holds (or evades) while
    # the route is blocked and resumes its plan once the mover has passed.
    import dataclasses as dc
    c = Config()
    c = dc.replace(c, planner=dc.replace(c.planner, max_obstacle_replans=0))
    w = World(bounds=[0, 8, 0, 12, 0, 6], pillars=[[6.0, 8.0, 0.5]], start=[1.0, 2.0],
              goal=[7.0, 2.0], route=[[1.0, 2.0], [7.0, 2.0]], sensing_range=3.0,
              moving_obstacles=[{"radius": 0.4, "speed": 0.5,
                                 "waypoints": [[3.5, 5.0], [3.5, 0.5], [3.5, 11.5]]}],
              name="shuttle_test")
    r = run_mission(c, w, [RotorFailure([4], 40.0)], seed=0)
    assert not any(e["reason"] == "obstacle" for e in r.info["replans"])
    assert r.info.get("obstacle_resumes"), r.info
    assert r.info["strike_time_s"] is None
    assert r.info["min_clearance_moving_m"] > 0
    assert r.outcome == "reached_goal"


def test_mission_json_reports_movers(capsys, tmp_path):
    from rotorloss_drake.cli import main
    path = tmp_path / "w.yaml"
    path.write_text("bounds: [0, 8, 0, 5, 0, 6]\npillars: [[4.0, 4.3, 0.5]]\nstart: [1, 2]\n"
                    "goal: [7, 2]\nroute: [[1, 2], [7, 2]]\n"
                    "moving_obstacles: [{radius: 0.4, speed: 0, waypoints: [[4, 2]]}]\n")
    assert main(["mission", "--world", str(path), "--failed", "4", "--failure-time", "30",
                 "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)  # strict JSON
    assert out["world"]["moving_obstacles"] == [{"radius": 0.4, "speed": 0.0,
                                                  "waypoints": [[4.0, 2.0]]}]
    assert out["min_clearance_moving_m"] > 0
    assert {e["reason"] for e in out["replans"]} <= {"obstacle", "rotor_loss"}
    assert any(e["reason"] == "obstacle" for e in out["replans"])
    assert out["evasions"] >= 0 and out["blocked_time_s"] >= 0
    assert isinstance(out["obstacle_resumes"], list)
    assert isinstance(out["transition_evasions"], list)


def test_the_study_tables_in_the_planning_docs_are_the_data():
    """docs/planning.md quotes the committed moving-obstacle study: its tables
    are recomputed here from the Parquet rows under docs/studies/moving/."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import failing_table, mission_tables, mover_tables
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    rows = ResultStore.reader(root / "docs" / "studies" / "moving").read_rows()
    assert len(rows) == 200
    assert mission_tables(rows).split("\n\n")[0] in doc
    assert mover_tables(rows) in doc
    listing = (root / "docs" / "studies" / "moving" / "failing_cases.md").read_text()
    assert failing_table(rows, True) in listing
    assert sum(r["outcome"] != "recovered" for r in rows) == listing.count("\n| ") - 1


def test_the_guarded_study_tables_in_the_planning_docs_are_the_data():
    """docs/planning.md quotes the study rerun with the guard (the route
    checked for the whole mission, hold, evade, resume) on the same 200 case
    ids: its tables and the before/after comparison are recomputed here from
    the Parquet rows under docs/studies/moving_guarded/."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import (
        compare_outcomes,
        failing_table,
        guarded,
        mission_tables,
        mover_tables,
    )
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    new = ResultStore.reader(root / "docs" / "studies" / "moving_guarded")
    old = ResultStore.reader(root / "docs" / "studies" / "moving")
    assert guarded(new) and not guarded(old)
    rows = new.read_rows()
    assert len(rows) == 200
    assert mission_tables(rows).split("\n\n")[0] in doc
    assert mover_tables(rows, flown_on_after_cap=False) in doc
    assert compare_outcomes(old.read_rows(), rows) in doc
    listing = (root / "docs" / "studies" / "moving_guarded" / "failing_cases.md").read_text()
    assert failing_table(rows, True) in listing
    assert sum(r["outcome"] != "recovered" for r in rows) == listing.count("\n| ") - 1


def test_the_out_of_sight_ablation_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 8": the two arms' counts, wall times and
    the strike list are recomputed from docs/studies/moving_s8_*."""
    import pathlib
    import statistics

    from rotorloss_drake.campaign.results import ResultStore
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    arms = {}
    for name in ("remember", "forget"):
        rows = ResultStore.reader(root / "docs" / "studies" / f"moving_s8_{name}").read_rows()
        assert len(rows) == 36
        n = {o: sum(r["mission_outcome"] == o for r in rows)
             for o in ("reached_goal", "crashed", "no_path")}
        w = sorted(r["wall_s"] for r in rows)
        arms[name] = rows
        assert (f"| {n['reached_goal']} | {n['crashed']} | {n['no_path']} | "
                f"{statistics.median(w):.0f} s / {w[int(0.9 * len(w))]:.0f} s |") in doc, name
    ids = {r["case_id"] for r in ResultStore.reader(
        root / "docs" / "studies" / "moving_flown").read_rows()}
    before = [r for r in ResultStore.reader(root / "docs" / "studies" / "moving_flown")
              .read_rows()]
    now = [r for r in arms["forget"] if r["case_id"] in ids]
    assert len(ids) == 33 and len(now) == 33

    def counts(rows):
        return "{} reached, {} struck, {} `no_path`".format(
            *(sum(r["mission_outcome"] == o for r in rows)
              for o in ("reached_goal", "crashed", "no_path")))
    assert f"the default now gives {counts(now)}" in doc.replace("\n  ", " ")
    b = counts(before).replace(" reached, ", " / ").replace(" struck, ", " / ")
    assert f"against {b.replace(' `no_path`', '')} for the session-6 code" in \
        doc.replace("\n  ", " ")
    for r in arms["forget"]:
        if r["strike"]:
            what = "mover" if r["strike_with"] == "moving_obstacle" else r["strike_with"]
            assert (f"| {r['case_id']} | {r['failed']} | {r['world']} | {what} | "
                    f"{r['strike_time_s']:.2f} | {r['failure_time']:.2f} |") in doc, r["case_id"]


def test_the_hold_point_moves_during_the_failure_transition():
    # The mission moves a held vehicle's set-point away from a predicted
    # mover, also while the failure transition owns it: rotor 4 lost at 1 s
    # in a hover at (2, 2); once held, the hold point moves 1 m in +x, and
    # the damaged vehicle settles there (its precession circle averaged).
    from rotorloss_drake import dynamics
    from rotorloss_drake.mission import hold_point as _hold_point
    from rotorloss_drake.planning.execute import ChunkedFlight
    from rotorloss_drake.planning.symmetry import NodeState
    c = Config()
    w = _world([])
    x0 = np.array(dynamics.hover_state(c.vehicle, (2.0, 2.0, w.altitude)))
    fl = ChunkedFlight(c, w, (), NodeState(x0, x0[0:6].copy()), [[2.0, 2.0]], 0.1,
                       failures=[RotorFailure([4], 1.0)], hold_on_failure=True,
                       stop_at_goal=False)
    fl.advance_to(0.9)
    assert not fl.held()
    fl.advance_to(1.5)
    assert fl.held()
    np.testing.assert_allclose(fl.hold_point(), [2.0, 2.0], atol=0.3)
    fl.move_hold([3.0, 2.0])
    np.testing.assert_allclose(fl.hold_point(), [3.0, 2.0])
    fl.advance_to(16.0)
    t, x = fl.trajectory()
    np.testing.assert_allclose(_hold_point(t, x, window=2.0), [3.0, 2.0], atol=0.1)
    assert np.min(x[2]) > 2.0  # no fall on the way


def test_evasion_prefers_a_buffer_beyond_the_margin():
    # The same threat as above: the nearest clear point clears it by
    # 0.36 m; with prefer = 0.5 m the chosen point clears it by 0.5 m or
    # more, farther away.
    p = Prediction(0, 0.0, np.array([5.0, 2.0]), np.array([-0.5, 0.0]), 0.4, 10.0)
    args = dict(t=0.0, speed=0.4, look=4.5, radius=0.65, time_tolerance=1.5)
    tg0, sc0 = evasion_target([p], (2.0, 2.0), distance=2.5, static_free=lambda a, b: True,
                              **args)
    tg, sc = evasion_target([p], (2.0, 2.0), distance=2.5, static_free=lambda a, b: True,
                            prefer=0.5, **args)
    assert sc >= 0.5 > sc0 >= 0
    assert np.hypot(*(tg - 2.0)) > np.hypot(*(tg0 - 2.0))


@pytest.mark.slow
@pytest.mark.parametrize("remember", [False, True])
def test_a_mover_reversing_outside_the_sensing_range_causes_no_strike(remember):
    """Issue 21: a shuttle crosses the route, turns back where the vehicle
    cannot see it (4.3 m from the route's nearest point, beyond the 3 m
    range) and comes back across the route at 1 m/s: the constant-velocity
    prediction made before the turn is wrong, and the mission must still
    keep clear - it senses the mover again every sense_interval and
    (``planner.remember_movers``) remembers it, widened, while out of sight
    - with a loss of rotor 4 on the way."""
    cfg = Config()
    cfg.planner.remember_movers = remember
    w = World(bounds=[0, 8, 0, 8, 0, 6], pillars=[[6.5, 6.5, 0.4]], start=[1.0, 2.0],
              goal=[7.0, 2.0], route=[[1.0, 2.0], [7.0, 2.0]], sensing_range=3.0,
              moving_obstacles=[{"radius": 0.4, "speed": 1.0,
                                 "waypoints": [[4.0, 0.3], [4.0, 6.7]]}],
              name="reversing_test")
    r = run_mission(cfg, w, [RotorFailure([4], 12.0)], seed=0)
    assert r.info["strike_time_s"] is None, (r.info.get("strike_with"), r.info["strike_time_s"])
    assert r.info["min_clearance_moving_m"] > 0
    assert r.outcome in ("reached_goal", "no_path"), r.outcome


def test_the_unchosen_ids_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 8": the ids not chosen for strikes, their
    counts and the transition from the guarded study, from the rows."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import compare_outcomes
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    rows = ResultStore.reader(root / "docs" / "studies" / "moving_s8_more").read_rows()
    old = ResultStore.reader(root / "docs" / "studies" / "moving_guarded").read_rows()
    n = {o: sum(r["mission_outcome"] == o for r in rows)
         for o in ("reached_goal", "crashed", "no_path")}
    assert (f"**{len(rows)} missions: {n['reached_goal']} reached the goal, {n['crashed']} "
            f"struck, {n['no_path']} `no_path`**") in doc
    for line in compare_outcomes(old, rows).split("\n"):
        assert line in doc
    assert f"strikes in {n['crashed']} of {len(rows)}" in doc


def test_a_moving_box_strikes_as_a_box_turned_along_its_travel():
    """Issue 25's forklifts: a box 2 m x 1 m driving along a square loop at
    1 m/s; distances by hand, on its sides, at a corner and inside, on the
    leg along x and on the leg along y."""
    from rotorloss_drake.planning.movers import Mover, true_clearance
    m = Mover(0.0, 1.0, [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]], size=[2.0, 1.0])
    assert m.radius == pytest.approx(0.5 * np.hypot(2.0, 1.0))
    hull = 0.25
    t = np.full(4, 2.0)  # at (2, 0), heading 0
    xy = np.array([[2.0, 2.0], [4.0, 0.0], [4.0, 2.0], [2.0, 0.2]])
    np.testing.assert_allclose(m.clearance(t, xy, hull),
                               [1.5 - hull, 1.0 - hull, np.hypot(1.0, 1.5) - hull, -0.3 - hull],
                               atol=1e-12)
    t = np.full(2, 12.0)  # at (10, 2), heading +y: the long side along y
    np.testing.assert_allclose(m.clearance(t, [[10.0, 4.0], [12.0, 2.0]], hull),
                               [1.0 - hull, 1.5 - hull], atol=1e-12)
    assert m.heading(12.0)[0] == pytest.approx(np.pi / 2)
    w = World(moving_obstacles=[{"size": [2.0, 1.0], "speed": 1.0,
                                 "waypoints": [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0],
                                               [0.0, 10.0]]}])
    np.testing.assert_allclose(true_clearance(w.movers, [2.0], [[2.0, 2.0]], hull), [1.25])


def test_a_moving_box_in_range_is_predicted_as_its_box_and_remembered_as_its_disc():
    """The forklift of the test above, seen at t = 2 s at (2, 0) heading +x
    at 1 m/s: predicted as the 2 m x 1 m box sliding along x (distances by
    hand, with a time tolerance that sweeps it 1 m), and once out of range
    as the half-diagonal disc (it may have turned).  Warehouse case 5 of
    session 9 was cornered by the disc, which leaves no room between a
    forklift's lane and the wall."""
    w = World(moving_obstacles=[{"size": [2.0, 1.0], "speed": 1.0,
                                 "waypoints": [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0],
                                               [0.0, 10.0]]}])
    hull = 0.25
    (p,) = sense(w.movers, (2.0, 3.0), 2.0, 3.0, 10.0)
    assert p.radius == pytest.approx(0.5 * np.hypot(2.0, 1.0))
    np.testing.assert_allclose(p.half, [1.0, 0.5])
    np.testing.assert_allclose(p.axis, [1.0, 0.0], atol=1e-12)
    t = np.full(4, 3.0)  # predicted at (3, 0)
    xy = np.array([[3.0, 1.0], [5.0, 0.0], [5.0, 1.5], [3.0, 0.0]])
    np.testing.assert_allclose(predicted_clearance([p], t, xy, hull),
                               [0.5 - hull, 1.0 - hull, np.hypot(1.0, 1.0) - hull, -0.5 - hull],
                               atol=1e-12)
    # A tolerance of 0.5 s: centres (2.5..3.5, 0), the box swept to x in [1.5, 4.5].
    np.testing.assert_allclose(predicted_clearance([p], t[:2], xy[:2], hull, 0.5),
                               [0.5 - hull, 0.5 - hull], atol=1e-12)
    # The disc would have left 1 - 1.118 < 0 above the box: no room there.
    assert predicted_clearance([dc.replace(p, half=None)], [3.0], [[3.0, 1.0]], 0.0)[0] < 0
    # Out of range: remembered as the disc, grown.
    # Out of range (the vehicle at (20, 20) at t = 3 s): remembered as the
    # disc, grown at 2 x its speed for the 1 s since it was seen.
    (r,) = remembered({0: p}, [], (20.0, 20.0), 3.0, 3.0, 2.0)
    assert not r.seen
    c = predicted_clearance([r], [3.0], [[3.0, 2.0]], hull)[0]
    assert c == pytest.approx(2.0 - (p.radius + 2.0 * 1.0 * 1.0) - hull, abs=1e-9)


def test_the_session_9_mover_rows_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 9": the transition tables of the 17
    session-8 strikes and of the unchosen ids, the strike counts, from the
    committed rows."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import compare_outcomes
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    studies = root / "docs" / "studies"
    old = ResultStore.reader(studies / "moving_s8_forget").read_rows() + \
        ResultStore.reader(studies / "moving_s8_more").read_rows()
    for name in ("moving_s9_strikes", "moving_s9_more"):
        rows = ResultStore.reader(studies / name).read_rows()
        ids = {r["case_id"] for r in rows}
        for line in compare_outcomes([r for r in old if r["case_id"] in ids], rows).split("\n"):
            assert line in doc, line
    strikes = ResultStore.reader(studies / "moving_s9_strikes").read_rows()
    gone = sum(r["mission_outcome"] != "crashed" for r in strikes)
    assert f"**No longer strike: {gone} of {len(strikes)}**" in doc
    more = ResultStore.reader(studies / "moving_s9_more").read_rows()
    n = sum(r["mission_outcome"] == "crashed" for r in more)
    ids = {r["case_id"] for r in more}
    n_old = sum(r["mission_outcome"] == "crashed" for r in old if r["case_id"] in ids)
    assert (f"**On these {len(more)} ids the mission strikes in {n} "
            f"({100 * n / len(more):.1f} %), against {n_old} ({100 * n_old / len(more):.1f} %) "
            "in session 8**") in doc


def test_a_mover_that_may_reverse_is_predicted_on_its_line_behind_as_ahead():
    """planner.mover_reversal (issue 21, case 80's shuttle): a 1 m/s mover of
    radius 0.4 m seen at (0, 0) at t = 0 driving +x is, 2 s later, anywhere
    from (-2, 0) to (2, 0); without reversal only at (2, 0).  By hand, for a
    0.2 m hull: at (-3, 0), 1 - 0.6 = 0.4 m (5 - 0.6 = 4.4 m without); at
    (0, 1), 1 - 0.6 = 0.4 m either way (the line passes under it: sqrt(4 + 1)
    - 0.6 without reversal); the swept capsule reaches 10 s behind too."""
    from rotorloss_drake.planning.movers import Prediction, predicted_clearance, swept_clearance
    kw = dict(index=0, t=0.0, p=np.zeros(2), v=np.array([1.0, 0.0]), radius=0.4, horizon=10.0)
    fwd, rev = Prediction(**kw), Prediction(**kw, reversal=True)
    xy, t = np.array([[-3.0, 0.0], [0.0, 1.0]]), np.array([2.0, 2.0])
    np.testing.assert_allclose(predicted_clearance([fwd], t, xy, 0.2), [4.4, 5 ** 0.5 - 0.6])
    np.testing.assert_allclose(predicted_clearance([rev], t, xy, 0.2), [0.4, 0.4])
    # A time tolerance widens the window to [1, 3] s: reversal reaches 3 m behind.
    np.testing.assert_allclose(predicted_clearance([rev], t[:1], xy[:1], 0.2, 1.0), [-0.6])
    np.testing.assert_allclose(swept_clearance([rev], [[-9.0, 1.0]], 0.2), [0.4])
    assert swept_clearance([fwd], [[-9.0, 1.0]], 0.2)[0] > 8.0


def test_a_reversal_is_predicted_behind_for_its_horizon_only():
    """planner.mover_reversal_horizon (session 18): the same 1 m/s mover,
    reversal predicted for 1.5 s.  By hand, for a 0.2 m hull at t = 2 s: at
    (-3, 0) it reaches 1.5 m behind, 3 - 1.5 - 0.6 = 0.9 m (0.4 m without the
    cap); at (1, 0), ahead, nothing changes, -0.6 m; the swept capsule
    reaches 1.5 m behind, so (-9, 1) is sqrt(7.5^2 + 1) - 0.6 m clear.  The
    mission's sensing passes the parameter into every prediction."""
    from rotorloss_drake.planning.movers import (
        Mover,
        Prediction,
        predicted_clearance,
        sense,
        swept_clearance,
    )
    kw = dict(index=0, t=0.0, p=np.zeros(2), v=np.array([1.0, 0.0]), radius=0.4, horizon=10.0)
    cap = Prediction(**kw, reversal=True, reversal_horizon=1.5)
    xy, t = np.array([[-3.0, 0.0], [1.0, 0.0]]), np.array([2.0, 2.0])
    np.testing.assert_allclose(predicted_clearance([cap], t, xy, 0.2), [0.9, -0.6])
    np.testing.assert_allclose(swept_clearance([cap], [[-9.0, 1.0]], 0.2),
                               [(7.5 ** 2 + 1) ** 0.5 - 0.6])
    shuttle = Mover(0.4, 1.0, [[0.0, 0.0], [5.0, 0.0]])
    (p,) = sense([shuttle], (0.0, 1.0), 0.0, 3.0, 10.0, True, 1.5)
    assert p.reversal and p.reversal_horizon == 1.5


def test_a_turn_seen_is_remembered_and_predicted_as_the_shuttle_flies():
    """planner.mover_turns: a shuttle between (0, 0) and (6, 0) at 1 m/s,
    seen just before and just after each end, is predicted from then on
    as it really moves - turning back at both ends (hand-computed); one end
    seen, it turns there only; a turn not seen is not predicted."""
    from rotorloss_drake.mission.guard import Guard
    m = Mover(0.3, 1.0, [[0.0, 0.0], [6.0, 0.0]])
    g = Guard(dc.replace(Config(), planner=dc.replace(Config().planner, mover_turns=True)),
              World(moving_obstacles=[{"radius": 0.3, "speed": 1.0,
                                       "waypoints": [[0.0, 0.0], [6.0, 0.0]]}],
                    sensing_range=100.0), 0, [], {}, None)
    p = g.sense([3.0, 3.0], 5.9)[0]
    assert p.ends is None
    p = g.sense([3.0, 3.0], 6.1)[0]  # turned at (6, 0) in between
    np.testing.assert_allclose(g.turns[0], [[6.0, 0.0]], atol=1e-12)
    assert g.info["turns_seen"] == [{"time": 6.1, "mover": 0, "at": [6.0, 0.0]}]
    assert p.ends == (pytest.approx(-0.1), math.inf)  # behind it; the other end unseen
    t = np.linspace(6.1, 12.0, 60)  # until the unseen end at (0, 0): as it flies
    np.testing.assert_allclose(p.at(t), m.position(t), atol=1e-9)
    assert p.at(14.0)[0, 0] == pytest.approx(-2.0)  # beyond it: straight on
    q = g.sense([3.0, 3.0], 13.0)[0]  # heading +x from (1, 0): the (6, 0) end ahead
    assert q.ends == (-math.inf, pytest.approx(5.0))
    t = np.linspace(13.0, 23.0, 201)
    np.testing.assert_allclose(q.at(t), m.position(t), atol=1e-9)  # turns at 6, not at 0
    far = np.linspace(19.0, 23.0, 5)
    assert np.all(q.at(far)[:, 0] < 6.0)
    g.sense([3.0, 3.0], 17.9)
    g.sense([3.0, 3.0], 18.1)  # at (6, 0) again: the same turn
    assert len(g.turns[0]) == 1
    g.sense([3.0, 3.0], 23.9)
    g.sense([3.0, 3.0], 24.1)  # turned at (0, 0)
    np.testing.assert_allclose(g.turns[0], [[6.0, 0.0], [0.0, 0.0]], atol=1e-12)
    r = g.sense([3.0, 3.0], 25.0)[0]
    assert r.ends == (pytest.approx(-1.0), pytest.approx(5.0))
    t = np.linspace(25.0, 35.0, 201)
    np.testing.assert_allclose(r.at(t), m.position(t), atol=1e-9)  # both ends
    # The window check covers the true place: the stretch turned back in
    # the window (a point just inside the end, 1 s either side of the turn).
    c = predicted_clearance([r], np.array([30.0]), np.array([[5.9, 0.0]]), 0.0,
                            time_tolerance=1.0)
    assert c[0] == pytest.approx(-0.3)  # the mover's centre passes it in the window
    a, b = r.span(np.array([29.0]), np.array([31.0]))
    np.testing.assert_allclose([a[0], b[0]], [[5.0, 0.0], [6.0, 0.0]], atol=1e-9)
    # Off by default: no turn is kept.
    g0 = Guard(Config(), g.world, 0, [], {}, None)
    g0.sense([3.0, 3.0], 5.9)
    assert g0.sense([3.0, 3.0], 6.1)[0].ends is None and not g0.turns


def test_the_session_12_mover_rows_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 12": the default code on ids never flown
    since the guarded study, and planner.mover_reversal on the session-9
    strikes - the transition tables and counts, from the committed rows."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import compare_outcomes
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    studies = root / "docs" / "studies"
    guarded = ResultStore.reader(studies / "moving_guarded").read_rows()
    rows = ResultStore.reader(studies / "moving_s12").read_rows()
    for line in compare_outcomes(guarded, rows).split("\n"):
        assert line in doc, line
    n = {k: sum(r["mission_outcome"] == k for r in rows)
         for k in ("reached_goal", "crashed", "no_path")}
    assert (f"**{len(rows)} missions: {n['reached_goal']} reached the goal, {n['crashed']} "
            f"struck, {n['no_path']} `no_path`**") in doc
    wall = [r["wall_s"] for r in rows]
    assert (f"median {np.median(wall):.0f} s, 90th percentile {np.percentile(wall, 90):.0f} s"
            in doc)
    assert n["crashed"] == 0
    s9 = ResultStore.reader(studies / "moving_s9_strikes").read_rows() + \
        ResultStore.reader(studies / "moving_s9_more").read_rows()
    rev = ResultStore.reader(studies / "moving_s12_reversal").read_rows()
    for line in compare_outcomes(s9, rev).split("\n"):
        assert line in doc, line


def _assert_failures_listed(rows, text):
    """Every mission of ``rows`` that did not reach the goal has its row in
    ``text`` (the docs' failing-mission table)."""
    from rotorloss_drake.campaign.summary import cause
    for r in rows:
        if r["mission_outcome"] != "reached_goal":
            assert (f"| {r['case_id']} | {r['failed']} | {r['world']} | "
                    f"{r['failure_time']:.2f} | {r['mission_outcome']} | {cause(r)} |") in text


def test_the_session_13_mover_rows_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 13: the mover study, flown on": the default
    code on the ids of moving_s12 and moving_s13 - outcome transition
    against the guarded study, counts, mover and segment tables, every
    mission that did not reach the goal, wall time; and the README's line."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import compare_outcomes, mover_tables, segment_table
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    studies = root / "docs" / "studies"
    guarded = ResultStore.reader(studies / "moving_guarded").read_rows()
    s13 = ResultStore.reader(studies / "moving_s13").read_rows()
    rows = ResultStore.reader(studies / "moving_s12").read_rows() + s13
    ids = {r["case_id"] for r in rows}
    assert len(ids) == len(rows)  # no id flown twice
    assert compare_outcomes(guarded, rows) in doc
    assert mover_tables(rows, flown_on_after_cap=False) in doc
    assert segment_table(rows) in doc
    assert segment_table([r for r in guarded if r["case_id"] in ids]) in doc
    n = {k: sum(r["mission_outcome"] == k for r in rows)
         for k in ("reached_goal", "crashed", "no_path")}
    assert (f"**{len(rows)} missions: {n['reached_goal']} reached the goal, {n['crashed']} "
            f"struck, {n['no_path']} `no_path`**") in doc
    _assert_failures_listed(rows, doc)
    for r in rows:
        if r["strike"]:
            struck = r["strike_with"].replace("moving_obstacle", "mover")
            assert (f"| {r['case_id']} | {r['failed']} | {struck} | {r['strike_time_s']:.2f} | "
                    f"{r['failure_time']:.2f} | "
                    f"{r['strike_time_s'] - r['failure_time']:.2f} | ") in doc
    wall = [r["wall_s"] for r in s13]
    assert (f"{len(s13)} session-13 rows: median {np.median(wall):.0f} s, 90th percentile "
            f"{np.percentile(wall, 90):.0f} s") in doc


def test_the_session_14_mover_rows_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 14: the mover study's remaining ids": the
    rows of moving_s14 with those of sessions 12 and 13 - counts, outcome
    transition against the guarded study, mover and segment tables, every
    session-14 mission that did not reach the goal and its strikes, wall
    time; and the README's line."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import compare_outcomes, mover_tables, segment_table
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    section = doc.split("### Session 14: the mover study's remaining ids")[1].split("\n### ")[0]
    studies = root / "docs" / "studies"
    guarded = ResultStore.reader(studies / "moving_guarded").read_rows()
    s14 = ResultStore.reader(studies / "moving_s14").read_rows()
    rows = (ResultStore.reader(studies / "moving_s12").read_rows()
            + ResultStore.reader(studies / "moving_s13").read_rows() + s14)
    ids = {r["case_id"] for r in rows}
    assert len(ids) == len(rows)  # no id flown twice
    n = {k: sum(r["mission_outcome"] == k for r in rows)
         for k in ("reached_goal", "crashed", "no_path")}
    assert (f"**{len(rows)} missions: {n['reached_goal']} reached the goal, {n['crashed']} "
            f"struck, {n['no_path']} `no_path`**") in section
    assert compare_outcomes(guarded, rows) in section
    assert mover_tables(rows, flown_on_after_cap=False) in section
    assert segment_table(rows) in section
    _assert_failures_listed(s14, section)
    for r in s14:
        if r["strike"]:
            assert f"| {r['case_id']} | {r['failed']} | " \
                   f"{r['strike_with'].replace('moving_obstacle', 'mover')} | " \
                   f"{r['strike_time_s']:.2f} | " in section
    wall = [r["wall_s"] for r in s14]
    assert (f"{len(s14)} session-14 rows: median {np.median(wall):.0f} s, 90th percentile "
            f"{np.percentile(wall, 90):.0f} s") in section
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"sessions 12-14, the default code on {len(rows)} of the 200 ids: "
            f"{n['reached_goal']} reach the goal, {n['crashed']} strike, {n['no_path']} end "
            "held (`no_path`)") in readme


def test_the_session_15_sector_rows_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 15: flown candidates from heading sectors":
    the rows of moving_s15 (the sector order, on the 20 strikes of sessions
    12-14 and 40 other ids drawn by a seeded generator) against the same ids
    before - counts, outcome transitions, every mission that did not reach
    the goal, wall time."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import compare_outcomes
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    section = doc.split("### Session 15: flown candidates from heading sectors")[1].split(
        "\n### ")[0]
    studies = root / "docs" / "studies"
    before = [r for d in ("moving_s12", "moving_s13", "moving_s14")
              for r in ResultStore.reader(studies / d).read_rows()]
    old = {r["case_id"]: r for r in before}
    rows = ResultStore.reader(studies / "moving_s15").read_rows()
    strikes = sorted(i for i, r in old.items() if r["mission_outcome"] == "crashed")
    assert len(strikes) == 20 and set(strikes) <= {r["case_id"] for r in rows}
    kinds = ("reached_goal", "crashed", "no_path")
    for name, sub in (("The 20 strikes", [r for r in rows if r["case_id"] in strikes]),
                      ("The others", [r for r in rows if r["case_id"] not in strikes])):
        ids = sorted(r["case_id"] for r in sub)
        o = [sum(old[i]["mission_outcome"] == k for i in ids) for k in kinds]
        n = [sum(r["mission_outcome"] == k for r in sub) for k in kinds]
        assert (f"**{name}, {len(ids)} ids ({', '.join(map(str, ids))}):** before "
                f"{o[0]} / {o[1]} / {o[2]}, after **{n[0]} / {n[1]} / {n[2]}**") in section
        assert compare_outcomes([old[i] for i in ids], sub) in section
    _assert_failures_listed(rows, section)
    # The weighted estimate for the 200 ids (the drawn ids stand for their groups).
    new = {r["case_id"]: r["mission_outcome"] for r in rows}
    est = {}
    for k in ("reached_goal", "crashed"):
        e = sum(new[i] == k for i in strikes)
        for group in ("reached_goal", "no_path"):
            drawn = [i for i in new if i not in strikes and old[i]["mission_outcome"] == group]
            size = sum(r["mission_outcome"] == group for r in before)
            e += size * sum(new[i] == k for i in drawn) / len(drawn)
        est[k] = e
    text = " ".join(section.split())
    assert (f"gives about {est['reached_goal']:.0f} reached the goal and {est['crashed']:.0f} "
            f"struck of the 200") in text
    assert (f"{est['reached_goal'] / 2:.0f} % and {est['crashed'] / 2:.1f} % against the "
            "targets") in text
    after = [r["strike_time_s"] - r["failure_time"] for r in rows
             if r["strike_with"] in ("pillar", "wall") and r["strike_time_s"] > r["failure_time"]]
    assert 0.6 <= min(after) and max(after) <= 0.9
    wall = [r["wall_s"] for r in rows]
    assert (f"{len(rows)} session-15 rows: median {np.median(wall):.0f} s, 90th percentile "
            f"{np.percentile(wall, 90):.0f} s") in section
    # The fresh-seed study's ids flown again.
    fresh_old = ResultStore.reader(studies / "moving_fresh").read_rows()
    fresh = ResultStore.reader(studies / "moving_fresh_s15").read_rows()
    assert {r["case_id"] for r in fresh} <= {r["case_id"] for r in fresh_old}
    o = [sum(r["mission_outcome"] == k for r in fresh_old) for k in kinds]
    n = [sum(r["mission_outcome"] == k for r in fresh) for k in kinds]
    assert (f"before {o[0]} / {o[1]} / {o[2]}, after **{n[0]} / {n[1]} / {n[2]}** (reached "
            "the goal / struck / `no_path`)") in section
    assert compare_outcomes(fresh_old, fresh) in section
    _assert_failures_listed(fresh, section)
    wall = [r["wall_s"] for r in fresh]
    assert (f"{len(fresh)} fresh rows: median {np.median(wall):.0f} s, 90th percentile "
            f"{np.percentile(wall, 90):.0f} s") in section
    readme = " ".join((root / "README.md").read_text().split())
    st = [new[i] for i in strikes]
    others = [new[i] for i in new if i not in strikes]
    assert (f"on those 20 strikes: {st.count('reached_goal')} reach the goal, "
            f"{st.count('crashed')} strike, {st.count('no_path')} end held, and on "
            f"{len(others)} other ids {others.count('crashed')} new strike") in readme
    assert (f"on the fresh-seed study's {len(fresh)} ids {n[0]} reach the goal, {n[1]} strikes, "
            f"{n[2]} end held ({o[0]}, {o[1]}, {o[2]} before)") in readme


def test_the_fresh_mover_study_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 13: fields and mover patterns not used for
    tuning": counts, tables, every mission that did not reach the goal and
    the wall time, from the rows under docs/studies/moving_fresh."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import mover_tables, segment_table
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    store = ResultStore.reader(root / "docs" / "studies" / "moving_fresh")
    assert store.manifest["spec"]["seed"] == 20261222
    rows = store.read_rows()
    n = {k: sum(r["mission_outcome"] == k for r in rows)
         for k in ("reached_goal", "crashed", "no_path")}
    assert (f"**{len(rows)} fresh missions: {n['reached_goal']} reached the goal, "
            f"{n['crashed']} struck, {n['no_path']} `no_path`**") in doc
    assert mover_tables(rows, flown_on_after_cap=False) in doc
    assert segment_table(rows) in doc
    _assert_failures_listed(rows, doc)
    wall = [r["wall_s"] for r in rows]
    assert (f"median {np.median(wall):.0f} s, 90th percentile {np.percentile(wall, 90):.0f} s "
            f"per mission ({len(rows)} fresh rows)") in doc


def _doc_section(title):
    import pathlib
    doc = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "planning.md").read_text()
    assert f"\n### {title}\n" in doc, title
    return doc.split(f"\n### {title}\n")[1].split("\n### ")[0]


def _assert_lines_in(lines, section):
    """Every non-empty line of a study module's output is in the section."""
    for line in lines:
        if line.strip():
            assert line in section, line


def test_the_session_16_17_mover_rows_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Sessions 16-17: the mover study's other ids at the
    sector-order code": the rows of moving_s16 against the same ids in
    sessions 12-14, and the 200 ids joined with session 15's rows
    (studies/mover_study.py prints both); and the README's line."""
    import pathlib

    from rotorloss_drake.studies.mover_study import AFTER, counts, later_lines, rows_of, union_lines
    root = pathlib.Path(__file__).resolve().parents[2]
    studies = root / "docs" / "studies"
    section = _doc_section("Sessions 16-17: the mover study's other ids at the sector-order code")
    _assert_lines_in(later_lines(studies) + union_lines(studies), section)
    rows = list(rows_of(studies, AFTER).values())
    assert sorted(r["case_id"] for r in rows) == list(range(200))
    a = counts(rows)
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"sessions 15-17, all 200 ids at the sector-order code: {a[0]} reach the goal, "
            f"{a[1]} strike, {a[2]} end held") in readme


def test_the_session_17_mover_levers_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 17: levers on the replan cap, the replan's
    root and the shuttles' reversal": each lever's rows against the default
    code's (studies/mover_study.py --capped / --compare)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import capped_lines, lever_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 17: levers on the replan cap, the replan's root and the "
                           "shuttles' reversal")
    capped = [studies / d for d in ("moving_s17_replans", "moving_s17_replans_b")
              if (studies / d / "results").is_dir()]
    _assert_lines_in(capped_lines(capped, studies=studies), section)
    for d in ("moving_s17_settled", "moving_s17_reversal"):
        _assert_lines_in(lever_lines(studies / d, studies), section)


def test_the_session_18_mover_levers_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 18": the three levers together and the
    reversal predicted for 4.5 s, each against the default code's rows, the
    converged-hover lever's and each other's on the same ids, and the three
    levers on the fresh-seed spec (studies/mover_study.py --compare --base)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import lever_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 18: the three levers together, and a reversal predicted "
                           "for the hold's window")
    combined, short = studies / "moving_s18_combined", studies / "moving_s18_short"
    _assert_lines_in(lever_lines(combined, studies), section)
    _assert_lines_in(lever_lines(combined, studies, ("moving_s17_settled",))[:1], section)
    _assert_lines_in(lever_lines(studies / "moving_fresh_s18_combined", studies,
                                 ("moving_fresh_s15",)), section)
    _assert_lines_in(lever_lines(short, studies), section)
    for base in ("moving_s17_settled", "moving_s18_combined"):
        _assert_lines_in(lever_lines(short, studies, (base,))[:1], section)
    whole = [short] + [studies / f"moving_s18_short_{d}" for d in ("lo", "hi", "hi2")]
    lines = lever_lines(whole, studies)
    assert lines[0].startswith("**200 ids (0, 1, 2,")
    _assert_lines_in(lines, section)
    from rotorloss_drake.studies.mover_study import counts, rows_in
    n = counts(rows_in(whole).values())
    readme = " ".join((studies.parents[1] / "README.md").read_text().split())
    assert f"{n[0]} reach the goal, {n[1]} strike, {n[2]} end held;" in readme
    fresh = [studies / "moving_fresh_s18_short", studies / "moving_fresh_s18_short_b"]
    lines = lever_lines(fresh, studies, ("moving_fresh_s15",))
    assert lines[0].startswith("**49 ids (0, 1, 2,")
    _assert_lines_in(lines, section)


def test_the_session_19_mover_levers_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 19": waiting as an action, and with the
    turning points seen, on the 30 random ids against the default code and
    each other; the waits on all 200 ids and on the fresh-seed spec
    (studies/mover_study.py --compare --base); and the README's line."""
    import pathlib

    from rotorloss_drake.studies.mover_study import counts, lever_lines, rows_in
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 19: waiting as an action in the replans, and the turning "
                           "points seen")
    waits, turns = studies / "moving_s19_waits", studies / "moving_s19_turns_waits"
    _assert_lines_in(lever_lines(waits, studies), section)
    _assert_lines_in(lever_lines(turns, studies), section)
    _assert_lines_in(lever_lines(turns, studies, ("moving_s19_waits",)), section)
    rest = [studies / f"moving_s19_waits_{d}" for d in ("lo", "hi")]
    _assert_lines_in(lever_lines(rest, studies), section)
    lines = lever_lines([waits] + rest, studies)
    assert lines[0].startswith("**69 ids (0, 1, 2,")
    _assert_lines_in(lines[:1], section)
    n = counts(rows_in([waits] + rest).values())
    readme = " ".join((studies.parents[1] / "README.md").read_text().split())
    assert f"{n[0]} reach the goal, {n[1]} strike, {n[2]} end held" in readme
    short = studies / "moving_s19_short_waits"
    _assert_lines_in(lever_lines(short, studies), section)
    _assert_lines_in(lever_lines(short, studies, ("moving_s18_short",)), section)
    fresh = lever_lines(studies / "moving_fresh_s19_waits", studies, ("moving_fresh_s15",))
    assert fresh[0].startswith("**49 ids (0, 1, 2,")
    _assert_lines_in(fresh, section)


def test_the_session_20_mover_levers_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 20": the transition's flown re-evasion,
    holds out of the movers' lanes and the swing-checked holds, each on the
    study's 20 struck ids and a sample of the rest, against the default code
    (studies/mover_study.py --compare)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import lever_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 20: three levers on the mover study's 20 strikes")
    for dirs in ([studies / "moving_s20_tfe_a", studies / "moving_s20_tfe_b"],
                 studies / "moving_s20_lanes", studies / "moving_s20_exposure",
                 [studies / "moving_s20_all_a", studies / "moving_s20_all_b"]):
        _assert_lines_in(lever_lines(dirs, studies), section)
    fresh = [studies / "moving_fresh_s20_all_a", studies / "moving_fresh_s20_all_b"]
    lines = lever_lines(fresh, studies, ("moving_fresh_s15",))
    assert lines[0].startswith("**49 ids (0, 1, 2,")
    _assert_lines_in(lines, section)


def test_the_mover_case_report_counts_replans_by_their_root():
    """studies/mover_case.py: the printed report counts the replans that
    found a path, and those from a root that was not the converged hover."""
    from rotorloss_drake.studies.mover_case import report_lines
    row = {"case_id": 7, "failed": "4", "failure_time": 6.73, "world": "default",
           "mission_outcome": "crashed", "strike": True, "strike_with": "moving_obstacle",
           "strike_time_s": 142.35}
    info = {"obstacle_replans": [
        {"time": 38.8, "success": False, "edges_simulated": 10,
         "root_matches_converged_hover": False},
        {"time": 66.4, "success": True, "edges_simulated": 328,
         "root_matches_converged_hover": True},
        {"time": 70.0, "success": False, "message": "inside a pillar's clearance"}],
        "transition_hold": None,
        "flown_choices": [{"time": 137.2, "kind": "hold", "index": 0, "flown": 4,
                           "clear": False, "moving_m": -0.168, "static_m": 0.2855,
                           "to": [8.7, 4.86]}]}
    out = report_lines(row, info, after=100.0)
    assert out[0].endswith("crashed, struck a moving_obstacle at 142.35 s")
    assert out[1] == ("obstacle replans: 3, 1 found a path; 2 from a root that was not the "
                      "converged hover, 0 of them found a path")
    assert len(out) == 3 + 3 + 1 + 1
    assert "-0.168 / 0.2855 [8.7, 4.86]" in out[-1]


def test_the_mover_study_scripts_refuse_bad_input_in_one_line(capsys):
    """studies/mover_study.py and mover_case.py: a directory without results,
    a case id outside the spec - a one-line error and exit 2, nothing flown."""
    from rotorloss_drake.studies import mover_case, mover_study
    for main, argv, words in (
            (mover_study.main, ["--compare", "/nonexistent"], "not a directory with campaign"),
            (mover_case.main, ["examples/campaigns/movers.yaml", "999"], "cases 0-199"),
            (mover_case.main, ["examples/campaigns/movers.yaml", "-1"], "cases 0-199")):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        assert words in capsys.readouterr().err


def test_where_the_default_code_stands_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Flown manoeuvres": the summary table of the default
    code on the mover, fresh-seed, warehouse and static studies."""
    import pathlib

    from rotorloss_drake.campaign.results import union_rows
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    text = (studies.parent / "planning.md").read_text()
    # (up to the target-by-target table, whose rows have labels of their own)
    block = text.split("**Where the default code stands**")[1].split("\n## ")[0]
    block = block.split("**Where issue 21 stands, target by target**")[0]

    def rows(*dirs):
        return union_rows([str(studies / d) for d in dirs])[0]

    def line(rs):
        n = len(rs)
        goal = sum(r["mission_outcome"] == "reached_goal" for r in rs)
        landed = sum(r["mission_outcome"] == "landed" for r in rs)
        struck = sum(bool(r["strike"]) for r in rs)
        held = sum(r["mission_outcome"] == "no_path" for r in rs)
        return f"| {n} | {goal} | {landed} | {struck} | {held} |"
    movers = rows("moving_s20_all_a", "moving_s20_all_b")
    tables = {"movers (": movers,
              "movers, fresh seeds": rows("moving_fresh_s20_all_a", "moving_fresh_s20_all_b"),
              "warehouse (": rows("warehouse/s20_levers_a", "warehouse/s20_levers_b",
                                  "warehouse/s21_defaults_a", "warehouse/s21_defaults_b"),
              "static fields": rows("static_s15", "static_s19", "static_s19_b")}
    for label, rs in tables.items():
        row = [ln for ln in block.splitlines() if ln.startswith("| " + label)]
        assert len(row) == 1 and line(rs) in row[0], label
    n = len(movers)
    goal = sum(r["mission_outcome"] == "reached_goal" for r in movers)
    struck = [r for r in movers if r["strike"]]
    static = tables["static fields"]
    clean = sum(not r["strike"] for r in static)
    flat = " ".join(block.split())
    assert (f"among movers {100 * goal / n:.1f} % reach the goal (target ≥ 90 %) and "
            f"{100 * len(struck) / n:.1f} % strike") in flat
    assert f"on static fields {100 * clean / len(static):.1f} % fly without contact" in flat
    outside = sum(not r["failure_in_exposure"] for r in struck)
    assert f"{outside} of the mover study's {len(struck)} strikes" in flat
    assert [r["case_id"] for r in static if r["strike"] and not r["failure_in_exposure"]] \
        == [147]
    held = [r for r in movers if r["mission_outcome"] == "no_path"]
    assert all(r["obstacle_replans"] >= 12 for r in held)
    assert f"All {len(held)} held mover missions used the 12 obstacle replans" in flat


def test_the_session_21_blocks_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 21": planner.count_unsettled_failures on
    the capped ids, and the residual detector's samples of the mover and
    static studies (studies/mover_study.py --capped / --compare)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import capped_lines, lever_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 21: the strikes and new strikes read again, and failed replans "
                           "from unsettled roots")
    base = ("moving_s20_all_a", "moving_s20_all_b")
    lines = capped_lines([studies / "moving_s21_uncounted"], studies=studies, base=base)
    _assert_lines_in(lines, section)
    assert "151 reached the goal (75.5 %), 20 struck (10.0 %), 29 `no_path`" in lines[-4]
    # The residual sample as session 21 left it (session 22 flew more ids into it).
    first = (0, 1, 6, 7, 10, 17, 19, 23, 29, 31, 37, 43, 48, 57, 61, 67, 68, 70, 92, 99, 105,
             106, 109, 123, 128, 129, 133, 138, 145, 152, 156, 166, 173, 175, 181, 182, 190, 194)
    _assert_lines_in(lever_lines(studies / "moving_s21_residual_a", studies, base, only=first),
                     section)
    static = lever_lines(studies / "static_s21_residual", studies,
                         ("static_s15", "static_s19", "static_s19_b"))
    _assert_lines_in(static, section)
    assert "after **7 / 1 / 0**" in static[0]


def test_the_session_22_blocks_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 22": planner.settle_prediction_time on the
    mover study's 200 ids and the fresh-seed study's 49
    (studies/mover_study.py --compare)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import lever_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 22: replans from the predicted converged hover")
    movers = lever_lines([studies / "moving_s22_settle_a", studies / "moving_s22_settle_b"],
                         studies, ("moving_s20_all_a", "moving_s20_all_b"))
    _assert_lines_in(movers, section)
    fresh = lever_lines(studies / "moving_fresh_s22_settle", studies,
                        ("moving_fresh_s20_all_a", "moving_fresh_s20_all_b"))
    _assert_lines_in(fresh, section)
    assert "before 40 / 0 / 9, after **45 / 2 / 2**" in fresh[0]


def test_the_readme_quotes_the_session_22_lever_as_the_data():
    """README.md's mover-study line: session 22's predicted-hover lever on the
    200 ids and the fresh-seed ids (studies/mover_study.py counts)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import counts, rows_in
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    movers = rows_in([studies / "moving_s22_settle_a", studies / "moving_s22_settle_b"])
    fresh = rows_in(studies / "moving_fresh_s22_settle")
    a, b = counts(movers.values()), counts(fresh.values())
    readme = " ".join((studies.parents[1] / "README.md").read_text().split())
    assert len(movers) == 200 and len(fresh) == 49
    assert (f"on all 200 ids {a[0]} reach the goal, {a[1]} strike, {a[2]} end held, on the "
            f"fresh-seed ids {b[0]}, {b[1]}, {b[2]}") in readme


def test_the_session_22_residual_block_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 22": the residual detector's mover sample
    as it stood (the ids of its bold line; the directories may grow)."""
    import pathlib
    import re

    from rotorloss_drake.studies.mover_study import lever_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 22: replans from the predicted converged hover")
    part = section.split("**The residual detector on noisy sensors, continued.**")[1]
    ids = [int(i) for i in re.search(r"\*\*\d+ ids \(([0-9, ]+)\):\*\*", part).group(1).split(",")]
    lines = lever_lines([studies / "moving_s21_residual_a", studies / "moving_s21_residual_b"],
                        studies, ("moving_s20_all_a", "moving_s20_all_b"), only=ids)
    _assert_lines_in(lines, part)
    assert len(ids) > 38


def test_the_session_23_blocks_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 23": the emergency evasion (planner.
    emergency_cruise_speed with flown_candidates_blocked) on the mover
    study's 200 ids and the fresh-seed study's ids (studies/mover_study.py
    --compare); the fresh block as it stood (the ids of its bold line)."""
    import pathlib
    import re

    from rotorloss_drake.studies.mover_study import lever_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 23: an emergency evasion when nothing is clear in flight")
    movers = lever_lines([studies / "moving_s23_emergency_a", studies / "moving_s23_emergency_b"],
                         studies, ("moving_s20_all_a", "moving_s20_all_b"))
    _assert_lines_in(movers, section)
    assert "before 141 / 16 / 43, after **139 / 15 / 46**" in movers[0]
    part = section.split("**The fresh-seed study**")[1]
    ids = [int(i) for i in re.search(r"\*\*\d+ ids \(([0-9, ]+)\):\*\*", part).group(1).split(",")]
    fresh = lever_lines([studies / "moving_fresh_s23_emergency_a",
                         studies / "moving_fresh_s23_emergency_b"], studies,
                        ("moving_fresh_s20_all_a", "moving_fresh_s20_all_b"), only=ids)
    _assert_lines_in(fresh, part)


def test_the_session_24_blocks_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 24": the emergency for four rotors only,
    flown where session 23's lever acted (studies/mover_study.py --within),
    on the mover study's 200 ids and the fresh-seed ids."""
    import pathlib

    from rotorloss_drake.studies.mover_study import within_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 24: the emergency for four rotors only")
    movers = within_lines([studies / "moving_s24_four_a", studies / "moving_s24_four_b"],
                          [studies / "moving_s23_emergency_a", studies / "moving_s23_emergency_b"],
                          studies, ("moving_s20_all_a", "moving_s20_all_b"))
    _assert_lines_in(movers, section)
    assert "138 reached the goal (69.0 %), 15 struck (7.5 %), 47 `no_path`." in movers[-1]
    assert "ids not flown" not in movers[-1]
    part = section.split("**The fresh-seed study**")[1]
    fresh = within_lines([studies / "moving_fresh_s24_four_a",
                          studies / "moving_fresh_s24_four_b"],
                         [studies / "moving_fresh_s23_emergency_a",
                          studies / "moving_fresh_s23_emergency_b"], studies,
                         ("moving_fresh_s20_all_a", "moving_fresh_s20_all_b"))
    _assert_lines_in(fresh, part)
    assert "39 reached the goal (79.6 %), 3 struck (6.1 %), 7 `no_path`." in fresh[-1]
    from rotorloss_drake.studies.mover_study import FLOWN_ALIKE, rows_in, rows_of
    check = rows_in([studies / "moving_s24_four_check"])
    base = rows_of(studies, ("moving_s20_all_a", "moving_s20_all_b"))
    assert sorted(check) == [57, 137] and "Ids 57 and 137" in section
    assert all(check[i][k] == base[i][k] for i in check for k in FLOWN_ALIKE)


def test_the_readme_quotes_the_session_24_lever_as_the_data():
    """README.md's mover-study line: session 24's four-rotor emergency, the
    study counts of studies/mover_study.py within_lines."""
    import pathlib
    import re

    from rotorloss_drake.studies.mover_study import within_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    counts = []
    for lever, wider, base in (("moving_s24_four", "moving_s23_emergency", "moving_s20_all"),
                               ("moving_fresh_s24_four", "moving_fresh_s23_emergency",
                                "moving_fresh_s20_all")):
        last = within_lines([studies / f"{lever}_a", studies / f"{lever}_b"],
                            [studies / f"{wider}_a", studies / f"{wider}_b"], studies,
                            (f"{base}_a", f"{base}_b"))[-1]
        counts.append(re.search(r"(\d+) reached the goal .*?, (\d+) struck .*?, (\d+) `no_path`",
                                last).groups())
    (a0, a1, a2), (b0, b1, b2) = counts
    readme = " ".join((studies.parents[1] / "README.md").read_text().split())
    assert (f"on all 200 ids {a0} reach the goal, {a1} strike, {a2} end held, on the "
            f"fresh-seed ids {b0}, {b1}, {b2};") in readme  # later sessions follow


def test_the_readme_quotes_the_session_23_lever_as_the_data():
    """README.md's mover-study line: session 23's emergency evasion on the
    200 ids and the fresh-seed ids (studies/mover_study.py counts)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import counts, rows_in
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    movers = rows_in([studies / "moving_s23_emergency_a", studies / "moving_s23_emergency_b"])
    fresh = rows_in([studies / "moving_fresh_s23_emergency_a",
                     studies / "moving_fresh_s23_emergency_b"])
    a, b = counts(movers.values()), counts(fresh.values())
    readme = " ".join((studies.parents[1] / "README.md").read_text().split())
    assert len(movers) == 200 and len(fresh) == 49
    assert (f"on all 200 ids {a[0]} reach the goal, {a[1]} strike, {a[2]} end held, on the "
            f"fresh-seed ids {b[0]}, {b[1]}, {b[2]};") in readme


def test_the_session_25_flown_budget_block_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 25: the flown-candidate budget": the lever's
    rows against the default code's (studies/mover_study.py --budget); the
    rows where it cannot act equal the default's, and the claims on 110, 139
    and 148 are the rows'."""
    import pathlib

    from rotorloss_drake.studies.mover_study import budget_lines, rows_in, rows_of
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _doc_section("Session 25: the flown-candidate budget (`planner.flown_budget`)")
    dirs = [studies / "moving_s25_budget_a", studies / "moving_s25_budget_b"]
    lines = budget_lines(dirs, studies=studies, base=("moving_s20_all_a", "moving_s20_all_b"))
    _assert_lines_in(lines, section)
    assert "of the other 18, 18 rows equal the default's" in lines[0]
    lever = rows_in(dirs)
    base = rows_of(studies, ("moving_s20_all_a", "moving_s20_all_b"))
    for i, t in ((110, 31.98), (139, 27.66)):
        assert lever[i]["strike_time_s"] == base[i]["strike_time_s"] == pytest.approx(t, abs=5e-3)
        assert lever[i]["strike_with"] == base[i]["strike_with"] == "moving_obstacle"
    assert [lever[i]["flown_candidates"] for i in (110, 139)] == [158, 259]
    assert "with 158 and 259 candidates flown" in " ".join(section.split())
    assert lever[148]["mission_outcome"] == "no_path" and lever[148]["flown_candidates"] == 190
    assert base[148]["strike_time_s"] == pytest.approx(265.01, abs=5e-3)


def test_the_readme_quotes_the_mover_study_at_the_default_code():
    """README.md's "Moving obstacles" line: the mover study's rows at the
    default code (studies/standing.py's CODES[0])."""
    import pathlib

    from rotorloss_drake.studies.standing import CODES, MOVER_IDS, _rows
    root = pathlib.Path(__file__).resolve().parents[2]
    rows = _rows(root / "docs" / "studies", CODES[0].movers)
    assert len(rows) == MOVER_IDS
    n = [sum(r["mission_outcome"] == o for r in rows)
         for o in ("reached_goal", "crashed", "no_path")]
    assert sum(r["strike"] for r in rows) == n[1]
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"at the default code: {n[0]} of {MOVER_IDS} missions reach the goal, {n[1]} strike "
            f"and {n[2]} end held (`no_path`)") in readme


def test_the_issue_21_standing_table_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Flown manoeuvres": the table of issue 21's targets
    that studies/standing.py computes from the recorded rows."""
    import pathlib

    from rotorloss_drake.studies.standing import standing_lines
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    section = doc.split("\n## Flown manoeuvres (issue 21, in progress)\n")[1].split("\n## ")[0]
    lines = standing_lines(root / "docs" / "studies")
    assert len(lines) > 10
    _assert_lines_in(lines, section)
