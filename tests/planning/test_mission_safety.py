"""Mission safety (rotor loss near obstacles): the measured swing, the
route's exposure, strike reporting and the reported strikes of the issue."""

import dataclasses as dc
import math

import numpy as np
import pytest

from rotorloss_drake.campaign.stats import wilson
from rotorloss_drake.config import Config, continuous_form
from rotorloss_drake.envelope import SwingFlight, SwingLibrary, route_exposure, swing_library
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.mission import first_strike, landing_spot, run_mission
from rotorloss_drake.mission.route import prepare_route
from rotorloss_drake.planning.world import World, load_world, resolve_world


def test_hover_swing_is_symmetric_and_lies_on_the_diagonal():
    lib = swing_library(Config())
    exc = [f.excursion_m for f in lib.hover_flights_yaw0]
    # The vehicle is symmetric under 90 deg turns with mirrored spins: the
    # four hover swings are equally large (to 1 mm) ...
    assert max(exc) - min(exc) < 1e-3
    # ... and mirror images about the diagonal between rotors 1 and 2 (45 deg).
    assert math.degrees(lib.hover_axis) % 180.0 == pytest.approx(45.0, abs=1.0)
    # Turned along the track, the sideways part is under half the swing.
    lat0 = max(float(np.max(np.abs(lib.flights[(r, 0.0)].d[:, 1]))) for r in (1, 2, 3, 4))
    assert lat0 < 0.5 * max(exc)


def _pure_lateral_library(lateral: float) -> SwingLibrary:
    """A library whose every loss swings ``lateral`` m straight to the left
    or right of the track (rotors 1, 2 left; 3, 4 right), at once."""
    lib = SwingLibrary.__new__(SwingLibrary)
    lib.track_yaw_offset = 0.0
    lib.speeds = [0.0]
    t = np.array([0.0, 1.0])
    lib.flights = {}
    for r in (1, 2, 3, 4):
        side = 1.0 if r in (1, 2) else -1.0
        lib.flights[(r, 0.0)] = SwingFlight(r, 0.0, t, np.array([[0.0, 0.0],
                                                                 [0.0, side * lateral]]), 0.0)
    return lib


def test_exposure_of_a_hand_made_narrow_passage():
    # Two pillars (radius 1) centred at y = 5 +/- 1.6 on x = 6: a passage of
    # 1.2 m.  A vehicle (hull 0.25 m) flying along y = 5 at 1 m/s from x = 1
    # to x = 11 (10 s) with a loss swinging it 0.5 m sideways touches a pillar
    # where the swung centre (1.1 m from the pillar axis line) comes within
    # 1.25 m (pillar + hull) of the axis: |x - 6| < sqrt(1.25^2 - 1.1^2) =
    # 0.594 m, i.e. 1.19 s of 10 s.
    world = World(bounds=[0, 12, 0, 10, 0, 6], pillars=[[6.0, 6.6, 1.0], [6.0, 3.4, 1.0]],
                  start=[1.0, 5.0], goal=[11.0, 5.0])
    t = np.linspace(0.0, 10.0, 2001)
    x = np.zeros((17, len(t)))
    x[0], x[1], x[2], x[3], x[6] = 1.0 + t, 5.0, 3.0, 1.0, 1.0
    res = route_exposure(world, t, x, _pure_lateral_library(0.5), 0.25, margin=0.0, dt=0.01)
    half = math.sqrt(1.25 ** 2 - (1.6 - 0.5) ** 2)
    expected = 2 * half / 10.0
    assert res["exposure"] == pytest.approx(expected, abs=0.003)
    (a, b), = res["intervals"]
    assert a == pytest.approx(5.0 - half, abs=0.02) and b == pytest.approx(5.0 + half, abs=0.02)
    # A swing of 0.3 m leaves 0.05 m to the pillars: nothing is exposed.
    assert route_exposure(world, t, x, _pure_lateral_library(0.3), 0.25)["exposure"] == 0.0


def test_a_movers_last_turn_is_its_last_waypoint_that_changed_its_direction():
    from rotorloss_drake.planning.movers import Mover
    # A shuttle between (0, 0) and (3, 0) at 1 m/s reverses at t = 3, 6, 9, ...
    s = Mover(0.4, 1.0, [[0, 0], [3, 0]])
    assert s.last_turn(2.0) == (None, None)  # it starts at waypoint 0: no turn
    for t, t_turn in ((3.5, 3.0), (5.99, 3.0), (6.0, 6.0), (7.2, 6.0)):
        got, deg = s.last_turn(t)
        assert got == pytest.approx(t_turn) and deg == pytest.approx(180.0)
    # A square at 0.5 m/s turns 90 deg at each corner (every 6 s); a
    # repeated waypoint and a collinear one are no turns.
    q = Mover(0.3, 0.5, [[0, 0], [3, 0], [3, 0], [3, 1.5], [3, 3], [0, 3]])
    got, deg = q.last_turn(11.0)  # past (3, 0) at 6 s; (3, 1.5) at 9 s is collinear
    assert got == pytest.approx(6.0) and deg == pytest.approx(90.0)
    assert q.last_turn(13.0)[0] == pytest.approx(12.0)
    assert Mover(0.3, 0.0, [[2, 2], [5, 5]]).last_turn(9.0) == (None, None)


