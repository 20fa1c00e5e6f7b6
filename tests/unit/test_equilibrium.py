"""Relaxed-hover equilibria: the paper's (10)-(12) within 1 %, any rotor index,
verified by evaluating the plant there."""

import numpy as np
import pytest

from rotorloss_drake.equilibrium import (
    NoEquilibrium,
    minimum_rate_equilibrium,
    solve_equilibrium,
    sweep_lambda,
    verify_with_plant,
)
from rotorloss_drake.failure_cases import FailureCase
from rotorloss_drake.params import VehicleParams

REL = 0.01  # the 1 % on n, w and Omega


def _close(ours, printed, rel=REL, floor=0.02):
    """Each entry within 1 % of the printed value (absolute `floor` for printed zeros)."""
    ours, printed = np.asarray(ours), np.asarray(printed)
    tol = np.maximum(rel * np.abs(printed), floor)
    assert np.all(np.abs(ours - printed) <= tol), (ours, printed)


def test_one_rotor_lost_reproduces_eq_10():
    eq = solve_equilibrium([4], lam=0.82)
    # Printed n = (0, 0.45, 0.89) is neither unit nor parallel to w (VEHICLE.md
    # item 2); w/|w| = (0, 0.444, 0.896) is within 1.3 % of it - compare at 2 %.
    _close(eq.n, [0.0, 0.45, 0.89], rel=0.02)
    _close(eq.omega_body, [0.0, 8.27, 16.67])
    _close(eq.rotor_speeds, [565.37, 463.61, 565.37, 0.0])
    assert abs(eq.omega_norm - 18.60) < 0.01 * 18.60


def test_lambda_of_minimum_rate_is_0_82():
    eq = minimum_rate_equilibrium([4])
    assert abs(eq.lam - 0.82) < 0.005
    assert abs(eq.omega_norm - 18.60) < 0.01 * 18.60


def test_two_opposing_reproduces_eq_11():
    eq = solve_equilibrium([2, 4])
    _close(eq.n, [0.0, 0.0, 1.0])
    _close(eq.omega_body, [0.0, 0.0, 30.05])
    _close(eq.rotor_speeds, [618.55, 0.0, 618.55, 0.0])


def test_three_lost_reproduces_eq_12():
    eq = solve_equilibrium([2, 3, 4])
    _close(eq.n, [0.41, 0.0, 0.91])
    _close(eq.omega_body, [14.74, 0.0, 32.93])
    _close(eq.rotor_speeds, [915.32, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("failed", [[1], [2], [3], [4], [1, 3], [2, 4],
                                    [1, 2, 3], [1, 2, 4], [1, 3, 4], [2, 3, 4]])
def test_every_rotor_index_is_a_verified_relaxed_hover(failed):
    lam = 0.82 if len(failed) == 1 else None
    eq = solve_equilibrium(failed, lam=lam)
    # The lost rotors do not spin; the rate norm is the same by symmetry.
    assert np.all(eq.rotor_speeds[np.array(failed) - 1] == 0.0)
    expected = {1: 18.60, 2: 30.05, 3: 36.07}[len(failed)]
    assert abs(eq.omega_norm - expected) < 0.01 * expected
    v = verify_with_plant(eq)
    np.testing.assert_allclose(v["n_in_body"], eq.n, atol=1e-9)
    assert v["omega_dot_norm"] < 1e-8  # rad/s^2
    assert v["n_dot_norm"] < 1e-8  # 1/s: n stationary in B
    assert abs(v["vertical_accel"]) < 1e-8  # m/s^2: thrust balances weight
    assert eq.stability == "marginally stable"  # a centre: see equilibrium.py
    assert eq.stable


def test_two_adjacent_lost_has_a_relaxed_hover_family():
    # The paper's future work.  Under the constraint "rotor after the lost
    # pair at Omega_ref, the other at lambda Omega_ref" a family exists; the
    # minimum-rate member within the rotor limit is found and verified.
    eq = minimum_rate_equilibrium([3, 4])
    v = verify_with_plant(eq)
    assert v["omega_dot_norm"] < 1e-8 and v["n_dot_norm"] < 1e-6
    assert eq.within_limits(VehicleParams())
    # At lambda = 1 (equal speeds) the yaw moment vanishes: no relaxed hover.
    with pytest.raises(NoEquilibrium):
        solve_equilibrium([3, 4], lam=1.0)


def test_sweep_has_its_minimum_inside_the_grid():
    sweep = sweep_lambda([4])
    norms = np.array([s["omega_norm"] for s in sweep])
    lams = np.array([s["lambda"] for s in sweep])
    i = int(np.nanargmin(norms))
    assert 0.78 <= lams[i] <= 0.86 and 0 < i < len(lams) - 1


@pytest.mark.parametrize("failed, msg", [
    ([5], "out of range"), ([2, 2], "repeats"), ([1, 2, 3, 4], "all four"), ("a", "not an integer"),
])
def test_bad_rotor_sets_are_rejected(failed, msg):
    with pytest.raises(ValueError, match=msg):
        FailureCase.of(failed)


@pytest.mark.parametrize("lam", [0.0, -0.5, float("inf"), float("nan")])
def test_bad_lambda_is_rejected(lam):
    with pytest.raises(ValueError, match="lambda"):
        solve_equilibrium([4], lam=lam)


def test_a_relaxed_hover_is_solved_once_per_process_and_handed_out_as_copies():
    """solve_equilibrium caches per (rotors, vehicle, lambda): every FLY root
    of a mission starts at the relaxed hover, and each solve of a one-rotor
    case linearises Python systems that pydrake 1.51 never frees (~5 MB).  A
    caller that edits its copy does not change the next one; another vehicle
    or lambda is another entry."""
    from rotorloss_drake import equilibrium as E
    from rotorloss_drake.params import VehicleParams
    E._EQUILIBRIA.clear()
    a = E.solve_equilibrium((4,))
    n = len(E._EQUILIBRIA._d)
    b = E.solve_equilibrium((4,))
    assert len(E._EQUILIBRIA._d) == n and a is not b
    np.testing.assert_array_equal(a.rotor_speeds, b.rotor_speeds)
    a.rotor_speeds[:] = 0.0
    assert np.all(E.solve_equilibrium((4,)).rotor_speeds == b.rotor_speeds)
    heavy = E.solve_equilibrium((4,), VehicleParams(mass=0.6))
    assert heavy.rotor_speeds[0] > b.rotor_speeds[0]
    assert E.solve_equilibrium((4,), lam=1.0).lam == 1.0
