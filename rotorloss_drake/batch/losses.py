"""N flights that each lose rotors in flight, in one diagram: the batched
twin of :func:`rotorloss_drake.simulate.simulate_flight` for a fixed
set-point (issue 23, docs/control.md "Batched flights").

Every vehicle of a batch loses the same rotors ``failed``, each at its own
time, and is told so by the oracle after its own delay; until then it flies
the four-rotor controller, then the controller of ``failed`` (spin-up,
lambda schedule, rate points, as the single diagram's).  The vehicles may
differ in mass, inertia and thrust coefficient (the plant) and in start
state, set-point and duration.  Each system is one for all N vehicles and
calls the same law functions as the single diagram's (:mod:`rotorloss_drake.batch`).

Scope (:func:`unsupported` says why a configuration cannot be batched):
the sampled-data controller, the oracle, no sensors, a fixed integrator
step, a lost propeller (health 0), one loss per flight.  What differs from
N single flights is the integrator's step boundaries: every vehicle's
failure time and end time split the step of all (the single diagram splits
only at its own), so a batch agrees with the single flights to the
integrator's local error, not to round-off (tests/unit/test_batch_losses.py).
"""

import copy
import dataclasses as dc
from typing import List, Optional, Sequence

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import (
    Demultiplexer,
    FirstOrderLowPassFilter,
    LogVectorOutput,
    ZeroOrderHold,
)

from ..config import Config
from ..control.design import design_case
from ..control.fdi import h_star
from ..failure_cases import FailureCase, port_label
from .attitude import BatchedAttitudeController
from .detector import BatchedOracleDetector
from .mixer import BatchedMixer
from .plant import BatchedQuadrotor
from .position import BatchedPositionController
from .schedule import BatchedFailureSchedule
from .setpoint import BatchedHoldSetpoint
from .switch import BatchedSwitch


@dc.dataclass
class LossHandles:
    """Handles to the parts of a batched loss diagram (:func:`build_batched_losses`)."""

    plant: BatchedQuadrotor
    schedule: BatchedFailureSchedule
    detector: BatchedOracleDetector
    filter: FirstOrderLowPassFilter
    setpoint: BatchedHoldSetpoint
    position: BatchedPositionController
    attitude: dict  # lost rotors (() four) -> BatchedAttitudeController
    mixer: dict  # lost rotors -> BatchedMixer
    switch: BatchedSwitch
    command_hold: ZeroOrderHold
    saturation_hold: ZeroOrderHold
    state_log: object
    saturation_log: object
    designs: dict  # lost rotors -> CaseDesign


@dc.dataclass
class LossFlight:
    """One vehicle's flight of a batch: what :func:`simulate_flight` records."""

    t: np.ndarray  # [s] (K,)
    x: np.ndarray  # plant state (17, K)
    saturation: np.ndarray  # the held saturation flags (4, K)
    crashed: bool
    detected_health: np.ndarray  # (4,) at the end
    estimated_health: np.ndarray  # (4,)
    switch_time: float  # [s] (FailureDetector.NEVER: none)
    decision_record: np.ndarray  # (6,), as FailureDetector's
    final_case: tuple  # the lost rotors the switch flies at the end


def unsupported(config: Config) -> Optional[str]:
    """Why flights of ``config`` cannot be batched (None: they can)."""
    ctl = config.controller
    if not ctl.period > 0:
        return "controller.rate_hz = 0 (the continuous controller)"
    if config.sensors.enabled:
        return "sensors.enabled (noisy measurements)"
    if ctl.detector != "oracle":
        return f"controller.detector = {ctl.detector} (a batch flies the oracle)"
    if config.simulation.simulator.use_error_control:
        return ("simulation.simulator.use_error_control (the step would be chosen for the "
                "whole batch)")
    return None


