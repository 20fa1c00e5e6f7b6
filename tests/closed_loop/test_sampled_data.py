"""The sampled-data flight controller (controller.rate_hz, default 500 Hz)
against the continuous-time form (rate_hz 0) on the same flights.

Tolerances (measured in docs/control.md, "Sampled-data control"): final
positions within 1 cm of each other; the in-flight swing and altitude lost
within 6 % (measured +4.6 % and +5.0 % at 500 Hz: the hold's half-period lag
on the stiff four-rotor loop); the settling time within 0.2 s.
"""

import numpy as np
import pytest

from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config, continuous_form
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight


def _both(**kw):
    return simulate_flight(continuous_form(), **kw), simulate_flight(Config(), **kw)


def test_default_controller_is_sampled_at_500_hz_behind_a_zero_order_hold():
    cfg = Config()
    assert cfg.controller.rate_hz == 500.0
    d, h = build_closed_loop(cfg, initial_failed=[4])
    assert h.command_hold is not None and h.command_hold.get_name() == "command_hold"
    assert h.command_hold.period() == pytest.approx(0.002)
    # The chain feeds the hold, the hold feeds the plant.
    _, h0 = build_closed_loop(continuous_form(), initial_failed=[4])
    assert h0.command_hold is None


def test_one_lost_step_same_both_ways():
    a, b = _both(goal=(1.5, -1.0, 3.0), start=(0, 0, 3), initial_failed=[4], duration=10.0)
    assert np.linalg.norm(a.x[0:3, -1] - b.x[0:3, -1]) < 0.01
    assert abs(a.metrics["settling_time"] - b.metrics["settling_time"]) < 0.2
    assert b.metrics["position_error"] < 0.1 and not b.crashed


@pytest.mark.parametrize("rotors", [[1], [2], [3], [4], [1, 3], [2, 4]])
def test_in_flight_loss_same_both_ways(rotors):
    a, b = _both(goal=(0, 0, 3), failures=[RotorFailure(rotors, 2.0)], duration=12.0)
    ma, mb = a.metrics, b.metrics
    assert not a.crashed and not b.crashed
    assert np.linalg.norm(a.x[0:3, -1] - b.x[0:3, -1]) < 0.01
    assert mb["horizontal_excursion_m"] <= 1.06 * ma["horizontal_excursion_m"] + 1e-3
    assert mb["altitude_lost_m"] <= 1.06 * ma["altitude_lost_m"]
    assert abs(ma["settling_time_after_failure"] - mb["settling_time_after_failure"]) < 0.2


def test_detection_lands_on_a_controller_sample():
    cfg = Config()
    cfg.controller.detection_delay = 0.1003  # between two 2 ms samples
    res = simulate_flight(cfg, goal=(0, 0, 3), failures=[RotorFailure([4], 1.0)], duration=1.2)
    assert not res.crashed
    d, h = build_closed_loop(cfg, failures=[RotorFailure([4], 1.0)])
    from rotorloss_drake.run import advance, start_simulator
    from rotorloss_drake.simulate import start_state
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3)))
    advance(sim, h, 1.2)
    sw = h.detector.GetOutputPort("switch_time").Eval(h.detector.GetMyContextFromRoot(ctx))[0]
    # The loss at 1.000 s coincides with a sample, whose updates all read the
    # state before it: the detector first sees it at the next sample (1.002
    # s) and decides at the first sample at or after 1.002 + 0.1003 s.
    assert sw == pytest.approx(1.104, abs=1e-9)


def test_rate_is_validated():
    import os
    import tempfile

    from rotorloss_drake.config import ConfigError, load_config
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "c.yaml")
        for bad in ("-5", "5", ".nan"):
            with open(p, "w") as f:
                f.write(f"controller:\n  rate_hz: {bad}\n")
            with pytest.raises(ConfigError, match="rate_hz"):
                load_config(p)


def test_a_flight_stopped_between_log_publishes_keeps_its_records_aligned():
    # 1.234 s is not a multiple of simulation.log_period (0.01 s): the
    # trajectory ends on the final state and the saturation record with it.
    res = simulate_flight(Config(), goal=(0, 0, 3), failures=[RotorFailure([4], 0.5)],
                          duration=1.234)
    assert res.t[-1] == pytest.approx(1.234)
    assert res.x.shape[1] == len(res.t) == res.saturation.shape[1]


def _python_derivatives(system) -> bool:
    """Whether ``system``'s Python class gives Drake a derivative callback."""
    return any("DoCalcTimeDerivatives" in vars(k) for k in type(system).__mro__
               if k.__module__.startswith("rotorloss_drake"))


@pytest.mark.parametrize("form", ["sampled", "continuous"])
def test_only_systems_with_continuous_state_give_drake_a_derivative_callback(form):
    """pydrake calls a Python DoCalcTimeDerivatives at every integrator stage
    of every system whose class defines one, with continuous state or none;
    the residual detector's diagram holds eleven attitude controllers.  Each
    leaf has the callback exactly when it has continuous state, and the
    continuous form's integral controllers (rate_hz 0) still integrate."""
    import dataclasses as dc
    cfg = Config() if form == "sampled" else continuous_form()
    cfg = dc.replace(cfg, controller=dc.replace(cfg.controller, detector="residual"))
    d, h = build_closed_loop(cfg, goal=(1.0, 0.0, 3.0), log=False,
                             failures=[RotorFailure((1, 3), 0.5)])
    leaves = [s for s in d.GetSystems() if s.get_name() != "measurement_filter"]
    with_state = {s.get_name() for s in leaves if s.num_continuous_states() > 0}
    assert {s.get_name() for s in leaves if _python_derivatives(s)} == with_state
    if form == "continuous":
        assert {"plant", "position_controller", "attitude_lost_1_3"} <= with_state
    else:
        assert with_state == {"plant"}
    from rotorloss_drake.run import start_simulator
    from rotorloss_drake.simulate import start_state
    sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), ()))
    sim.AdvanceTo(3.0)
    att = d.GetSubsystemByName("attitude_lost_1_3")
    assert np.any(att.integral(att.GetMyContextFromRoot(sim.get_context())) != 0.0)


def test_the_measured_state_is_computed_twice_per_sample_not_per_stage(monkeypatch):
    """MeasuredState reads only its held inputs, so Drake computes it twice
    per 500 Hz sample - for the sample's updates (the detector, the chain),
    and once more after them, when the held inputs have changed, for the
    velocity filter's integration - not again at each integrator stage (3
    per sample before its prerequisites were declared)."""
    import dataclasses as dc

    from rotorloss_drake.run import start_simulator
    from rotorloss_drake.sensors.measurement import MeasuredState
    from rotorloss_drake.sensors.params import SensorParams
    from rotorloss_drake.simulate import start_state
    calls = []
    calc = MeasuredState._calc
    monkeypatch.setattr(MeasuredState, "_calc",
                        lambda self, c, o: (calls.append(c.get_time()), calc(self, c, o)))
    cfg = Config()
    cfg = dc.replace(cfg, controller=dc.replace(cfg.controller, detector="residual"),
                     sensors=SensorParams(enabled=True, seed=3))
    d, h = build_closed_loop(cfg, goal=(1.0, 0.0, 3.0), log=False,
                             failures=[RotorFailure((4,), 0.3)])
    sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), ()))
    sim.Initialize()
    n0 = len(calls)
    sim.AdvanceTo(0.5)
    samples = int(round(0.5 * cfg.controller.rate_hz))
    assert 2 * samples <= len(calls) - n0 <= 2 * samples + 2