def test_a_strike_on_a_shuttle_names_the_shuttle_and_its_reversal():
    from rotorloss_drake.campaign.summary import cause
    from rotorloss_drake.mission.strikes import struck_mover
    # A shuttle runs from (0, 2) to (6, 2) at 1 m/s and back.  The vehicle
    # waits 2 m aside at (2, 4) until the shuttle has passed, moves into its
    # lane behind it, at (2, 2) by 4 s, and waits there.  The shuttle
    # reverses at 6 s and strikes the hull (0.25 m) when its centre is back
    # at 2 + 0.65 m, 3.35 s later.
    shuttle = {"radius": 0.4, "speed": 1.0, "waypoints": [[0.0, 2.0], [6.0, 2.0]]}
    far = {"radius": 0.4, "speed": 0.5, "waypoints": [[8.0, 8.0], [8.0, 9.0]]}
    world = World(bounds=[0, 10, 0, 10, 0, 6], pillars=[], moving_obstacles=[far, shuttle],
                  sensing_range=3.0)
    t = np.linspace(0.0, 12.0, 121)
    x = np.zeros((17, len(t)))
    x[0], x[1], x[2] = 2.0, np.interp(t, [3.5, 4.0], [4.0, 2.0]), 3.0
    segs = [("s", t, x)]
    t_hit, what = first_strike(world, segs, 0.25, 0.05)
    assert what == "moving_obstacle" and t_hit == pytest.approx(9.35, abs=0.011)
    sm = struck_mover(world, segs, t_hit, 0.25)
    assert sm["mover"] == 1 and sm["turn_deg"] == pytest.approx(180.0)
    assert sm["turned_s_before"] == pytest.approx(3.35, abs=0.011)
    assert struck_mover(world, segs, 5.0, 0.25) is None  # nothing struck at 5 s
    row = {"outcome": "crashed", "mission_outcome": "crashed", "strike": True,
           "strike_with": what, "strike_time_s": t_hit, "failure_in_exposure": False,
           "strike_mover_turned_s": sm["turned_s_before"], "strike_mover_turn_deg": 180.0}
    assert cause(row).endswith(f"exposure; the mover had reversed {t_hit - 6.0:.2f} s before)")
    row["strike_mover_turned_s"] = None  # rows recorded before the column
    assert cause(row).endswith("the route's exposure)")
    # The mission's human report names it too.
    from rotorloss_drake.cli.mission import format_human
    rep = {"outcome": "crashed", "success": False, "failed": [1], "failure_time": 2.0,
           "replan_time_s": 0.0, "min_clearance_m": None, "flight": [[12.0]], "exposure": 0.0,
           "failure_in_exposure": False, "strike_time_s": t_hit, "strike_with": what,
           "strike_mover": sm}
    assert format_human(rep).splitlines()[-1] == (
        f"struck a moving_obstacle at {t_hit:.2f} s (mover 1, {t_hit - 6.0:.2f} s after it "
        "turned 180 deg)")


def test_first_strike_names_pillar_and_wall():
    world = World(bounds=[0, 10, 0, 10, 0, 6], pillars=[[5.0, 5.0, 1.0]])
    t = np.array([0.0, 1.0, 2.0])
    x = np.zeros((17, 3))
    x[2] = 3.0
    x[0], x[1] = [2.0, 3.9, 2.0], [5.0, 5.0, 5.0]  # hull 0.25 enters the pillar at t = 1
    assert first_strike(world, [("s", t, x)], 0.25, 0.05) == (1.0, "pillar")
    x[0], x[1] = [2.0, 0.1, 2.0], [2.0, 2.0, 2.0]  # and the wall x = 0
    assert first_strike(world, [("s", t, x)], 0.25, 0.05) == (1.0, "wall")
    x[0] = [2.0, 2.0, 2.0]
    assert first_strike(world, [("s", t, x)], 0.25, 0.05) == (None, None)


def test_landing_spot_keeps_clear_of_pillars_and_walls():
    world = World(bounds=[0, 10, 0, 10, 0, 6], pillars=[[5.0, 5.0, 1.0]])
    spot, clear = landing_spot(world, (0.3, 5.0), 0.25, 0.5, 2.0)
    assert clear >= 0.5 and spot[0] >= 0.75 - 1e-9  # moved off the wall, just enough
    assert spot[0] == pytest.approx(0.8, abs=0.051)
    spot, clear = landing_spot(world, (6.3, 5.0), 0.25, 0.5, 2.0)
    assert np.hypot(spot[0] - 5.0, spot[1] - 5.0) >= 1.75 - 1e-9


def test_wilson_interval():
    lo, hi = wilson(95, 100)
    assert lo == pytest.approx(0.888, abs=0.001) and hi == pytest.approx(0.978, abs=0.001)


