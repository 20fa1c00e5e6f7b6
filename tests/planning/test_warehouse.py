"""Issue 25: inspection routes, the station and what a damaged vehicle does
after a loss (``--on-loss``), on hand-made worlds; the warehouse world."""

import numpy as np
import pytest

from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.mission import run_mission
from rotorloss_drake.mission.core import ON_LOSS, loss_targets, resolve_on_loss
from rotorloss_drake.mission.route import leg_tolerance, visits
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


def test_an_inspection_route_is_visited_and_a_damaged_vehicle_returns_to_the_station():
    """One rotor lost on the second leg of a two-point inspection route: the
    vehicle visited the first point, replans to the station from its
    spinning state and reaches it without contact."""
    cfg = Config()
    w = World(bounds=[0, 8, 0, 6, 0, 6], pillars=[[5.5, 2.5, 0.4]],
              boxes=[{"center": [2.5, 3.5], "size": [0.6, 2.0], "yaw_deg": 0.0}],
              start=[1.0, 1.0], goal=[7.0, 5.0], inspection=[[4.0, 1.0], [4.0, 4.5]],
              station=[1.0, 1.0], name="inspection_test")
    r = run_mission(cfg, w, [RotorFailure([4], 14.0)], seed=0)
    info = r.info
    assert info["on_loss"] == "station" and info["loss_targets"] == [[1.0, 1.0]]
    assert info["inspection_visits"][0]["time_s"] is not None
    assert info["inspection_visits"][0]["time_s"] < 14.0
    assert r.outcome == "reached_goal", (r.outcome, info.get("note"), info["loss_legs"])
    assert info["strike_time_s"] is None
    end = r.segments[-1][2][0:2, -1]
    assert np.hypot(*(end - np.array(w.station))) <= leg_tolerance(cfg) + 0.2
