"""Closed-loop convergence after rotor loss (paper Figs. 14-19) and the
in-flight switch.  Each test flies the full diagram with Drake's Simulator."""

import numpy as np
import pytest

from rotorloss_drake import dynamics
from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.control.design import design_case
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight, start_state


def _n_body(res, i=-1):
    return np.array(dynamics.vertical_in_body(res.x[6:10, i].tolist()))


def _perturbed(cfg, failed, dw=(1.0, -1.0, 0.0)):
    x0 = start_state(cfg, (0.0, 0.0, 3.0), failed)
    x0[10:13] += dw  # body-rate kick [rad/s]
    return x0


def test_fig14_15_one_lost_reduced_attitude_converges_and_yaw_spins():
    cfg = Config()
    res = simulate_flight(cfg, goal=(0, 0, 3), x0=_perturbed(cfg, [4]), initial_failed=[4],
                          duration=8.0)
    n_bar = design_case([4], cfg.vehicle, cfg.controller).final.n_bar
    # The printed n = (0, 0.45, 0.89); ours, w/|w| = (0, 0.444, 0.896).
    np.testing.assert_allclose(n_bar, [0.0, 0.45, 0.89], atol=0.01)
    # Converged within 0.03 of n_bar (the filtered position loop leaves a
    # 0.03 ripple at the precession frequency; docs/control.md).
    late = [np.linalg.norm(_n_body(res, i) - n_bar) for i in np.flatnonzero(res.t > 6.0)]
    assert max(late) < 0.04
    assert res.metrics["reduced_attitude_error"] < 0.04
    # Yaw spins freely: r stays near 16.67 rad/s, yaw angle unbounded.
    assert abs(res.x[12, -1] - 16.67) < 0.5
    assert not res.crashed


@pytest.mark.parametrize("failed", [[2, 4], [2, 3, 4]])
def test_fig16_17_reduced_attitude_converges(failed):
    cfg = Config()
    res = simulate_flight(cfg, goal=(0, 0, 3), x0=_perturbed(cfg, failed, (0.5, -0.5, 0.0)),
                          initial_failed=failed, duration=10.0)
    n_bar = design_case(failed, cfg.vehicle, cfg.controller).final.n_bar
    # n_des = e3 in the world; in the body it settles on the equilibrium's n.
    assert np.linalg.norm(_n_body(res) - n_bar) < 0.01
    assert not res.crashed


def test_fig18_one_lost_position_converges_within_10s():
    res = simulate_flight(Config(), goal=(1.5, -1.0, 3.0), start=(0, 0, 3), initial_failed=[4],
                          duration=10.0)
    m = res.metrics
    # The paper: converged after 7-8 s with 0.25-0.3 m steady-state error.
    # Ours (measured): settled into the 0.3 m band at 2.1 s, 0.014 m error.
    assert m["position_error"] < 0.1
    assert m["settling_time"] is not None and m["settling_time"] < 8.0
    assert not m["crashed"] and m["min_altitude"] > 2.9


def test_fig19_two_opposing_position_converges():
    res = simulate_flight(Config(), goal=(0.0, -1.0, 3.0), start=(0, 0, 3), initial_failed=[2, 4],
                          duration=10.0)
    m = res.metrics
    # Measured: 0.010 m final error, settled at 1.5 s (paper: larger/longer
    # than the one-rotor case; ours is not - docs/control.md).
    assert m["position_error"] < 0.1
    assert m["settling_time"] is not None and m["settling_time"] < 8.0
    assert not m["crashed"]


def test_three_lost_holds_hover_with_only_gentle_guidance():
    cfg = Config()
    res = simulate_flight(cfg, goal=(1.0, 0.0, 3.0), start=(0, 0, 3), initial_failed=[2, 3, 4],
                          duration=10.0)
    m = res.metrics
    # One rotor hovers at Omega_1 = 915.6 rad/s: margin (1000 / 915.6)^2 - 1.
    assert m["thrust_margin"] == pytest.approx((1000.0 / 915.62) ** 2 - 1.0, abs=0.005)
    assert m["position_control_feasible"] is False  # 0.19 < min_thrust_margin 0.25
    assert np.max(np.abs(res.x[2] - 3.0)) < 0.05  # altitude held
    # The landing guidance (land_accel_xy = 0.5 m/s^2) still brings it the
    # 1 m to the spot: a PD limited to 0.5 m/s^2 covers 1 m in ~3-4 s.
    assert np.hypot(res.x[0, -1] - 1.0, res.x[1, -1]) < 0.05
    # Without guidance there is no horizontal command: it stays near the start.
    cfg.controller.position.land_accel_xy = 0.0
    res = simulate_flight(cfg, goal=(1.0, 0.0, 3.0), start=(0, 0, 3), initial_failed=[2, 3, 4],
                          duration=10.0)
    assert np.hypot(*res.x[0:2, -1]) < 0.2


def test_three_lost_descends_at_the_land_speed():
    cfg = Config()
    res = simulate_flight(cfg, goal=(0.0, 0.0, 0.0), start=(0, 0, 3), initial_failed=[2, 3, 4],
                          duration=4.0)
    vz = res.x[5]
    late = vz[res.t > 2.0]
    assert np.all(np.abs(late + cfg.controller.position.land_speed) < 0.1)


@pytest.mark.parametrize("rotors", [[1], [2], [3], [4], [1, 3], [2, 4]])
def test_in_flight_failure_from_healthy_hover(rotors):
    """Hover at 3 m, rotors fail at t = 2 s, detected 0.1 s later."""
    res = simulate_flight(Config(), goal=(0, 0, 3), failures=[RotorFailure(rotors, 2.0)],
                          duration=12.0)
    m = res.metrics
    assert not m["crashed"]
    assert m["final_case"] == rotors
    # Measured: single loss 0.68 m excursion, 0.18 m altitude lost, settled
    # 1.9 s after the failure; opposing pair 0.00 m (symmetric) and 0.15 m.
    # Bound: the measured swing plus 10 % (it was 0.95 m with the earlier
    # four-rotor weights, which this bound rejects).
    assert m["horizontal_excursion_m"] <= 0.75
    assert m["altitude_lost_m"] < 0.5
    assert m["settling_time_after_failure"] is not None
    assert m["settling_time_after_failure"] < 6.0
    assert m["position_error"] < 0.1


def test_nominal_recovers_from_a_perturbed_start():
    cfg = Config()
    x0 = start_state(cfg, (0.5, -0.4, 2.6))
    x0[10:13] = [2.0, -2.0, 1.0]
    res = simulate_flight(cfg, goal=(0, 0, 3), x0=x0, duration=6.0)
    assert res.metrics["position_error"] < 0.05


def test_all_four_lost_is_a_clear_error():
    with pytest.raises(ValueError, match="all four"):
        build_closed_loop(Config(), failures=[RotorFailure([1, 2], 1.0),
                                              RotorFailure([3, 4], 2.0)])
