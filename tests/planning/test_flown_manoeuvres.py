"""Flown manoeuvres (rotorloss_drake.mission.manoeuvres): the mission's run-time
holds, evasions, resumes and transition hold points are chosen among
candidates flown ahead by the closed loop, and what is flown is what was
checked."""

import numpy as np
import pytest

from rotorloss_drake import dynamics
from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.mission.manoeuvres import (
    FlownCheck,
    check_flight,
    choose,
    transition_candidates,
    transition_hold,
)
from rotorloss_drake.planning.execute import ChunkedFlight
from rotorloss_drake.planning.movers import Prediction
from rotorloss_drake.planning.symmetry import NodeState
from rotorloss_drake.planning.world import World


def _world(pillars=((6.0, 6.0, 0.3),)):
    return World(pillars=[list(p) for p in pillars])


def _hover(config, xy):
    x0 = np.array(dynamics.hover_state(config.vehicle, (xy[0], xy[1], 3.0)))
    return NodeState(x0, x0[0:6].copy())


def test_preview_is_what_the_flight_then_flies_and_leaves_it_unchanged():
    config = Config()
    world = _world()
    fl = ChunkedFlight(config, world, (), _hover(config, (2.0, 2.0)), [[4.0, 2.0]], 0.1,
                       stop_at_goal=False)
    fl.advance_to(0.4)
    x_before = fl.node().x.copy()
    t_p, x_p = fl.preview(2.0)
    assert fl.time == pytest.approx(0.4)
    np.testing.assert_array_equal(fl.node().x, x_before)
    fl.advance_to(2.0)
    t, x = fl.trajectory()
    keep = t >= 0.4 - 1e-9
    common = np.intersect1d(np.round(t[keep], 6), np.round(t_p, 6))
    assert len(common) > 100
    i = np.searchsorted(np.round(t, 6), common)
    j = np.searchsorted(np.round(t_p, 6), common)
    np.testing.assert_allclose(x[:, i], x_p[:, j], atol=1e-9)
    # The preview really moved: the vehicle is on its way to (4, 2).
    assert x_p[0, -1] > 2.3


def test_check_flight_against_a_pillar_and_a_prediction_by_hand():
    world = _world(pillars=((5.0, 2.0, 0.5),))
    t = np.linspace(0.0, 2.0, 201)
    x = np.zeros((17, len(t)))
    x[0] = 2.0 + t  # along y = 2 from x = 2 to 4 at 1 m/s
    x[1] = 2.0
    x[2] = 3.0
    r = 0.25
    # Nothing predicted: the pillar's surface is 0.5 m beyond x = 4, less the hull.
    fc = check_flight(world, (), t, x, r, margin=0.3, tolerance=0.0, interval=0.05)
    assert fc.static_m == pytest.approx(0.5 - r, abs=1e-6)
    assert fc.moving_m == np.inf
    np.testing.assert_allclose(fc.end_xy, [4.0, 2.0])
    # A still mover of radius 0.4 at (3, 3): the flight passes (3, 2) at t = 1, 1 m away.
    pred = Prediction(index=0, t=0.0, p=np.array([3.0, 3.0]), v=np.zeros(2), radius=0.4,
                      horizon=10.0)
    fc = check_flight(world, [pred], t, x, r, margin=0.3, tolerance=0.0, interval=0.05)
    assert fc.moving_m == pytest.approx(1.0 - 0.4 - r - 0.3, abs=1e-3)
    assert fc.score(0.05) == pytest.approx(min(0.5 - r - 0.05, 1.0 - 0.4 - r - 0.3), abs=1e-3)


def test_choose_order():
    checks = {"a": FlownCheck(0.2, -0.1, np.zeros(2)),
              "b": FlownCheck(0.3, 0.5, np.zeros(2)),
              "c": FlownCheck(1.5, 0.4, np.zeros(2)),
              "d": FlownCheck(0.01, 0.0, np.zeros(2))}

    def fly(c):
        return c, c, None

    def check(t, x):
        return checks[t]

    ch = choose(["a", "b", "c"], fly, check, 0.05, room=1.0)
    assert (ch.index, ch.clear, ch.flown) == (2, True, 3)  # room first
    ch = choose(["a", "b", "c"], fly, check, 0.05, room=1.0, limit=2)
    assert (ch.index, ch.clear) == (1, True)  # no room within the limit: clear without it
    ch = choose(["a", "d"], fly, check, 0.05)
    assert (ch.index, ch.clear) == (1, False)  # nothing clear: the best score (-0.04 > -0.1)
    assert choose([], fly, check, 0.05) is None
    # Nothing clear within the limit: with extra, the next ones are flown.
    ch = choose(["a", "d", "b", "c"], fly, check, 0.05, limit=2, extra=2)
    assert (ch.index, ch.clear, ch.flown) == (2, True, 3)
    ch = choose(["a", "d", "a"], fly, check, 0.05, limit=2, extra=5)
    assert (ch.index, ch.clear, ch.flown) == (1, False, 3)  # still the best score
    ch = choose(["b", "a", "c"], fly, check, 0.05, limit=1, extra=5)
    assert (ch.index, ch.flown) == (0, 1)  # the first was clear: no extra flight


