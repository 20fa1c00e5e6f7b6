"""Builders: the closed-loop diagram (plant, failures, detector, controllers)."""

import dataclasses as dc
from typing import Dict, List, Optional, Sequence

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    FirstOrderLowPassFilter,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
    ZeroOrderHold,
)

from . import dynamics
from .batch.attitude import BatchedAttitudeController
from .batch.mixer import BatchedMixer
from .batch.plant import BatchedQuadrotor
from .batch.position import BatchedPositionController
from .config import Config
from .control.attitude_controller import ReducedAttitudeController
from .control.design import CaseDesign, design_case
from .control.detector import FailureDetector
from .control.fdi import ResidualDetector, h_star
from .control.fused_controller import INPUTS as FUSED_INPUTS
from .control.fused_controller import ORACLE_INPUTS as FUSED_ORACLE_INPUTS
from .control.fused_controller import FusedController
from .control.mixer import Mixer
from .control.position_controller import PositionController
from .control.setpoint import PositionSetpoint
from .control.switch import ControllerSwitch
from .control.waypoints import WaypointFollower
from .failure import FailureSchedule, RotorFailure
from .failure_cases import FailureCase, controllable_lost_sets, port_label
from .params import VehicleParams
from .plant import RotorLossQuadrotor
from .sensors.attitude_filter import AttitudeFilter
from .sensors.measurement import add_sensors, seed_sensors


@dc.dataclass
class ClosedLoopHandles:
    """Handles to the parts of a closed-loop diagram."""

    plant: RotorLossQuadrotor
    failure_schedule: FailureSchedule
    # FailureDetector, ResidualDetector, or (fused_controller with the oracle)
    # the FusedController, which runs the oracle's rule and has its ports.
    detector: FailureDetector
    setpoint: object  # PositionSetpoint or WaypointFollower
    position_controller: PositionController
    switch: ControllerSwitch
    measurement_filter: FirstOrderLowPassFilter
    attitude_controllers: Dict[tuple, ReducedAttitudeController]
    mixers: Dict[tuple, Mixer]
    designs: Dict[tuple, CaseDesign]
    state_log: Optional[object] = None
    saturation_log: Optional[object] = None
    command_log: Optional[object] = None
    initial_failed: tuple = ()
    visualizer: Optional[object] = None
    # The sampled-data controller's zero-order holds (None when continuous).
    command_hold: Optional[ZeroOrderHold] = None
    saturation_hold: Optional[ZeroOrderHold] = None
    # With sensors.enabled: the measured state the controllers read, and
    # its (noise source, sample hold) pairs.
    measured_state: Optional[object] = None
    sensor_sources: tuple = ()
    # (log=True) the detector's decided and estimated health.
    detection_log: Optional[object] = None
    estimate_log: Optional[object] = None
    # The residual detector's noiseless sample holds (state, specific force),
    # without sensors; and the attitude filter, with sensors.attitude_filter.
    detector_holds: tuple = ()
    attitude_filter: Optional[object] = None
    # With simulation.fused_controller: the one system that stands for the
    # position controller, the attitude controllers and mixers, the switch
    # and the command's and saturation's holds (``switch`` is it too, and
    # ``position_controller``, ``attitude_controllers``, ``mixers`` empty).
    fused: Optional[FusedController] = None

    # The loop's integral action, in either form of the diagram (``context``
    # the root context).

    def has_attitude_integral(self, failed) -> bool:
        return self.designs[tuple(failed)].final.K_i.shape[1] > 0

    def attitude_integral(self, context, failed) -> np.ndarray:
        """The attitude integral action (k) of the case ``failed``."""
        if self.fused is not None:
            return self.fused.attitude_integral(self.fused.GetMyContextFromRoot(context), failed)
        a = self.attitude_controllers[tuple(failed)]
        return a.integral(a.GetMyContextFromRoot(context)).copy() if a.has_integral \
            else np.zeros(0)

    def set_attitude_integral(self, context, failed, z) -> None:
        if self.fused is not None:
            self.fused.set_attitude_integral(self.fused.GetMyContextFromRoot(context), failed, z)
        else:
            a = self.attitude_controllers[tuple(failed)]
            a.reset_integral(a.GetMyContextFromRoot(context), list(z))

    @property
    def has_position_integral(self) -> bool:
        return (self.fused or self.position_controller).has_integral

    def position_integral(self, context) -> np.ndarray:
        """The position loop's integrated errors (3) [m s]."""
        pc = self.fused or self.position_controller
        return np.array(pc.integral(pc.GetMyContextFromRoot(context)))

    def set_position_integral(self, context, z, setpoint=None) -> None:
        """Set the position integral (3) [m s] belonging to ``setpoint`` (3) [m]."""
        if self.fused is not None:
            self.fused.set_position_integral(self.fused.GetMyContextFromRoot(context), z,
                                             setpoint)
        else:
            pc = self.position_controller
            pc.reset_integral(pc.GetMyContextFromRoot(context), z, setpoint=setpoint)


