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


def test_each_value_has_its_declared_kind_and_reads_as_an_attribute():
    """The typed report: numpy scalars and arrays are stored plain (the JSON
    and the Parquet rows take them as they are), a value of another kind is a
    TypeError naming the key, None is allowed everywhere, and fields read as
    attributes (None while unwritten)."""
    import numpy as np

    from rotorloss_drake.mission.report import KINDS
    assert set(KINDS) == set(FIELDS)
    r = MissionReport()
    r["route_time_s"] = np.float64(61.25)
    r["replan_nodes"] = np.int64(40)
    r["collision"] = np.bool_(False)
    r["route"] = np.array([[1.0, 1.0], [11.0, 11.0]])
    r["strike_with"] = None
    assert type(r["route_time_s"]) is float and type(r["replan_nodes"]) is int
    assert r["collision"] is False and r["route"] == [[1.0, 1.0], [11.0, 11.0]]
    assert r.route_time_s == 61.25 and r.goal_error_m is None and r.strike_with is None
    with pytest.raises(TypeError, match="'exposure' = 'high'.*must be float"):
        r["exposure"] = "high"
    with pytest.raises(TypeError, match="'collision'.*must be bool"):
        r["collision"] = 1
    with pytest.raises(AttributeError, match="no field 'route_time'"):
        _ = r.route_time
