"""One case: its task (a small picklable dict) and its flight, in a worker.

Drake objects do not pickle, so a worker receives only a *task*: the case
id, its sampled parameters, the duration, the recovery thresholds and the
configuration as YAML text (the world's text too, for missions).  The worker
parses the configuration once per campaign and caches it; the controller
designs are cached by :func:`rotorloss_drake.control.design.design_case`
(per failure case, vehicle and controller settings), mission routes here
per (configuration, world, route seed), so that the cases of one failure
case reuse the same designs.  Each flight builds its own diagram through
:func:`rotorloss_drake.simulate.simulate_flight` (the plant's parameters and
the detection delay are fixed when a diagram is built, and they vary per
case), taking the integrator and controller rates from the configuration.

How a single flight is set up (physically): the vehicle starts in *trimmed
cruise* (:func:`.trim.cruise_state`) at ``speed`` along ``heading_deg`` at
``altitude``, with the body rates perturbed by ``body_rate``; the four-rotor
controller flies it; ``failure_time`` s later the rotors of ``failed`` are
lost and, after ``detection_delay``, the controller switches.  With
``cruise: brake`` the set-point all along is the *hold point*: the position
the cruise reaches at the failure time.  The four-rotor controller starts
braking at once (its own speed limit is ``controller.position.cruise_speed``),
so a short ``failure_time`` (0-0.3 s) meets the vehicle close to the cruise
state.  With ``cruise: steady`` the four-rotor loop flies on at ``speed``
(its cruise limit raised to it) toward a point far ahead, and the set-point
freezes where the loss is detected (``WaypointOptions.hold_on_failure``): a
loss in a steady cruise of any length.  The state actually met is in the
row (``speed_at_failure_m_s``).
"""

import copy
import dataclasses as dc
import hashlib
import math
import os
import tempfile
import time
import traceback

import numpy as np

from ..builders import WaypointOptions
from ..config import Config, KeyedCache
from ..failure import RotorFailure
from ..mission import run_mission
from ..mission.route import prepare_route
from ..mission.segments import join_segments
from ..planning.movers import random_movers
from ..planning.world import load_world
from ..simulate import flight_measures, simulate_flight
from ..yamlio import one_line
from .outcome import flight_outcome, healthy_outcome, mission_outcome
from .results import empty_row, versions
from .sampler import case_parameters
from .trim import cruise_state

# A steady cruise heads for a point this far beyond where it could get [m].
STEADY_LEAD_M = 50.0
_CONFIGS = {}  # config hash -> Config (a worker flies one or two campaigns)
_ROUTES = KeyedCache(16)  # (config hash, world hash, route seed) -> RoutePlan
_WORLD_FILES = {}  # world text hash -> a file holding it (load_world reads files)


class WorkerMismatch(RuntimeError):
    """A worker whose project or Drake version differs from the campaign's:
    not a property of the case, so it stops the campaign instead of
    becoming an error row."""


@dc.dataclass
class CaseFlight:
    """A flown case: its row, the time spent simulating [s], and what a
    replay needs."""

    row: dict
    sim_s: float
    t: np.ndarray
    x: np.ndarray
    failures: list
    vehicle: object
    world: object = None
    path: object = None


def make_task(campaign, case_id: int) -> dict:
    """The task of case ``case_id``: plain data, a few kB."""
    spec = campaign.spec
    p = case_parameters(spec, case_id)
    task = {"case_id": int(case_id), "params": p, "duration": float(spec.duration),
            "mission": bool(spec.mission),
            "settle_window": float(spec.recovery.settle_window),
            "max_altitude_loss": float(spec.recovery.max_altitude_loss),
            "config_text": campaign.config_text, "config_hash": campaign.config_hash,
            "versions": versions()}
    if spec.mission:
        task["world_text"] = campaign.worlds[p["world"]]
        task["campaign_seed"] = int(spec.seed)  # the movers' generator
    return task