def test_choose_emergency_flies_its_own_candidates_its_own_way():
    """choose(..., emergency=): nothing clear within the limit, the extra
    candidates are the emergency's, flown by its own function; the choice
    names the candidate, counts its index on from the limit and says it was
    an emergency.  Without extra, or with a clear first choice, it is not
    asked for."""
    checks = {"a": FlownCheck(0.2, -0.1, np.zeros(2)),
              "b": FlownCheck(0.3, 0.5, np.zeros(2)),
              "d": FlownCheck(0.01, 0.0, np.zeros(2)),
              "fast-b": FlownCheck(0.4, 0.2, np.ones(2)),
              "fast-a": FlownCheck(0.2, -0.05, np.ones(2))}
    asked = []

    def fly(c):
        return c, c, None

    def check(t, x):
        return checks[t]

    def emergency():
        asked.append(1)
        return ["a", "b"], lambda c: ("fast-" + c, "fast-" + c, None)

    ch = choose(["a", "d", "b"], fly, check, 0.05, limit=2, extra=2, emergency=emergency)
    assert (ch.index, ch.candidate, ch.leg, ch.clear, ch.emergency, ch.flown) == \
        (3, "b", "fast-b", True, True, 4)
    assert len(asked) == 1
    # Nothing clear among the emergency's either: the best of all.
    ch = choose(["a", "d"], fly, check, 0.05, limit=2, extra=1, emergency=emergency)
    assert (ch.index, ch.candidate, ch.leg, ch.clear, ch.emergency) == \
        (1, "d", "d", False, False)  # d: -0.04 > fast-a: -0.05
    ch = choose(["a", "d"], fly, check, 0.05, limit=2, extra=0, emergency=emergency)
    ch2 = choose(["b", "a"], fly, check, 0.05, limit=2, extra=3, emergency=emergency)
    assert len(asked) == 2 and (ch.candidate, ch2.candidate, ch2.emergency) == ("d", "b", False)


def test_a_bounded_choose_stops_hopeless_flights_and_chooses_as_in_full():
    """choose(..., bound=sample_score): a candidate's flight stops once its
    samples show it can neither pass nor beat the best score flown so far.
    Over 200 seeded random sets of straight flights past a pillar and a
    mover, the choice (index, clear, score, number flown) is the one flown
    in full, with fewer samples flown."""
    from rotorloss_drake.mission.manoeuvres import sample_score
    world = _world(pillars=((5.0, 5.0, 0.5),))
    pred = Prediction(index=0, t=0.0, p=np.array([3.0, 6.5]), v=np.array([0.3, 0.0]),
                      radius=0.4, horizon=10.0)
    r, margin, tol, need = 0.25, 0.3, 0.5, 0.05
    t = np.linspace(0.0, 3.0, 301)
    rng = np.random.default_rng(2026122401)

    def check(tt, xx):
        return check_flight(world, [pred], tt, xx, r, margin, tol, 0.05)

    def bound(tt, xx):
        return sample_score(world, [pred], tt, xx, r, margin, tol, need)
    flown = {True: 0, False: 0}
    stopped = 0
    for _ in range(200):
        cands = [(rng.uniform(3.0, 7.0, 2), rng.uniform(-1.0, 1.0, 2)) for _ in range(5)]

        def fly(c, stop=None, _b=None):
            p0, v = c
            x = np.zeros((17, len(t)))
            x[0:2] = p0[:, None] + v[:, None] * t[None, :]
            x[2] = 3.0
            n = len(t)
            for k in range(25, len(t), 25):  # asked every 25 samples, as preview asks
                if stop is not None and stop(t[k - 25:k], x[:, k - 25:k]):
                    n = k
                    break
            flown[_b] += n
            return c, t[:n], x[:, :n]
        full = choose(cands, lambda c: fly(c, None, False), check, need)
        cut = choose(cands, lambda c, stop: fly(c, stop, True), check, need, bound=bound)
        assert (cut.index, cut.clear, cut.flown) == (full.index, full.clear, full.flown)
        assert cut.check.score(need) == full.check.score(need)
        stopped += flown[True] < flown[False]
    assert flown[True] < flown[False] and stopped > 0


