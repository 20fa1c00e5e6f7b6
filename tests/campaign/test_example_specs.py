"""The example specs load, and the documented ones describe what issue 8 asks for."""

import os

import pytest

from rotorloss_drake.campaign.load import load_campaign
from rotorloss_drake.campaign.sampler import case_parameters

HERE = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
    __file__)))), "examples", "campaigns")


@pytest.mark.parametrize("name", sorted(n for n in os.listdir(HERE) if n.endswith(".yaml")))
def test_example_spec_loads(name):
    camp = load_campaign(os.path.join(HERE, name))
    p = case_parameters(camp.spec, camp.spec.cases - 1)
    assert p["failed"] or camp.spec.factors.failed == [[]]  # [] is the healthy flight


def test_documented_inflight_campaign():
    s = load_campaign(os.path.join(HERE, "inflight.yaml")).spec
    f = s.factors
    assert s.cases >= 2000 and not s.mission
    assert sorted(map(tuple, f.failed)) == [(1,), (1, 3), (2,), (2, 4), (3,), (4,)]
    assert f.speed == [0.0, 3.0] and f.heading_deg == [0.0, 360.0]
    assert f.detection_delay == [0.05, 0.2]
    assert f.mass_scale == [0.9, 1.1] and f.inertia_scale == [0.9, 1.1]
    assert f.thrust_coefficient_scale == [0.95, 1.05]


def test_documented_mission_campaign():
    camp = load_campaign(os.path.join(HERE, "missions.yaml"))
    s = camp.spec
    assert s.cases >= 200 and s.mission and all(len(r) == 1 for r in s.factors.failed)
    assert "default" in camp.world_labels and len(camp.world_labels) >= 2


def test_the_random_mission_study_is_two_campaign_specs():
    """Issue 24's one study engine: the random-mission study's two kinds
    (docs/planning.md) as campaign specs - 300 single-rotor missions on three
    fields, each with its own route seed, and 100 staged ones (an opposing
    pair, then a third rotor 10-30 s later) on the default field."""
    camp = load_campaign(os.path.join(HERE, "static.yaml"))
    s = camp.spec
    assert s.cases == 300 and s.mission and sorted(map(tuple, s.factors.failed)) == [
        (1,), (2,), (3,), (4,)]
    assert camp.world_labels == ["default", "field_a", "field_b"]
    assert s.factors.route_seed == [0, 999] and s.factors.route_fraction == [0.0, 1.0]
    camp = load_campaign(os.path.join(HERE, "staged.yaml"))
    s = camp.spec
    assert s.cases == 100 and s.factors.staged == [True]
    assert s.factors.stage_delay == [10.0, 30.0] and s.factors.route_fraction == [0.0, 0.8]
    for i in range(20):
        p = case_parameters(s, i)
        assert p["failed"] in ((1, 3), (2, 4)) and len(set(p["failed"] + p["stage_rotors"])) == 3
