"""Failure detection and isolation from measured signals (controller.detector:
residual), the accelerometer, and partial loss of rotor effectiveness."""

import json
import subprocess
import sys

import numpy as np
import pytest

from rotorloss_drake import dynamics
from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config, ConfigError, load_config
from rotorloss_drake.control.fdi import decide, estimate_sigma, h_star, solve_spd4
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.failure_cases import controllable_lost_sets
from rotorloss_drake.params import VehicleParams
from rotorloss_drake.run import advance, start_simulator
from rotorloss_drake.simulate import simulate_flight, start_state


def _residual(noise=True, seed=0):
    cfg = Config()
    cfg.controller.detector = "residual"
    cfg.sensors.enabled = noise
    cfg.sensors.seed = seed
    return cfg


def test_h_star_is_the_hover_share_with_its_headroom():
    vp = VehicleParams()
    f_hover = vp.mass * vp.gravity / 4
    f_max = vp.k_thrust * vp.max_rotor_speed ** 2
    assert h_star(vp, 0.0) == pytest.approx(f_hover / f_max)  # 0.191: hover at full speed
    assert h_star(vp, 0.5) == pytest.approx(1.5 * f_hover / f_max)  # the default, 0.287
    assert h_star(vp, 0.5) == pytest.approx(0.287, abs=0.001)
    assert h_star(vp, 100.0) == 1.0


def test_specific_force_is_thrust_and_drag_over_mass():
    vp = VehicleParams()
    x = dynamics.hover_state(vp)
    f = dynamics.specific_force(x, [1.0] * 4, vp)
    assert f == pytest.approx([0.0, 0.0, vp.gravity])
    # Level, moving along x_W at 2 m/s: drag -b v along x_B, per unit mass already.
    x[3] = 2.0
    f = dynamics.specific_force(x, [1.0, 1.0, 1.0, 0.0], vp)
    assert f[0] == pytest.approx(-vp.b_drag[0] * 2.0)
    assert f[2] == pytest.approx(0.75 * vp.gravity)
    # It is v_dot + g e3 in W, rotated into B: the plant's own derivative.
    rng = np.random.default_rng(1)
    x = list(rng.normal(size=17))
    x[13:17] = list(rng.uniform(300, 700, 4))
    xd = dynamics.plant_derivatives(x, x[13:17], [1.0, 0.5, 1.0, 1.0], vp)
    R = np.array(dynamics.rotation_matrix(x[6:10]))
    expect = R.T @ (np.array(xd[3:6]) + [0, 0, vp.gravity])
    assert dynamics.specific_force(x, [1.0, 0.5, 1.0, 1.0], vp) == pytest.approx(expect)


def test_accelerometer_noise_has_its_configured_statistics():
    cfg = _residual()
    d, h = build_closed_loop(cfg, log=False)
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3)))
    sim.Initialize()
    m = h.measured_state
    hold = d.GetSubsystemByName("accel_sample")
    err = []
    for k in range(1, 2001):
        sim.AdvanceTo(k * 0.004)
        y = m.GetOutputPort("specific_force").Eval(m.GetMyContextFromRoot(ctx))
        t = hold.get_output_port().Eval(hold.GetMyContextFromRoot(ctx))
        err.append(y - t - m.accel_bias)
    err = np.array(err)
    assert np.std(err) == pytest.approx(cfg.sensors.accel_noise_std, rel=0.10)
    assert np.all(np.abs(m.accel_bias) < 5 * cfg.sensors.accel_bias_std)
    assert np.any(m.accel_bias != 0)