def _pillar_pass_world():
    # A straight route past one pillar whose surface is 0.2 m from the hull
    # at the closest approach (x = 5, between the stops at x = 4 and 6).
    return World(bounds=[0, 12, 0, 8, 0, 6], pillars=[[5.0, 3.0 + 1.0 + 0.25 + 0.2, 1.0]],
                 start=[1.0, 3.0], goal=[9.0, 3.0],
                 route=[[1.0, 3.0], [4.0, 3.0], [6.0, 3.0], [9.0, 3.0]])


@pytest.mark.parametrize("rotor", [4, pytest.param(1, marks=pytest.mark.slow),
                                   pytest.param(2, marks=pytest.mark.slow),
                                   pytest.param(3, marks=pytest.mark.slow)])
def test_failure_0_2_m_from_a_pillar_does_not_strike(rotor):
    cfg, world = Config(), _pillar_pass_world()
    rp = prepare_route(cfg, world)
    k = int(np.argmin(np.hypot(rp.x[0] - 5.0, rp.x[1] - 4.45)))
    assert rp.info["route_min_clearance_m"] == pytest.approx(0.2, abs=0.01)
    assert np.hypot(*rp.x[3:5, k]) > 0.3  # cruising past it, not stopped
    r = run_mission(cfg, world, [RotorFailure([rotor], float(rp.t[k]))], route=rp)
    assert r.outcome == "reached_goal" and r.info["strike_time_s"] is None
    # Measured 0.16-0.20 m (rotor 4: 0.159 m): it never closes more than 0.05 m.
    assert r.min_clearance_m > 0.15


@pytest.mark.parametrize("form", [
    pytest.param("continuous", marks=pytest.mark.slow),
    # With the 500 Hz sampled controller the transition swing is 4.6 % larger
    # and, holding at the retreat point, this failure touched the wall y = 0
    # at 10.02 s, 0.006 m deep (an xfail until session 6); the flown choice of
    # the transition's hold point (mission/manoeuvres.py) now keeps it clear.
    "sampled"])
def test_reported_pillar_strike_now_clear(form):
    # The issue: rotor 1 at 9.03 s, seed 49 entered a pillar 0.94 m deep.
    cfg = continuous_form() if form == "continuous" else Config()
    r = run_mission(cfg, load_world(), [RotorFailure([1], 9.03)], seed=49)
    assert r.outcome == "reached_goal" and r.info["strike_with"] is None
    assert r.min_clearance_m > 0.0


@pytest.mark.parametrize("field", ["field_a", pytest.param("field_b", marks=pytest.mark.slow)])
def test_reported_wall_strike_now_clear(field):
    # The issue's rotor 3 at 6.88 s, seed 22 struck the wall y = 0 on "another
    # ten-pillar field" (not given); flown on each of the study's fields
    # (field_b with -m slow: ~100 s each).
    r = run_mission(Config(), load_world(resolve_world(field)), [RotorFailure([3], 6.88)],
                    seed=22)
    assert r.outcome == "reached_goal", (field, r.info.get("strike_with"))


def test_staged_three_rotor_landing_is_clear():
    r = run_mission(Config(), load_world(), [RotorFailure([2, 4], 10.0), RotorFailure([3], 25.0)],
                    seed=0)
    assert r.outcome == "landed" and r.info["strike_time_s"] is None
    assert r.info["touchdown_speed_m_s"] < Config().planner.safe_touchdown_speed
    assert r.info["landing_target_clearance_m"] >= Config().planner.land_clearance


@pytest.mark.parametrize("name", ["none", "no_cruise_speed", "no_stiff_nominal",
                                  "no_track_yaw"])
def test_the_lever_configurations_turn_off_what_they_name(name):
    """The study's lever sets (examples/configs/levers/): 'none' turns every
    lever off, 'no_X' only X; every other value is the default."""
    from rotorloss_drake.config import load_config
    cfg, base = load_config(f"examples/configs/levers/{name}.yaml"), Config()
    off = {"none": {"cruise_speed", "stiff_nominal", "track_yaw", "failure_aware_route",
                    "hold_from_walls", "route_candidates", "land_guidance"}}.get(
        name, {name[3:]})
    assert math.isinf(cfg.controller.position.cruise_speed) == ("cruise_speed" in off)
    assert (cfg.controller.nominal.Q[0] == 100.0) == ("stiff_nominal" in off)
    assert base.controller.nominal.Q[0] == 1000.0
    assert cfg.planner.track_yaw == ("track_yaw" not in off)
    assert cfg.planner.failure_aware_route == ("failure_aware_route" not in off)
    assert cfg.planner.hold_from_walls == ("hold_from_walls" not in off)
    assert (cfg.planner.route_candidates == 1) == ("route_candidates" in off)
    assert (cfg.controller.position.land_accel_xy == 0.0) == ("land_guidance" in off)
    keep = dc.replace(cfg.planner, track_yaw=base.planner.track_yaw,
                      failure_aware_route=base.planner.failure_aware_route,
                      hold_from_walls=base.planner.hold_from_walls,
                      route_candidates=base.planner.route_candidates)
    assert keep == base.planner