def test_transition_candidates_leave_out_points_inside_the_field():
    world = _world(pillars=((3.0, 2.0, 0.5),))
    c = transition_candidates([2.2, 2.0], world, 0.25, 0.6, 16)
    np.testing.assert_allclose(c[0], [2.2, 2.0])
    clear = world.clearance(np.column_stack([c, np.full(len(c), 3.0)]), 0.25)
    assert np.all(clear[1:] > 0)
    assert len(c) < 17  # the points towards the pillar are gone
    assert np.all(np.diff(clear[1:]) <= 1e-12)  # most clearance first


def test_transition_hold_keeps_at_least_the_retreat_points_clearance():
    """A loss next to a pillar: the flown choice of the hold point keeps at
    least the clearance that the retreat point's own transition keeps."""
    config = Config()
    world = _world(pillars=((3.0, 2.0, 0.4),))
    fl = ChunkedFlight(config, world, (), _hover(config, (2.0, 2.0)), [[4.0, 4.0]], 0.1,
                       failures=[RotorFailure([4], time=0.3)], hold_on_failure=True,
                       stop_at_goal=False)
    fl.advance_to(0.3 + config.controller.detection_delay + 0.01)
    assert fl.held()
    kept = fl.hold_point().copy()
    rec = transition_hold(fl, world, (), config, look=2.0)
    if rec is None:  # the retreat point's flight already keeps the search clearance
        return
    assert rec["score_m"] >= rec["kept_score_m"]
    assert rec["flown"] >= 2
    if rec["to"] != rec["from"]:
        assert not np.allclose(fl.hold_point(), kept)


def test_the_transition_search_stops_losers_early_and_chooses_as_the_full_search():
    """The transition's candidates after the first stop flying once their
    samples come closer than the best score so far: the same record (the
    chosen point, its score, the number flown) as flying each one in full,
    with fewer simulated seconds."""
    import rotorloss_drake.mission.manoeuvres as man
    config = Config()
    world = _world(pillars=((1.2, 2.0, 0.4),))  # the retreat's swing comes within 0.3 m
    runs = {}
    for bounded in (True, False):
        fl = ChunkedFlight(config, world, (), _hover(config, (2.0, 2.0)), [[4.0, 4.0]], 0.1,
                           failures=[RotorFailure([4], time=0.3)], hold_on_failure=True,
                           stop_at_goal=False)
        fl.advance_to(0.3 + config.controller.detection_delay + 0.01)
        flown = []
        preview = fl.preview

        def spy(until, hold_xy=None, stop=None, preview=preview, bounded=bounded, flown=flown,
                **kw):
            t, x = preview(until, hold_xy=hold_xy, stop=stop if bounded else None, **kw)
            flown.append(t[-1] - t[0])
            return t, x
        fl.preview = spy
        rec = man.transition_hold(fl, world, (), config, look=2.0)
        runs[bounded] = (rec, flown, fl.hold_point().copy())
        fl.close()
    (rec_b, flown_b, hp_b), (rec_f, flown_f, hp_f) = runs[True], runs[False]
    assert rec_f is not None and rec_f["flown"] >= 3  # the search ran
    assert rec_b == rec_f
    np.testing.assert_array_equal(hp_b, hp_f)
    assert len(flown_b) == len(flown_f)
    assert sum(flown_b) < sum(flown_f) - 0.5  # some losers stopped early
    assert min(flown_b) < 1.0 <= min(flown_f)


@pytest.mark.slow
@pytest.mark.parametrize("config", [
    pytest.param(None, marks=pytest.mark.xfail(
        strict=False, reason="at session 9 (6cf225f) case 80 kept clear of the pillar but "
        "struck a shuttle that reversed in range, at 46.89 s (docs/planning.md)")),
    "examples/configs/mover_reversal.yaml"])
def test_case_80_of_the_mover_study_keeps_clear(config):
    """Case 80 of the mover study (docs/studies/moving_guarded): the damaged
    vehicle's evasion carried it into a pillar at 91.15 s; with the flown
    manoeuvres it keeps clear of the pillar, and with planner.mover_reversal
    (a shuttle in range may reverse) of the shuttle too (session 11: reached
    the goal, 0.736 m from the movers)."""
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "rotorloss_drake", "campaign",
                          "examples/campaigns/movers.yaml", "--case", "80", "--json"]
                         + (["--config", config] if config else []),
                         capture_output=True, text=True, timeout=3600)
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)
    row = row.get("row", row)
    assert not row["strike"], row


