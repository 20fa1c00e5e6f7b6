"""Run a closed-loop flight with Drake's Simulator and measure it."""

import dataclasses as dc
import math
from typing import List, Optional, Sequence

import numpy as np

from . import dynamics
from .builders import build_closed_loop
from .config import Config
from .control.fdi import h_star
from .equilibrium import equilibrium_state, solve_equilibrium
from .failure import RotorFailure
from .run import advance, ground_contact, release, resample, start_simulator

ERROR_BAND_M = 0.3  # [m] the paper's steady-state error band (Fig. 18: 0.25-0.3 m)


@dc.dataclass
class FlightResult:
    """A simulated flight: samples and the measures of the CLI's JSON."""

    t: np.ndarray  # [s] (N,)
    x: np.ndarray  # plant state (17, N)
    saturation: np.ndarray  # per-rotor flags (4, N)
    goal: np.ndarray  # [m]
    failures: List[RotorFailure]
    crashed: bool
    reduced_attitude_error: float
    metrics: dict

    def resampled(self, dt: float = 0.05) -> np.ndarray:
        """(t, x, y, z) rows at a fixed step [s] (linear interpolation)."""
        return resample(self.t, self.x[0:3], dt)


def start_state(config: Config, start=(0.0, 0.0, 3.0), failed: Sequence[int] = ()):
    """Hover at ``start`` [m]: level and still with four rotors, or at the
    relaxed hover of the lost rotors (the final, scheduled equilibrium)."""
    if not failed:
        return np.array(dynamics.hover_state(config.vehicle, start))
    lam = config.controller.lambda_one or None
    eq = solve_equilibrium(failed, config.vehicle, lam)
    return equilibrium_state(eq, start, config.vehicle)


def _time_fraction(t, flags, t0: float = -math.inf) -> float:
    """Share of the time from ``t0`` (default: the start) to the end with
    ``flags`` (N,) set, sample-and-hold over the times ``t`` (N,) [s]."""
    n = min(len(t), len(flags))
    t, flags = np.asarray(t)[:n], np.asarray(flags)[:n]
    i = int(np.searchsorted(t, t0)) if math.isfinite(t0) else 0
    if n - i < 2 or t[-1] <= t[i]:
        return 0.0
    return float(np.sum(np.diff(t[i:]) * flags[i:-1]) / (t[-1] - t[i]))


def flight_measures(t, x, goal, failures=(), sat_t=None, sat=None) -> dict:
    """The measures of one flown trajectory, the one definition that
    ``simulate``, the live view and the campaign rows share.

    ``t`` (N,) [s] and ``x`` (17, N) the plant's samples; ``goal`` (3,) [m]
    the set-point the errors are measured from (None: no error measures);
    ``failures`` the RotorFailure applied (the first loss is the earliest);
    ``sat_t`` (M,) [s] and ``sat`` (4, M) the rotor-saturation flags.
    With a loss inside the trajectory it adds ``failure_time``,
    ``altitude_lost_m`` (height at the loss less the lowest after it),
    ``min_altitude_after_failure_m``, ``horizontal_excursion_m`` (from the
    position at the loss), ``speed_at_failure_m_s``,
    ``saturation_after_failure`` (time share) and
    ``settling_time_after_failure`` [s] (None if it never settles)."""
    t, x = np.asarray(t, float), np.asarray(x, float)
    m = {"final_position": x[0:3, -1].tolist(), "min_altitude": float(np.min(x[2])),
         "duration_s": float(t[-1] - t[0])}
    err = None
    if goal is not None:
        err = np.linalg.norm(x[0:3] - np.asarray(goal, float)[:, None], axis=0)
        m.update(position_error=float(err[-1]), error_band_m=ERROR_BAND_M,
                 settling_time=settling_time(t, err, ERROR_BAND_M))
    flags = None
    if sat is not None and np.size(sat):
        flags = np.max(np.asarray(sat), axis=0) > 0.5
        m["max_rotor_saturation"] = _time_fraction(sat_t, flags)
    elif sat is not None:
        m["max_rotor_saturation"] = 0.0
    if failures:
        tf = min(f.time for f in failures)
        i0 = int(np.searchsorted(t, tf))
        if i0 < len(t):
            p0 = x[0:3, i0]
            hor = np.hypot(x[0, i0:] - p0[0], x[1, i0:] - p0[1])
            m.update(failure_time=tf, altitude_lost_m=float(p0[2] - np.min(x[2, i0:])),
                     min_altitude_after_failure_m=float(np.min(x[2, i0:])),
                     horizontal_excursion_m=float(np.max(hor)),
                     speed_at_failure_m_s=float(np.linalg.norm(x[3:6, i0])))
            if flags is not None:
                m["saturation_after_failure"] = _time_fraction(sat_t, flags, tf)
            if err is not None:
                st = settling_time(t[i0:], err[i0:], ERROR_BAND_M)
                m["settling_time_after_failure"] = None if st is None else st - tf
    return m