def reachable_cases(failures: Sequence[RotorFailure], initial: Sequence[int] = (),
                    hstar: float = 0.0) -> List[tuple]:
    """The lost-rotor sets the flight passes through, starting from
    ``initial``: a rotor whose health falls below ``hstar`` (h*) is lost."""
    lost = set(initial)
    out = [tuple(sorted(lost))]
    for f in sorted(failures, key=lambda f: f.time):
        if f.health <= 0.0 or f.health < hstar:
            lost |= set(f.rotors)
            FailureCase.of(sorted(lost))  # validates (e.g. all four lost)
            if tuple(sorted(lost)) not in out:
                out.append(tuple(sorted(lost)))
    return out


def _measurement_filter(time_constant: float):
    """A named sub-diagram: state (17) -> low-passed p_W, v_W (6).

    Drake's C++ MatrixGain and FirstOrderLowPassFilter inside, with named
    exported ports (their own are the anonymous u0 / y0).
    """
    b = DiagramBuilder()
    select = np.zeros((6, 17))
    select[:, :6] = np.eye(6)
    pv = b.AddNamedSystem("position_velocity_selector", MatrixGain(select))
    filt = b.AddNamedSystem("low_pass", FirstOrderLowPassFilter(time_constant, 6))
    b.Connect(pv.get_output_port(0), filt.get_input_port())
    b.ExportInput(pv.get_input_port(), "state")
    b.ExportOutput(filt.get_output_port(), "position_velocity")
    d = b.Build()
    d.set_name("measurement_filter")
    return d, filt


@dc.dataclass
class WaypointOptions:
    """A route for the closed loop: a WaypointFollower replaces the fixed
    set-point (see :class:`rotorloss_drake.control.waypoints.WaypointFollower`)."""

    waypoints: np.ndarray  # (N, 3) positions [m]
    # The next waypoint once within this distance [m] ...
    radius: float = 0.3
    # ... with a filtered speed below this [m/s] (inf: pass through).
    speed: float = np.inf
    # Freeze the set-point where the vehicle is when a failure is detected.
    hold_on_failure: bool = False
    # The hold point retreats from these pillars ([x, y, r] rows), boxes (the
    # world's box mappings) and walls ([x_min, x_max, y_min, y_max]) up to
    # this clearance [m].
    hold_pillars: Optional[object] = None
    hold_boxes: Optional[object] = None
    hold_walls: Optional[object] = None
    hold_clearance: float = 0.0
    # Four-rotor heading = leg heading + this [rad]; None: the fixed heading.
    track_yaw_offset: Optional[float] = None
    # Leave waypoint i no earlier than release[i] [s] (a planned wait; None: none).
    release: Optional[object] = None


