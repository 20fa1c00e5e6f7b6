"""Issue 25: inspection routes, the station and what a damaged vehicle does
after a loss (``--on-loss``), on hand-made worlds; the warehouse world."""

import numpy as np
import pytest

from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.mission import run_mission
from rotorloss_drake.mission.on_loss import ON_LOSS, loss_targets, resolve_on_loss
from rotorloss_drake.mission.route import visits
from rotorloss_drake.planning.world import World, WorldError, load_world


def test_visits_are_first_arrivals_in_order():
    t = np.arange(6.0)
    x = np.array([[0.0, 1.0, 2.0, 1.0, 0.0, 2.0], [0.0] * 6])
    # Point (2, 0) first at t = 2; then (0, 0) after it at t = 4; then (1, 0) after that: never.
    assert visits([[2.0, 0.0], [0.0, 0.0], [1.0, 0.0]], t, x, 0.1) == [2.0, 4.0, None]
    assert visits([[5.0, 5.0], [0.0, 0.0]], t, x, 0.1) == [None, None]


def test_loss_targets_and_the_default_choice():
    w = World(inspection=[[3.0, 3.0], [6.0, 6.0], [9.0, 3.0]], station=[1.0, 2.0])
    assert resolve_on_loss(w, None) == "station"
    assert resolve_on_loss(World(), None) == "goal"
    with pytest.raises(ValueError, match="no station"):
        resolve_on_loss(World(), "station")
    with pytest.raises(ValueError, match="must be one of station, goal, continue, land"):
        resolve_on_loss(w, "home")
    assert ON_LOSS == ("station", "goal", "continue", "land")
    np.testing.assert_array_equal(loss_targets("station", w, [1.0, None, None]), [[1.0, 2.0]])
    np.testing.assert_array_equal(loss_targets("goal", w, [1.0, None, None]), [w.goal])
    # continue: the points not visited before the loss, then the goal
    np.testing.assert_array_equal(loss_targets("continue", w, [1.0, None, None]),
                                  [[6.0, 6.0], [9.0, 3.0], w.goal])
    assert loss_targets("land", w, [None] * 3) == []


def test_the_warehouse_world_loads_by_name_with_racks_station_route_and_forklifts():
    w = load_world("warehouse")
    w.validate(Config().vehicle.radius)
    assert w.name == "warehouse" and len(w.boxes) == 3 and w.station == [1.0, 1.0]
    assert len(w.inspection) == 5 and len(w.movers) == 2
    assert all(m.size is not None for m in w.movers)
    with pytest.raises(WorldError, match="packaged world"):
        load_world("no_such_world")


def test_an_inspection_route_is_visited_and_a_damaged_vehicle_lands_nearby():
    """One rotor lost on the second leg of a two-point inspection route: the
    vehicle visited the first point, and (``on_loss="land"``) lands at the
    nearest clear spot under position control, touching down slowly, without
    contact.  (The return to the station is flown by
    ``examples/warehouse_missions.py --only one_station`` in tests/test_examples.py.)"""
    cfg = Config()
    w = World(bounds=[0, 8, 0, 6, 0, 6], pillars=[[5.5, 2.5, 0.4]],
              boxes=[{"center": [2.5, 3.5], "size": [0.6, 2.0], "yaw_deg": 0.0}],
              start=[1.0, 1.0], goal=[7.0, 5.0], inspection=[[4.0, 1.0], [4.0, 4.5]],
              station=[1.0, 1.0], name="inspection_test")
    r = run_mission(cfg, w, [RotorFailure([4], 14.0)], seed=0, on_loss="land")
    info = r.info
    assert info["on_loss"] == "land"
    assert info["inspection_visits"][0]["time_s"] is not None
    assert info["inspection_visits"][0]["time_s"] < 14.0
    assert r.outcome == "landed", (r.outcome, info.get("note"), info["loss_legs"])
    assert info["strike_time_s"] is None
    assert info["touchdown_speed_m_s"] <= cfg.planner.safe_touchdown_speed
    spot = np.asarray(info["landing_target"])
    assert np.hypot(*(np.asarray(info["landing_spot"]) - spot)) <= 0.2
    assert info["landing_target_clearance_m"] >= cfg.planner.land_clearance