def loop_measures(h, context, x_last) -> dict:
    """What the closed loop's controllers say at the end of a flight
    (``h`` the ClosedLoopHandles, ``context`` the root context, ``x_last``
    (17,) the final plant state): the active case, its thrust margin and
    position feasibility, and the reduced-attitude error |R^T n_des - n_bar|."""
    case = tuple(h.switch.active_case(h.switch.GetMyContextFromRoot(context)))
    if h.fused is not None:
        fc = h.fused.GetMyContextFromRoot(context)
        F = h.fused.force_desired(fc)
        pt = h.fused.point(fc)
        feasible = h.fused.position_feasible(case)
    else:
        att = h.attitude_controllers[case]
        F = h.position_controller.GetOutputPort("force_desired").Eval(
            h.position_controller.GetMyContextFromRoot(context))
        _, pt = att.phase(att.GetMyContextFromRoot(context))
        feasible = h.position_controller.position_feasible(case)
    R = np.array(dynamics.rotation_matrix(list(x_last[6:10])))
    n = R.T @ (F / np.linalg.norm(F))
    return {"reduced_attitude_error": float(np.linalg.norm(n - pt.n_bar)),
            "final_case": list(case), "thrust_margin": h.designs[case].thrust_margin,
            "position_control_feasible": feasible}


def settling_time(t, err, band) -> Optional[float]:
    """First time after which ``err`` stays <= ``band`` (None if it never does)."""
    outside = np.flatnonzero(err > band)
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1])


def detection_metrics(config: Config, handles, context, failures, initial_failed=()) -> dict:
    """What the failure detector decided, against the truth.

    - ``detector``: oracle or residual;
    - ``detected_rotors``: the lost set decided at the end;
    - ``detected_faulty``: every rotor ever declared faulty (lost or weak);
    - ``detection_delay_s``: from the first failure to the decision [s]:
      the last change of the lost set when rotors were lost, else the first
      declaration; None without a failure or a decision;
    - ``false_alarms``: rotors declared faulty that did not fail, plus 1 if
      a declaration came before the first failure;
    - ``estimated_health`` (4): the detector's last effectiveness estimate;
    - ``isolation_correct``: the decided lost set is the true one (rotors
      whose health fell below h*); None without a failure.
    """
    det = handles.detector
    dctx = det.GetMyContextFromRoot(context)
    rec = det.GetOutputPort("decision_record").Eval(dctx)
    est = det.GetOutputPort("estimated_health").Eval(dctx)
    decided = det.GetOutputPort("detected_health").Eval(dctx).tolist()
    sw = float(det.GetOutputPort("switch_time").Eval(dctx)[0])
    return decision_metrics(config, rec, est, decided, sw, failures, initial_failed)


def decision_metrics(config: Config, rec, est, decided, sw: float, failures,
                     initial_failed=()) -> dict:
    """:func:`detection_metrics` from what a detector holds at the end: its
    ``decision_record`` (6), ``estimated_health`` (4), ``detected_health``
    (4) and ``switch_time`` [s] (a batched flight's vehicle gives them too)."""
    decided = [float(v) for v in decided]
    hstar = h_star(config.vehicle, config.controller.fdi.effectiveness_margin)
    faulty, lost = set(initial_failed), set(initial_failed)
    for f in failures:
        if f.health < 1.0:
            faulty |= set(f.rotors)
        if f.health <= 0.0 or f.health < hstar:
            lost |= set(f.rotors)
    declared = {i + 1 for i in range(4) if rec[2 + i] > 0.5}
    out = {"detector": config.controller.detector,
           "detected_rotors": [i + 1 for i in range(4) if decided[i] <= 0.0],
           "detected_faulty": sorted(declared | set(initial_failed)),
           "estimated_health": [float(v) for v in est],
           "false_alarms": len(declared - faulty), "detection_delay_s": None,
           "isolation_correct": None}
    if failures:
        tf = min(f.time for f in failures)
        first = float(rec[0])
        if first == first and first < tf - 1e-9:
            out["false_alarms"] += 1
        if lost - set(initial_failed) and sw >= tf - 1e-9:
            out["detection_delay_s"] = sw - tf
        elif not (lost - set(initial_failed)) and first == first and first >= tf - 1e-9:
            out["detection_delay_s"] = first - tf
        out["isolation_correct"] = set(out["detected_rotors"]) == lost
    return out


