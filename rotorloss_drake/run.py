"""Running a closed-loop flight: one Simulator start, composable stop
conditions, and the :class:`Trajectory` every caller reads.

Every flight of the tool (``simulate``, plan execution, the mission's
phases, the planner's FLY and the transition-envelope flights) is
``start_simulator`` + :func:`advance` with a list of stop conditions.  A
stop condition is a callable ``cond(view) -> str | None`` on a
:class:`FlightView`; the first that returns a reason ends the flight.
"""

import dataclasses as dc
from typing import Callable, Optional, Sequence

import numpy as np
from pydrake.systems.framework import EventStatus

from .builders import set_initial_conditions


@dc.dataclass
class Trajectory:
    """Logged samples of a flight: times [s] (N,) and plant states (17, N)."""

    t: np.ndarray
    x: np.ndarray

    def resampled(self, dt: float = 0.05) -> np.ndarray:
        """(t, x, y, z) rows every ``dt`` s, the last sample kept (linear)."""
        return resample(self.t, self.x[0:3], dt)


def resample(t, xyz, dt: float = 0.05) -> np.ndarray:
    """(t, x, y, z) rows every ``dt`` s from times (N,) and positions (3, N)."""
    ts = np.arange(t[0], t[-1] + 1e-9, dt)
    if ts[-1] < t[-1] - 1e-9:
        ts = np.append(ts, t[-1])
    return np.column_stack([ts] + [np.interp(ts, t, xyz[i]) for i in range(3)])


class FlightView:
    """What a stop condition may read: the plant state and the filtered
    position/velocity, from the root context of a closed loop."""

    def __init__(self, handles, root_context):
        self.h = handles
        self.root = root_context
        self._pctx = handles.plant.GetMyContextFromRoot(root_context)
        self._fctx = handles.measurement_filter.GetMyContextFromRoot(root_context)
        self._sctx = handles.setpoint.GetMyContextFromRoot(root_context)
        self._hull = float(handles.plant.vehicle.radius)

    @property
    def x(self) -> np.ndarray:
        """Plant state (17)."""
        return self._pctx.get_continuous_state_vector().CopyToVector()

    def z(self) -> float:
        return self._pctx.get_continuous_state_vector().GetAtIndex(2)

    def hull_bottom(self) -> float:
        """Height of the hull's lowest point above the ground [m]: the
        centre of mass less the hull radius (``vehicle.radius`` of the
        simulated vehicle, the sphere the collision checks use)."""
        return self.z() - self._hull

    def filtered(self) -> np.ndarray:
        """Low-passed p_W, v_W (6)."""
        return self.h.measurement_filter.get_output_port().Eval(self._fctx)

    def filter_state(self) -> np.ndarray:
        return self._fctx.get_continuous_state_vector().CopyToVector()

    def waypoint_index(self) -> int:
        return int(self.h.setpoint.GetOutputPort("waypoint_index").Eval(self._sctx)[0])


StopCondition = Callable[[FlightView], Optional[str]]


def ground_contact(z_ground: float = 0.0) -> StopCondition:
    """Stop when the hull (the sphere of ``vehicle.radius`` about the centre
    of mass) reaches ``z_ground`` [m]: a crash, or a landing's touchdown."""
    def cond(v: FlightView):
        return "ground contact" if v.hull_bottom() < z_ground else None
    return cond


def arrived(target, delta: float, speed_bound: float, last_waypoint: Optional[int] = None,
            horizontal: bool = False) -> StopCondition:
    """Stop inside the ``delta``-ball [m] of ``target`` (3,) with a filtered
    speed below ``speed_bound`` [m/s]; with ``last_waypoint``, only once the
    waypoint follower is on that waypoint."""
    target = np.asarray(target, dtype=float)
    d2, v2 = delta * delta, speed_bound * speed_bound

    def cond(v: FlightView):
        if last_waypoint is not None and v.waypoint_index() != last_waypoint:
            return None
        e = v.x[0:3] - target
        if e.dot(e) < d2:
            f = v.filtered()
            if f[3:6].dot(f[3:6]) < v2:
                return "arrived"
        return None
    return cond


@dc.dataclass
class Flight:
    """The result of :func:`advance`."""

    trajectory: Trajectory
    reason: str  # the stop condition's reason, or "time"
    x_end: np.ndarray  # plant state at the end (17)
    filt_end: np.ndarray  # measurement filter state at the end (6)


def start_simulator(config, diagram, handles, state, filt=None, t0: float = 0.0,
                    accuracy: Optional[float] = None):
    """A Simulator of ``diagram`` at time ``t0`` [s] from the plant state (17)
    and filter state (6), its integrator set by ``simulation.simulator``
    (Drake's ApplySimulatorConfig); ``accuracy`` overrides that config's
    accuracy.  Returns (simulator, context)."""
    import copy

    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    sim = Simulator(diagram)
    sim_config = config.simulation.simulator
    if accuracy is not None:
        sim_config = copy.copy(sim_config)
        sim_config.accuracy = float(accuracy)
    ApplySimulatorConfig(sim_config, sim)
    ctx = sim.get_mutable_context()
    ctx.SetTime(t0)
    set_initial_conditions(diagram, handles, ctx, state, filt=filt)
    return sim, ctx


def release(diagram) -> None:
    """Let a diagram that is done with be freed: clears the attributes of
    its systems.  pydrake 1.51 never frees a Python ``LeafSystem`` that
    keeps its own port objects as attributes (drake#22515; every system
    here does), so each closed loop built would stay in memory, about
    0.9 MB (docs/campaigns.md, "Worker memory").  The diagram's systems
    cannot be used afterwards: call it only when nothing refers to them."""
    if diagram is None:
        return
    for system in diagram.GetSystems():
        try:
            vars(system).clear()
        except TypeError:  # a C++ system without Python attributes
            pass


def advance(sim, handles, until: float, stops: Sequence[StopCondition] = (),
            log=None, initialize: bool = True) -> Flight:
    """Advance ``sim`` to time ``until`` [s] or the first stop condition.

    ``log``: the state logger's log to read (default the handles' state
    logger in the simulator's context; a reused simulator passes its own,
    cleared, log)."""
    ctx = sim.get_mutable_context()
    view = FlightView(handles, ctx)
    why = {"reason": "time"}

    def monitor(_):
        for cond in stops:
            r = cond(view)
            if r is not None:
                why["reason"] = r
                return EventStatus.ReachedTermination(handles.plant, r)
        return EventStatus.DidNothing()

    sim.set_monitor(monitor)
    try:
        if initialize:
            sim.Initialize()
        sim.AdvanceTo(until)
    finally:
        # The monitor closes over this context: held by the C++ Simulator, a
        # cycle the garbage collector cannot see, which would keep the
        # simulator, its context and logs alive (docs/campaigns.md, "Worker memory").
        sim.clear_monitor()
    log = handles.state_log.FindLog(ctx) if log is None else log
    t, x = log.sample_times(), log.data()
    x_end = view.x
    if len(t) == 0 or t[-1] < ctx.get_time() - 1e-12:
        # The logger publishes every simulation.log_period: the flight's
        # final state (a stop between publishes) is its last sample.
        t = np.append(t, ctx.get_time())
        x = np.column_stack([x, x_end]) if len(t) > 1 else x_end[:, None]
    else:
        t, x = t.copy(), x.copy()
    return Flight(Trajectory(t, x), why["reason"], x_end, view.filter_state())