def build_closed_loop(config: Config, *, failures: Sequence[RotorFailure] = (),
                      initial_failed: Sequence[int] = (), goal=(0.0, 0.0, 3.0),
                      extra_cases: Sequence[Sequence[int]] = (), log=True,
                      meshcat=None, name: str = "rotorloss_closed_loop",
                      route: Optional[WaypointOptions] = None,
                      plant_vehicle: Optional[VehicleParams] = None,
                      command_inputs: bool = False):
    """Plant + failure schedule + detector + per-case controllers + switch.

    Args:
      failures: rotor failures during the flight (time, rotors).
      initial_failed: rotors already lost (and detected) at the start.
      goal: initial position setpoint p_W [m].
      extra_cases: further lost-rotor sets to build controllers for.
      log: True: loggers of the plant state, command and saturation;
        "state": of the plant state only (what planning and missions read);
        False: none.  They publish every ``simulation.log_period`` s (0:
        every integrator step).
      meshcat: a pydrake Meshcat to draw the vehicle in while simulating
        (a QuadrotorVisualizer named "visualizer"); None: no visualisation.
      route: if given, a WaypointFollower on its waypoints replaces the
        fixed set-point (see :class:`WaypointOptions`).
      plant_vehicle: the vehicle the plant simulates, when it differs from
        ``config.vehicle`` that the controllers are designed for (model
        uncertainty: a heavier vehicle, a weaker propeller); None: the same.
      command_inputs: True: the diagram has two input ports for a loop that
        drives the flight from outside (the live view): ``health_command``
        (4, in [0, 1]; the plant's health is the minimum of the schedule's
        and this) and ``position_command`` (3, the set-point p_W [m]).  Left
        without a value they change nothing.  Lost-rotor sets they may reach
        need controllers: list them in ``extra_cases``.  Not with ``route``.
    Returns:
      (diagram, ClosedLoopHandles).  Raises ValueError naming any failure set
      that has no controller (all four rotors).

    With ``controller.rate_hz`` > 0 the flight controller is sampled: a
    zero-order hold ("command_hold", Drake's C++ ZeroOrderHold) between the
    switch and the plant samples the whole chain (position controller,
    attitude controller, mixer, switch) every period and holds the
    rotor-speed command; the detector, waypoint follower and integral
    action update at the same instants.  Only the plant, its motors and
    the measurement filter are integrated.
    """
    vp, controller = config.vehicle, config.controller
    hstar = h_star(vp, controller.fdi.effectiveness_margin)
    cases = reachable_cases(failures, initial_failed, hstar)
    if controller.detector == "residual":  # it may decide any set: a controller for each
        extra_cases = list(extra_cases) + list(controllable_lost_sets())
    for c in extra_cases:
        c = FailureCase.of(c).failed
        if c not in cases:
            cases.append(c)
    designs = {}
    for c in cases:
        try:
            designs[c] = design_case(c, vp, controller)
        except ValueError as e:
            raise ValueError(f"the flight reaches lost rotors {list(c)}: {e}") from None

    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", RotorLossQuadrotor(
        plant_vehicle or vp, compiled=config.simulation.compiled_plant))
    all_failures = list(failures)
    if initial_failed:
        all_failures.insert(0, RotorFailure(rotors=list(initial_failed), time=0.0))
    if command_inputs and route is not None:
        raise ValueError("command_inputs drive a fixed set-point: not with a route "
                         "(the waypoint follower makes its own set-point)")
    schedule = b.AddNamedSystem("failure_schedule",
                                FailureSchedule(all_failures, command_input=command_inputs))
    period = controller.period
    fused = config.simulation.fused_controller
    # The fused controller runs the oracle's rule in its own update (one
    # Python crossing per sample fewer); the residual detector stays a system.
    fused_oracle = fused and controller.detector != "residual"
    if controller.detector == "residual":
        det_period = period if period > 0 else 1.0 / config.sensors.imu_rate_hz
        detector = b.AddNamedSystem("failure_detector", ResidualDetector(
            vp, config.sensors, controller.fdi, det_period, allowed_sets=set(designs) - {()}))
    elif not fused_oracle:
        detector = b.AddNamedSystem("failure_detector",
                                    FailureDetector(controller.detection_delay, period, hstar))
    if route is None:
        setpoint = b.AddNamedSystem("position_setpoint", PositionSetpoint(
            goal, controller.yaw_desired, command_input=command_inputs))
    else:
        h0 = FailureCase(tuple(sorted(initial_failed))).health
        r = route
        setpoint = b.AddNamedSystem("waypoint_follower", WaypointFollower(
            r.waypoints, r.radius, r.speed, r.hold_on_failure, h0, r.hold_pillars,
            r.hold_clearance, yaw_desired=controller.yaw_desired,
            track_yaw_offset=r.track_yaw_offset,
            walls=r.hold_walls, period=period, boxes=r.hold_boxes, release=r.release))
    margin = controller.position.min_thrust_margin
    feasible = {c: d.thrust_margin >= margin for c, d in designs.items()}
    if fused:
        if not period > 0:
            raise ValueError("simulation.fused_controller needs the sampled controller "
                             f"(controller.rate_hz > 0, not {controller.rate_hz!r})")
        posctl = switch = b.AddNamedSystem("flight_controller", FusedController(
            vp, controller, designs, feasible,
            compiled=config.simulation.compiled_controller,
            oracle=(controller.detection_delay, hstar) if fused_oracle else None))
        if fused_oracle:
            detector = switch
    else:
        posctl = b.AddNamedSystem("position_controller", PositionController(
            vp, controller.position, feasible, period))
        switch = b.AddNamedSystem("controller_switch", ControllerSwitch(list(designs)))

    b.Connect(schedule.GetOutputPort("rotor_health"), plant.get_rotor_health_input_port())
    # What the controllers read: the true state, or the sensors' measurement.
    sensed, sensor_sources = plant.get_state_output_port(), ()
    measured = att_filter = None
    detector_holds = ()
    if config.sensors.enabled:
        measured, sensor_sources = add_sensors(b, plant.get_state_output_port(), config.sensors,
                                               plant.get_specific_force_output_port())
        sensed = measured.GetOutputPort("measured_state")
        if config.sensors.attitude_filter:
            sp = config.sensors
            att_filter = b.AddNamedSystem("attitude_filter", AttitudeFilter(
                1.0 / sp.imu_rate_hz, sp.attitude_filter_gain, sp.attitude_filter_bias_gain,
                1.0 / sp.mocap_rate_hz))
            b.Connect(sensed, att_filter.GetInputPort("measured_state"))
            sensed = att_filter.GetOutputPort("filtered_state")
    if controller.detector == "residual":
        if measured is not None:
            imu = measured.GetOutputPort("measured_state")
            force = measured.GetOutputPort("specific_force")
        else:  # noiseless measurements, sampled as the sensors would be
            hs = b.AddNamedSystem("imu_sample", ZeroOrderHold(det_period, 17))
            hf = b.AddNamedSystem("accel_sample", ZeroOrderHold(det_period, 3))
            b.Connect(plant.get_state_output_port(), hs.get_input_port())
            b.Connect(plant.get_specific_force_output_port(), hf.get_input_port())
            imu, force = hs.get_output_port(), hf.get_output_port()
            detector_holds = (hs, hf)
        b.Connect(imu, detector.GetInputPort("measured_state"))
        b.Connect(force, detector.GetInputPort("specific_force"))
    elif not fused_oracle:
        b.Connect(schedule.GetOutputPort("rotor_health"), detector.GetInputPort("rotor_health"))
    meas, filt = _measurement_filter(controller.position.velocity_filter_time_constant)
    b.AddSystem(meas)
    b.Connect(sensed, meas.GetInputPort("state"))
    if not fused:
        b.Connect(meas.GetOutputPort("position_velocity"),
                  posctl.GetInputPort("position_velocity"))
    if route is not None:
        b.Connect(meas.GetOutputPort("position_velocity"),
                  setpoint.GetInputPort("position_velocity"))
        b.Connect(detector.GetOutputPort("detected_health"),
                  setpoint.GetInputPort("detected_health"))
    if not fused:
        b.Connect(setpoint.GetOutputPort("position_desired"),
                  posctl.GetInputPort("position_desired"))
        b.Connect(detector.GetOutputPort("detected_health"),
                  posctl.GetInputPort("detected_health"))
    att, mix = {}, {}
    if fused:  # its inputs gathered by a C++ Multiplexer: one evaluation per sample
        layout = FUSED_ORACLE_INPUTS if fused_oracle else FUSED_INPUTS
        mux = b.AddNamedSystem("flight_controller_inputs",
                               Multiplexer([n for _, n in layout]))
        ports = {"state": sensed,
                 "position_velocity": meas.GetOutputPort("position_velocity"),
                 "position_desired": setpoint.GetOutputPort("position_desired"),
                 "yaw_desired": setpoint.GetOutputPort("yaw_desired"),
                 "rotor_health": schedule.GetOutputPort("rotor_health"),
                 "detected_health": detector.GetOutputPort("detected_health"),
                 "switch_time": detector.GetOutputPort("switch_time")}
        for j, (port_name, _) in enumerate(layout):
            b.Connect(ports[port_name], mux.get_input_port(j))
        b.Connect(mux.get_output_port(0), switch.GetInputPort("inputs"))
    else:
        b.Connect(detector.GetOutputPort("detected_health"), switch.GetInputPort("detected_health"))
    for c, d in (() if fused else designs.items()):
        label = port_label(c)
        a = b.AddNamedSystem(f"attitude_{label}",
                             ReducedAttitudeController(d, controller.transition, period))
        m = b.AddNamedSystem(f"mixer_{label}", Mixer(d.M, d.c, vp))
        b.Connect(sensed, a.GetInputPort("state"))
        b.Connect(posctl.GetOutputPort("force_desired"), a.GetInputPort("force_desired"))
        b.Connect(detector.GetOutputPort("switch_time"), a.GetInputPort("switch_time"))
        if a.HasInputPort("yaw_desired"):
            b.Connect(setpoint.GetOutputPort("yaw_desired"), a.GetInputPort("yaw_desired"))
        if a.has_integral:
            b.Connect(detector.GetOutputPort("detected_health"),
                      a.GetInputPort("detected_health"))
        b.Connect(a.GetOutputPort("reduced_command"), m.GetInputPort("reduced_command"))
        b.Connect(detector.GetOutputPort("detected_health"), m.GetInputPort("detected_health"))
        b.Connect(m.GetOutputPort("rotor_speed_command"),
                  switch.GetInputPort(f"rotor_speed_command_{label}"))
        b.Connect(m.GetOutputPort("saturation"), switch.GetInputPort(f"saturation_{label}"))
        att[c], mix[c] = a, m
    handles = ClosedLoopHandles(plant, schedule, detector, setpoint,
                                None if fused else posctl, switch, filt, att,
                                mix, designs, initial_failed=tuple(sorted(initial_failed)),
                                measured_state=measured, sensor_sources=tuple(sensor_sources),
                                detector_holds=detector_holds, attitude_filter=att_filter,
                                fused=switch if fused else None)
    command = switch.GetOutputPort("rotor_speed_command")
    saturation = switch.GetOutputPort("saturation")
    if fused:
        pass  # the command and the saturation are the fused system's held state
    elif posctl.has_integral:  # anti-windup: read by the integration alone
        b.Connect(saturation, posctl.GetInputPort("saturation"))
    if period > 0 and not fused:
        handles.command_hold = b.AddNamedSystem("command_hold", ZeroOrderHold(period, 4))
        b.Connect(command, handles.command_hold.get_input_port())
        command = handles.command_hold.get_output_port()
        if log is True:
            handles.saturation_hold = b.AddNamedSystem("saturation_hold",
                                                       ZeroOrderHold(period, 4))
            b.Connect(saturation, handles.saturation_hold.get_input_port())
            saturation = handles.saturation_hold.get_output_port()
    b.Connect(command, plant.get_rotor_speed_command_input_port())
    if controller.detector == "residual":
        b.Connect(command, detector.GetInputPort("rotor_speed_command"))

    lp = config.simulation.log_period

    def logger(port, name):
        sink = LogVectorOutput(port, b, publish_period=lp) if lp > 0 else \
            LogVectorOutput(port, b)
        sink.set_name(name)
        return sink
    if log:
        handles.state_log = logger(plant.get_state_output_port(), "state_log")
    if log is True:
        handles.saturation_log = logger(saturation, "saturation_log")
        handles.command_log = logger(command, "command_log")
        handles.detection_log = logger(detector.GetOutputPort("detected_health"),
                                       "detection_log")
        handles.estimate_log = logger(detector.GetOutputPort("estimated_health"),
                                      "estimate_log")
    if meshcat is not None:
        from .visualization import add_visualizer  # Meshcat is opt-in: see LAZY
        handles.visualizer = add_visualizer(b, plant, schedule.GetOutputPort("rotor_health"),
                                            meshcat, vp)
    if command_inputs:
        b.ExportInput(schedule.GetInputPort("health_command"), "health_command")
        b.ExportInput(setpoint.GetInputPort("position_command"), "position_command")
    diagram = b.Build()
    diagram.set_name(name)
    return diagram, handles


