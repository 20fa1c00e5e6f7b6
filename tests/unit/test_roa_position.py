"""The position loop's certified region and the planner's certified delta
(rotorloss_drake/roa/position*.py, series.py, gram.py; issue 26)."""

import copy
import json
import math

import numpy as np
import pytest

from rotorloss_drake.cli import main
from rotorloss_drake.config import load_config
from rotorloss_drake.roa.flights import sample_in_set
from rotorloss_drake.roa.position import (
    POSITION_COORDS,
    caps_level,
    check_position_case,
    coordinates_of,
    position_loop_model,
    state_of,
)
from rotorloss_drake.roa.position_certify import (
    _candidates,
    certify_position,
    flown_coordinates,
    position_certificate,
)
from rotorloss_drake.roa.series import Basis, evaluate
from rotorloss_drake.roa.series import sqrt as ssqrt


@pytest.fixture(scope="module")
def config():
    return load_config(None)


@pytest.fixture(scope="module")
def model4(config):
    return position_loop_model((4,), config)


def test_series_arithmetic_is_the_symbolic_taylor_expansion():
    # Oracle: Drake's TaylorExpand of the same function, compared as
    # polynomials at random points near the expansion point.
    from pydrake.symbolic import Evaluate, MakeVectorVariable, TaylorExpand, sqrt
    a = np.array([0.3, -0.2, 0.5])

    def f(x, y, z, root):
        return root(2.0 + x + 0.5 * y * z) / (1.5 + x * y) - 3.0 * z * z * x + 1.0 / (1.0 + y)

    b = Basis(3, 3)
    s = f(*(b.variable(i, a[i]) for i in range(3)), ssqrt)
    X = MakeVectorVariable(3, "x")
    e = TaylorExpand(f(*X, sqrt), {X[i]: a[i] for i in range(3)}, 3)
    rng = np.random.default_rng(1)
    for d in rng.normal(scale=0.05, size=(10, 3)):
        want = float(Evaluate(np.array([[e]]), {X[i]: a[i] + d[i] for i in range(3)})[0, 0])
        assert evaluate([s], d[None, :])[0, 0] == pytest.approx(want, abs=1e-12)


def test_the_flown_hover_settles_at_the_models_fixed_point(config, model4):
    # The spinning hover is a fixed point in the body frame: its centimetre
    # circle about the set-point (|p*| ~ 1.4 cm at ~0.26 m/s).  The full
    # closed loop (motor lag, 500 Hz sampling, clips and gates) flown for
    # 20 s from the relaxed hover ends within 1e-3 of it in every coordinate.
    from rotorloss_drake.planning.flyer import ClosedLoopFlyer
    pos = [model4.coordinates.index(c) for c in POSITION_COORDS]
    assert 0.010 < np.linalg.norm(model4.x_star[pos[:3]]) < 0.02
    assert 0.2 < np.linalg.norm(model4.x_star[pos[3:]]) < 0.3
    assert np.max(np.linalg.eigvals(model4.A).real) < -0.3
    fl = ClosedLoopFlyer(config, (4,), 3.0)
    fl.simulate(fl.hover_node((0.0, 0.0)), (0.0, 0.0), 20.0)
    xt = flown_coordinates(model4, fl.h, fl.ctx, (4,), (0.0, 0.0, 3.0))
    assert np.max(np.abs(xt)) < 1e-3
    # The world-frame circle: the centre of mass is |p*| from the set-point.
    x17 = fl.h.plant.GetMyContextFromRoot(fl.ctx).get_continuous_state_vector().CopyToVector()
    assert math.hypot(x17[0], x17[1]) == pytest.approx(
        np.linalg.norm(model4.x_star[pos[:3]]), abs=1e-3)


def test_coordinates_and_states_round_trip(config, model4):
    rng = np.random.default_rng(0)
    base = np.array(__import__("rotorloss_drake.simulate", fromlist=["x"]).start_state(
        config, (1.0, 2.0, 3.0), (4,)))
    for xt in rng.normal(scale=0.01, size=(5, model4.size)):
        x17, filt, za, zp = state_of(model4, xt, base, (1.0, 2.0, 3.0))
        back = coordinates_of(model4, x17, filt, za, zp, (1.0, 2.0, 3.0))
        assert np.allclose(back, xt, atol=1e-12)


