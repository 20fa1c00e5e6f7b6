"""A mission campaign of one case (route, rotor 4 lost, replan, goal: ~25 s):
its row has the mission columns and the summary counts strikes and goals."""

from campaign_util import run_cli, strict_json, write_spec

from rotorloss_drake.campaign.results import ResultStore

MISSION = """\
cases: 1
seed: 0
mission: true
world: default
factors:
  failed: [[4]]
  route_seed: [3]
  route_fraction: [0.3]
"""


def test_one_mission_case(tmp_path):
    spec = write_spec(tmp_path / "m.yaml", MISSION)
    out = tmp_path / "out"
    rc, text, err = run_cli(["campaign", spec, "--out", out, "--workers", "1", "--json"])
    assert rc == 0, err
    s = strict_json(text)
    (r,) = ResultStore.reader(out).read_rows()
    assert r["world"] == "default" and r["route_seed"] == 3 and r["failed"] == "4"
    assert r["route_time_s"] > 10.0
    assert r["failure_time"] == round(2.0 + 0.3 * (r["route_time_s"] - 2.0), 2)
    assert r["mission_outcome"] in ("reached_goal", "landed", "crashed", "no_path")
    assert r["outcome"] == {"reached_goal": "recovered", "landed": "recovered",
                            "crashed": "crashed", "no_path": "not_settled"}[r["mission_outcome"]]
    assert r["goal_reached"] == (r["mission_outcome"] == "reached_goal")
    assert r["strike"] == (r["strike_with"] is not None)
    assert r["speed"] is None and r["mass_scale"] is None  # flight-only factors
    assert r["max_excursion_m"] is not None and r["altitude_lost_m"] >= 0.0
    assert r["min_altitude_m"] <= 3.0 + 0.05  # the default field's altitude
    assert s["strikes"] == int(r["strike"]) and s["reached_goals"] == int(r["goal_reached"])
    assert s["by_world"]["default"]["n"] == 1
