"""Mixer saturation is reported; the detector switches after its delay."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Integrator

from rotorloss_drake.control.detector import FailureDetector
from rotorloss_drake.control.mixer import Mixer
from rotorloss_drake.failure import FailureSchedule, RotorFailure
from rotorloss_drake.failure_cases import FailureCase
from rotorloss_drake.params import VehicleParams


def test_mixer_clips_and_reports():
    vp = VehicleParams()
    M, c, _ = FailureCase.of([4]).input_map()
    mixer = Mixer(M, c, vp)
    ctx = mixer.CreateDefaultContext()
    mixer.GetInputPort("detected_health").FixValue(ctx, [1.0, 1.0, 1.0, 0.0])
    mixer.GetInputPort("reduced_command").FixValue(ctx, [0.0, 3.0, 4.0])  # f2 = 4 - 3 = 1 N
    speeds = mixer.GetOutputPort("rotor_speed_command").Eval(ctx)
    np.testing.assert_allclose(speeds, np.sqrt(np.array([1.5, 1.0, 1.5, 0.0]) / vp.k_thrust))
    assert not mixer.GetOutputPort("saturation").Eval(ctx).any()
    # Ask for f2 < 0 and f3 above the limit (k 1000^2 = 6.41 N).
    mixer.GetInputPort("reduced_command").FixValue(ctx, [6.0, 8.0, 4.0])
    speeds = mixer.GetOutputPort("rotor_speed_command").Eval(ctx)
    sat = mixer.GetOutputPort("saturation").Eval(ctx)
    assert speeds[1] == 0.0 and speeds[2] == vp.max_rotor_speed and speeds[3] == 0.0
    np.testing.assert_array_equal(sat, [0.0, 1.0, 1.0, 0.0])


def test_mixer_allocates_over_the_detected_effectiveness():
    """A weak rotor (h = 0.5) is asked for its thrust over h: sqrt(2) faster,
    and saturation is judged on what it must really make."""
    vp = VehicleParams()
    M, c, _ = FailureCase.of([4]).input_map()
    mixer = Mixer(M, c, vp)
    ctx = mixer.CreateDefaultContext()
    mixer.GetInputPort("reduced_command").FixValue(ctx, [0.0, 3.0, 4.0])
    mixer.GetInputPort("detected_health").FixValue(ctx, [1.0, 0.5, 1.0, 0.0])
    speeds = mixer.GetOutputPort("rotor_speed_command").Eval(ctx)
    np.testing.assert_allclose(speeds, np.sqrt(np.array([1.5, 2.0, 1.5, 0.0]) / vp.k_thrust))
    mixer.GetInputPort("reduced_command").FixValue(ctx, [0.0, 3.0, 6.5])  # f2 = 3.5 N / 0.5
    assert mixer.GetOutputPort("saturation").Eval(ctx)[1] == 1.0


def test_detector_reports_after_the_delay():
    b = DiagramBuilder()
    sched = b.AddNamedSystem("s", FailureSchedule([RotorFailure([2], 1.0)]))
    det = b.AddNamedSystem("d", FailureDetector(0.1))
    b.Connect(sched.GetOutputPort("rotor_health"), det.GetInputPort("rotor_health"))
    # A continuous state makes the integrator take steps (as the plant does).
    integ = b.AddNamedSystem("i", Integrator(1))
    src = b.AddNamedSystem("c", ConstantVectorSource([1.0]))
    b.Connect(src.get_output_port(), integ.get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    dctx = det.GetMyContextFromRoot(ctx)
    # Steps of at most 1 ms: detection within 1 ms of t_fail + delay.
    sim.get_mutable_integrator().set_maximum_step_size(1e-3)
    sim.Initialize()
    sim.AdvanceTo(1.05)
    np.testing.assert_array_equal(det.GetOutputPort("detected_health").Eval(dctx), np.ones(4))
    sim.AdvanceTo(1.2)
    np.testing.assert_array_equal(det.GetOutputPort("detected_health").Eval(dctx), [1, 0, 1, 1])
    t_sw = det.GetOutputPort("switch_time").Eval(dctx)[0]
    assert 1.1 - 1e-9 <= t_sw <= 1.102


def test_hold_point_retreats_from_the_nearest_pillar():
    from rotorloss_drake.control.waypoints import WaypointFollower
    wf = WaypointFollower([[0.0, 0.0, 3.0]], 0.1, pillars=[[5.0, 5.0, 1.0]], hold_clearance=1.2)
    p = np.array([5.0, 6.3, 3.0])  # 0.3 m from the pillar's surface
    h = wf.hold_point(p)
    assert np.hypot(h[0] - 5.0, h[1] - 5.0) - 1.0 >= 1.2 - 1e-9  # clear by hold_clearance
    assert np.linalg.norm(h[0:2] - p[0:2]) <= 1.0 + 1e-9 and h[2] == p[2]
    assert h[1] > p[1]  # away from the pillar
    far = np.array([0.0, 0.0, 3.0])
    np.testing.assert_allclose(wf.hold_point(far), far)  # already clear: stays
    free = WaypointFollower([[0.0, 0.0, 3.0]], 0.1)
    np.testing.assert_allclose(free.hold_point(p), p)