def _finite(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _config(task):
    key = task["config_hash"]
    if key not in _CONFIGS:
        from pydrake.common.yaml import yaml_load_typed

        cfg = yaml_load_typed(schema=Config, data=task["config_text"], defaults=Config())
        cfg.validate()
        _CONFIGS.clear()
        _CONFIGS[key] = cfg
    return _CONFIGS[key]


def _world_file(text: str):
    key = hashlib.sha256(text.encode()).hexdigest()
    path = _WORLD_FILES.get(key)
    if path is None or not os.path.exists(path):
        d = tempfile.mkdtemp(prefix="rotorloss-campaign-world-")
        path = os.path.join(d, "world.yaml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        _WORLD_FILES[key] = path
    return path, key


def input_row(task) -> dict:
    """The input columns of a case's row (outcome columns None)."""
    p = task["params"]
    row = empty_row()
    row.update({k: p.get(k) for k in ("failure_time", "speed", "heading_deg", "detection_delay",
                                      "mass_scale", "inertia_scale", "thrust_coefficient_scale",
                                      "body_rate", "altitude", "world", "route_seed",
                                      "route_fraction", "cruise", "on_loss", "health")})
    row["case_id"] = task["case_id"]
    row["failed"] = ",".join(map(str, p["failed"]))
    row["staged"] = bool(p.get("staged"))
    if p.get("stage_rotors"):
        row["stage_rotors"] = ",".join(map(str, p["stage_rotors"]))
    if p.get("movers"):
        row["movers"] = int(p["movers"])
    axis = p.get("body_rate_axis")
    if axis is not None:
        w = p["body_rate"] * np.asarray(axis)
        row["body_rate_x"], row["body_rate_y"], row["body_rate_z"] = (float(c) for c in w)
    return row


def plant_vehicle(vehicle, p):
    """The simulated vehicle: a deep copy of the design vehicle with mass,
    inertia (Jxx, Jyy, Jzz) and thrust coefficient scaled; None when every
    scale is 1 (the plant is the design vehicle)."""
    ms, js, ks = p["mass_scale"], p["inertia_scale"], p["thrust_coefficient_scale"]
    if ms == 1.0 and js == 1.0 and ks == 1.0:
        return None
    v = copy.deepcopy(vehicle)
    v.mass *= ms
    v.Jxx, v.Jyy, v.Jzz = v.Jxx * js, v.Jyy * js, v.Jzz * js
    v.k_thrust *= ks
    v.validate()
    return v


def case_failures(p, t_first: float) -> list:
    """The case's losses: its ``failed`` set at ``t_first`` [s] (keeping the
    case's ``health``), and for a staged case its second set ``stage_delay``
    later (lost; rounded to 0.01 s)."""
    if not p["failed"]:  # a healthy flight
        return []
    h = p.get("health")
    out = [RotorFailure(list(p["failed"]), t_first, float(h) if h is not None else 0.0)]
    if p.get("staged"):
        out.append(RotorFailure(list(p["stage_rotors"]),
                                round(t_first + float(p["stage_delay"]), 2)))
    return out


@dc.dataclass
class SingleSetup:
    """How one single-flight case is flown: what :func:`_fly_single` gives
    :func:`simulate_flight` (and a batch, :mod:`.batched`, its vehicle)."""

    cfg: Config  # the case's configuration (its detection delay, noise seed, cruise limit)
    vehicle: object  # the simulated vehicle (None: the design vehicle)
    real: object  # the simulated vehicle (always a VehicleParams)
    x0: np.ndarray  # the start state (17,)
    goal: np.ndarray  # the set-point [m] (3,)
    route: object  # WaypointOptions (cruise: steady) or None
    failures: list
    duration: float  # [s]


def single_setup(task, base) -> SingleSetup:
    """The set-up of single-flight case ``task`` (see the module doc)."""
    p = task["params"]
    cfg = copy.deepcopy(base)
    cfg.controller.detection_delay = float(p["detection_delay"])
    if cfg.sensors.enabled:  # each case its own noise, from the seed and the case id
        cfg.sensors.seed = case_noise_seed(cfg, task)
    vehicle = plant_vehicle(cfg.vehicle, p)
    real = vehicle or cfg.vehicle
    heading = math.radians(p["heading_deg"])
    start = np.array([0.0, 0.0, p["altitude"]])
    x0 = cruise_state(real, start, p["speed"], heading, cfg.controller.yaw_desired)
    x0[10:13] += p["body_rate"] * np.asarray(p["body_rate_axis"])
    tf = float(p["failure_time"])
    along = np.array([math.cos(heading), math.sin(heading), 0.0])
    goal = start + p["speed"] * tf * along
    route = None
    if p.get("cruise") == "steady":
        # Cruise on at the case's speed toward a point far ahead; the
        # set-point freezes where the loss is detected.
        pos = cfg.controller.position
        pos.cruise_speed = max(float(p["speed"]), 1e-3)
        lasts = tf + float(p.get("stage_delay") or 0.0) + task["duration"]
        far = start + (p["speed"] * lasts + STEADY_LEAD_M) * along
        route = WaypointOptions(np.array([far]), radius=0.3, hold_on_failure=True)
    failures = case_failures(p, tf)
    t_last = failures[-1].time if failures else tf
    return SingleSetup(cfg, vehicle, real, x0, goal, route, failures,
                       t_last + task["duration"])


def case_noise_seed(cfg, task) -> int:
    """Case ``task``'s own sensor-noise seed: drawn from ``sensors.seed``
    and the case id (a single flight's ``sensors.seed``, a mission's
    ``sensors.flight_seed``)."""
    return int(np.random.SeedSequence(
        [int(cfg.sensors.seed), int(task["case_id"])]).generate_state(1)[0])


def _fly_single(task, base) -> CaseFlight:
    s = single_setup(task, base)
    t0 = time.perf_counter()
    res = simulate_flight(s.cfg, goal=s.goal, x0=s.x0, failures=s.failures,
                          duration=s.duration, plant_vehicle=s.vehicle, route=s.route)
    sim_s = time.perf_counter() - t0
    return single_flight(task, s, res.t, res.x, res.crashed, res.metrics, sim_s)


def detection_columns(m) -> dict:
    """A row's detection columns from :func:`rotorloss_drake.simulate.detection_metrics`'s
    dict ``m`` (a single flight's measures, or a mission's ``detection``)."""
    return {"detector": m["detector"],
            "detected_rotors": ",".join(map(str, m["detected_rotors"])),
            "detected_faulty": ",".join(map(str, m["detected_faulty"])),
            "detection_delay_s": _finite(m["detection_delay_s"]),
            "false_alarms": int(m["false_alarms"]),
            "isolation_correct": m["isolation_correct"]}


def single_flight(task, s: SingleSetup, t, x, crashed: bool, m: dict, sim_s: float) -> CaseFlight:
    """The CaseFlight of single-flight case ``task`` flown as ``s`` says:
    its samples (t (N,), x (17, N)), whether it crashed and the flight's
    measures ``m`` (:func:`simulate_flight`'s metrics)."""
    p = task["params"]
    tf = float(p["failure_time"])
    failures = s.failures
    i0 = int(np.searchsorted(t, tf))
    failed_in_flight = i0 < len(t)
    feasible = bool(m["position_control_feasible"])
    settle = m.get("settling_time_after_failure")
    alt_lost = m.get("altitude_lost_m")
    row = input_row(task)
    row.update({
        "crashed": bool(crashed),
        "altitude_lost_m": _finite(alt_lost),
        "min_altitude_m": m.get("min_altitude_after_failure_m"),
        "max_excursion_m": _finite(m.get("horizontal_excursion_m")),
        "settle_time_s": _finite(settle),
        "final_error_m": _finite(m["position_error"]),
        "saturation_fraction": m.get("saturation_after_failure", 0.0),
        "speed_at_failure_m_s": m.get("speed_at_failure_m_s"),
        "position_control": feasible,
        **detection_columns(m),
        "stage_time_s": failures[-1].time if len(failures) > 1 else None,
    })
    if not failures:  # healthy: no crash and no rotor declared
        row["outcome"] = healthy_outcome(crashed=bool(crashed),
                                         declared=list(m["detected_faulty"]))
        return CaseFlight(row, sim_s, t, x, failures, s.real)
    row["outcome"] = flight_outcome(
        crashed=bool(crashed) or not failed_in_flight, position_control=feasible,
        settle_time_s=settle, flown_after_failure_s=float(t[-1] - tf),
        altitude_lost_m=alt_lost, final_descent_speed=float(-x[5, -1]),
        settle_window=task["settle_window"], max_altitude_loss=task["max_altitude_loss"],
        safe_descent_speed=s.cfg.planner.safe_touchdown_speed)
    return CaseFlight(row, sim_s, t, x, failures, s.real)


def _fly_mission(task, base) -> CaseFlight:
    p = task["params"]
    path, wkey = _world_file(task["world_text"])
    world = load_world(path)
    if p.get("movers"):  # moving obstacles: seeded by (campaign seed, case id) alone
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
            int(task.get("campaign_seed", 0)), spawn_key=(int(task["case_id"]), 1))))
        world.moving_obstacles = random_movers(world, int(p["movers"]),
                                               list(p["mover_speed_range"]), rng)
    world.validate(base.vehicle.radius)  # once, here: run_mission trusts it
    cfg = copy.deepcopy(base)
    cfg.controller.detection_delay = float(p["detection_delay"])
    if cfg.sensors.enabled:
        # The vehicle flies the case's own noise; the planner's flights keep
        # sensors.seed's, so their caches serve every case (config.flown_config).
        cfg.sensors.flight_seed = case_noise_seed(cfg, task)
    seed = int(p["route_seed"])
    t0 = time.perf_counter()
    # The route is planned with the campaign's configuration (its nominal
    # detection delay): the planner does not know the case's delay.
    prepared = _ROUTES.get((task["config_hash"], wkey, seed),
                     lambda: prepare_route(base, load_world(path), seed))
    T = float(prepared.info["route_time_s"])
    tfail = round(2.0 + p["route_fraction"] * max(T - 2.0, 0.0), 2)
    failures = case_failures(p, tfail)
    r = run_mission(cfg, world, failures, seed=seed, route=prepared, on_loss=p.get("on_loss"))
    sim_s = time.perf_counter() - t0
    info = r.info
    t, x = join_segments(r.segments)
    fm = flight_measures(t, x, None, failures)
    row = input_row(task)
    row.update({
        "failure_time": tfail, "route_time_s": T,
        "crashed": r.outcome == "crashed",
        "altitude_lost_m": fm.get("altitude_lost_m"),
        "min_altitude_m": fm.get("min_altitude_after_failure_m"),
        "max_excursion_m": _finite(info.get("transition_excursion_m")),
        "final_error_m": _finite(info.get("goal_error_m")),
        "speed_at_failure_m_s": fm.get("speed_at_failure_m_s"),
        "mission_outcome": r.outcome, "goal_reached": r.outcome == "reached_goal",
        "strike": info.get("strike_time_s") is not None,
        "strike_with": info.get("strike_with"),
        "strike_time_s": _finite(info.get("strike_time_s")),
        "strike_mover_turned_s": _finite((info.get("strike_mover") or {}).get("turned_s_before")),
        "strike_mover_turn_deg": _finite((info.get("strike_mover") or {}).get("turn_deg")),
        "failure_in_exposure": info.get("failure_in_exposure"),
        "outcome": mission_outcome(r.outcome),
        "on_loss": info.get("on_loss"),
        "loss_state_exposed": info.get("loss_state_exposed"),
        "stage_time_s": failures[-1].time if len(failures) > 1 else None,
        "predicted_clearance_m": _finite(info.get("predicted_clearance_m")),
        "transition_min_clearance_m": _finite(info.get("transition_min_clearance_m")),
        "inspection_visited": sum(v["time_s"] is not None
                                  for v in info.get("inspection_visits") or []),
    })
    det = info.get("detection")
    if det:  # the detector's decision on the flight that met the loss
        row.update(detection_columns(det))
    if world.moving_obstacles:
        import json
        row.update({
            "movers": len(world.moving_obstacles),
            "mover_speed_max": max(m["speed"] for m in world.moving_obstacles),
            "moving_obstacles": json.dumps(world.moving_obstacles, separators=(",", ":")),
            "min_clearance_moving_m": _finite(info.get("min_clearance_moving_m")),
            "obstacle_replans": sum(1 for e in info.get("replans", [])
                                    if e["reason"] == "obstacle"),
            "flown_candidates": info.get("flown_candidates"),
            "flown_budget_spent_s": _finite(info.get("flown_budget_spent_s"))})
    path_xy = info.get("replan_path") or None
    return CaseFlight(row, sim_s, t, x, failures, cfg.vehicle, world, path_xy)