def build_batched_losses(config: Config, failed, times, delays, vehicles=None,
                         name: Optional[str] = None, hold_on_failure: bool = False,
                         yaw=None):
    """N closed loops (N = len(times)) that lose rotors ``failed`` (one set
    for all, or N sets, one per vehicle) at ``times`` [s] (inf: never), the
    oracle reporting it ``delays`` [s] later, flying the plants ``vehicles``
    (N VehicleParams; None: all the design vehicle).  The single diagram of
    :func:`builders.build_closed_loop` (``log=True``), each system batched:
    a fixed set-point, or with ``hold_on_failure`` one frozen where the loss
    is detected (a waypoint leg the vehicle does not leave); ``yaw`` [rad]:
    the four-rotor heading, (N,) (default ``controller.yaw_desired``).
    Returns (diagram, LossHandles)."""
    problem = unsupported(config)
    if problem:
        raise ValueError(f"a batched flight cannot fly this configuration: {problem}")
    times = np.asarray(times, float).reshape(-1)
    n = len(times)
    sets = per_vehicle_sets(failed, n)
    if any(not c for c in sets):
        raise ValueError("a batched loss flight needs rotors to lose: a failed set is empty")
    cases = [()] + sorted(set(sets))
    vp, ctl = config.vehicle, config.controller
    designs = {c: design_case(c, vp, ctl) for c in cases}
    margin = ctl.position.min_thrust_margin
    if designs[()].thrust_margin < margin:
        raise ValueError("the four-rotor design cannot hold position: nothing to batch")
    period = ctl.period
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", BatchedQuadrotor(
        vp, n, vehicles, compiled=config.simulation.compiled_plant))
    health = np.column_stack([np.asarray(FailureCase(c).health, float) for c in sets])
    schedule = b.AddNamedSystem("failure_schedule", BatchedFailureSchedule(times, health))
    detector = b.AddNamedSystem("failure_detector", BatchedOracleDetector(
        delays, period, h_star(vp, ctl.fdi.effectiveness_margin)))
    # Component-major: the first 6 N entries are the positions and velocities.
    pv = b.AddNamedSystem("position_velocity_selector", Demultiplexer([6 * n, 11 * n]))
    filt = b.AddNamedSystem("low_pass", FirstOrderLowPassFilter(
        ctl.position.velocity_filter_time_constant, 6 * n))
    setpoint = b.AddNamedSystem("position_setpoint",
                                BatchedHoldSetpoint(n, period, hold_on_failure))
    position = b.AddNamedSystem("position_controller", BatchedPositionController(
        vp, ctl.position, n, sets[0], designs[sets[0]].thrust_margin >= margin, period,
        switched=True, cases={c: designs[c].thrust_margin >= margin for c in cases if c}))
    switch = b.AddNamedSystem("controller_switch", BatchedSwitch(cases, n))
    state = plant.GetOutputPort("state")
    detected = detector.GetOutputPort("detected_health")
    b.Connect(schedule.get_output_port(), plant.GetInputPort("rotor_health"))
    b.Connect(schedule.get_output_port(), detector.GetInputPort("rotor_health"))
    b.Connect(state, pv.get_input_port())
    b.Connect(pv.get_output_port(0), filt.get_input_port())
    b.Connect(filt.get_output_port(), position.GetInputPort("position_velocity"))
    b.Connect(filt.get_output_port(), setpoint.GetInputPort("position_velocity"))
    b.Connect(detected, setpoint.GetInputPort("detected_health"))
    b.Connect(setpoint.get_output_port(), position.GetInputPort("position_desired"))
    b.Connect(detected, position.GetInputPort("detected_health"))
    b.Connect(detected, switch.GetInputPort("detected_health"))
    att, mix = {}, {}
    yaw = ctl.yaw_desired if yaw is None else np.asarray(yaw, float).reshape(n)
    for c, d in designs.items():
        label = port_label(c)
        a = b.AddNamedSystem(f"attitude_{label}", BatchedAttitudeController(
            d, ctl.transition, n, period, None, yaw))
        m = b.AddNamedSystem(f"mixer_{label}", BatchedMixer(d.M, d.c, vp, n, d.case.health))
        b.Connect(state, a.GetInputPort("state"))
        b.Connect(position.GetOutputPort("force_desired"), a.GetInputPort("force_desired"))
        b.Connect(detector.GetOutputPort("switch_time"), a.GetInputPort("switch_time"))
        if a.has_integral:
            b.Connect(detected, a.GetInputPort("detected_health"))
        b.Connect(a.GetOutputPort("reduced_command"), m.GetInputPort("reduced_command"))
        b.Connect(m.GetOutputPort("rotor_speed_command"),
                  switch.GetInputPort(f"rotor_speed_command_{label}"))
        b.Connect(m.GetOutputPort("saturation"), switch.GetInputPort(f"saturation_{label}"))
        att[c], mix[c] = a, m
    if position.HasInputPort("saturation"):
        b.Connect(switch.GetOutputPort("saturation"), position.GetInputPort("saturation"))
    hold = b.AddNamedSystem("command_hold", ZeroOrderHold(period, 4 * n))
    sat_hold = b.AddNamedSystem("saturation_hold", ZeroOrderHold(period, 4 * n))
    b.Connect(switch.GetOutputPort("rotor_speed_command"), hold.get_input_port())
    b.Connect(switch.GetOutputPort("saturation"), sat_hold.get_input_port())
    b.Connect(hold.get_output_port(), plant.GetInputPort("rotor_speed_command"))
    lp = config.simulation.log_period

    def logger(port, label):
        log = LogVectorOutput(port, b, publish_period=lp) if lp > 0 else LogVectorOutput(port, b)
        log.set_name(label)
        return log
    slog = logger(state, "state_log")
    satlog = logger(sat_hold.get_output_port(), "saturation_log")
    diagram = b.Build()
    diagram.set_name(name or f"losses_batch_{n}")
    return diagram, LossHandles(plant, schedule, detector, filt, setpoint, position, att, mix,
                                switch, hold, sat_hold, slog, satlog, designs)