def set_initial_conditions(diagram, handles: ClosedLoopHandles, context, state, goal=None,
                           filt=None):
    """Write the plant state (17) and, optionally, the setpoint into ``context``.

    The position/velocity filter starts at the state's values and the
    controllers' integral action at zero.  If the
    flight starts with rotors already lost, the detector starts with
    them detected and the schedules complete (switch time long ago).
    """
    pc = handles.plant.GetMyContextFromRoot(context)
    state = np.asarray(state, dtype=float)
    pc.SetContinuousState(state)
    # The measurement filter starts at ``filt`` (6), or converged on the
    # initial position/velocity.
    handles.measurement_filter.set_initial_output_value(
        handles.measurement_filter.GetMyContextFromRoot(context),
        state[:6] if filt is None else np.asarray(filt, dtype=float))
    if goal is not None and isinstance(handles.setpoint, PositionSetpoint):
        handles.setpoint.set_position(handles.setpoint.GetMyContextFromRoot(context), goal)
    # Integral action starts from zero (also on every reuse of a context).
    for a in handles.attitude_controllers.values():
        if a.has_integral:
            a.reset_integral(a.GetMyContextFromRoot(context))
    # ... and so do the position loop's, its jerk limiter from a steady flight.
    if handles.fused is not None:
        handles.fused.reset(handles.fused.GetMyContextFromRoot(context))
    else:
        pc_ = handles.position_controller
        pcc = pc_.GetMyContextFromRoot(context)
        pc_.reset_integral(pcc)
        pc_.reset_jerk(pcc)
    dctx = handles.detector.GetMyContextFromRoot(context)
    if handles.initial_failed:
        h = FailureCase(handles.initial_failed).health
        handles.detector.set_detected(dctx, h)
    if hasattr(handles.detector, "set_initial_speeds"):
        handles.detector.set_initial_speeds(dctx, state[13:17])
        if not handles.initial_failed:
            handles.detector.set_detected(dctx, np.ones(4))
    force0 = None
    if handles.detector_holds or handles.measured_state is not None:
        # The accelerometer's first sample: the specific force in the initial state.
        health0 = FailureCase(handles.initial_failed).health.tolist()
        force0 = np.array(dynamics.specific_force(state.tolist(), health0,
                                                  handles.plant.vehicle))
    for hold, value in zip(handles.detector_holds, (state, force0)):
        hold.SetVectorState(hold.GetMyContextFromRoot(context), value)
    if handles.attitude_filter is not None:
        af = handles.attitude_filter
        af.reset(af.GetMyContextFromRoot(context), state[6:10])
    if handles.measured_state is not None:
        seed_sensors(context, handles.measured_state, handles.sensor_sources,
                     handles.measured_state.params, state, force0)
    # The holds start with what the controller computes in the initial state
    # (its first sample), not with zeros.
    if handles.fused is not None:
        handles.fused.prime(handles.fused.GetMyContextFromRoot(context))
    for hold, port in ((handles.command_hold, "rotor_speed_command"),
                       (handles.saturation_hold, "saturation")):
        if hold is not None:
            value = handles.switch.GetOutputPort(port).Eval(
                handles.switch.GetMyContextFromRoot(context))
            hold.SetVectorState(hold.GetMyContextFromRoot(context), value)