def test_the_estimate_spread_at_hover_matches_the_noise_model():
    """The threshold is set from sigma: check sigma against a noisy hover."""
    cfg = _residual()
    cfg.simulation.log_period = 0.002
    d, h = build_closed_loop(cfg)
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3)))
    advance(sim, h, 6.0, [])
    e = h.estimate_log.FindLog(ctx).data()[:, 500:]
    sigma = h.detector.sigma
    s = cfg.sensors
    assert sigma == pytest.approx(estimate_sigma(cfg.vehicle, s.gyro_noise_std,
                                                 s.accel_noise_std, 0.002, 0.04))
    # Measured 0.0069-0.0071 against sigma 0.0061 (the normalisation by the
    # largest estimate adds spread).
    assert np.std(e, axis=1) == pytest.approx([sigma] * 4, rel=0.25)
    assert h.detector.threshold < 1 - 5 * sigma


@pytest.mark.parametrize("rotors", [[1], [2], [3], [4], [1, 3], [2, 4]])
def test_every_rotor_and_both_opposing_pairs_are_isolated_within_0_1_s(rotors):
    res = simulate_flight(_residual(seed=7), goal=(0, 0, 3),
                          failures=[RotorFailure(rotors, 1.0)], duration=3.0)
    m = res.metrics
    assert m["detected_rotors"] == rotors and m["isolation_correct"] is True
    assert m["false_alarms"] == 0
    assert 0.01 < m["detection_delay_s"] <= 0.1
    assert not res.crashed and m["altitude_lost_m"] < 0.3
    for i in range(4):
        if i + 1 in rotors:
            assert m["estimated_health"][i] == 0.0
        else:  # a rotor stopped by the spin-up keeps its last estimate
            assert m["estimated_health"][i] > 0.85


def test_three_lost_rotors_are_isolated_and_the_vehicle_descends():
    res = simulate_flight(_residual(seed=3), goal=(0, 0, 3),
                          failures=[RotorFailure([2, 3, 4], 1.0)], duration=2.5)
    m = res.metrics
    assert m["detected_rotors"] == [2, 3, 4] and m["false_alarms"] == 0
    assert m["detection_delay_s"] <= 0.1
    assert m["position_control_feasible"] is False


@pytest.mark.slow  # ~55 s; the default run flies healthy noisy flights in
# tests/campaign/test_steady_cruise.py (the campaign's health factor)
def test_no_false_alarm_in_a_seeded_noisy_healthy_minute():
    """A minute of noisy flight: a 6 m cruise out and back, then hover."""
    cfg = _residual(seed=11)
    cfg.controller.position.cruise_speed = 1.0
    res = simulate_flight(cfg, goal=(6.0, 0.0, 3.0), start=(0.0, 0.0, 3.0), duration=30.0)
    assert res.metrics["false_alarms"] == 0 and res.metrics["detected_faulty"] == []
    res = simulate_flight(cfg, goal=(0.0, 0.0, 3.0), start=(6.0, 0.0, 3.0), duration=30.0)
    assert res.metrics["false_alarms"] == 0 and res.metrics["detected_faulty"] == []
    assert res.metrics["position_error"] < 0.05


@pytest.mark.parametrize("detector", ["oracle", "residual"])
def test_a_weak_rotor_above_h_star_is_flown_on_four_rotors(detector):
    cfg = _residual() if detector == "residual" else Config()
    res = simulate_flight(cfg, goal=(0, 0, 3), failures=[RotorFailure([2], 1.0, 0.5)],
                          duration=4.0)
    m = res.metrics
    assert m["final_case"] == [] and m["detected_rotors"] == []
    assert m["detected_faulty"] == [2] and m["isolation_correct"] is True
    assert m["estimated_health"][1] == pytest.approx(0.5, abs=0.03)
    assert m["position_error"] < 0.05 and m["altitude_lost_m"] < 0.1
    # The weak rotor makes its share: it spins faster, by 1/sqrt(0.5).
    om = res.x[13:17, -1]
    assert om[1] / np.mean(om[[0, 2]]) == pytest.approx(1 / np.sqrt(0.5), rel=0.05)


