"""Certified regions of attraction (rotorloss_drake/roa/, issue 26)."""

import json

import numpy as np
import pytest

from rotorloss_drake import roa
from rotorloss_drake.cli import main
from rotorloss_drake.config import load_config


@pytest.fixture(scope="module")
def config():
    return load_config(None)


@pytest.fixture(scope="module")
def model4(config):
    return roa.closed_loop_model((4,), config)


@pytest.fixture(scope="module")
def result4(config):
    # Few flights (4 s of flight each, about 1 s of wall time): the docs' run flies 100.
    return roa.certify((4,), config, samples=4, seed=3)


def test_polynomial_model_linearises_to_the_designed_closed_loop(model4):
    # Oracle: the Jacobian of the Taylor model at 0 is A - B K of the design
    # (autodiff linearisation of the same plant), to round-off.
    pt = model4.design.final
    assert model4.coordinates == ("n_x", "n_y", "p", "q", "r")
    assert np.allclose(model4.A, pt.A - pt.B @ pt.K, rtol=1e-9, atol=1e-9)
    # The polynomial model is at rest at the equilibrium and cubic.
    assert np.allclose(model4.evaluate(np.zeros((1, 5))), 0.0, atol=1e-9)


def test_polynomial_model_matches_true_reduced_loop_near_hover(model4):
    # Inside the unsaturated set the cubic model and the true (sqrt, mixer)
    # reduced loop agree to the Taylor remainder: < 1 % of |x_dot| at 1 % of the set.
    rng = np.random.default_rng(0)
    S = roa.lyapunov_candidates(model4, load_config(None))[0].S
    X = roa.sample_in_set(S, 0.01 * roa.saturation_level(model4, S), 50, rng)
    fp, ft = model4.evaluate(X), roa.reduced_derivatives(model4, X)
    assert np.max(np.linalg.norm(fp - ft, axis=1) / np.linalg.norm(ft, axis=1)) < 0.01


def test_riccati_S_is_the_lqr_solution(model4, config):
    lyap = roa.lyapunov_candidates(model4, config)[0]
    assert lyap.source == "riccati" and lyap.blend == 0.0
    # Riccati: (A - B K)^T S + S (A - B K) = -(Q + K^T R K).
    pt = model4.design.final
    Acl = pt.A - pt.B @ pt.K
    Q, R = np.diag(config.controller.one.Q), np.diag(config.controller.one.R)
    lhs = Acl.T @ lyap.S + lyap.S @ Acl
    assert np.allclose(lhs, -(Q + pt.K.T @ R @ pt.K), rtol=1e-6, atol=1e-6)
    assert lyap.decay_rate > 0


def test_rotor4_certificate_has_positive_level(result4):
    r = result4
    assert r.level > 0 and r.level_sos > 0
    assert r.level == pytest.approx(min(r.level_sos, r.level_saturation))
    # V strictly decreases on samples of the certified set (polynomial model).
    assert r.vdot_max < 0
    # No rotor thrust saturates inside: the level is at most the saturation level.
    assert r.level <= r.level_saturation * (1 + 1e-12)


def test_rotor4_sampled_states_converge_in_the_full_loop(result4):
    s = result4.sampled
    assert s["flown"] == 4 and s["converged"] == 4 and s["crashed"] == 0


def test_states_far_outside_do_not_all_converge(model4, config, result4):
    # The convergence rule can fail: states at 400 x the certified level
    # (tilt errors of ~1.8 times the set's) in the true reduced loop.
    S = np.array(result4.lyapunov_matrix)
    X0 = roa.sample_in_set(S, 400 * result4.level, 40, np.random.default_rng(1), shell=True)
    ok = roa.converged_batch(model4, S, X0, roa.flight_duration(model4), False, result4.level)
    assert not ok.all()


def test_roa_cli_json_keys(capsys, tmp_path):
    rc = main(["roa", "--failed", "4", "--samples", "2", "--json", "--plot", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0
    r = json.loads(out)
    for k in ("solver", "solve_time_s", "level", "lyapunov_matrix", "coordinates", "sampled"):
        assert k in r
    assert r["solver"] == "Clarabel" and r["level"] > 0
    assert len(r["lyapunov_matrix"]) == len(r["coordinates"]) == 5
    assert r["sampled"]["flown"] == 2 and r["sampled"]["converged"] == 2
    assert [p.name for p in tmp_path.iterdir()] == ["roa_4.png"]


@pytest.mark.parametrize("args, fragment", [
    (["--failed", "1,2"], "adjacent"),
    (["--failed", "7"], "out of range"),
    (["--samples", "-3"], "--samples"),
    (["--order", "9"], "--order"),
])
def test_roa_cli_bad_input_exit_2(capsys, args, fragment):
    rc = main(["roa"] + args)
    err = capsys.readouterr().err
    assert rc == 2
    assert fragment in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args", [["--samples", "lots"], ["--solver", "Gurobi"]])
def test_roa_cli_bad_input_usage_error(capsys, args):
    with pytest.raises(SystemExit) as e:
        main(["roa"] + args)
    assert e.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_the_dense_check_flies_states_of_each_certified_set(config):
    """docs/planning.md's dense check (studies/roa.py dense_check), here on
    the saved rotor-4 certificate with 40 states: each converges in the
    polynomial model and in the true reduced loop; the docs' table of 1,000
    per case is in docs/planning.md."""
    import pathlib

    from rotorloss_drake.studies.roa import dense_check
    root = pathlib.Path(__file__).resolve().parents[2]
    saved = json.loads((root / "docs" / "studies" / "roa" / "results.json").read_text())
    r4 = [roa.RoaResult(**d) for d in saved if tuple(d["failed"]) == (4,)]
    table = dense_check(r4, config, 40, seed=7)
    assert "| 4 | 40 | 40 | 40 |" in table, table
    doc = (root / "docs" / "planning.md").read_text()
    assert "| rotors lost | states | converged, polynomial model | converged, reduced loop |" \
        in doc