@dc.dataclass
class BatchedLoopHandles:
    """Handles to the parts of a batched closed loop (:func:`build_batched_loop`)."""

    plant: BatchedQuadrotor
    filter: FirstOrderLowPassFilter  # position/velocity (6 N) low-pass
    setpoint: ConstantVectorSource  # position set-points (3 N) [m]
    position: BatchedPositionController
    attitude: BatchedAttitudeController
    mixer: BatchedMixer
    hold: ZeroOrderHold  # the rotor-speed command's sample hold (4 N)
    state_log: object  # the plant state's logger (17 N)


def build_batched_loop(config: Config, failed=(), n: int = 1,
                       name: Optional[str] = None):
    """N closed loops of lost rotors ``failed``, already detected, in one
    diagram: the batched plant, the position-velocity low-pass, the position
    and attitude controllers and the mixer of the case, and the command's
    zero-order hold, each one system for all N vehicles (vectors
    component-major, :mod:`rotorloss_drake.batch`).  The same loop as
    :func:`build_closed_loop` with ``initial_failed=failed`` and
    ``log="state"``, less the failure schedule, detector and switch (the case
    is fixed).  The sampled-data controller only (``controller.rate_hz`` >
    0).  Returns (diagram, BatchedLoopHandles)."""
    failed = tuple(sorted(failed))
    n = int(n)
    vp, ctl = config.vehicle, config.controller
    design = design_case(failed, vp, ctl)
    health = FailureCase(failed).health
    period = ctl.period
    label = port_label(failed)
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", BatchedQuadrotor(
        vp, n, compiled=config.simulation.compiled_plant))
    hsrc = b.AddNamedSystem("rotor_health",
                            ConstantVectorSource(np.repeat(np.asarray(health, float), n)))
    # Component-major: the first 6 N entries are the positions and velocities.
    pv = b.AddNamedSystem("position_velocity_selector", Demultiplexer([6 * n, 11 * n]))
    filt = b.AddNamedSystem("low_pass", FirstOrderLowPassFilter(
        ctl.position.velocity_filter_time_constant, 6 * n))
    setpoint = b.AddNamedSystem("position_setpoint", ConstantVectorSource(np.zeros(3 * n)))
    feasible = design.thrust_margin >= ctl.position.min_thrust_margin
    position = b.AddNamedSystem("position_controller", BatchedPositionController(
        vp, ctl.position, n, failed, feasible, period))
    attitude = b.AddNamedSystem(f"attitude_{label}", BatchedAttitudeController(
        design, ctl.transition, n, period, FailureDetector.NEVER, ctl.yaw_desired))
    mixer = b.AddNamedSystem(f"mixer_{label}", BatchedMixer(design.M, design.c, vp, n, health))
    hold = b.AddNamedSystem("command_hold", ZeroOrderHold(period, 4 * n))
    state = plant.GetOutputPort("state")
    b.Connect(hsrc.get_output_port(), plant.GetInputPort("rotor_health"))
    b.Connect(state, pv.get_input_port())
    b.Connect(pv.get_output_port(0), filt.get_input_port())
    b.Connect(filt.get_output_port(), position.GetInputPort("position_velocity"))
    b.Connect(setpoint.get_output_port(), position.GetInputPort("position_desired"))
    b.Connect(state, attitude.GetInputPort("state"))
    b.Connect(position.GetOutputPort("force_desired"), attitude.GetInputPort("force_desired"))
    b.Connect(attitude.GetOutputPort("reduced_command"), mixer.GetInputPort("reduced_command"))
    if position.HasInputPort("saturation"):
        b.Connect(mixer.GetOutputPort("saturation"), position.GetInputPort("saturation"))
    b.Connect(mixer.GetOutputPort("rotor_speed_command"), hold.get_input_port())
    b.Connect(hold.get_output_port(), plant.GetInputPort("rotor_speed_command"))
    lp = config.simulation.log_period
    log = LogVectorOutput(state, b, publish_period=lp) if lp > 0 else LogVectorOutput(state, b)
    log.set_name("state_log")
    diagram = b.Build()
    diagram.set_name(name or f"fly_batch_{label}_{n}")
    return diagram, BatchedLoopHandles(plant, filt, setpoint, position, attitude, mixer, hold,
                                       log)
