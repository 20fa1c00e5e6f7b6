"""Case parameters from (seed, id) alone; the trimmed cruise is an equilibrium;
the outcome rules.  No flights."""

import math

import numpy as np
import pytest

from rotorloss_drake import dynamics
from rotorloss_drake.campaign.outcome import flight_outcome, mission_outcome
from rotorloss_drake.campaign.sampler import (
    DRAWS,
    case_parameters,
    case_rng,
    grid_levels,
    grid_size,
)
from rotorloss_drake.campaign.spec import CampaignSpec, Factors
from rotorloss_drake.campaign.trim import cruise_state
from rotorloss_drake.params import VehicleParams


def _spec(**factors):
    f = Factors(failed=[[1], [2], [3], [4], [1, 3], [2, 4]], failure_time=[0.0, 0.3],
                speed=[0.0, 3.0], heading_deg=[0.0, 360.0], detection_delay=[0.05, 0.2],
                mass_scale=[0.9, 1.1])
    for k, v in factors.items():
        setattr(f, k, v)
    return CampaignSpec(cases=1000, seed=11, factors=f)


def test_case_is_a_function_of_seed_and_id_only():
    a = [case_parameters(_spec(), i) for i in (7, 3, 500)]
    spec = _spec()
    spec.cases = 10  # the number of cases does not enter
    b = [case_parameters(spec, i) for i in (500, 7, 3)]
    assert a == [b[1], b[2], b[0]]
    assert case_parameters(_spec(), 7) != case_parameters(_spec(), 8)
    other = _spec()
    other.seed = 12
    assert case_parameters(other, 7) != case_parameters(_spec(), 7)


def test_case_generator_is_the_spawned_child():
    child = np.random.SeedSequence(11).spawn(6)[5]
    assert np.array_equal(np.random.default_rng(child).random(4), case_rng(11, 5).random(4))


def test_changing_one_range_leaves_the_other_factors_alone():
    a = case_parameters(_spec(), 42)
    b = case_parameters(_spec(speed=[1.0, 1.5]), 42)
    assert 1.0 <= b["speed"] <= 1.5
    for k in ("failed", "failure_time", "heading_deg", "detection_delay", "mass_scale"):
        assert a[k] == b[k], k


def test_the_cruise_factor_leaves_the_other_factors_and_the_hash_alone():
    """A factor added later (cruise) draws last: the other factors keep
    their values, and a spec that leaves it at its default keeps its hash
    (recorded campaigns still resume)."""
    from rotorloss_drake.campaign.spec import Campaign
    a = case_parameters(_spec(), 42)
    b = case_parameters(_spec(cruise=["brake", "steady"]), 42)
    assert a["cruise"] == "brake" and b["cruise"] in ("brake", "steady")
    assert {k: v for k, v in a.items() if k != "cruise"} == \
        {k: v for k, v in b.items() if k != "cruise"}
    assert {case_parameters(_spec(cruise=["brake", "steady"]), i)["cruise"]
            for i in range(40)} == {"brake", "steady"}
    h = Campaign(_spec(), "s.yaml", None, "").spec_hash
    assert Campaign(_spec(cruise=["brake"]), "s.yaml", None, "").spec_hash == h
    assert Campaign(_spec(cruise=["steady"]), "s.yaml", None, "").spec_hash != h


def test_a_staged_case_loses_a_flown_second_set_and_leaves_the_other_factors_alone():
    """Staged losses (issue 22, and the mission study's staged kind): the
    second set is the opposite rotor after one, a remaining rotor after an
    opposing pair, uniform per case; the factors drawn before keep their
    values, and a spec without stages keeps its hash."""
    from rotorloss_drake.campaign.spec import Campaign, stage_options
    assert stage_options((4,)) == [(2,)] and stage_options((1,)) == [(3,)]
    assert stage_options((2, 4)) == [(1,), (3,)] and stage_options((1, 2, 3)) == []
    a = case_parameters(_spec(), 42)
    b = case_parameters(_spec(staged=[True], stage_delay=[10.0, 30.0]), 42)
    assert a["stage_rotors"] is None and a["stage_delay"] is None and a["staged"] is False
    assert b["staged"] is True and 10.0 <= b["stage_delay"] <= 30.0
    assert b["stage_rotors"] in stage_options(b["failed"])
    same = ("staged", "stage_delay", "stage_rotors")
    assert {k: v for k, v in a.items() if k not in same} == \
        {k: v for k, v in b.items() if k not in same}
    seen = {case_parameters(_spec(staged=[True], failed=[[2, 4]]), i)["stage_rotors"]
            for i in range(40)}
    assert seen == {(1,), (3,)}
    h = Campaign(_spec(), "s.yaml", None, "").spec_hash
    assert Campaign(_spec(staged=[False]), "s.yaml", None, "").spec_hash == h
    assert Campaign(_spec(staged=[True]), "s.yaml", None, "").spec_hash != h


def test_random_values_cover_their_ranges():
    ps = [case_parameters(_spec(), i) for i in range(600)]
    assert {p["failed"] for p in ps} == {(1,), (2,), (3,), (4,), (1, 3), (2, 4)}
    for k, (lo, hi) in {"failure_time": (0, 0.3), "speed": (0, 3), "heading_deg": (0, 360),
                        "mass_scale": (0.9, 1.1)}.items():
        v = np.array([p[k] for p in ps])
        assert v.min() >= lo and v.max() <= hi and v.max() - v.min() > 0.9 * (hi - lo), k
    axis = np.array([p["body_rate_axis"] for p in ps])
    assert np.allclose(np.linalg.norm(axis, axis=1), 1.0)
    assert all(p["world"] is None and p["route_seed"] is None for p in ps)  # not a mission
    assert len(DRAWS) == len(set(DRAWS))


