"""LQR synthesis: the paper's gains (32)-(34) from the paper's construction,
the consistent gains we fly, the mixers and the finite-horizon option."""

import numpy as np
import pytest
from pydrake.systems.controllers import LinearQuadraticRegulator

from rotorloss_drake.config import Config
from rotorloss_drake.control.design import design_case, lqr_gain
from rotorloss_drake.control.params import LqrWeights
from rotorloss_drake.controllability import reduced_linearization
from rotorloss_drake.equilibrium import solve_equilibrium
from rotorloss_drake.failure_cases import FailureCase

K3_PRINTED = np.array([[-4.04, -1.85, -0.01, 1.06, -0.30], [1.95, -4.04, -1.06, -0.01, 0.13]])
K2_PRINTED = np.array([[-25.89, -25.79, -0.09, 1.02]])
K1_PRINTED = np.array([[6.56, 2.61, 0.08, -0.73]])


def _paper_gain(failed, Q, R, lam=None):
    eq = solve_equilibrium(failed, lam=lam)
    lin = reduced_linearization(eq, form="paper")
    K, _ = LinearQuadraticRegulator(lin.A, lin.B, np.diag(Q), np.diag(R))
    return K


def test_K3_reproduces_eq_32_within_0_02():
    K = _paper_gain([4], [20, 20, 1, 1, 1], [1, 1], lam=0.82)
    assert np.max(np.abs(K - K3_PRINTED)) <= 0.02, K


def test_K1_reproduces_eq_34_within_0_02():
    K = _paper_gain([2, 3, 4], [100, 100, 1, 1], [4])
    assert np.max(np.abs(K - K1_PRINTED)) <= 0.02, K


def test_K2_printed_weights_do_not_give_eq_33():
    # VEHICLE.md item 1: Q = diag(100, 100, 0, 0), R = 0.75 give about
    # [-12.6, -10.4, 0.23, 0.58]; Q = diag(1000, 0, 0, 0) comes close to (33).
    K = _paper_gain([2, 4], [100, 100, 0, 0], [0.75])
    np.testing.assert_allclose(K, [[-12.6, -10.4, 0.23, 0.58]], atol=0.05)
    assert np.max(np.abs(K - K2_PRINTED)) > 10.0
    K = _paper_gain([2, 4], [1000, 0, 0, 0], [0.75])
    assert np.max(np.abs(K - K2_PRINTED)) < 0.25, K


def test_consistent_gains_differ_from_the_paper_form():
    cfg = Config()
    d = design_case([4], cfg.vehicle, cfg.controller)
    K = d.final.K
    assert K.shape == (2, 5)
    # Same weights as (32); the consistent A and B move every gain by < 1.5
    # (docs/control.md lists them) but it is not the printed matrix.
    assert 0.05 < np.max(np.abs(K - K3_PRINTED)) < 1.5
    # Closed-loop linear design is stable.
    assert np.max(np.linalg.eigvals(d.final.A - d.final.B @ K).real) < -0.1


@pytest.mark.parametrize("failed", [(), (1,), (2,), (3,), (4,), (1, 3), (2, 4), (1, 2, 3),
                                    (2, 3, 4), (3, 4), (1, 4)])
def test_every_design_is_stable_about_its_point(failed):
    cfg = Config()
    d = design_case(failed, cfg.vehicle, cfg.controller)
    members = [d] + ([d.mirror] if d.mirror is not None else [])
    for pt in [p for m in members for p in m.points + m.rate_points]:
        eig = np.linalg.eigvals(pt.A - pt.B @ pt.K)
        assert np.max(eig.real) < -1e-3, (failed, pt.lam, pt.r, eig)


def test_input_maps_reproduce_the_paper_mixers():
    # (17)-(18): rotor 4 lost, u1 = f3 - f1, u2 = f3 + f1, f2 = T - u2.
    M, c, _ = FailureCase.of([4]).input_map()
    u, T = np.array([0.3, 2.0]), 5.0
    f = M @ u + c * T
    assert np.isclose(f[2] - f[0], 0.3) and np.isclose(f[2] + f[0], 2.0)
    assert np.isclose(f.sum(), T) and f[3] == 0.0
    # (21)-(22): rotors 2, 4 lost, u = f3 - f1, f3 + f1 = T.
    M, c, _ = FailureCase.of([2, 4]).input_map()
    f = M @ [0.4] + c * T
    assert np.isclose(f[2] - f[0], 0.4) and np.isclose(f.sum(), T) and f[1] == f[3] == 0.0
    # (25): three lost, u = f1.
    M, c, _ = FailureCase.of([2, 3, 4]).input_map()
    assert np.allclose(M @ [4.9] + c * T, [4.9, 0, 0, 0])
    # Relabelled: rotor 1 lost uses its neighbours 2, 4 and opposite 3.
    M, c, names = FailureCase.of([1]).input_map()
    assert names == ("u1 = f4 - f2", "u2 = f4 + f2")
    # Two adjacent (3, 4 lost): u = f1 - f2, rotor 1 (after the lost pair) the faster.
    M, c, names = FailureCase.of([3, 4]).input_map()
    assert names == ("u = f1 - f2",)
    assert np.allclose(M @ [2.0] + c * T, [T / 2 + 1.0, T / 2 - 1.0, 0, 0])


def test_finite_horizon_gain_tends_to_the_infinite_horizon_gain():
    eq = solve_equilibrium([2, 4])
    lin = reduced_linearization(eq)
    w = LqrWeights(Q=[100, 100, 1, 1], R=[0.75])
    K_inf, _ = lqr_gain(lin.A, lin.B, w)
    K_fin, _ = lqr_gain(lin.A, lin.B, w, horizon=20.0)
    K_short, _ = lqr_gain(lin.A, lin.B, w, horizon=0.05)
    assert np.max(np.abs(K_fin - K_inf)) < 1e-3 * np.max(np.abs(K_inf))
    assert np.max(np.abs(K_short - K_inf)) > 0.1 * np.max(np.abs(K_inf))


def test_integral_action_of_the_two_rotor_case_follows_the_labels():
    cfg = Config()
    a = design_case((2, 4), cfg.vehicle, cfg.controller).final
    b = design_case((1, 3), cfg.vehicle, cfg.controller).final
    # The one integrable combination: n_x for rotors 2, 4 lost, n_y for 1, 3.
    np.testing.assert_allclose(np.abs(a.C_int[0, :2]), [1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(np.abs(b.C_int[0, :2]), [0.0, 1.0], atol=1e-9)
    assert a.K_i.shape == (1, 1) and np.allclose(a.K_i, b.K_i)
    # Integrating both n errors with one input is not stabilisable: a clear error.
    eq = solve_equilibrium([2, 4])
    lin = reduced_linearization(eq)
    with pytest.raises(ValueError, match="not stabilisable"):
        lqr_gain(lin.A, lin.B, LqrWeights(Q=[100, 100, 0, 0], R=[0.75], Q_integral=[20, 20]),
                 integral=True)


def test_finite_horizon_option_is_flown_from_the_config():
    cfg = Config()
    cfg.controller.lqr_horizon = 20.0
    K_fin = design_case((2, 3, 4), cfg.vehicle, cfg.controller).final.K
    K_inf = design_case((2, 3, 4), Config().vehicle, Config().controller).final.K
    assert np.max(np.abs(K_fin - K_inf)) < 1e-3 * np.max(np.abs(K_inf))
