"""Two adjacent rotors lost (issue 22; the paper's future work;
docs/control.md section 13): the reduced-attitude LQR about the relaxed
hover of minimum |w| (lambda 0.515), with its mirrored member, flown in the
full closed loop."""

import numpy as np
import pytest

from rotorloss_drake.config import Config
from rotorloss_drake.control.design import design_case
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight


def test_the_adjacent_design_and_its_mirror_spin_opposite_ways():
    cfg = Config()
    d = design_case([3, 4], cfg.vehicle, cfg.controller)
    assert d.final.lam == pytest.approx(0.5151, abs=1e-3)
    assert d.mirror.final.lam == pytest.approx(1.0 / d.final.lam, rel=1e-6)
    assert d.final.w_bar[2] * d.mirror.final.w_bar[2] < 0  # opposite yaw rates
    assert np.linalg.norm(d.final.w_bar) == pytest.approx(29.97, abs=0.01)
    assert np.linalg.norm(d.mirror.final.w_bar) == pytest.approx(29.97, abs=0.01)
    # The pair can hold position: 26 % thrust above hover at the faster rotor's limit.
    assert d.thrust_margin == pytest.approx(0.26, abs=0.01)


def _staged(first, second, altitude=30.0):
    return simulate_flight(Config(), goal=(0.0, 0.0, altitude),
                           failures=[RotorFailure([first], 1.0),
                                     RotorFailure([first, second], 10.0)], duration=22.0)


def test_rotor_3_lost_during_the_rotor_4_spin_is_recovered_with_position():
    """Rotor 4 lost at 1 s (its spinning hover), rotor 3 at 10 s: the pair's
    controller brings the vehicle back to the hold point, losing 6.6 m of
    altitude on the way (so not from the missions' 3 m)."""
    res = _staged(4, 3)
    assert not res.crashed
    assert res.metrics["final_case"] == [3, 4]
    assert res.metrics["position_error"] < 0.02
    assert res.metrics["reduced_attitude_error"] < 0.05
    i = int(np.searchsorted(res.t, 10.0))
    lost = float(res.x[2, i] - np.min(res.x[2, i:]))
    assert 5.0 < lost < 7.5, lost


@pytest.mark.slow
def test_the_other_order_flies_the_mirrored_member():
    """Rotor 3 first spins the other way: the controller takes the member
    that spins as the body does, and the flight mirrors the one above."""
    res = _staged(3, 4)
    assert not res.crashed and res.metrics["position_error"] < 0.02


@pytest.mark.xfail(strict=True, reason=(
    "finding (docs/control.md section 13): two adjacent rotors lost at once from hover - at "
    "zero yaw rate the two remaining thrust moments have no precession to balance them; the "
    "rates pass 150 rad/s within 0.8 s and the vehicle falls (from 60 m too)"))
def test_an_adjacent_pair_lost_at_once_from_hover_is_recovered():
    res = simulate_flight(Config(), goal=(0.0, 0.0, 3.0),
                          failures=[RotorFailure([3, 4], 1.0)], duration=8.0)
    assert not res.crashed


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "finding (docs/control.md section 13): the pairs 1,4 and 2,3 are the other chirality (the "
    "remaining rotors' spins the other way round the body); from the one-lost spin, in either "
    "order and with either member, the LQR loses the attitude and the vehicle falls"))
def test_rotor_1_lost_during_the_rotor_4_spin_is_recovered():
    res = _staged(4, 1)
    assert not res.crashed