def test_the_flown_study_table_in_the_planning_docs_is_the_data():
    """docs/planning.md ("Flown manoeuvres") quotes 33 case ids of the mover
    study flown again with the flown manoeuvres: the outcome transition and
    the failing cases are recomputed here from the Parquet rows under
    docs/studies/moving_flown/."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import compare_outcomes, failing_table
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    new = ResultStore.reader(root / "docs" / "studies" / "moving_flown").read_rows()
    old = ResultStore.reader(root / "docs" / "studies" / "moving_guarded").read_rows()
    assert len(new) == 33
    assert compare_outcomes(old, new).split("\n\n")[0] in doc
    listing = (root / "docs" / "studies" / "moving_flown" / "failing_cases.md").read_text()
    assert failing_table(new, True) in listing
    crashed = sorted(r["case_id"] for r in new if r["mission_outcome"] == "crashed")
    assert crashed == [49, 71, 76, 102, 158, 165]
    for i in crashed:
        assert f"**{i}**" in doc or f"{i}, " in doc or f", {i}" in doc


def test_the_static_strike_rerun_in_the_planning_docs_is_the_data():
    """docs/planning.md quotes the 13 static-study strikes flown again:
    recomputed here from docs/studies/missions_flown/strikes.jsonl."""
    import json
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    rows = [json.loads(line) for line in
            (root / "docs" / "studies" / "missions_flown" / "strikes.jsonl").read_text().split("\n")
            if line.strip()]
    assert len(rows) == 13
    ok = sum(r["outcome"] == "reached_goal" for r in rows)
    assert f"**{ok} of 13 now reach the goal**" in doc
    for r in rows:
        if r["outcome"] != "reached_goal":
            assert r["command"].replace("rotorloss mission ", "") in doc.replace("\n  ", " ")


def test_waypoints_left_after_a_resume_skip_none_of_the_plan():
    """Blocked again on the way back to the plan, the waypoints still to fly
    come from the leg's own list: the way-back point is dropped, and no plan
    waypoint is skipped (case 35 of the mover study skipped one and cut a
    corner into a pillar)."""
    from rotorloss_drake.mission.guard import waypoints_left
    plan = np.array([[1.64, 7.43], [2.6, 7.26], [3.39, 7.8]])
    back = np.vstack([[1.08, 6.72], plan])  # the way back, then the plan
    np.testing.assert_array_equal(waypoints_left(back, 0, prefix=1), plan)
    np.testing.assert_array_equal(waypoints_left(back, 1, prefix=1), plan)
    np.testing.assert_array_equal(waypoints_left(back, 2, prefix=1), plan[1:])
    np.testing.assert_array_equal(waypoints_left(plan, 1), plan[1:])
    np.testing.assert_array_equal(waypoints_left(plan, 7), plan[-1:])


def test_sector_order_flies_one_candidate_per_heading_sector_first():
    """The flown candidates come from the heading sectors in turn: the
    model's first stays first, then the first of each other sector in the
    order they appear, then the seconds (case 101 of the mover study: the
    model's four nearest lay north across a mover's lane)."""
    from rotorloss_drake.mission.evasion import sector_order
    xy = np.array([6.0, 6.0])
    # North, north again, north-east, here, south, north, south again.
    c = xy + np.array([[0.0, 2.0], [0.0, 1.5], [1.0, 1.0], [0.0, 0.0], [0.0, -1.0],
                       [0.0, 2.5], [0.0, -2.0]])
    np.testing.assert_array_equal(sector_order(c, xy, 8), [0, 2, 3, 4, 1, 6, 5])
    np.testing.assert_array_equal(sector_order(c, xy, 1), np.arange(7))
    np.testing.assert_array_equal(sector_order(c, xy, 0), np.arange(7))
    # The 16 headings of the evasion rings: 2 per sector of 8, none on an edge.
    a = 2 * np.pi * np.arange(16) / 16
    ring = xy + 0.5 * np.column_stack([np.cos(a), np.sin(a)])
    first = sector_order(ring, xy, 8)[:8]
    np.testing.assert_array_equal(first, np.arange(0, 16, 2))


def test_the_guard_flies_its_candidates_in_sector_order():
    """Guard.candidates returns the model's order interleaved by sector,
    and the model's order alone with planner.flown_candidate_sectors = 1
    (the lanes' order, planner.hold_out_of_lanes, off)."""
    import dataclasses as dc

    from rotorloss_drake.mission.evasion import sector_order
    from rotorloss_drake.mission.guard import Guard
    config = Config()
    config = dc.replace(config, planner=dc.replace(config.planner, hold_out_of_lanes=False))
    world = World(pillars=[[6.0, 4.0, 1.0]])
    pred = Prediction(index=0, t=0.0, p=np.array([3.0, 7.0]), v=np.array([0.7, 0.0]),
                      radius=0.4, horizon=10.0)
    xy = np.array([6.0, 6.2])
    g = Guard(config, world, 0, [], {}, None)
    got = g.candidates([pred], xy, 0.0, 0.1)
    one = dc.replace(config, planner=dc.replace(config.planner, flown_candidate_sectors=1))
    model = Guard(one, world, 0, [], {}, None).candidates([pred], xy, 0.0, 0.1)
    assert len(got) == len(model) > 8
    np.testing.assert_array_equal(got, model[sector_order(model, xy, 8)])
    heads = np.round(np.degrees(np.arctan2(*(got[:4] - xy).T[::-1])))
    assert len(set(heads)) == 4  # four different headings among the first four


@pytest.mark.slow
def test_case_101_of_the_mover_study_is_not_struck_before_its_loss():
    """Case 101 (docs/studies/moving_s14): on four rotors, in the gap between
    two pillars, a shuttle reversed 1.8 m away and came back; the four flown
    candidates all lay north across its lane and the vehicle was struck at
    32.02 s.  With the sector order the way back south is flown third, and
    the mission reaches the goal (session 15)."""
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "rotorloss_drake", "campaign",
                          "examples/campaigns/movers.yaml", "--case", "101", "--json"],
                         capture_output=True, text=True, timeout=3600)
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)
    row = row.get("row", row)
    assert not row["strike"], row