def fly_case(task) -> CaseFlight:
    """Fly one case (raises what the flight raises)."""
    base = _config(task)
    return _fly_mission(task, base) if task["mission"] else _fly_single(task, base)


def error_row(task, e: BaseException) -> dict:
    """The row of a case that raised: its inputs, outcome ``error``, the message."""
    row = input_row(task)
    where = ""
    tb = traceback.extract_tb(e.__traceback__)
    if tb:
        f = tb[-1]
        where = f" (at {os.path.basename(f.filename)}:{f.lineno} in {f.name})"
    row["outcome"] = "error"
    row["error"] = one_line(f"{type(e).__name__}: {e}{where}", 500)
    return row


def check_versions(task) -> None:
    mine = versions()
    if task.get("versions") != mine:
        raise WorkerMismatch(f"a worker runs {mine}, the campaign {task.get('versions')}: "
                             "install the same rotorloss_drake and drake on every worker")


def execute_case(task) -> dict:
    """Run one case in a worker: ``{"row": ..., "sim_s": ...}``.  A case that
    raises becomes an ``error`` row; KeyboardInterrupt (and the like) and a
    worker of another version are not rows."""
    check_versions(task)
    t0 = time.perf_counter()
    try:
        fl = fly_case(task)
        row, sim_s = fl.row, fl.sim_s
    except Exception as e:  # a case that raises is a finding, not a stop
        row, sim_s = error_row(task, e), 0.0
    row["wall_s"] = time.perf_counter() - t0
    return {"row": row, "sim_s": sim_s}


def run_case(task) -> dict:
    """The row of one case (as :func:`execute_case`, without the timing)."""
    return execute_case(task)["row"]