@pytest.mark.slow  # ~3 min
def test_case_153_of_the_static_study_is_predicted_or_avoided():
    """The static study's one unpredicted strike (docs/planning.md, case 153:
    rotor 3 at 39.46 s, seed 970, the predictor had 0.125 m and the flight
    came to -0.070 m): it must either keep clear or have its loss reported as
    exposed.  Session 12: reached the goal, 0.098 m from the pillars and
    walls, the loss state's predicted clearance 0.311 m, the flown
    transition 0.248 m."""
    r = run_mission(Config(), load_world(), [RotorFailure([3], 39.46)], seed=970)
    predicted = r.info["failure_in_exposure"] or r.info["loss_state_exposed"]
    assert r.info["strike_with"] is None or predicted, r.info["strike_with"]
    assert r.outcome == "reached_goal"


def _assert_static_tables(rows, section):
    """The static study's headline, tables, predictor line and failing cases
    (campaign.tables) of ``rows`` are in the docs ``section``; returns (the
    missions without contact, the rows of losses in the first 30 s)."""
    from rotorloss_drake.campaign.tables import (
        failing_table,
        mission_tables,
        predictor_line,
        segment_table,
    )
    clean = sum(not r["strike"] for r in rows)
    early = [r for r in rows if r["failure_time"] < 30.0]
    reached = sum(r["mission_outcome"] == "reached_goal" for r in rows)
    assert (f"**{clean} of {len(rows)} missions without contact**, {reached} reached the goal; "
            f"losses in the first 30 s of the route: {sum(not r['strike'] for r in early)} of "
            f"{len(early)} without contact.") in section
    for part in (mission_tables(rows), segment_table(rows), predictor_line(rows),
                 failing_table(rows, True)):
        assert part in section
    return clean, early


def test_the_session_15_static_study_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 15: the static study on the campaign
    engine": the headline counts, tables, predictor line, failing cases and
    wall time, recomputed from the rows under docs/studies/static_s15."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    section = doc.split("### Session 15: the static study on the campaign engine")[1].split(
        "\n### ")[0]
    store = ResultStore.reader(root / "docs" / "studies" / "static_s15")
    assert store.manifest["spec"]["cases"] == 300
    rows = store.read_rows()
    clean, early = _assert_static_tables(rows, section)
    wall = [r["wall_s"] for r in rows]
    assert (f"{len(rows)} rows: median {np.median(wall):.0f} s, 90th percentile "
            f"{np.percentile(wall, 90):.0f} s") in section
    text = " ".join(section.split())
    ce = sum(not r["strike"] for r in early)
    assert (f"{100 * clean / len(rows):.1f} % without contact overall and {ce} of "
            f"{len(early)} for losses in the first 30 s") in text
    lo = wilson(clean, len(rows))[0]
    assert f"the intervals reach down to {100 * lo:.1f} %" in text
    outside = sorted(r["case_id"] for r in rows if r["strike"] and not r["failure_in_exposure"])
    assert outside == [147] and "struck a pillar after a loss outside the route's" in text


def test_the_session_19_static_study_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 19: the static study completed": the 300
    rows of sessions 15 and 19 joined (campaign.tables --union), the
    per-rotor counts of the first 30 s, the wall time of session 19's
    rows, the re-flown check (identical rows), and the README's line."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore, union_rows
    root = pathlib.Path(__file__).resolve().parents[2]
    studies = root / "docs" / "studies"
    doc = (root / "docs" / "planning.md").read_text()
    section = doc.split("### Session 19: the static study completed")[1].split("\n### ")[0]
    section = section.split("\n## ")[0]
    rows, _, _ = union_rows([str(studies / d) for d in ("static_s15", "static_s19",
                                                         "static_s19_b")])
    assert len(rows) == 300 and [r["case_id"] for r in rows] == list(range(300))
    clean, early = _assert_static_tables(rows, section)
    per = ", ".join(f"rotor {k} {sum(not r['strike'] for r in early if r['failed'] == k)}/"
                    f"{sum(r['failed'] == k for r in early)}" for k in "1234")
    assert f"each rotor on its own: {per}." in section
    new = [r["wall_s"] for r in rows if r["case_id"] >= 163]
    assert (f"the 137 rows at session 19's code: median {np.median(new):.0f} s, 90th "
            f"percentile {np.percentile(new, 90):.0f} s") in section
    outside = sorted(r["case_id"] for r in rows if r["strike"] and not r["failure_in_exposure"])
    assert outside == [147]
    old = {r["case_id"]: r for r in ResultStore.reader(studies / "static_s15").read_rows()}
    check = ResultStore.reader(studies / "static_s19_check").read_rows()
    keys = ("mission_outcome", "strike", "max_excursion_m", "final_error_m",
            "predicted_clearance_m", "transition_min_clearance_m", "route_time_s")
    assert len(check) == 12 and all(r[k] == old[r["case_id"]][k] for r in check for k in keys)
    text = " ".join(section.split())
    assert (f"from a median {np.median([old[r['case_id']]['wall_s'] for r in check]):.1f} s "
            f"to {np.median([r['wall_s'] for r in check]):.1f} s") in text
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"the static study on the campaign engine, all 300 cases (sessions 15 and 19): "
            f"{clean} without contact, one strike after a loss outside the reported exposure "
            f"(case 147)") in readme