@pytest.mark.parametrize("detector", ["oracle", "residual"])
def test_a_weak_rotor_below_h_star_is_stopped_and_flown_as_lost(detector):
    cfg = _residual() if detector == "residual" else Config()
    res = simulate_flight(cfg, goal=(0, 0, 3), failures=[RotorFailure([2], 1.0, 0.2)],
                          duration=4.0)
    m = res.metrics
    assert m["final_case"] == [2] and m["detected_rotors"] == [2]
    assert m["isolation_correct"] is True and not res.crashed
    assert res.x[14, -1] < 1.0  # stopped [rad/s]


def test_the_detectors_float_solve_is_numpys_to_round_off():
    """The least squares' 4 x 4 solve on plain floats (Cholesky) agrees with
    numpy.linalg.solve on symmetric positive definite matrices from 1 to
    1e8 in condition, and names a matrix that is not positive definite."""
    rng = np.random.default_rng(27)
    for cond in (1.0, 1e3, 1e8):
        Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
        M = Q @ np.diag(np.geomspace(1.0, cond, 4)) @ Q.T
        M = 0.5 * (M + M.T)
        b = rng.normal(size=4)
        x = np.array(solve_spd4(M.ravel().tolist(), b.tolist()))
        ref = np.linalg.solve(M, b)
        assert np.allclose(x, ref, rtol=1e-15 * cond * 100, atol=0.0), (cond, x, ref)
    with pytest.raises(ValueError, match="not positive definite"):
        solve_spd4(np.diag([1.0, -1.0, 1.0, 1.0]).ravel().tolist(), [1.0] * 4)


def test_decide_revises_a_misisolation_and_joins_simultaneous_losses():
    allowed = set(controllable_lost_sets())
    assert decide((), [4], [], allowed) == (4,)
    assert decide((4,), [2], [], allowed) == (2, 4)          # opposing: both
    assert decide((1,), [2], [], allowed) == (2,)            # adjacent: revised
    assert decide((), [2], [3, 4], allowed) == (2, 3, 4)     # simultaneous triple
    assert decide((2,), [3], [], {(2,), (3,)}) == (3,)
    assert decide((2,), [3], [], {(2,)}) == (2,)             # nothing better: kept


def test_residual_detector_builds_every_controllable_case():
    d, h = build_closed_loop(_residual(noise=False), log=False)
    assert set(h.designs) == {()} | set(controllable_lost_sets())
    assert len(h.designs) == 11


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rotorloss_drake", *args],
                          capture_output=True, text=True, timeout=300)


def test_cli_json_reports_the_detection():
    r = _cli("simulate", "--failed", "2", "--failure-time", "1", "--duration", "2.5",
             "--noise", "default", "--detector", "residual", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["detector"] == "residual" and out["detected_rotors"] == [2]
    assert out["isolation_correct"] is True and out["false_alarms"] == 0
    assert 0 < out["detection_delay_s"] <= 0.1 and len(out["estimated_health"]) == 4
    r = _cli("simulate", "--failed", "3", "--health", "0.6", "--failure-time", "1",
             "--duration", "2.5", "--json")
    out = json.loads(r.stdout)
    assert out["detected_rotors"] == [] and out["detected_faulty"] == [3]
    assert out["detection_delay_s"] == pytest.approx(0.1, abs=0.003)  # the oracle's delay


@pytest.mark.parametrize("args, fragment", [
    (["--failed", "3", "--health", "1"], "--health 1: must be a finite number >= 0 and < 1"),
    (["--failed", "3", "--health", "-0.5"], "--health -0.5"),
    (["--failed", "3", "--health", "nan"], "--health nan"),
    (["--health", "0.5"], "--health needs --failed"),
    (["--detector", "magic"], "invalid choice: 'magic'"),
])
def test_bad_health_and_detector_are_one_line_errors(args, fragment):
    r = _cli("simulate", "--duration", "1", *args)
    assert r.returncode == 2 and r.stdout == ""
    assert fragment in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("text, fragment", [
    ("controller:\n  detector: magic\n", "controller.detector"),
    ("controller:\n  fdi:\n    window_time_constant: 0\n", "controller.fdi.window_time_constant"),
    ("controller:\n  fdi:\n    model_allowance: -0.1\n", "controller.fdi.model_allowance"),
    ("sensors:\n  accel_noise_std: -1\n", "sensors.accel_noise_std"),
    ("sensors:\n  imu_rate_hz: 0\n", "sensors.imu_rate_hz"),
    ("sensors:\n  accel_bias_std: .nan\n", "sensors.accel_bias_std"),
])
def test_bad_detector_and_sensor_settings_name_the_field(tmp_path, text, fragment):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=fragment.replace(".", r"\.")):
        load_config(p)
    r = _cli("simulate", "--duration", "1", "--config", str(p))
    assert r.returncode == 2 and fragment in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