def test_the_warehouse_table_in_the_planning_docs_is_the_data():
    """docs/planning.md's warehouse table is printed from the committed
    summary (examples/warehouse_missions.py --table), and the summary says
    what the docs claim: every mission reached its target or landed, no
    strike."""
    import json
    import pathlib
    import subprocess
    import sys
    root = pathlib.Path(__file__).resolve().parents[2]
    data = root / "docs" / "studies" / "warehouse" / "missions.json"
    table = subprocess.run([sys.executable, str(root / "examples" / "warehouse_missions.py"),
                            "--table", str(data)], capture_output=True, text=True,
                           check=True).stdout.strip()
    assert table in (root / "docs" / "planning.md").read_text()
    rows = json.loads(data.read_text())
    assert len(rows) == 9
    assert all(r["outcome"] in ("reached_goal", "landed") and r["strike"] is None for r in rows)
    assert {r["on_loss"] for r in rows} == {"station", "goal", "continue", "land"}


def test_the_loss_state_is_exposed_next_to_a_pillar_and_not_in_the_open():
    """mission.on_loss.loss_state_exposure judges the state really flown at the
    loss (here a hover) by the swing library: 0.3 m from a pillar the swing
    of a loss (0.71 m at hover) reaches it; 4 m away it does not."""
    from rotorloss_drake import dynamics
    from rotorloss_drake.mission.on_loss import loss_state_exposure
    cfg = Config()
    w = World(pillars=[[6.0, 6.0, 0.5]])
    for gap, exposed in ((0.3, True), (4.0, False)):
        xy = (6.0 - 0.5 - cfg.vehicle.radius - gap, 6.0)
        x = np.array(dynamics.hover_state(cfg.vehicle, (xy[0], xy[1], 3.0)))
        X = np.column_stack([x, x])
        r = loss_state_exposure(cfg, w, np.array([0.0, 1.0]), X, 1.0)
        assert r["loss_state_exposed"] is exposed, (gap, r)
        assert (r["loss_predicted_clearance_m"] < cfg.planner.exposure_margin) is exposed


def test_the_warehouse_campaign_rows_in_the_reliability_docs_are_the_data():
    """docs/reliability.md, "The warehouse mission campaign": the table of
    outcomes per on-loss choice and the strikes, from the committed rows."""
    import pathlib

    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import on_loss_table
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "reliability.md").read_text()
    rows = ResultStore.reader(root / "docs" / "studies" / "warehouse" / "campaign").read_rows()
    assert on_loss_table(rows) in doc
    assert f"partial: {len(rows)} of 200" in doc
    struck = sorted(r["case_id"] for r in rows if r["mission_outcome"] == "crashed")
    if struck:
        assert "strikes: cases " + ", ".join(map(str, struck)) in doc.lower()
    else:
        assert "No mission struck anything" in doc
    # The session-9 rows (the disc prediction) kept beside them: cases 5 and 9
    # struck a forklift on four rotors, before the loss.
    old = ResultStore.reader(root / "docs" / "studies" / "warehouse" / "campaign_s9").read_rows()
    assert sorted(r["case_id"] for r in old if r["mission_outcome"] == "crashed") == [5, 9]
    assert all(r["strike_time_s"] < r["failure_time"] for r in old
               if r["mission_outcome"] == "crashed")


