"""Controllability of the reduced attitude (section VI.B), and our A, B against
the printed (19)-(26)."""

import numpy as np
import pytest

from rotorloss_drake.controllability import paper_constants, reduced_linearization
from rotorloss_drake.equilibrium import solve_equilibrium


@pytest.fixture(scope="module")
def eqs():
    return {"one": solve_equilibrium([4], lam=0.82), "two": solve_equilibrium([2, 4]),
            "three": solve_equilibrium([2, 3, 4])}


@pytest.mark.parametrize("form", ["paper", "consistent"])
def test_full_rank_for_the_chosen_reduced_states(eqs, form):
    assert reduced_linearization(eqs["one"], form=form).rank == 5
    assert reduced_linearization(eqs["two"], form=form).rank == 4
    assert reduced_linearization(eqs["three"], form=form).rank == 4


def test_two_opposing_with_r_loses_rank(eqs):
    lin = reduced_linearization(eqs["two"], include_r=True)
    assert lin.A.shape == (5, 5) and lin.rank == 4


def test_paper_form_matches_printed_19_20(eqs):
    eq = eqs["one"]
    c = paper_constants(eq=eq)
    nx, ny, nz = eq.n
    p, q, r = eq.omega_body
    # (19), with a6 (not -a6) in the r row: VEHICLE.md, eq. (4) vs (27).
    A19 = np.array([
        [0, r, 0, -nz, ny],
        [-r, 0, nz, 0, -nx],
        [0, 0, 0, c["a1"] * r + c["a4"], c["a1"] * q],
        [0, 0, c["a2"] * r + c["a5"], 0, c["a2"] * p],
        [0, 0, c["a3"] * q, c["a3"] * p, c["a6"]],
    ])
    B20 = np.array([[0, 0], [0, 0], [0, -c["b1"]], [c["b2"], 0], [0, c["b3"]]])
    lin = reduced_linearization(eq, form="paper")
    np.testing.assert_allclose(lin.A, A19, atol=1e-9)
    np.testing.assert_allclose(lin.B, B20, atol=1e-12)
    assert abs(c["b1"] - 53.125) < 1e-9 and abs(c["b3"] - 3.063) < 1e-3


def test_consistent_form_differs_where_documented(eqs):
    """docs/controllability.md lists these differences."""
    eq = eqs["one"]
    paper = reduced_linearization(eq, form="paper")
    cons = reduced_linearization(eq, form="consistent")
    c = paper_constants(eq=eq)
    diff = np.argwhere(np.abs(cons.A - paper.A) > 1e-9)
    # Only the n_y column changes: n_z eliminated through |n| = 1 (item 4).
    assert {tuple(d) for d in diff} == {(0, 1)}
    # d(n_x dot)/dn_y = r + q n_y / n_z = 20.77 (paper: r = 16.67; VEHICLE.md: 20.85).
    p, q, r = eq.omega_body
    assert abs(cons.A[0, 1] - (r + q * eq.n[1] / eq.n[2])) < 1e-6
    # B: u2 = f3 + f1 moves f2 = T - u2 too, so the yaw row is 2 b3 (item 3);
    # the gyroscopic term adds to the roll row.
    assert abs(cons.B[4, 1] - 2 * c["b3"]) < 1e-6
    assert abs(cons.B[2, 1] + c["b1"]) > 1.0


def test_three_lost_paper_form_matches_23_26(eqs):
    eq = eqs["three"]
    c = paper_constants(eq=eq)
    nz, r = eq.n[2], eq.omega_body[2]
    A23 = np.array([[0, r, 0, -nz], [-r, 0, nz, 0], [0, 0, 0, c["a1"] * r + c["a4"]],
                    [0, 0, c["a2"] * r + c["a5"], 0]])
    lin = reduced_linearization(eq, form="paper")
    np.testing.assert_allclose(lin.A, A23, atol=1e-9)
    np.testing.assert_allclose(lin.B[:, 0], [0, 0, 0, -c["b2"]], atol=1e-12)