def test_a_planned_wait_is_flown_the_vehicle_leaves_the_waypoint_at_its_release_time():
    """A plan's wait (waypoint_releases) holds the vehicle at its waypoint
    until the planned time, then it flies on; without the release the same
    waypoints pass at once."""
    config = Config()
    world = _world()
    wps = [[2.0, 2.0], [2.0, 2.0], [4.0, 2.0]]

    def fly(release):
        fl = ChunkedFlight(config, world, (), _hover(config, (2.0, 2.0)), wps, 0.1,
                           release=release)
        fl.advance_to(6.0)
        return fl.trajectory()
    t, x = fly([-np.inf, 3.0, -np.inf])
    moved = t[np.flatnonzero(np.hypot(x[0] - 2.0, x[1] - 2.0) > 0.05)[0]]
    assert 3.0 <= moved < 3.6  # 0.46 s to move 5 cm (measured), as without a wait
    t, x = fly(None)
    assert t[np.flatnonzero(np.hypot(x[0] - 2.0, x[1] - 2.0) > 0.05)[0]] < 1.0
    with pytest.raises(ValueError, match="2 times for 3 waypoints"):
        ChunkedFlight(config, world, (), _hover(config, (2.0, 2.0)), wps, 0.1,
                      release=[0.0, 1.0])


def test_a_closed_flight_frees_its_simulator_and_an_open_one_does_not():
    """Memory (docs/campaigns.md, "Worker memory"): the monitor, a Python
    closure held by the C++ Simulator, keeps an unclosed flight's simulator,
    context and log alive through a cycle the garbage collector cannot
    see; ChunkedFlight.close (which the guarded flight calls on every leg
    it built) lets them go."""
    import gc
    import weakref
    config = Config()
    for close in (False, True):
        fl = ChunkedFlight(config, _world(), (), _hover(config, (2.0, 2.0)), [[4.0, 2.0]], 0.1)
        fl.advance_to(0.5)
        fl.preview(1.0)
        sim = weakref.ref(fl.sim)
        if close:
            fl.close()
        del fl
        gc.collect()
        assert (sim() is None) == close