def test_the_whole_warehouse_campaign_in_the_reliability_docs_is_the_data():
    """docs/reliability.md, "The warehouse mission campaign, all 200": the
    joined rows of sessions 10 and 19 (campaign.tables --union), their
    tables, counts and strikes."""
    import pathlib

    from rotorloss_drake.campaign.results import union_rows
    from rotorloss_drake.campaign.tables import failing_table, mission_tables, on_loss_table
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "reliability.md").read_text()
    section = doc.split("## The warehouse mission campaign, all 200")[1].split("\n## ")[0]
    wh = root / "docs" / "studies" / "warehouse"
    rows, _, _ = union_rows([str(wh / d) for d in ("campaign", "campaign_s19", "campaign_s19_b")])
    assert [r["case_id"] for r in rows] == list(range(200))
    for part in (mission_tables(rows), on_loss_table(rows), failing_table(rows, True)):
        assert part in section
    ok = sum(r["mission_outcome"] in ("reached_goal", "landed") for r in rows)
    struck = sorted(r["case_id"] for r in rows if r["strike"])
    no_path = sum(r["mission_outcome"] == "no_path" for r in rows)
    assert (f"{ok} of 200 missions reached their target or landed; {len(struck)} struck, "
            f"{no_path} ended `no_path`") in " ".join(section.split())
    assert struck == [36, 75, 85, 148, 166, 182, 192]
    assert not any(r["strike_with"] == "moving_obstacle" for r in rows)
    outside = [r["case_id"] for r in rows if r["strike"] and not r["failure_in_exposure"]]
    assert outside == [36, 75, 85, 148, 166, 192]
    assert [r["case_id"] for r in rows if r["strike"] and r["loss_state_exposed"]] == \
        [75, 148, 166]
    # The flown transition lever on the struck ids and on a sample.
    from rotorloss_drake.campaign.results import ResultStore
    lever = {r["case_id"]: r for r in ResultStore.reader(wh / "s19_flown_transition").read_rows()}
    assert sorted(lever) == struck
    assert sorted(i for i, r in lever.items() if r["strike"]) == [75, 166]
    assert sum(r["mission_outcome"] == "reached_goal" for r in lever.values()) == 4
    sample = ResultStore.reader(wh / "s19_flown_transition_sample").read_rows()
    by_id = {r["case_id"]: r for r in rows}
    assert len(sample) == 24 and all(
        r["mission_outcome"] == by_id[r["case_id"]]["mission_outcome"] for r in sample)
    # Session 20: the three mover levers together on the same 31 ids.
    s20 = {r["case_id"]: r for d in ("s20_levers_a", "s20_levers_b")
           for r in ResultStore.reader(wh / d).read_rows()}
    assert sorted(s20) == sorted(struck + [r["case_id"] for r in sample])
    assert not any(r["strike"] for r in s20.values())
    assert sorted(i for i in struck if s20[i]["mission_outcome"] == "reached_goal") == \
        [36, 148, 166, 182, 192]
    assert sorted(i for i in struck if s20[i]["mission_outcome"] == "landed") == [75, 85]
    assert all(s20[r["case_id"]]["mission_outcome"] == by_id[r["case_id"]]["mission_outcome"]
               for r in sample)
    text = " ".join(section.split())
    assert ("4 reach the goal, 1 lands, and 75 and 166 still strike a wall" in text
            and "all 24 keep their outcome (18 reach the goal, 6 land)" in text)
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"At session 19's code, {len(struck)} struck a rack, pillar or wall, "
            f"{len(outside)} of them in the failure transition.") in readme


def test_the_warehouse_campaign_at_the_session_20_defaults_in_the_docs_is_the_data():
    """docs/reliability.md, "... at session 20's defaults, all 200": the 31
    ids of session 20 and the 169 of session 21 joined, their tables, the
    transition from the session-19 rows, and the README's counts."""
    import pathlib

    from rotorloss_drake.campaign.results import union_rows
    from rotorloss_drake.campaign.tables import (
        compare_outcomes,
        failing_table,
        mission_tables,
        on_loss_table,
    )
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "reliability.md").read_text()
    section = doc.split("## The warehouse mission campaign at session 20's defaults")[1] \
        .split("\n## ")[0]
    wh = root / "docs" / "studies" / "warehouse"
    rows, _, _ = union_rows([str(wh / d) for d in ("s20_levers_a", "s20_levers_b",
                                                    "s21_defaults_a", "s21_defaults_b")])
    old, _, _ = union_rows([str(wh / d) for d in ("campaign", "campaign_s19", "campaign_s19_b")])
    assert [r["case_id"] for r in rows] == list(range(200))
    import json
    hashes = {json.loads((wh / d / "campaign.json").read_text())["config_hash"]
              for d in ("s20_levers_a", "s20_levers_b", "s21_defaults_a", "s21_defaults_b")}
    assert len(hashes) == 1  # one configuration, the session-20 defaults
    for part in (mission_tables(rows), on_loss_table(rows), failing_table(rows, True),
                 compare_outcomes(old, rows)):
        assert part in section
    ok = sum(r["mission_outcome"] in ("reached_goal", "landed") for r in rows)
    struck = [r["case_id"] for r in rows if r["strike"]]
    no_path = [r["case_id"] for r in rows if r["mission_outcome"] == "no_path"]
    text = " ".join(section.split())
    assert (f"{ok} of 200 missions reached their target or landed; {len(struck)} struck, "
            f"{len(no_path)} ended `no_path`.") in text
    assert (ok, struck, no_path) == (199, [], [63])
    before = {r["case_id"]: r["mission_outcome"] for r in old}
    moved = {r["case_id"]: r["mission_outcome"] for r in rows
             if r["mission_outcome"] != before[r["case_id"]]}
    assert moved == {36: "reached_goal", 75: "landed", 85: "landed", 148: "reached_goal",
                     166: "reached_goal", 182: "reached_goal", 192: "reached_goal"}
    exposed = sum(bool(r["loss_state_exposed"]) for r in rows)
    assert f"{exposed} of the 200 missions lost their rotor in a state" in text
    readme = " ".join((root / "README.md").read_text().split())
    assert (f"at the default code since session 20: {ok} reach their target or land, "
            f"{len(struck)} strike, {len(no_path)} ends held.") in readme
