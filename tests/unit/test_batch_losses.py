"""Batched loss flights (issue 23; rotorloss_drake/batch/losses.py): N vehicles
that each lose rotors in flight, at their own time, detected after their own
delay, fly in one diagram what the single diagram flies one at a time."""

import copy

import numpy as np
import pytest

from rotorloss_drake import dynamics
from rotorloss_drake.batch.losses import fly_losses
from rotorloss_drake.campaign import batched, cases
from rotorloss_drake.campaign.executors import open_backend
from rotorloss_drake.campaign.load import load_campaign
from rotorloss_drake.campaign.results import ResultStore
from rotorloss_drake.campaign.runner import chunks, run_campaign
from rotorloss_drake.config import Config
from rotorloss_drake.control.design import design_case
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight

# Round-off: numpy's elementwise functions against math's, and a few
# thousand steps (the FLY batch's bound, tests/unit/test_batch.py).
TOL_M = 1e-9


def _vehicle(cfg, mass, inertia, thrust):
    v = copy.deepcopy(cfg.vehicle)
    v.mass *= mass
    v.Jxx, v.Jyy, v.Jzz = v.Jxx * inertia, v.Jyy * inertia, v.Jzz * inertia
    v.k_thrust *= thrust
    return v


@pytest.mark.parametrize("failed", [(1,), (2, 4)])
def test_a_batch_flies_each_loss_as_the_single_diagram_with_its_step_boundaries(failed):
    """One lost rotor (spin-up on the opposing pair's rate points, then the
    lambda ramp: 4 s + 3 s after the switch), two opposing lost (rate
    points, integral action): three vehicles of different mass, inertia and
    thrust, start states, set-points, failure times, delays and durations.
    Each equals its single flight once that flight's integrator steps are
    split where the batch's are - at the other vehicles' failure and end
    times (no-op failure events: no rotor) - to round-off: the batch's only
    difference from N single flights is those step boundaries.  The switch
    times are the single detector's."""
    cfg = Config()
    vehicles = [_vehicle(cfg, 1.0, 1.0, 1.0), _vehicle(cfg, 1.08, 0.93, 0.97),
                _vehicle(cfg, 0.92, 1.1, 1.04)]
    starts = []
    for j, v in enumerate(vehicles):
        x = np.array(dynamics.hover_state(v, (0.3 * j, -0.2 * j, 3.0)))
        x[3:5] = [0.4 - 0.3 * j, 0.2 * j]
        x[10:13] += [0.2, -0.1 * j, 0.05]
        starts.append(x)
    goals = [s[0:3] + [0.2, 0.0, 0.0] for s in starts]
    times = [0.131, 0.05, 0.2737]
    delays = [0.1, 0.173, 0.05]
    durations = [7.9, 7.55, 8.0]
    got = fly_losses(cfg, failed, starts, goals, times, delays, durations, vehicles)
    assert len(got) == 3
    for j in range(3):
        c = copy.deepcopy(cfg)
        c.controller.detection_delay = delays[j]
        splits = [RotorFailure([], t) for k, t in enumerate(times + durations)
                  if k % 3 != j and t < durations[j]]
        fails = [RotorFailure(list(failed), times[j])] + splits
        res = simulate_flight(c, goal=goals[j], x0=starts[j], failures=fails,
                              duration=durations[j], plant_vehicle=vehicles[j])
        f = got[j]
        assert f.t.shape == res.t.shape and np.max(np.abs(f.t - res.t)) < 1e-12
        assert np.max(np.abs(f.x - res.x)) < TOL_M, (j, np.max(np.abs(f.x - res.x)))
        assert np.array_equal(f.saturation, res.saturation)
        assert not f.crashed and not res.crashed
        assert f.final_case == tuple(failed) == tuple(res.metrics["final_case"])
        # (the single flight's delay counts from its first event, a split)
        switch = res.metrics["detection_delay_s"] + min(e.time for e in fails)
        assert f.switch_time == pytest.approx(switch, abs=1e-12)
        assert res.metrics["detected_rotors"] == list(failed)


