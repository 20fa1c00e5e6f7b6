"""The fused flight controller (simulation.fused_controller) flies the
separate systems' flight: the same law functions on the same values."""

import dataclasses as dc

import numpy as np
import pytest

from rotorloss_drake.builders import WaypointOptions, build_closed_loop
from rotorloss_drake.config import Config, ConfigError, continuous_form, load_config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight


def _both(mutate=None, **kw):
    out = []
    for fused in (False, True):
        c = Config()
        if mutate is not None:
            mutate(c)
        c.simulation.fused_controller = fused
        out.append(simulate_flight(c, start=(0.0, 0.0, 3.0), **kw))
    return out


def _same(a, b):
    assert a.x.shape == b.x.shape and a.saturation.shape == b.saturation.shape
    assert np.array_equal(a.x, b.x)  # bit for bit: the same arithmetic in the same order
    assert np.array_equal(a.saturation, b.saturation)
    assert a.metrics.keys() == b.metrics.keys()
    for k, v in a.metrics.items():
        if k != "wall_time_s" and not k.startswith("realtime"):
            assert b.metrics[k] == v or (v != v and b.metrics[k] != b.metrics[k]), k


@pytest.mark.parametrize("kw", [
    dict(goal=(1.5, -1.0, 3.0), initial_failed=(4,), duration=4.0),
    # An in-flight loss: the jerk limit before it, the spin-up and lambda ramp after.
    dict(goal=(2.0, 1.0, 3.0), failures=[RotorFailure([2], 2.0)], duration=5.0),
    # Two opposing rotors, then three: hover and land.
    dict(goal=(1.0, 1.0, 3.0), failures=[RotorFailure([1, 3], 1.0), RotorFailure([2], 3.0)],
         duration=5.0),
    # Two opposing lost long ago: the attitude loop's integral action.
    dict(goal=(1.0, 0.5, 3.0), initial_failed=(2, 4), duration=4.0),
    # The oracle's rule inside the fused system: a dip that recovers before
    # the delay (nothing pending after it, nothing decided), then a partial
    # loss above h* (reported as it is, no switch) and a full one.
    dict(goal=(1.0, 0.0, 3.0), failures=[RotorFailure([1], 0.5, 0.2), RotorFailure([1], 0.55, 1.0),
                                         RotorFailure([1], 1.0, 0.9), RotorFailure([1], 2.0, 0.0)],
         duration=4.0),
], ids=["rotor4", "in_flight_2", "two_then_three", "two_opposing_integral", "dip_partial_loss"])
def test_the_fused_controller_flies_the_separate_systems_flight(kw):
    _same(*_both(**kw))


def test_with_integral_action_on_a_heavier_vehicle_and_a_route():
    """A heavier plant (the position integral winds up), a route of three
    waypoints (new set-points restart it) and a loss on the way."""
    cfg = Config()
    plant = dc.replace(cfg.vehicle, mass=cfg.vehicle.mass * 1.1)
    route = WaypointOptions(waypoints=np.array([[0, 0, 3], [1.5, 0, 3], [1.5, 1.5, 3.0]]),
                            hold_on_failure=True)
    a, b = _both(goal=(0.0, 0.0, 3.0), failures=[RotorFailure([3], 3.0)], duration=6.0,
                 plant_vehicle=plant, route=route)
    _same(a, b)
    assert np.max(np.abs(a.x[0])) > 0.5  # it flew the route


def test_with_the_residual_detector_on_noisy_sensors():
    def residual(c):
        c.controller.detector = "residual"
        c.sensors.enabled = True
    _same(*_both(residual, goal=(1.0, 0.0, 3.0), failures=[RotorFailure([4], 1.0)],
                 duration=4.0))


def test_the_fused_diagram_has_one_controller_system():
    c = Config()
    c.simulation.fused_controller = True
    d, h = build_closed_loop(c, initial_failed=(4,))
    names = {s.get_name() for s in d.GetSystems()}
    assert d.get_name() == "rotorloss_closed_loop"
    assert {"flight_controller", "flight_controller_inputs"} <= names and h.fused is h.switch
    assert not names & {"position_controller", "controller_switch", "command_hold",
                        "attitude_lost_4", "mixer_lost_4", "failure_detector"}
    assert h.detector is h.fused  # the oracle's rule runs in its update
    for port in ("detected_health", "switch_time", "estimated_health", "decision_record"):
        assert h.detector.HasOutputPort(port)
    with pytest.raises(RuntimeError, match=r"no controller for lost rotors \(1,\)"):
        ctx = d.CreateDefaultContext()
        h.detector.set_detected(h.detector.GetMyContextFromRoot(ctx), [0.0, 1, 1, 1])
        h.fused.active_case(h.fused.GetMyContextFromRoot(ctx))


def test_the_residual_detector_stays_a_system_beside_the_fused_one():
    c = Config()
    c.simulation.fused_controller = True
    c.controller.detector = "residual"
    d, h = build_closed_loop(c, failures=[RotorFailure([4], 1.0)])
    assert "failure_detector" in {s.get_name() for s in d.GetSystems()}
    assert h.detector is not h.fused
    ctx = d.CreateDefaultContext()
    with pytest.raises(RuntimeError, match="built without oracle"):
        h.fused.set_detected(h.fused.GetMyContextFromRoot(ctx), [1.0, 1, 1, 0])