def test_lane_clearance_by_hand():
    """The lane is the whole line a mover was seen moving along, less its
    half-width across (radius, or a box's half side); a still mover is its
    disc."""
    from rotorloss_drake.planning.movers import lane_clearance
    moving = Prediction(index=0, t=0.0, p=np.array([0.0, 0.0]), v=np.array([0.5, 0.0]),
                        radius=0.4, horizon=10.0)
    # Behind it (x < 0) as well as ahead: a shuttle comes back along its line.
    xy = np.array([[5.0, 1.0], [-7.0, -1.5], [100.0, 0.3]])
    np.testing.assert_allclose(lane_clearance([moving], xy, 0.2), [0.4, 0.9, -0.3])
    still = Prediction(index=1, t=0.0, p=np.array([0.0, 0.0]), v=np.zeros(2), radius=0.4,
                       horizon=10.0)
    np.testing.assert_allclose(lane_clearance([still], [[3.0, 4.0]], 0.2), [4.4])
    box = Prediction(index=2, t=0.0, p=np.array([0.0, 0.0]), v=np.array([0.0, 1.0]),
                     radius=1.2, horizon=10.0, half=np.array([1.0, 0.5]),
                     axis=np.array([0.0, 1.0]))
    np.testing.assert_allclose(lane_clearance([box], [[2.0, -9.0]], 0.2), [1.3])
    assert np.isinf(lane_clearance([], [[0.0, 0.0]], 0.2)).all()


def test_the_guard_holds_out_of_a_movers_lane_with_the_lever():
    """A vehicle in a shuttle's lane, the shuttle 5 m off and heading away:
    the straight-move model finds staying clear (the first candidate).  With
    planner.hold_out_of_lanes the clear points out of the lane come first,
    and the in-lane ones after them, before those the model finds
    threatened, each part in the sector order."""
    import dataclasses as dc

    from rotorloss_drake.mission.guard import Guard
    from rotorloss_drake.planning.movers import lane_clearance
    config = Config()
    assert config.planner.hold_out_of_lanes  # on by default since session 20
    config = dc.replace(config, planner=dc.replace(config.planner, hold_out_of_lanes=False))
    world = World(pillars=[[10.0, 10.0, 0.3]])
    pred = Prediction(index=0, t=0.0, p=np.array([1.0, 6.0]), v=np.array([-0.5, 0.0]),
                      radius=0.4, horizon=10.0)
    xy = np.array([6.0, 6.1])
    plain = Guard(config, world, 0, [], {}, None).candidates([pred], xy, 0.0, 0.1)
    np.testing.assert_allclose(plain[0], xy)
    on = dc.replace(config, planner=dc.replace(config.planner, hold_out_of_lanes=True))
    got = Guard(on, world, 0, [], {}, None).candidates([pred], xy, 0.0, 0.1)
    assert sorted(map(tuple, got)) == sorted(map(tuple, plain))  # the same points
    need = config.vehicle.radius + 0.1 + config.planner.mover_margin
    lane = lane_clearance([pred], got, need)
    assert lane[0] >= 0 and not np.allclose(got[0], xy)
    first_in = int(np.argmax(lane < 0))
    assert np.all(lane[:first_in] >= 0) and first_in > 8  # every out-of-lane clear point first
    keep = [tuple(c) for c in plain if lane_clearance([pred], c[None, :], need)[0] >= 0]
    assert [tuple(c) for c in got[:first_in]] == keep[:first_in]  # in the sector order


def test_a_hold_behind_a_shuttle_fails_its_check_with_the_hold_reversal_lever():
    """planner.hold_reversal_horizon (session 28): a shuttle seen at (5, 6)
    driving +x at 1 m/s; a hold 1.5 m behind it, at (3.5, 6), for 2 s.  At
    constant velocity the shuttle only drives away (clear); as a shuttle
    that may reverse within 3 s it may be back on the hold point (not
    clear).  Only the hold's check (``hold=True``) reads the lever, and a
    remembered mover is left as it was predicted."""
    import dataclasses as dc

    from rotorloss_drake.mission.guard import Guard
    from rotorloss_drake.planning.movers import reversing
    config = Config()
    assert config.planner.hold_reversal_horizon == 0.0  # off by default
    on = dc.replace(config, planner=dc.replace(config.planner, hold_reversal_horizon=3.0))
    world = World(pillars=[[10.0, 10.0, 0.3]])
    pred = Prediction(index=0, t=0.0, p=np.array([5.0, 6.0]), v=np.array([1.0, 0.0]),
                      radius=0.4, horizon=10.0)
    t = np.linspace(0.0, 2.0, 21)
    x = np.zeros((17, len(t)))
    x[0], x[1], x[2] = 3.5, 6.0, 3.0
    margin = config.planner.clearance_margin
    for cfg, hold, clear in ((config, True, True), (on, False, True), (on, True, False)):
        c = Guard(cfg, world, 0, [], {}, None).check([pred], hold=hold)(t, x)
        assert (c.score(margin) >= 0) == clear, (cfg.planner.hold_reversal_horizon, hold)
    (r,) = reversing([pred], 3.0)
    assert r.reversal and r.reversal_horizon == 3.0 and not pred.reversal
    gone = dc.replace(pred, unseen_xy=np.array([0.0, 0.0]), growth=0.5)
    assert reversing([gone], 3.0)[0] is gone


