"""Integral action of the position loop (issue 22) and the hull's ground test.

A vehicle heavier than the controllers were designed for holds its altitude
with the integral and sags with the paper's PD alone; the integral is clamped
(anti-windup) and stays at zero while the error is large."""

import dataclasses as dc

import numpy as np
import pytest

from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config, ConfigError, load_config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.run import advance, start_simulator
from rotorloss_drake.simulate import simulate_flight, start_state


def _heavy(cfg, scale):
    return dc.replace(cfg.vehicle, mass=cfg.vehicle.mass * scale)


def _pd_only(cfg):
    cfg.controller.position.ki_xy = cfg.controller.position.ki_z = 0.0
    return cfg


@pytest.mark.parametrize("failed", [[], [4], [2, 4]])
def test_heavier_vehicle_holds_altitude(failed):
    """+10 % mass: the PD alone sags by (0.1 g / kp_z) = 0.245 m; with the
    integral the final error is inside the 0.05 m band, in every case that
    holds position (a loss at 1 s)."""
    failures = [RotorFailure(failed, 1.0)] if failed else []
    cfg = Config()
    r = simulate_flight(cfg, goal=(0, 0, 3), start=(0, 0, 3), failures=failures, duration=20.0,
                        plant_vehicle=_heavy(cfg, 1.10))
    assert not r.crashed
    assert r.metrics["position_error"] < 0.05, r.metrics["position_error"]
    pd = _pd_only(Config())
    r = simulate_flight(pd, goal=(0, 0, 3), start=(0, 0, 3), failures=failures, duration=20.0,
                        plant_vehicle=_heavy(pd, 1.10))
    sag = 0.1 * pd.vehicle.gravity / pd.controller.position.kp_z
    assert 3.0 - r.x[2, -1] == pytest.approx(sag, abs=0.01)


def _integral_after(cfg, goal, duration, plant_vehicle=None):
    d, h = build_closed_loop(cfg, goal=goal, plant_vehicle=plant_vehicle)
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3), ()))
    pc = h.position_controller
    advance(sim, h, duration, [])
    return pc.integral(pc.GetMyContextFromRoot(ctx)), h, ctx


def test_integral_is_clamped():
    """+30 % mass is more than the clamp covers (2.94 > 2.5 m/s^2): the
    integral stops at max_integral_accel_z (no wind-up past it) and the
    vehicle holds an altitude below the set-point."""
    cfg = Config()
    z, h, ctx = _integral_after(cfg, (0, 0, 3), 15.0, _heavy(cfg, 1.30))
    p = cfg.controller.position
    assert p.ki_z * z[2] == pytest.approx(p.max_integral_accel_z, rel=1e-3)
    zpos = h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().GetAtIndex(2)
    assert 1.5 < zpos < 3.0 - 0.05


def test_integral_waits_for_a_small_error():
    """A 3 m step: the integral stays at zero while the error is outside
    integral_radius_xy (0.5 m), so it does not wind up on the way (the altitude,
    near its set-point, integrates)."""
    cfg = Config()
    z, _, _ = _integral_after(cfg, (3.0, 0.0, 3.0), 2.0)
    assert np.all(z[0:2] == 0.0)


def test_paper_pd_has_no_integral_state():
    cfg = _pd_only(Config())
    d, h = build_closed_loop(cfg, goal=(0, 0, 3))
    assert not h.position_controller.has_integral
    assert not h.position_controller.HasInputPort("saturation")


def test_unstable_integral_gain_is_refused(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("controller:\n  position:\n    ki_z: 16.0\n")
    with pytest.raises(ConfigError, match=r"ki_z = 16 1/s\^3: must be < kp_z \* kd_z = 16"):
        load_config(str(f))


@pytest.mark.parametrize("guidance, t_touch, speed", [(0.0, 5.63, 0.47), (0.5, 5.91, 0.43)])
def test_touchdown_is_the_hulls(guidance, t_touch, speed):
    """docs/control.md, hover-and-land: three lost rotors descend at 0.5 m/s;
    the flight ends when the hull (radius 0.25 m), not the centre of mass,
    reaches the ground."""
    cfg = Config()
    cfg.controller.position.land_accel_xy = guidance
    r = simulate_flight(cfg, goal=(0, 0, 0), start=(0, 0, 3), initial_failed=[2, 3, 4],
                        duration=8.0)
    assert r.crashed
    assert r.t[-1] == pytest.approx(t_touch, abs=0.01)
    assert r.x[2, -1] == pytest.approx(cfg.vehicle.radius, abs=0.01)
    assert float(np.linalg.norm(r.x[3:6, -1])) == pytest.approx(speed, abs=0.01)


@pytest.mark.parametrize("speed_gate, overshoot, err6", [(float("inf"), 0.094, 0.076),
                                                           (0.15, 0.033, 0.023)])
def test_the_speed_gate_keeps_a_transient_out_of_the_integral(speed_gate, overshoot, err6):
    """docs/control.md section 4: a perturbed four-rotor start (0.64 m and
    0.4 m off, body rates kicked) with and without ``integral_speed``."""
    cfg = Config()
    cfg.controller.position.integral_speed = speed_gate
    x0 = start_state(cfg, (0.5, -0.4, 2.6))
    x0[10:13] = [2.0, -2.0, 1.0]
    r = simulate_flight(cfg, goal=(0, 0, 3), x0=x0, duration=6.0)
    assert float(r.x[2].max() - 3.0) == pytest.approx(overshoot, abs=0.002)
    assert r.metrics["position_error"] == pytest.approx(err6, abs=0.002)


def test_the_paper_reproduction_moves_by_under_two_centimetres():
    """docs/control.md section 6: Figs. 14, 15, 18 (rotor 4 lost, to
    (1.5, -1, 3), continuous form) flown with the integral action and with
    the paper's PD alone differ by at most 1.7 cm in position."""
    from rotorloss_drake.config import continuous_form
    runs = []
    for ki in ((0.3, 1.5), (0.0, 0.0)):
        c = continuous_form()
        c.controller.position.ki_xy, c.controller.position.ki_z = ki
        runs.append(simulate_flight(c, goal=(1.5, -1, 3), start=(0, 0, 3), initial_failed=[4],
                                    duration=10.0))
    a, b = runs
    t = np.linspace(0.0, 10.0, 201)
    d = max(np.max(np.abs(np.interp(t, a.t, a.x[i]) - np.interp(t, b.t, b.x[i])))
            for i in range(3))
    assert d == pytest.approx(0.0167, abs=0.001)
    assert a.metrics["settling_time"] == b.metrics["settling_time"]


def test_an_undeclared_weak_rotor_leaves_no_standing_offset():
    """docs/control.md section 11: rotor 3 at 70 % effectiveness is above the
    weak-rotor threshold (not declared), flown on four rotors allocating as
    if healthy; the PD alone held 0.29 m off, the integral brings it within
    the 0.05 m band in 8 s (residual detector, noisy sensors)."""
    cfg = Config()
    cfg.controller.detector = "residual"
    cfg.sensors.enabled = True
    # The noise seed the detection study's former engine drew for this flight.
    cfg.sensors.seed = int(np.random.SeedSequence([20, 2, 0]).generate_state(1)[0])
    m = simulate_flight(cfg, goal=(0, 0, 3), failures=[RotorFailure([3], 1.0, 0.7)],
                        duration=8.0).metrics
    assert m["detected_rotors"] == []
    assert m["position_error"] == pytest.approx(0.044, abs=0.003)