def test_swing_clearance_of_a_hover_by_hand():
    """envelope.swing_clearance (planner.flown_exposure): a hover at (5, 5)
    whose losses swing 0.5 m to either side (y); a pillar of radius 1 at
    (5, 7) leaves the swung hull (0.25 m) 1.5 - 1 - 0.25 = 0.25 m, and a still
    mover of radius 0.4 predicted at (5, 4) leaves it 0.5 - 0.4 - 0.25 = -0.15 m."""
    from rotorloss_drake.envelope import swing_clearance
    from rotorloss_drake.planning.movers import Prediction
    world = World(bounds=[0, 12, 0, 10, 0, 6], pillars=[[5.0, 7.0, 1.0]],
                  start=[1.0, 1.0], goal=[11.0, 9.0])
    t = np.linspace(0.0, 1.0, 11)
    x = np.zeros((17, len(t)))
    x[0], x[1], x[2], x[6] = 5.0, 5.0, 3.0, 1.0
    lib = _pure_lateral_library(0.5)
    assert swing_clearance(world, t, x, lib, 0.25) == pytest.approx(0.25)
    still = Prediction(index=0, t=0.0, p=np.array([5.0, 4.0]), v=np.zeros(2), radius=0.4,
                       horizon=10.0)
    assert swing_clearance(world, t, x, lib, 0.25, [still]) == pytest.approx(-0.15)
    # The same mover seen 3 s later is not predicted at the swing's times.
    late = dc.replace(still, t=3.0)
    assert swing_clearance(world, t, x, lib, 0.25, [late]) == pytest.approx(0.25)


def test_braking_swings_are_flown_and_blended_by_the_deceleration():
    """planner.brake_swings (issue 21, session 24): the library also flies
    each loss while braking (set-point at the vehicle); a prediction blends
    the cruise and the braking swing by the along-track deceleration over
    kd v; off, the library and its predictions are as before."""
    import math

    import numpy as np

    from rotorloss_drake.config import Config
    from rotorloss_drake.envelope import SwingLibrary, _braking, fly_swing

    off = SwingLibrary(Config())
    assert off.brake_flights == {}
    cfg = Config()
    cfg.planner.brake_swings = True
    lib = SwingLibrary(cfg)
    v = cfg.controller.position.cruise_speed
    assert set(lib.brake_flights) == set(lib.flights)
    assert lib.brake_flights[(4, 0.0)] is lib.flights[(4, 0.0)] or \
        np.array_equal(lib.brake_flights[(4, 0.0)].d, lib.flights[(4, 0.0)].d)
    braked = fly_swing(cfg, 4, v, lib.track_yaw_offset, brake=True)
    assert np.array_equal(braked.d, lib.brake_flights[(4, v)].d)
    # Braking at the cruise speed swings rotor 4 far wider than cruising does.
    assert braked.excursion_m > lib.flights[(4, v)].excursion_m + 0.2
    cruise = lib.displacement(4, v)
    assert np.array_equal(cruise, off.displacement(4, v))
    full = lib.displacement(4, v, braking=1.0)
    half = lib.displacement(4, v, braking=0.5)
    n = min(len(cruise), len(full))
    assert np.allclose(half[:n], 0.5 * (cruise[:n] + full[:n]))
    assert np.allclose(full, lib._on_grid(4, v, 0.05, True)[:len(full)])
    # The deceleration measure: kd v braking is 1, steady cruise 0, clamped.
    t = np.array([0.0, 0.1, 0.2])
    k = lib.brake_gain
    vel = np.array([[0.4 + 0.1 * k * 0.4, 0.0], [0.4, 0.0], [0.4 - 0.1 * k * 0.4, 0.0]])
    assert math.isclose(_braking(t, vel, 1, 0.0, 0.4, k), 1.0)
    assert _braking(t, np.array([[0.4, 0.0]] * 3), 1, 0.0, 0.4, k) == 0.0
    assert _braking(t, vel[::-1], 1, 0.0, 0.4, k) == 0.0
    assert _braking(t, 3 * vel - 0.8 * np.array([1.0, 0.0]), 1, 0.0, 0.4, k) == 1.0


@pytest.mark.slow  # ~2 min
def test_the_static_studys_strikes_keep_clear_with_braking_swings():
    """Cases 22, 147 and 206 of the static study struck a pillar after a loss
    while braking into a waypoint (147 outside the reported exposure); with
    examples/configs/brake_swings.yaml each reaches the goal without contact
    (docs/planning.md, "Session 24: braking swings")."""
    import json
    import subprocess
    import sys
    for case in (22, 147, 206):
        out = subprocess.run([sys.executable, "-m", "rotorloss_drake", "campaign",
                              "examples/campaigns/static.yaml", "--case", str(case), "--json",
                              "--config", "examples/configs/brake_swings.yaml"],
                             capture_output=True, text=True, timeout=3600)
        assert out.returncode == 0, out.stderr
        row = json.loads(out.stdout)
        row = row.get("row", row)
        assert not row["strike"], (case, row)
        assert row["mission_outcome"] == "reached_goal", (case, row)