def per_vehicle_sets(failed, n: int) -> list:
    """``failed`` as N sorted lost-rotor tuples: one set (ints) for all, or N sets."""
    failed = list(failed)
    if failed and all(isinstance(f, (int, np.integer)) for f in failed):
        return [FailureCase.of(failed).failed] * n
    if len(failed) != n:
        raise ValueError(f"{len(failed)} failed sets for {n} vehicles: give one set or {n}")
    return [FailureCase.of(f).failed for f in failed]


def fly_losses(config: Config, failed, starts, goals, times, delays, durations,
               vehicles=None, hold_on_failure: bool = False, yaw=None) -> List[LossFlight]:
    """Fly N vehicles from the plant states ``starts`` (N, 17) to the
    set-points ``goals`` (N, 3) [m], vehicle j losing ``failed`` (one set,
    or its own ``failed[j]``) at ``times[j]`` [s] (detected ``delays[j]`` s
    later) and flying for ``durations[j]`` s or until its hull touches the
    ground (each stops on its own; the others fly on).  Vehicle j's flight
    is the one :func:`simulate_flight` flies with ``x0=starts[j]``,
    ``goal=goals[j]``, that failure, ``plant_vehicle=vehicles[j]`` and that
    duration, to the integrator's local error (see the module doc);
    ``hold_on_failure`` and ``yaw``: see :func:`build_batched_losses`."""
    starts = np.asarray(starts, float).reshape(-1, 17)
    n = len(starts)
    goals = np.asarray(goals, float).reshape(n, 3)
    durations = np.asarray(durations, float).reshape(n)
    if not np.all(durations > 0) or not np.all(np.isfinite(durations)):
        raise ValueError(f"durations {durations.tolist()} s: each must be a finite number > 0")
    diagram, h = build_batched_losses(config, failed, times, delays, vehicles,
                                      hold_on_failure=hold_on_failure, yaw=yaw)
    sim = Simulator(diagram)
    ApplySimulatorConfig(copy.copy(config.simulation.simulator), sim)
    ctx = sim.get_mutable_context()
    ctx.SetTime(0.0)
    pctx = h.plant.GetMyContextFromRoot(ctx)
    pctx.SetContinuousState(starts.T.ravel())
    h.filter.set_initial_output_value(h.filter.GetMyContextFromRoot(ctx),
                                      starts[:, :6].T.ravel())
    h.setpoint.set_goals(h.setpoint.GetMyContextFromRoot(ctx), goals.T)
    h.position.reset(h.position.GetMyContextFromRoot(ctx))
    for a in h.attitude.values():
        a.reset(a.GetMyContextFromRoot(ctx))
    sctx = h.switch.GetMyContextFromRoot(ctx)
    # The holds start with what the controller computes in the initial state.
    for hold, port in ((h.command_hold, "rotor_speed_command"), (h.saturation_hold, "saturation")):
        hold.SetVectorState(hold.GetMyContextFromRoot(ctx),
                            h.switch.GetOutputPort(port).Eval(sctx))
    hull = np.array([float(v.radius) for v in (vehicles or [config.vehicle] * n)])
    dctx = h.detector.GetMyContextFromRoot(ctx)
    shctx = h.saturation_hold.GetMyContextFromRoot(ctx)
    ends = [None] * n  # (time, crashed, x, saturation held, detector outputs)

    def snapshot(j, t, x, crashed):
        det = h.detector
        sat = shctx.get_discrete_state_vector().get_value().reshape(4, n)[:, j].copy()
        ends[j] = (t, crashed, x[:, j].copy(), sat,
                   det.GetOutputPort("detected_health").Eval(dctx).reshape(4, n)[:, j].copy(),
                   dctx.get_discrete_state(det._est).get_value().reshape(4, n)[:, j].copy(),
                   float(det.GetOutputPort("switch_time").Eval(dctx)[j]),
                   det.GetOutputPort("decision_record").Eval(dctx).reshape(6, n)[:, j].copy(),
                   h.switch.active_case(sctx, j))

    def monitor(_):
        x = pctx.get_continuous_state_vector().get_value().reshape(17, n)
        down = (x[2] - hull < 0.0) & np.array([e is None for e in ends])
        if down.any():
            t = ctx.get_time()
            for j in np.flatnonzero(down):
                snapshot(j, t, x, True)
        if all(e is not None for e in ends):
            return EventStatus.ReachedTermination(h.plant, "all flights stopped")
        return EventStatus.DidNothing()

    sim.set_monitor(monitor)
    try:
        sim.Initialize()
        for t_end in sorted(set(durations.tolist())):
            if all(e is not None for e in ends):
                break
            sim.AdvanceTo(t_end)
            if ctx.get_time() < t_end - 1e-12:  # every flight stopped
                break
            x = pctx.get_continuous_state_vector().get_value().reshape(17, n)
            for j in np.flatnonzero(durations == t_end):
                if ends[j] is None:
                    snapshot(j, ctx.get_time(), x, False)
    finally:
        sim.clear_monitor()
    lt, lx = h.state_log.FindLog(ctx).sample_times(), h.state_log.FindLog(ctx).data()
    st, sx = h.saturation_log.FindLog(ctx).sample_times(), \
        h.saturation_log.FindLog(ctx).data()
    out = []
    for j in range(n):
        t_end, crashed, x_end, sat_end, det, est, sw, rec, case = ends[j]
        k = int(np.searchsorted(lt, t_end + 1e-12))
        t, x = lt[:k].copy(), lx[j::n][:, :k].copy()
        if len(t) == 0 or t[-1] < t_end - 1e-12:  # the final state, between publishes
            t = np.append(t, t_end)
            x = np.column_stack([x, x_end]) if x.shape[1] else x_end[:, None]
        ks = int(np.searchsorted(st, t_end + 1e-12))
        sat = sx[j::n][:, :ks].copy()
        if sat.shape[1] < len(t):  # the flags held at the end complete the record
            sat = np.column_stack([sat] + [sat_end] * (len(t) - sat.shape[1]))
        out.append(LossFlight(t, x, sat, crashed, det, est, sw, rec, case))
    return out


def group_key(failed: Sequence[int]) -> tuple:
    """The lost-rotor set that puts campaign flights into one batch (sorted)."""
    return FailureCase.of(failed).failed