def test_the_caps_closed_form_holds_on_sampled_states(model4):
    S = dict(_candidates(model4))["identity"]
    rho, which = caps_level(model4, S)
    assert rho > 0 and which
    X = sample_in_set(S, rho, 2000, np.random.default_rng(2))
    for c in model4.caps:
        lin = np.linalg.norm(X @ c.G.T + c.g0[None, :], axis=1)
        assert np.max(lin) <= c.limit * (1 + 1e-9), c.name
    # At the binding cap the boundary reaches the limit (it is tight).
    Xs = sample_in_set(S, rho, 20000, np.random.default_rng(3), shell=True)
    c = next(c for c in model4.caps if c.name == which)
    assert np.max(np.linalg.norm(Xs @ c.G.T + c.g0[None, :], axis=1)) > 0.95 * c.limit


def test_cases_without_a_position_loop_are_refused_in_one_line(config):
    from rotorloss_drake.failure_cases import FailureCase
    with pytest.raises(ValueError, match=r"rotors 2,3,4 lost: no position loop to certify"):
        check_position_case(FailureCase((2, 3, 4)), config)
    bad = copy.deepcopy(config)
    bad.vehicle.b_drag = [0.1, 0.1, 0.2]
    with pytest.raises(ValueError, match=r"vehicle.b_drag = \[0.1, 0.1, 0.2\].*isotropic"):
        check_position_case(FailureCase((4,)), bad)