TINY = str(__import__("pathlib").Path(__file__).resolve().parents[2] / "examples" / "campaigns"
           / "tiny.yaml")


def test_campaign_noise_and_detector_options_change_the_campaign_config():
    r = _cli("campaign", TINY, "--case", "0", "--noise", "default",
             "--detector", "residual", "--json")
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)
    assert row["detector"] == "residual" and row["outcome"] != "error"
    # Case 0 loses rotors 2, 4 at 1.3 m/s: rotor 4 is decided in 36 ms; its pair is one
    # of the two-step decisions of docs/reliability.md (not within the 4 s flown).
    assert row["detected_rotors"] and set(row["detected_rotors"].split(",")) <= \
        set(row["failed"].split(","))
    assert row["false_alarms"] == 0 and 0 < row["detection_delay_s"] <= 0.1
    r = _cli("campaign", TINY, "--case", "0", "--json")
    assert json.loads(r.stdout)["detector"] == "oracle"
    r = _cli("campaign", TINY, "--case", "0", "--noise-seed", "3")
    assert r.returncode == 2 and "--noise-seed 3 without noise" in r.stderr


def test_the_partial_loss_sweep_in_the_docs_is_the_data():
    """Issue 22: no standing offset above 0.05 m for any h (the committed
    sweep, docs/studies/fdi/partial_sweep.json), and docs/control.md quotes
    its worst case."""
    import json
    import os
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    with open(os.path.join(root, "docs", "studies", "fdi", "partial_sweep.json")) as f:
        rows = json.load(f)["rows"]
    assert len(rows) == 104 and not any(r["crashed"] for r in rows)
    worst = max(r["final_error_m"] for r in rows if r["detector"] == "residual")
    assert worst <= 0.05
    with open(os.path.join(root, "docs", "control.md"), encoding="utf-8") as f:
        assert f"at most **{worst * 1000:.1f} mm**" in f.read()


def test_the_campaign_sweep_in_the_docs_is_the_data():
    """docs/control.md, 'The sweep on the campaign engine': the committed rows of
    examples/campaigns/partial_sweep.yaml (residual on noisy sensors, and the
    oracle) - every case recovered, the worst final errors and the one weak
    rotor decided lost, as quoted."""
    import os

    from rotorloss_drake.campaign.results import ResultStore
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    doc = open(os.path.join(root, "docs", "control.md"), encoding="utf-8").read()
    res = ResultStore.reader(os.path.join(root, "docs", "studies", "fdi", "sweep_residual"))
    orc = ResultStore.reader(os.path.join(root, "docs", "studies", "fdi", "sweep_oracle"))
    res, orc = res.read_rows(), orc.read_rows()
    assert len(res) == len(orc) == 80
    assert all(r["outcome"] == "recovered" for r in res + orc)
    worst = max(r["final_error_m"] for r in res)
    assert worst <= 0.05 and f"at most **{worst * 1000:.1f} mm**" in doc
    assert f"the oracle's at most {max(r['final_error_m'] for r in orc) * 1000:.1f} mm" in doc
    odd = [r for r in res if 0.287 < r["health"] < 0.66 and r["detected_rotors"]]
    assert [(r["case_id"], r["failed"]) for r in odd] == [(24, "1")]
    assert "rotor 1 at h = 0.30** (case 24)" in doc
