"""A mission campaign of one case (route, rotor 4 lost, replan, goal: ~25 s):
its row has the mission columns and the summary counts strikes and goals."""

import pytest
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
    # The detector's decision on the flight that met the loss (the oracle's 0.1 s delay,
    # on the 500 Hz samples).
    assert r["detector"] == "oracle" and r["detected_rotors"] == "4"
    assert r["isolation_correct"] is True and r["false_alarms"] == 0
    assert 0.1 - 1e-9 <= r["detection_delay_s"] <= 0.1 + 0.002 + 1e-9
    assert s["by_world"]["default"]["n"] == 1


def test_a_noisy_mission_case_flies_its_own_noise_and_plans_on_the_shared(monkeypatch):
    """With --noise each mission case's vehicle flies its own sensor seed
    (sensors.flight_seed, from sensors.seed and the case id, as a single
    flight's sensors.seed), while the configuration the planner and the
    route read keeps sensors.seed: the cases share its cached flights."""
    import copy

    from rotorloss_drake.campaign import cases
    from rotorloss_drake.config import Config

    seen = []

    class Stop(Exception):
        pass

    class Plan:
        info = {"route_time_s": 60.0}

    def fake_run_mission(cfg, world, failures, **kw):
        seen.append((cfg.sensors.seed, cfg.sensors.flight_seed))
        raise Stop

    routes = []
    monkeypatch.setattr(cases, "prepare_route",
                        lambda base, world, seed: routes.append(base.sensors.seed) or Plan())
    monkeypatch.setattr(cases, "run_mission", fake_run_mission)
    base = Config()
    base.sensors.enabled = True
    base.sensors.seed = 7
    from pathlib import Path

    import rotorloss_drake
    world = (Path(rotorloss_drake.__file__).parent / "worlds" / "default.yaml").read_text()
    task = {"params": {"detection_delay": 0.1, "route_seed": 3, "route_fraction": 0.5,
                       "failed": [4], "movers": 0},
            "config_hash": "test-noise", "world_text": world}
    for case_id in (0, 1):
        with pytest.raises(Stop):
            cases._fly_mission(dict(task, case_id=case_id), copy.deepcopy(base))
    (s0, f0), (s1, f1) = seen
    assert s0 == s1 == 7 and f0 != f1 and min(f0, f1) >= 0
    assert f0 == cases.case_noise_seed(base, {"case_id": 0})
    assert routes == [7]  # one route for both cases, planned on sensors.seed