def test_stacked_design_points_are_the_points_vehicle_by_vehicle():
    """CaseDesign.at_columns / at_rate_columns (the batch's per-vehicle
    points) equal at / at_rate, bit for bit, vehicle by vehicle: the ends
    of the schedule, its samples and between them."""
    cfg = Config()
    d = design_case((4,), cfg.vehicle, cfg.controller)
    lams = np.array([p.lam for p in d.points])
    lam = np.concatenate([[lams[0] - 0.1, lams[-1] + 0.1], lams,
                          0.5 * (lams[:-1] + lams[1:]), [lams[0] + 0.3 * (lams[1] - lams[0])]])
    seen = np.zeros(len(lam), bool)
    for js, pt in d.at_columns(lam):
        for k, j in enumerate(np.atleast_1d(np.arange(len(lam))[js])):
            want = d.at(float(lam[j]))
            seen[j] = True
            stacked = pt.K.ndim == 3
            K = pt.K[k] if stacked else pt.K
            n = pt.n_bar[:, k] if stacked else pt.n_bar
            u = pt.u_rel[:, k] if stacked else pt.u_rel
            assert np.array_equal(K, want.K) and np.array_equal(n, want.n_bar)
            assert np.array_equal(u, want.u_rel)
            assert (pt.C_int is None) == (want.C_int is None)
    assert seen.all()
    s = design_case((2, 4), cfg.vehicle, cfg.controller)
    top = s.rate_points[-1].r
    r = np.array([0.0, 0.3 * top, -0.7 * top, top, 2 * top, s.rate_points[1].r])
    seen = np.zeros(len(r), bool)
    for js, pt in s.at_rate_columns(r):
        for k, j in enumerate(js):
            want = s.at_rate(float(r[j]))
            seen[j] = True
            K = pt.K[k] if pt.K.ndim == 3 else pt.K
            assert np.array_equal(K, want.K)
            assert (pt.C_int is None) == (want.C_int is None)
    assert seen.all()


def test_a_batched_campaign_gives_the_rows_flown_one_by_one(tmp_path):
    """``rotorloss campaign --batch``: the in-flight campaign's first 10
    cases (rotors 1-4 and both opposing pairs, cruise at 0-3 m/s, delays,
    vehicle scales) in batches give the same outcomes and measures as one by
    one, within 1e-4 m (the step boundaries); the units group one
    lost-rotor set each."""
    camp = load_campaign("examples/campaigns/inflight.yaml", None)
    ids = list(range(10))
    units = list(chunks(camp, ids, 4))
    assert sorted(i for u in units for i in u) == ids
    for u in units:
        assert len(u) <= 4
        assert len({tuple(cases.make_task(camp, i)["params"]["failed"]) for i in u}) == 1
    rows = {}
    for label, batch in (("one", 1), ("batch", 4)):
        store = ResultStore.open(str(tmp_path / label), camp)
        with open_backend(1) as backend:
            run_campaign(camp, store, backend, ids, batch=batch)
        rows[label] = {r["case_id"]: r for r in store.read_rows()}
        store.close()
    assert sorted(rows["batch"]) == ids
    for i in ids:
        a, b = rows["one"][i], rows["batch"][i]
        assert a["outcome"] == b["outcome"] and a["error"] is None and b["error"] is None
        for k in ("altitude_lost_m", "max_excursion_m", "final_error_m", "settle_time_s",
                  "detection_delay_s", "speed_at_failure_m_s"):
            if a[k] is None:
                assert b[k] is None, (i, k)
            else:
                assert b[k] == pytest.approx(a[k], abs=1e-4), (i, k, a[k], b[k])
        for k in ("detected_rotors", "isolation_correct", "position_control", "crashed"):
            assert a[k] == b[k], (i, k)


def test_what_a_batch_cannot_fly_is_flown_alone():
    camp = load_campaign("examples/campaigns/inflight.yaml", None)
    task = cases.make_task(camp, 0)
    base = cases._config(task)
    assert batched.batch_problem(task, base) is None
    for change, why in ((dict(failed=[]), "healthy"), (dict(staged=True), "staged"),
                        (dict(health=0.5), "partial"), (dict(cruise="steady"), "steady")):
        t = copy.deepcopy(task)
        t["params"].update(change)
        assert why in batched.batch_problem(t, base)
    noisy = copy.deepcopy(base)
    noisy.sensors.enabled = True
    assert "sensors" in batched.batch_problem(task, noisy)


def test_the_swing_library_batched_is_the_library_flown_one_by_one():
    """The transition envelope's swing library (envelope.fly_swings): its
    twelve flights - rotors 1-4 lost from hover and from two cruise speeds,
    the set-point frozen where the loss is detected, the heading turned per
    flown in batched diagrams of four lost-rotor sets equal the
    flights one by one (the library's way) to round-off: they lose their
    rotors at the same time and end together, so the step boundaries are
    the same."""
    from rotorloss_drake import envelope
    cfg = Config()
    a = envelope.SwingLibrary.__new__(envelope.SwingLibrary)._fly(cfg, None, 2.0)
    b = envelope.SwingLibrary.__new__(envelope.SwingLibrary)._fly(cfg, None, 2.0, batched=True)
    assert a["hover_axis"] == pytest.approx(b["hover_axis"], abs=1e-12)
    assert a["speeds"] == b["speeds"] and sorted(a["flights"]) == sorted(b["flights"])
    assert len(a["flights"]) == 12
    for k, fa in a["flights"].items():
        fb = b["flights"][k]
        assert fa.t.shape == fb.t.shape
        assert np.max(np.abs(fa.d - fb.d)) < TOL_M, k
        assert fa.altitude_lost_m == pytest.approx(fb.altitude_lost_m, abs=TOL_M)