def test_the_session_24_braking_swing_study_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 24: braking swings": the static study's 300
    ids with planner.brake_swings, its tables (campaign.tables --union) and
    its comparison with sessions 15 and 19 (studies/mover_study.py --compare)."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.studies.mover_study import lever_lines
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    title = "### Session 24: braking swings (`planner.brake_swings`)"
    section = doc.split(title)[1].split("\n### ")[0]
    dirs = [root / "docs" / "studies" / f"static_s24_brake_{k}" for k in ("a", "b")]
    rows = [r for d in dirs for r in ResultStore.reader(d).read_rows()]
    assert sorted(r["case_id"] for r in rows) == list(range(300))
    clean, early = _assert_static_tables(rows, section)
    assert clean == 295
    struck = [r for r in rows if r["strike"]]
    assert all(r["failure_in_exposure"] for r in struck)  # no unpredicted strike
    assert not any(r["strike"] for r in rows if r["case_id"] in (22, 147, 206))
    for line in lever_lines(dirs, root / "docs" / "studies",
                            ("static_s15", "static_s19", "static_s19_b")):
        assert line in section, line
    import re

    from rotorloss_drake.studies.mover_study import lever_lines as movers_lines
    part = section.split("**Among movers, a first sample**")[1]
    ids = [int(i) for i in re.search(r"\*\*\d+ ids \(([0-9, ]+)\):\*\*", part).group(1).split(",")]
    sample = movers_lines([root / "docs" / "studies" / f"moving_s24_brake_{k}" for k in "ab"],
                          root / "docs" / "studies", ("moving_s20_all_a", "moving_s20_all_b"),
                          only=ids)
    for line in sample:
        assert line in part, line
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"braking swings (`examples/configs/brake_swings.yaml`, not the default) {clean} "
            "without contact, every strike after a loss inside the reported exposure") in readme



def _planning_section(title):
    """The text of docs/planning.md's section ``### title``, up to the next."""
    import pathlib
    doc = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "planning.md").read_text()
    assert f"\n### {title}\n" in doc, title
    return doc.split(f"\n### {title}\n")[1].split("\n### ")[0]

def test_the_braking_swings_on_the_whole_mover_study_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Sessions 25-26: braking swings on the whole mover
    study": the lever's 200 rows against the default code's
    (studies/mover_study.py --compare), and the section's counts."""
    import pathlib

    from rotorloss_drake.studies.mover_study import counts, lever_lines, rows_in, rows_of
    root = pathlib.Path(__file__).resolve().parents[2]
    studies = root / "docs" / "studies"
    section = _planning_section("Sessions 25-26: braking swings on the whole mover study")
    dirs = [studies / f"moving_s24_brake_{k}" for k in "ab"]
    base_names = ("moving_s20_all_a", "moving_s20_all_b")
    for line in lever_lines(dirs, studies, base_names):
        if line.strip():
            assert line in section, line
    lever, base = rows_in(dirs), rows_of(studies, base_names)
    assert sorted(lever) == list(range(200))
    flat = " ".join(section.split())
    (g, s, n), (g0, s0, n0) = counts(lever.values()), counts(base.values())
    assert f"All 200 ids: {g} / {s} / {n} against {g0} / {s0} / {n0}" in flat
    pre = [i for i, r in lever.items() if r["strike"] and r["strike_time_s"] < r["failure_time"]]
    assert pre == [185] and not any(r["strike"] and r["strike_time_s"] < r["failure_time"]
                                    for r in base.values())
    inside = [sum(bool(r["failure_in_exposure"]) for r in rows.values() if r["strike"])
              for rows in (lever, base)]
    assert (f"{inside[0]} of the {s} strikes follow a loss inside the route's reported "
            f"exposure and {s - inside[0]} outside it") in flat
    assert f"against {inside[1]} and {s0 - inside[1]} at the default code" in flat


def test_the_readme_quotes_the_whole_braking_swing_mover_study_as_the_data():
    """README.md's mover-study line: the braking swings' 200 rows."""
    import pathlib

    from rotorloss_drake.studies.mover_study import counts, rows_in
    root = pathlib.Path(__file__).resolve().parents[2]
    rows = rows_in([root / "docs" / "studies" / f"moving_s24_brake_{k}" for k in "ab"])
    g, s, n = counts(rows.values())
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"session 24's braking swings on all {len(rows)} ids: {g} reach the goal, {s} "
            f"strike, {n} end held") in readme


