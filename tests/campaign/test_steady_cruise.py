"""Issue 22: a loss during a steady cruise (campaign factor ``cruise:
steady``): the four-rotor loop flies on at the case's speed, above its
default 0.4 m/s limit, until the loss; the set-point freezes where the loss
is detected and the damaged loop holds there."""

import pytest
from campaign_util import run_cli, write_spec

from rotorloss_drake.campaign.results import ResultStore

SPEC = """\
cases: 2
seed: 5
duration: 8.0
factors:
  failed: [[4], [2, 4]]
  cruise: [steady]
  failure_time: [2.0]
  speed: [2.5]
  heading_deg: [0.0, 360.0]
"""


def test_a_loss_in_a_steady_2_5_m_s_cruise_is_met_at_that_speed_and_recovered(tmp_path):
    spec = write_spec(tmp_path / "steady.yaml", SPEC)
    rc, out, err = run_cli(["campaign", spec, "--out", tmp_path / "out", "--workers", "1"])
    assert rc == 0, err
    rows = ResultStore.reader(tmp_path / "out").read_rows()
    assert len(rows) == 2 and {r["failed"] for r in rows} <= {"4", "2,4"}
    for r in rows:
        assert r["cruise"] == "steady"
        # Two seconds after the trimmed start it still cruises near 2.5 m/s
        # (braking, as cruise: brake does, would have slowed it to about
        # 0.4 m/s by then).  The loop's steady speed is 4-5 % below the
        # commanded one: the PD's velocity form, a = kd (v_des - v), has
        # no feed-forward of the translational drag.
        assert r["speed_at_failure_m_s"] == pytest.approx(2.5, rel=0.06), r
        assert r["outcome"] == "recovered", r
        # The error is from the frozen hold point, where the loss was detected.
        assert r["final_error_m"] < 0.05, r
        assert r["max_excursion_m"] > 0.5, r  # it overshoots the hold point, then returns


STAGED = """\
cases: 2
seed: 5
duration: 6.0
factors:
  failed: [[4], [2, 4]]
  staged: [true]
  stage_delay: [3.0]
  failure_time: [0.5]
"""


def test_staged_losses_fly_both_sets_and_recover_from_the_second(tmp_path):
    """Issue 22's staged-loss factor: rotor 4 then rotor 2 (two opposing
    lost), or rotors 2 and 4 then a third (hover-and-land's criterion); the
    flight lasts ``duration`` after the second loss."""
    spec = write_spec(tmp_path / "staged.yaml", STAGED)
    rc, out, err = run_cli(["campaign", spec, "--out", tmp_path / "out", "--workers", "1"])
    assert rc == 0, err
    rows = ResultStore.reader(tmp_path / "out").read_rows()
    assert len(rows) == 2
    for r in rows:
        assert r["staged"] is True and r["stage_time_s"] == pytest.approx(3.5), r
        if r["failed"] == "4":
            assert r["stage_rotors"] == "2" and r["detected_rotors"] == "2,4", r
            assert r["outcome"] == "recovered" and r["final_error_m"] < 0.05, r
        else:
            assert r["stage_rotors"] in ("1", "3"), r
            assert len(r["detected_rotors"].split(",")) == 3, r
            assert r["position_control"] is False and r["outcome"] == "recovered", r


PARTIAL = """\
cases: 2
seed: 20
duration: 7.0
sampler: grid
grid_levels: 2
factors:
  failed: [[3]]
  failure_time: [1.0]
  health: [0.0, 0.5]
"""


def test_a_partial_loss_factor_flies_a_weak_rotor_on_four_rotors():
    """The partial-loss sweep's factor (examples/campaigns/partial_sweep.yaml):
    rotor 3 lost (h = 0) is flown on the rotor-3 controller; at h = 0.5 it is
    above the oracle's h* = 0.25 (controller.fdi): not declared lost, flown on
    four rotors, and held (the position loop's integral takes out the offset)."""
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        spec = write_spec(Path(d) / "partial.yaml", PARTIAL)
        rc, out, err = run_cli(["campaign", spec, "--out", Path(d) / "out", "--workers", "1"])
        assert rc == 0, err
        rows = {r["health"]: r for r in ResultStore.reader(Path(d) / "out").read_rows()}
    assert sorted(rows) == [0.0, 0.5]
    assert rows[0.0]["detected_rotors"] == "3" and rows[0.0]["outcome"] == "recovered"
    assert rows[0.5]["detected_rotors"] == "" and rows[0.5]["outcome"] == "recovered"
    assert rows[0.5]["final_error_m"] < 0.05, rows[0.5]


HEALTHY = """\
cases: 2
seed: 10
duration: 3.0
factors:
  failed: [[]]
  failure_time: [0.0]
  cruise: [steady]
  speed: [1.0]
"""


def test_a_healthy_flight_counts_a_false_alarm_as_a_failure(tmp_path):
    """failed: [[]] (the detection study's healthy minutes on the campaign
    engine): no loss; with the residual detector on noisy sensors the case is
    recovered only if no rotor is declared faulty."""
    from rotorloss_drake.campaign.outcome import healthy_outcome
    assert healthy_outcome(crashed=False, declared=[]) == "recovered"
    assert healthy_outcome(crashed=False, declared=[2]) == "not_settled"
    assert healthy_outcome(crashed=True, declared=[]) == "crashed"
    spec = write_spec(tmp_path / "healthy.yaml", HEALTHY)
    rc, out, err = run_cli(["campaign", spec, "--out", tmp_path / "out", "--workers", "1",
                            "--detector", "residual", "--noise", "default"])
    assert rc == 0, err
    rows = ResultStore.reader(tmp_path / "out").read_rows()
    assert len(rows) == 2
    for r in rows:
        assert r["failed"] == "" and r["detector"] == "residual", r
        assert r["false_alarms"] == 0 and r["detected_faulty"] == "", r
        assert r["outcome"] == "recovered", r