def _reused(fused: bool):
    """Two flights on one context, as planners and missions reuse it: a loss
    in the first, the second started from four rotors detected again."""
    from rotorloss_drake.builders import set_initial_conditions
    from rotorloss_drake.run import start_simulator
    from rotorloss_drake.simulate import start_state
    c = Config()
    c.simulation.fused_controller = fused
    d, h = build_closed_loop(c, goal=(1.0, 0.0, 3.0), failures=[RotorFailure([2], 1.0)], log=False)
    x0 = start_state(c, (0.0, 0.0, 3.0))
    sim, _ = start_simulator(c, d, h, x0)
    ctx = sim.get_mutable_context()
    out = []
    for _ in range(2):
        ctx.SetTime(0.0)
        h.detector.set_detected(h.detector.GetMyContextFromRoot(ctx), np.ones(4))
        set_initial_conditions(d, h, ctx, x0)
        sim.Initialize()
        sim.AdvanceTo(2.0)
        dctx = h.detector.GetMyContextFromRoot(ctx)
        out.append((h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector(),
                    h.detector.GetOutputPort("detected_health").Eval(dctx).copy(),
                    h.detector.GetOutputPort("switch_time").Eval(dctx).copy()))
    return out


def test_a_reused_context_flies_as_the_separate_systems_do():
    sep, fus = _reused(False), _reused(True)
    for (xa, ha, sa), (xb, hb, sb) in zip(sep, fus):
        assert np.array_equal(xa, xb) and np.array_equal(ha, hb) and np.array_equal(sa, sb)
    assert fus[1][1].tolist() == [1.0, 0.0, 1.0, 1.0]  # decided again in the second flight
    assert np.array_equal(fus[0][0], fus[1][0])


def test_the_fused_controller_is_sampled_only(tmp_path):
    c = continuous_form()
    assert c.simulation.fused_controller is False
    c.simulation.fused_controller = True
    with pytest.raises(ValueError, match="rate_hz"):
        c.validate()
    f = tmp_path / "c.yaml"
    f.write_text("simulation:\n  fused_controller: 2\n")
    with pytest.raises(ConfigError, match="fused_controller"):
        load_config(f)


def _compiled(c):
    c.simulation.fused_controller = True
    c.simulation.compiled_controller = True


@pytest.mark.parametrize("kw", [
    # Four rotors (jerk limit, heading, position integral on a heavier plant,
    # a route), the spin-up and ramp of a loss, then its final point.
    dict(failures=[RotorFailure([3], 3.0)], duration=8.0, heavy=True),
    # Two opposing lost long ago: rate-scheduled points, attitude integral action.
    dict(initial_failed=(2, 4), duration=5.0),
], ids=["route_in_flight_3", "two_opposing"])
def test_the_compiled_sample_flies_the_python_flight_to_round_off(kw):
    kw = dict(kw)
    if kw.pop("heavy", False):
        cfg = Config()
        kw["plant_vehicle"] = dc.replace(cfg.vehicle, mass=cfg.vehicle.mass * 1.1)
        kw["route"] = WaypointOptions(waypoints=np.array([[0, 0, 3], [1.5, 0, 3],
                                                          [1.5, 1.5, 3.0]]))
        kw["goal"] = (0.0, 0.0, 3.0)
    else:
        kw["goal"] = (1.0, 0.5, 3.0)
    c = Config()
    a = simulate_flight(c, start=(0.0, 0.0, 3.0), **kw)
    _compiled(c)
    b = simulate_flight(c, start=(0.0, 0.0, 3.0), **kw)
    assert a.x.shape == b.x.shape
    assert np.max(np.abs(a.x - b.x)) < 1e-9  # numba reorders a few operations
    assert np.max(np.abs(a.x[0:3, -1] - a.x[0:3, 0])) > 0.4  # it flew somewhere
    assert np.array_equal(a.saturation, b.saturation)


def test_the_compiled_controller_needs_the_fused_one():
    c = Config()
    c.simulation.compiled_controller = True
    with pytest.raises(ValueError, match="needs simulation.fused_controller"):
        c.validate()


def test_the_compiled_sample_is_cached_by_every_file_it_compiles():
    """The machine code's cache key covers the file of every function numba
    compiles into the sample (an edit of any of them compiles anew)."""
    import inspect
    from pathlib import Path

    from rotorloss_drake.control import chain, columns, compiled_chain
    root = Path(compiled_chain.__file__).resolve().parent.parent
    keyed = {(root / name).resolve() for name in compiled_chain.SOURCES}
    used = list(compiled_chain.jitable_functions()) + list(columns.FLOAT.values()) + [
        chain.chain_sample, compiled_chain.kernel]
    for f in used:
        assert Path(inspect.getfile(inspect.unwrap(f))).resolve() in keyed, f.__qualname__
    assert len(compiled_chain.source_key()) == 24


def test_the_fast_and_fused_example_configs_turn_on_what_they_say():
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    s = load_config(root / "examples" / "configs" / "fast.yaml").simulation
    assert s.fused_controller and s.compiled_controller and s.compiled_plant
    s = load_config(root / "examples" / "configs" / "fused.yaml").simulation
    assert s.fused_controller and not (s.compiled_controller or s.compiled_plant)
