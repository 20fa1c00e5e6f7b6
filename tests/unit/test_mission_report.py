"""The mission's report (rotorloss_drake/mission/report.py): one schema,
an undeclared key refused with its name, the keys written kept in order."""

import json
import pickle

import pytest

from rotorloss_drake.mission.report import FIELDS, MissionReport


def test_the_report_takes_only_declared_keys_and_names_a_bad_one():
    r = MissionReport({"route_time_s": 12.5})
    r["exposure"] = 0.25
    r.update(strike_time_s=None, strike_with=None)
    assert list(r) == ["route_time_s", "exposure", "strike_time_s", "strike_with"]
    assert r.get("goal_error_m") is None and "goal_error_m" not in r
    with pytest.raises(KeyError, match="'route_time'"):
        r["route_time"] = 1.0
    with pytest.raises(KeyError, match="'bogus'"):
        MissionReport({"bogus": 1})
    d = r.to_dict()
    assert type(d) is dict and json.loads(json.dumps(d)) == d
    assert pickle.loads(pickle.dumps(r)).to_dict() == d  # campaign workers pickle it


def test_every_field_says_what_it_is():
    assert all(isinstance(v, str) and len(v) > 10 for v in FIELDS.values())
    # Units are stated for the keys that carry one in their name.
    for k, v in FIELDS.items():
        if k.endswith("_m"):
            assert "[m]" in v, k
        if k.endswith("_s") and not k.endswith("_m_s"):
            assert "[s]" in v, k