def test_grid_enumerates_every_combination_failed_fastest():
    spec = _spec(mass_scale=[1.0], detection_delay=[0.1], heading_deg=[0.0, 360.0])
    spec.sampler, spec.grid_levels = "grid", 4
    assert grid_levels(spec, "heading_deg") == [0.0, 90.0, 180.0, 270.0]  # no 360 duplicate
    n = grid_size(spec)
    assert n == 6 * 4 * 4 * 4
    ps = [case_parameters(spec, i) for i in range(n)]
    keys = {(p["failed"], p["failure_time"], p["speed"], p["heading_deg"]) for p in ps}
    assert len(keys) == n
    assert [p["failed"] for p in ps[:6]] == [(1,), (2,), (3,), (4,), (1, 3), (2, 4)]


@pytest.mark.parametrize("speed, heading, yaw, scale", [
    (0.0, 0.0, 0.0, 1.0), (3.0, 0.7, 0.0, 1.0), (2.0, -2.5, 1.1, 1.1), (15.0, 4.0, -0.3, 0.9)])
def test_trimmed_cruise_is_an_equilibrium_of_the_plant(speed, heading, yaw, scale):
    vp = VehicleParams()
    vp.mass *= scale
    vp.k_thrust /= scale
    x = cruise_state(vp, (1.0, -2.0, 3.0), speed, heading, yaw)
    d = np.array(dynamics.plant_derivatives(x.tolist(), x[13:17].tolist(), [1.0] * 4, vp))
    v = speed * np.array([math.cos(heading), math.sin(heading), 0.0])
    assert np.allclose(d[0:3], v, atol=1e-12)  # moves at the cruise velocity
    assert np.max(np.abs(d[3:])) < 1e-9, d  # and nothing else changes (1e-9 in SI units)
    R = np.array(dynamics.rotation_matrix(x[6:10].tolist()))
    assert abs(math.atan2(R[1, 0], R[0, 0]) - yaw) < 1e-9 or speed > 0  # yaw kept
    assert abs(np.linalg.norm(x[6:10]) - 1.0) < 1e-12


def test_trim_above_the_rotor_limit_is_an_error():
    with pytest.raises(ValueError, match="max_rotor_speed"):
        cruise_state(VehicleParams(b_drag=[10.0, 10.0, 0.1]), (0, 0, 3), 20.0, 0.0)


def _o(**kw):
    base = dict(crashed=False, position_control=True, settle_time_s=1.0,
                flown_after_failure_s=5.0, altitude_lost_m=0.2, final_descent_speed=0.0,
                settle_window=1.0, max_altitude_loss=1.0, safe_descent_speed=1.0)
    base.update(kw)
    return flight_outcome(**base)


def test_outcome_rules():
    assert _o() == "recovered"
    assert _o(crashed=True) == "crashed"
    assert _o(settle_time_s=None) == "not_settled"
    assert _o(settle_time_s=4.5) == "not_settled"  # inside the band for 0.5 s < 1 s window
    three = dict(position_control=False, settle_time_s=None)
    assert _o(**three) == "recovered"
    assert _o(**three, altitude_lost_m=1.5) == "not_settled"
    assert _o(**three, final_descent_speed=2.0) == "not_settled"
    assert _o(**three, crashed=True) == "crashed"
    assert [mission_outcome(o) for o in ("reached_goal", "landed", "crashed", "no_path")] == \
        ["recovered", "recovered", "crashed", "not_settled"]


def test_a_later_config_field_at_its_default_keeps_a_recorded_campaigns_hash():
    """planner.mover_reversal came after the warehouse campaign of session 9
    was recorded: at its default (false, the code before it) the hash is the
    recorded one, so that campaign resumes and its rows compare (--case);
    turned on, the hash differs.  planner.flown_candidate_sectors (session
    15) is on by default and flies anew: the default hashes anew, and its
    off value 1 (the code before it) hashes as recorded."""
    import dataclasses as dc
    import json
    import pathlib

    from pydrake.common.yaml import yaml_dump_typed

    from rotorloss_drake.campaign.spec import Campaign, hashed_config_text
    from rotorloss_drake.config import Config
    root = pathlib.Path(__file__).resolve().parents[2]
    stored = json.loads((root / "docs/studies/warehouse/campaign_s9/campaign.json").read_text())
    assert Campaign(_spec(), "s.yaml", None, yaml_dump_typed(Config())).config_hash != \
        stored["config_hash"]
    before = Config()
    # (and the session-20 mover levers, on by default since, off)
    before = dc.replace(before, planner=dc.replace(
        before.planner, flown_candidate_sectors=1, transition_flown_evasion=False,
        hold_out_of_lanes=False, flown_exposure=False))
    text = yaml_dump_typed(before)
    assert "  mover_reversal: false\n" in text
    assert "mover_reversal" not in hashed_config_text(text)
    assert "flown_candidate_sectors" not in hashed_config_text(text)
    assert Campaign(_spec(), "s.yaml", None, text).config_hash == stored["config_hash"]
    c = before
    c = dc.replace(c, planner=dc.replace(c.planner, mover_reversal=True))
    assert Campaign(_spec(), "s.yaml", None, yaml_dump_typed(c)).config_hash != \
        stored["config_hash"]