def test_the_residual_static_sample_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Sessions 26-28: the static study with the residual
    detector": the sample's rows against the oracle's on the same ids
    (studies/mover_study.py lever_lines), its strikes one by one, the
    failure times and route lengths against the oracle's, and the ids it
    shares with session 21's sample."""
    import pathlib

    from rotorloss_drake.campaign.stats import rate_with_interval
    from rotorloss_drake.studies.mover_study import lever_lines, rows_in
    root = pathlib.Path(__file__).resolve().parents[2]
    studies = root / "docs" / "studies"
    section = _planning_section("Sessions 26-28: the static study with the residual detector, "
                                "at session 26's code")
    dirs = [studies / f"static_s26_residual_{k}" for k in "ab"]
    oracle_dirs = ("static_s15", "static_s19", "static_s19_b")
    for line in lever_lines(dirs, studies, oracle_dirs):
        if line.strip():
            assert line in section, line
    new, old = rows_in(dirs), rows_in([studies / "static_s21_residual"])
    orc = rows_in([studies / d for d in oracle_dirs])
    struck = sorted(i for i, r in new.items() if r["strike"])
    flat = " ".join(section.split())
    n = len(new)
    assert (f"{n} ids: {n - len(struck)} without contact, {len(struck)} "
            f"struck** ({', '.join(map(str, struck))})") in flat
    assert f"Without contact: {rate_with_interval(n - len(struck), n)}" in flat
    if all(new[i]["failure_in_exposure"] for i in struck):
        assert "no unpredicted strike in the sample" in flat
    for i in struck:
        r = new[i]
        assert (f"**{i}** (rotor {r['failed']}, {r['world']}): lost at {r['failure_time']:.2f} s "
                f"({orc[i]['failure_time']:.2f} s at the oracle") in flat, i
        assert f"flown {r['transition_min_clearance_m']:.3f} m" in flat, i
    # Every loss at another time, on a route of another length, than at the oracle.
    dt = [abs(r["failure_time"] - orc[i]["failure_time"]) for i, r in new.items()]
    dT = [abs(r["route_time_s"] - orc[i]["route_time_s"]) for i, r in new.items()]
    assert min(dT) > 0
    same = [i for i, d in zip(new, dt) if d == 0]
    for i in same:  # the same loss time only through the failure time's 0.01 s rounding
        frac = new[i]["route_fraction"]
        assert frac * abs(new[i]["route_time_s"] - orc[i]["route_time_s"]) < 0.01, i
        assert f"{i} is lost {new[i]['failure_time']:.2f} s into both routes" in flat
    assert (f"in {n - len(same)} of {n} ids** (median {np.median(dt):.2f} s apart" in flat
            and f"median {np.median(dT):.2f} s of route time apart" in flat)
    shared = sorted(set(new) & set(old))
    assert f"({', '.join(map(str, shared))}) have the same outcome and failure time" in flat
    assert all(new[i]["mission_outcome"] == old[i]["mission_outcome"]
               and new[i]["failure_time"] == old[i]["failure_time"] for i in shared)
    assert new[22]["mission_outcome"] == "reached_goal" and new[27]["mission_outcome"] == "no_path"
    assert f"lost at {new[22]['failure_time']:.2f} s instead of" in flat
    early = {}
    for r in new.values():
        if r["failure_time"] < 30:
            e = early.setdefault(r["failed"], [0, 0])
            e[0] += not r["strike"]
            e[1] += 1
    assert ("Losses in the first 30 s: " + ", ".join(
        f"rotor {k} {early[k][0]}/{early[k][1]}" for k in sorted(early))) in flat
    neg = sum(new[i]["predicted_clearance_m"] < 0 for i in struck)
    both = sum(bool(orc[i]["failure_in_exposure"]) for i in struck)
    assert (f"({neg} of {len(struck)} with a negative predicted clearance" in flat
            and f"{both} of them inside the exposure at the oracle's failure time too" in flat)
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"the static study with the residual detector on noisy sensors on {n} of its 300 "
            f"ids (at session 26's code, one noise draw for every mission): "
            f"{n - len(struck)} without contact, {len(struck)} strikes") in readme
    assert all(new[i]["failure_in_exposure"] for i in struck)  # "each ... inside the exposure"
    wall = np.median([r["wall_s"] for r in new.values()])
    assert f"median {wall:.0f} s against {np.median([orc[i]['wall_s'] for i in new]):.0f} s" in flat


def test_the_session_28_strike_turns_in_the_planning_docs_are_the_data():
    """docs/planning.md, "Session 28: what the struck shuttles had just
    done": the default code's mover strikes re-flown with the turn columns
    (studies/strike_turns.py), each as its row at the default code."""
    import pathlib

    from rotorloss_drake.studies.mover_study import rows_of
    from rotorloss_drake.studies.standing import CODES
    from rotorloss_drake.studies.strike_turns import strike_turn_lines
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _planning_section("Session 28: what the struck shuttles had just done")
    lines = strike_turn_lines(studies, ["moving_s28_strikes"])
    for line in lines:
        assert line in section, line
    rows, base = rows_of(studies, ["moving_s28_strikes"]), rows_of(studies, CODES[0].movers)
    struck = sorted(i for i, r in base.items() if r["strike_with"] == "moving_obstacle")
    assert sorted(rows) == struck  # every mover strike of the default code, re-flown
    assert all("| yes |" in line for line in lines if line.startswith("| ") and
               line.split("|")[1].strip().isdigit())
    near = sum(rows[i]["strike_mover_turned_s"] <= 3.0 for i in rows)
    assert f"{near} of {len(rows)} mover strikes came within 3 s" in " ".join(section.split())