def test_room_is_the_predicted_swing_when_it_is_computed():
    """FlownCheck.roomy: the static room alone, unless the swing was
    computed (planner.flown_exposure), which then decides alone."""
    end = np.zeros(2)
    assert FlownCheck(0.2, np.inf, end).roomy(None)
    assert FlownCheck(0.2, np.inf, end).roomy(0.2) and not FlownCheck(0.19, np.inf, end).roomy(0.2)
    assert not FlownCheck(0.9, np.inf, end, swing_m=-0.01).roomy(0.2)
    assert FlownCheck(0.05, np.inf, end, swing_m=0.0).roomy(0.2)
    assert FlownCheck(0.05, np.inf, end, swing_m=-1.0).roomy(None)


@pytest.mark.parametrize("count", [True, False])
def test_a_failed_replan_from_an_unsettled_root_counts_toward_the_cap_only_if_asked(count):
    """planner.count_unsettled_failures: a replan from a state that is not
    the converged hover, which finds no path within its FLY budget, counts
    toward planner.max_obstacle_replans (True, the default) or not; the
    seed stream of the replans advances either way."""
    import dataclasses as dc

    from rotorloss_drake.mission.guard import Guard
    from rotorloss_drake.planning.world import load_world
    from rotorloss_drake.simulate import start_state
    config = Config()
    config = dc.replace(config, planner=dc.replace(config.planner, mover_plan_flights=1,
                                                   count_unsettled_failures=count))
    world = load_world(None)
    x = start_state(config, (world.start[0], world.start[1], world.altitude))
    x[3] = 0.5  # moving: not the converged hover
    info = {}
    g = Guard(config, world, 0, [], info, None)
    assert g.replan((), NodeState(x, x[0:6].copy()), np.asarray(world.start), 0.0, []) is None
    rec = info["obstacle_replans"][-1]
    assert not rec["success"] and not rec["root_matches_converged_hover"]
    assert g.n_obstacle == 1 and g.n_counted == (1 if count else 0)


def test_a_replan_from_an_unsettled_hold_starts_at_the_predicted_converged_hover():
    """planner.settle_prediction_time: a held vehicle not yet the converged
    hover plans from the converged hover its hold is predicted to reach.
    The root is the state the hold then flies (to 1e-9 m), it matches the
    converged hover, the plan starts at a sense time after now, and from
    that root the planner reuses library flights; off, the same replan
    starts where the vehicle is."""
    import dataclasses as dc

    from rotorloss_drake.mission.guard import Guard
    from rotorloss_drake.planning.execute import ChunkedFlight
    from rotorloss_drake.planning.planner import steer_for
    from rotorloss_drake.planning.world import load_world
    from rotorloss_drake.simulate import start_state
    config = Config()
    config = dc.replace(config, planner=dc.replace(config.planner, settle_prediction_time=6.0))
    world = load_world(None)
    hold = np.asarray(world.start, float) + [0.5, 0.5]
    x = start_state(config, (hold[0] - 0.3, hold[1], world.altitude))
    x[3] = 0.3  # moving towards the hold point: not the converged hover
    node = NodeState(x, x[0:6].copy())
    steer = steer_for(config, (), world.altitude)
    assert not steer.match(x, hold)[0]
    fl = ChunkedFlight(config, world, (), node, hold[None, :], 0.1, stop_at_goal=False,
                       hold_on_failure=False)
    info = {}
    g = Guard(config, world, 0, [], info, None)
    plan = g.replan((), node, hold, 0.0, [], hold_flight=fl)
    rec = info["obstacle_replans"][-1]
    assert plan is not None and rec["success"] and not rec["root_matches_converged_hover"]
    si = config.planner.sense_interval
    assert 0 < g.plan_start <= 6.0 and rec["predicted_settle_s"] == pytest.approx(g.plan_start)
    assert g.plan_start / si == pytest.approx(round(g.plan_start / si), abs=0.06)
    root = plan.result.tree.payload[0]
    assert root.frame is not None and steer.match(root.x, hold)[0]
    assert plan.result.tree.time[0] == pytest.approx(g.plan_start)
    fl.advance_to(g.plan_start)  # the hold flies to the predicted root
    np.testing.assert_allclose(fl.node().x, root.x, atol=1e-9)
    fl.close()
    off = dc.replace(config, planner=dc.replace(config.planner, settle_prediction_time=0.0))
    g0 = Guard(off, world, 0, [], {}, None)
    g0.replan((), node, hold, 0.0, [], hold_flight=None)
    assert g0.plan_start == 0.0