def simulate_flight(config: Config, goal=(0.0, 0.0, 3.0), start=None, x0=None,
                    failures: Sequence[RotorFailure] = (), initial_failed: Sequence[int] = (),
                    duration: float = 10.0, accuracy: float | None = None,
                    plant_vehicle=None, meshcat=None,
                    realtime_rate: float = 0.0, route=None) -> FlightResult:
    """Fly the closed loop from ``start`` (hover) or the full state ``x0`` to ``goal``.

    The simulation stops early on ground contact (the hull: z below
    ``vehicle.radius``).  The integrator
    is ``simulation.simulator``; ``accuracy`` overrides its accuracy (which
    only matters with error control).  ``plant_vehicle`` (a
    VehicleParams) is the vehicle simulated when it differs from the
    ``config.vehicle`` the controllers are designed for.  With ``meshcat``
    the vehicle is drawn while it flies, paced at ``realtime_rate`` (0: as
    fast as it goes); ``metrics["realtime_factor_achieved"]`` reports the
    pace reached (simulated / wall seconds).  ``route`` (a
    :class:`.builders.WaypointOptions`) replaces the fixed set-point by a
    waypoint follower; the errors are then measured from its final
    set-point (with ``hold_on_failure``, the hold point), not ``goal``.
    """
    if not duration > 0 or not math.isfinite(duration):
        raise ValueError(f"duration {duration!r} s: must be a finite number > 0")
    diagram, h = build_closed_loop(config, failures=failures, initial_failed=initial_failed,
                                   goal=goal, plant_vehicle=plant_vehicle, meshcat=meshcat,
                                   route=route)
    if x0 is None:
        x0 = start_state(config, start if start is not None else goal, initial_failed)
    sim, ctx = start_simulator(config, diagram, h, x0, accuracy=accuracy)
    sim.set_target_realtime_rate(float(realtime_rate))
    import time as _time
    wall0 = _time.perf_counter()
    flight = advance(sim, h, duration, [ground_contact()])
    wall = _time.perf_counter() - wall0
    crashed = [flight.reason == "ground contact"]
    t, x = flight.trajectory.t, flight.trajectory.x
    sat = h.saturation_log.FindLog(ctx).data()
    if sat.shape[1] < len(t):
        # The trajectory ends on the final state (a stop between two log
        # publishes): the saturation flags held then complete the record.
        port = (h.saturation_hold.get_output_port() if h.saturation_hold is not None
                else h.switch.GetOutputPort("saturation"))
        sys_ = h.saturation_hold if h.saturation_hold is not None else h.switch
        last = port.Eval(sys_.GetMyContextFromRoot(ctx))
        sat = np.column_stack([sat] + [last] * (len(t) - sat.shape[1]))

    if route is not None:  # the follower's final set-point
        goal = h.setpoint.GetOutputPort("position_desired").Eval(
            h.setpoint.GetMyContextFromRoot(ctx))
    goal = np.asarray(goal, dtype=float)
    metrics = flight_measures(t, x, goal, failures, t, sat)
    metrics["crashed"] = crashed[0]
    metrics.update(loop_measures(h, ctx, x[:, -1]))
    metrics.update(detection_metrics(config, h, ctx, failures, initial_failed))
    if meshcat is not None:
        metrics["realtime_factor_achieved"] = float(t[-1] / wall) if wall > 0 else None
    red_err = metrics["reduced_attitude_error"]
    if meshcat is None:  # drawn flights keep theirs (the replay's recording)
        release(diagram)
    return FlightResult(t, x, sat, goal, list(failures), crashed[0], red_err, metrics)