def test_the_session_28_hold_reversal_lever_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 28": planner.hold_reversal_horizon flown on
    the default code's 16 strike ids and on 30 random others, against the
    default code's rows (studies/mover_study.py lever_lines)."""
    import pathlib

    from rotorloss_drake.studies.mover_study import lever_lines, rows_in, rows_of
    from rotorloss_drake.studies.standing import CODES
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _planning_section("Session 28: what the struck shuttles had just done")
    base = rows_of(studies, CODES[0].movers)
    strikes = [studies / "moving_s28_holdrev_strikes"]
    sample = [studies / "moving_s28_holdrev_sample", studies / "moving_s28_holdrev_sample_b"]
    for dirs in (strikes, sample):
        for line in lever_lines(dirs, studies, CODES[0].movers):
            if line.strip():
                assert line in section, line
    lever = rows_in(strikes)
    assert sorted(lever) == sorted(i for i, r in base.items() if r["strike"])
    gone = sorted(i for i, r in lever.items() if not r["strike"])
    assert gone == [80, 104, 110, 159, 190]
    assert lever[190]["mission_outcome"] == "reached_goal"
    rest = rows_in(sample)
    assert len(rest) == 30 and not any(r["strike"] for r in rest.values())
    assert not set(rest) & set(lever)
    flat = " ".join(section.split())
    assert "on these 46 ids it turns 5 strikes into 4 held missions and a goal" in flat
    # The other ids as they stood at the section's writing (the run resumes).
    rest_dirs = [studies / "moving_s28_holdrev_rest_a", studies / "moving_s28_holdrev_rest_b"]
    begun = [0, 1, 3, 5, 13, 16, 18, 20, 23, 24, 26, 27, 28, 29, 30, 33, 35, 36, 41, 42, 47, 49,
             53, 57, 58, 60, 63, 81, 82, 84, 86, 87, 89, 91, 94, 97, 98, 99, 101, 103, 108, 121,
             124, 140, 141, 146, 147, 151, 158, 163, 164, 165, 168, 174, 182, 193, 194, 199]
    for line in lever_lines(rest_dirs, studies, CODES[0].movers, only=begun):
        if line.strip():
            assert line in section, line
    later = rows_in(rest_dirs)
    assert set(begun) <= set(later) and not set(later) & (set(lever) | set(rest))
    assert [i for i in begun if later[i]["strike"]] == [53] and not base[53]["strike"]


def test_the_session_29_hold_reversal_lever_on_all_200_ids_in_the_planning_docs_is_the_data():
    """docs/planning.md, "Session 29": planner.hold_reversal_horizon on the
    mover study's 200 ids (session 28's five directories joined) against the
    default code's rows, and on the fresh-seed study's 49 ids."""
    import pathlib

    from rotorloss_drake.studies.mover_study import counts, lever_lines, rows_in, rows_of
    from rotorloss_drake.studies.standing import CODES
    studies = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
    section = _planning_section("Session 29: the hold-reversal lever on all 200 ids")
    names = ["moving_s28_holdrev_strikes", "moving_s28_holdrev_sample",
             "moving_s28_holdrev_sample_b", "moving_s28_holdrev_rest_a",
             "moving_s28_holdrev_rest_b"]
    dirs = [studies / n for n in names]
    for line in lever_lines(dirs, studies, CODES[0].movers):
        if line.strip():
            assert line in section, line
    base, lever = rows_of(studies, CODES[0].movers), rows_in(dirs)
    assert sorted(lever) == sorted(base) and len(lever) == 200
    assert counts(list(lever.values())) == (146, 14, 40)
    assert counts(list(base.values())) == (141, 16, 43)
    new = sorted(i for i in lever if lever[i]["strike"] and not base[i]["strike"])
    gone = sorted(i for i in lever if base[i]["strike"] and not lever[i]["strike"])
    assert new == [53, 68, 125] and gone == [80, 104, 110, 159, 190]
    assert lever[68]["strike_time_s"] < lever[68]["failure_time"]  # struck on four rotors
    flat = " ".join(section.split())
    assert "Net: 5 goals more and 2 strikes fewer" in flat
    fresh = [studies / "moving_s29_holdrev_fresh_a", studies / "moving_s29_holdrev_fresh_b"]
    fresh_base = ("moving_fresh_s20_all_a", "moving_fresh_s20_all_b")
    for line in lever_lines(fresh, studies, fresh_base):
        if line.strip():
            assert line in section, line
    f_lever, f_base = rows_in(fresh), rows_of(studies, fresh_base)
    assert sorted(f_lever) == sorted(f_base) == list(range(49))
    assert counts(list(f_lever.values())) == (41, 1, 7)
    assert [i for i in f_lever if f_lever[i]["strike"]] == [44] and not f_base[44]["strike"]
    assert "The lever stays off." in flat