@pytest.mark.parametrize("args, fragment", [
    (["--failed", "2,3,4", "--loop", "position"], "no position loop to certify"),
    (["--failed", "4", "--loop", "position", "--plot", "x"], "--plot: for --loop attitude"),
    (["--failed", "4", "--loop", "position", "--solver", "Clarabel"], "needs SCS"),
    (["--failed", "4", "--loop", "position", "--order", "2"], "cubic (3) only"),
])
def test_roa_position_cli_bad_input_exit_2(capsys, args, fragment):
    assert main(["roa", *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1


def test_planner_delta_must_be_simulated_or_certified(tmp_path, capsys):
    p = tmp_path / "c.yaml"
    p.write_text("planner:\n  delta: proven\n")
    assert main(["plan", "--config", str(p)]) == 2
    assert "planner.delta = 'proven': must be one of simulated, certified" in \
        capsys.readouterr().err


def test_certified_position_region_and_a_plan_with_the_certified_delta(config, capsys):
    # One test (the SOS program takes about a minute): the rotor-4 position
    # loop's certificate, flights from inside it, then RRT_FLY with
    # planner.delta: certified on the default field.
    r = certify_position((4,), config, samples=3, seed=5)
    assert r.level > 0 and r.limited_by in ("sos", "caps", "saturation")
    assert r.vdot_max < 0
    assert r.sampled["flown"] == 3 and r.sampled["converged"] == 3
    assert r.circle_radius_m < r.position_radius_m < 0.1
    cert = position_certificate((4,), config, result=r)
    assert cert.position_radius == pytest.approx(r.position_radius_m)
    from rotorloss_drake.planning.planner import plan_case
    from rotorloss_drake.planning.world import load_world
    cfg = copy.deepcopy(config)
    cfg.planner.delta = "certified"
    cfg.planner.directions = 8
    cfg.planner.calibration_directions = 2
    cp = plan_case(cfg, load_world(None), (4,), seed=0)
    st = cp.steer
    assert st.delta == pytest.approx(r.position_radius_m)
    cal = st.library.calibration
    assert cal.certified_ends == len(st.library.flights) == 8
    assert cp.result.success
    # A FLY simulated afresh stops inside the certified set of its target.
    node = st.root((0.0, 0.0))
    res = st.flyer.simulate(node, (0.5, 0.3), st.horizon, stop=st.stop)
    assert res[0] == "reached"
    xt = flown_coordinates(cert, st.flyer.h, st.flyer.ctx, (4,), (0.5, 0.3, 3.0))
    assert float(xt @ cert.S @ xt) <= cert.level
    # `rotorloss roa --loop position --json`, its SOS levels from the
    # persistent cache this test filled (the program is not solved again).
    d = _cli_json(capsys, ["--failed", "4", "--loop", "position", "--samples", "2"])
    assert d["loop"] == "position" and d["solver"] == "SCS"
    assert d["level"] == pytest.approx(r.level)
    for key in ("solve_time_s", "lyapunov_matrix", "coordinates", "sampled",
                "position_radius_m", "circle_radius_m", "limited_by"):
        assert key in d
    n = len(d["coordinates"])
    assert n == 20 and np.array(d["lyapunov_matrix"]).shape == (n, n)
    assert d["sampled"]["flown"] == 2 and d["sampled"]["converged"] == 2


def _cli_json(capsys, args):
    assert main(["roa", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_certified_delta_tables_in_the_planning_docs_are_the_data():
    # docs/planning.md's two tables are rendered from the saved study rows.
    import pathlib

    from rotorloss_drake.studies import certified_delta, roa_position
    root = pathlib.Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "planning.md").read_text()
    plans = json.loads((root / "docs/studies/certified_delta/results.json").read_text())
    assert certified_delta.table(plans) in doc
    assert len(plans) == 6 and all(len(r["plans"]) == 20 for r in plans)
    regions = json.loads((root / "docs/studies/roa/position.json").read_text())
    assert roa_position.table(regions) in doc
    assert {tuple(r["failed"]) for r in regions} == set(roa_position.CASES)
    for r in regions:
        assert r["sampled"]["flown"] == 100 and r["dense"]["states"] == 1000
    # The prose's numbers, recomputed from the rows.
    r4 = next(r for r in regions if tuple(r["failed"]) == (4,))
    ratios = [r["level_caps"] / r["level"] for r in regions]
    assert all(r["limited_by"] == "sos" for r in regions)
    assert f"1.2x (one rotor) to {max(ratios):.1f}x (two opposing)" in doc
    assert round(min(ratios), 1) == 1.2
    assert f"{r4['circle_radius_m'] * 100:.2f} cm of the {r4['position_radius_m'] * 100:.2f} cm" \
        in doc
    assert all(r["gap"]["largest_polynomial"] == 1000 for r in regions)
    med = {(tuple(r["failed"]), r["delta_source"]): (
        np.median([x["planning_time_s"] for x in r["plans"]]),
        np.median([x["path_length_m"] for x in r["plans"] if x["success"]]),
        r["horizon_s"], r["setup_s"]) for r in plans}
    cases = {c for c, _ in med}
    growth = [med[(c, "certified")][0] / med[(c, "simulated")][0] for c in cases]
    assert f"**Plan time grows {min(growth):.0f}-{max(growth):.0f}x**" in doc
    dl = [abs(med[(c, "certified")][1] / med[(c, "simulated")][1] - 1) for c in cases]
    assert max(dl) < 0.045 and "within\n  4 %" in doc
    dT = [med[(c, "certified")][2] - med[(c, "simulated")][2] for c in cases]
    assert f"{min(dT):.0f}-{max(dT):.0f} s longer" in doc
    setup = [r["setup_s"] for r in plans if r["delta_source"] == "certified"]
    assert f"took {min(setup):.0f}-{max(setup):.0f} s" in doc
    assert all(r["certified_ends"] == r["library_flights"] == 16 for r in plans
               if r["delta_source"] == "certified")
    assert all(x["success"] for r in plans for x in r["plans"])
    readme = (root / "README.md").read_text()
    deltas = [r["position_radius_m"] for r in regions]
    assert (f"a certified δ of {min(deltas) * 100:.1f}-{max(deltas) * 100:.1f} cm" in readme
            and f"at {min(growth):.0f}-{max(growth):.0f}x the plan time" in readme)
