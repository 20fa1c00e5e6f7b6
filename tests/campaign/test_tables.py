"""The Markdown breakdowns of docs/reliability.md, on synthetic rows."""

from rotorloss_drake.campaign.results import empty_row
from rotorloss_drake.campaign.tables import (
    failing_table,
    inflight_tables,
    mission_tables,
    segment_table,
)


def _row(i, failed, outcome, **kw):
    r = empty_row()
    r.update(case_id=i, failed=failed, outcome=outcome, failure_time=0.1, speed=1.0,
             heading_deg=10.0, detection_delay=0.1, mass_scale=1.0, inertia_scale=1.0,
             thrust_coefficient_scale=1.0, speed_at_failure_m_s=kw.pop("v", 0.7),
             altitude_lost_m=0.2, max_excursion_m=0.5, final_error_m=0.01,
             crashed=outcome == "crashed", settle_time_s=2.0, position_control=True)
    r.update(kw)
    return r


def test_inflight_tables_count_by_set_and_bin():
    rows = [_row(0, "4", "recovered"), _row(1, "4", "crashed", v=2.2),
            _row(2, "2,4", "recovered", v=2.4)]
    md = inflight_tables(rows)
    assert "| 4 | 1 | 1 | 0 | 0 | 1/2 = 50.0 %" in md
    assert "| all | 2 | 1 | 0 | 0 | 2/3 = 66.7 %" in md
    assert "| 2–2.5 | – | 0/1 | 1/1 |" not in md  # columns are sets ordered 4, then 2,4
    assert "| 2–2.5 | 0/1 | 1/1 | 1/2 |" in md
    bad = failing_table(rows, mission=False)
    assert "| 1 | 4 | 2.20 |" in bad and "ground contact" in bad and "| 0 |" not in bad


def test_mission_tables_count_strikes_inside_the_exposure():
    rows = [_row(0, "1", "recovered", world="default", mission_outcome="reached_goal",
                 strike=False, failure_in_exposure=True, route_seed=1, route_fraction=0.5),
            _row(1, "1", "crashed", world="default", mission_outcome="crashed", strike=True,
                 strike_with="wall", strike_time_s=9.0, failure_in_exposure=True,
                 route_seed=2, route_fraction=0.25)]
    md = mission_tables(rows)
    assert "| default | all | 2 | 1/2 = 50.0 %" in md
    assert "| inside the route's exposure | 2 | 1 |" in md
    assert "struck a wall" in failing_table(rows, mission=True)


def test_segment_table_counts_by_the_loss_time_and_rotor():
    rows = [_row(0, "1", "recovered", mission_outcome="reached_goal", strike=False,
                 failure_time=4.0),
            _row(1, "1", "crashed", mission_outcome="crashed", strike=True, failure_time=12.0),
            _row(2, "2", "recovered", mission_outcome="no_path", strike=False, failure_time=20.0),
            _row(3, "2", "crashed", mission_outcome="crashed", strike=True, failure_time=70.0)]
    md = segment_table(rows)
    assert "| loss at [s] | lost 1 | lost 2 | all | struck (case ids) |" in md
    assert "| 0–15 | 1/2 | – | 1/2 | 1 |" in md
    assert "| 15–30 | – | 1/1 | 1/1 | – |" in md
    assert "| 60 or later | – | 0/1 | 0/1 | 3 |" in md
    assert "30–45" not in md  # no loss there: no row


def test_the_tables_module_prints_its_usage(capsys):
    from rotorloss_drake.campaign.tables import main
    for argv in ([], ["--help"], ["-h"]):
        main(argv)
        out = capsys.readouterr().out
        assert out.startswith("usage: python -m rotorloss_drake.campaign.tables")