def test_an_emergency_leg_flies_four_rotors_at_the_emergency_cruise_speed():
    """planner.emergency_cruise_speed (issue 21, session 23): the guard's
    emergency configuration raises the four-rotor cruise limit and nothing
    else; a 2.5 m leg flown with it reaches about that speed, the same leg
    at the default configuration its 0.4 m/s."""
    from rotorloss_drake.mission.guard import Guard
    config = Config()
    config.planner.emergency_cruise_speed = 1.0
    guard = Guard(config, _world(), 0, [], {}, None)
    fast = guard.emergency_config()
    assert fast is guard.emergency_config()  # made once
    assert fast.controller.position.cruise_speed == 1.0
    assert config.controller.position.cruise_speed == 0.4
    assert fast.vehicle == config.vehicle and fast.planner == config.planner
    speeds = []
    for c in (config, fast):
        fl = ChunkedFlight(c, _world(), (), _hover(c, (2.0, 2.0)), [[4.5, 2.0]], 0.1,
                           stop_at_goal=False)
        fl.advance_to(5.0)
        _, x = fl.trajectory()
        fl.close()
        speeds.append(float(np.max(np.hypot(x[3], x[4]))))
    assert speeds[0] == pytest.approx(0.4, abs=0.03)
    assert 0.9 < speeds[1] < 1.1


def test_the_extra_candidates_go_to_a_damaged_vehicle_only_with_emergency_damaged():
    """planner.emergency_damaged (issue 21, session 24): false keeps the
    extra candidates of flown_candidates_blocked for four rotors."""
    from rotorloss_drake.mission.guard import Guard
    config = Config()
    config.planner.flown_candidates_blocked = 12
    guard = Guard(config, _world(), 0, [], {}, None)
    assert guard.blocked_extra(()) == 12 and guard.blocked_extra((4,)) == 12
    config.planner.emergency_damaged = False
    assert guard.blocked_extra(()) == 12
    assert guard.blocked_extra((4,)) == 0 and guard.blocked_extra((2, 4)) == 0
    config.planner.flown_candidates_blocked = 0
    assert guard.blocked_extra(()) == 0


@pytest.mark.slow
def test_case_154_of_the_mover_study_is_not_struck_with_the_emergency_lever():
    """Case 154 (docs/studies/moving_s20_all_b): on four rotors, chased by a
    shuttle at up to 1 m/s; at 36.20 s none of the 4 holds and at 36.40 s none
    of the 5 evasions flown at the 0.4 m/s cruise limit was clear, and the
    vehicle struck the shuttle at 38.40 s, 0.99 s after losing rotor 3.  With
    examples/configs/emergency_evasion.yaml (12 more candidates, flown at
    1 m/s) it reaches the goal (docs/planning.md, "Session 23")."""
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "rotorloss_drake", "campaign",
                          "examples/campaigns/movers.yaml", "--case", "154", "--json",
                          "--config", "examples/configs/emergency_evasion.yaml"],
                         capture_output=True, text=True, timeout=3600)
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)
    row = row.get("row", row)
    assert not row["strike"], row
    assert row["mission_outcome"] == "reached_goal", row


def test_the_guard_notes_when_the_flown_budget_is_used_up():
    """planner.flown_budget (issue 21, session 25): the guard counts every
    candidate flight its checks judge, and notes the mission time at which
    the budget was used up (after it the straight-move model alone
    decides); the campaign row carries both."""
    from rotorloss_drake.campaign.results import COLUMN_NAMES, LATER_COLUMNS
    from rotorloss_drake.mission.guard import Guard
    config = Config()
    config.planner.flown_budget = 3
    guard = Guard(config, _world(), 0, [], {}, None)
    check = guard.check([])
    x = np.zeros((17, 2))
    x[0:3] = [[1.0, 1.2], [1.0, 1.0], [3.0, 3.0]]
    for k, t0 in enumerate((5.0, 6.0)):
        check(np.array([t0, t0 + 0.5]), x)
        assert guard.flown_count == k + 1 and guard.budget_spent_s is None
    guard.count_flown(2, 7.25)  # a transition search of two flights
    assert guard.flown_count == 4 and guard.budget_spent_s == 7.25
    check(np.array([9.0, 9.5]), x)
    assert guard.budget_spent_s == 7.25  # the first time only
    for name in ("flown_candidates", "flown_budget_spent_s"):
        assert name in COLUMN_NAMES and name in LATER_COLUMNS
