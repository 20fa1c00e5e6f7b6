"""The transition envelope: where a rotor loss swings the vehicle in the
first seconds, measured by closed-loop flights, and the exposure of a route.

After a single-rotor loss the four-rotor controller flies a three-rotor
vehicle for the detection delay; the switch then flies the spin-up.  In
those first ~1.5 s the vehicle swings sideways (most of a metre at hover
with the paper's 0.1 s delay) before the position loop brings it back.  The swing is
a property of the closed loop, so it is measured here, not modelled: each
:class:`SwingFlight` is a real Drake simulation of the mission's own
closed loop (waypoint follower, hold on failure, detector, switch) from a
level cruise at a given speed along a track.

The closed loop is invariant under translation and rotation about the
vertical (the four-rotor heading turns with the track), so a swing flown
once in the *track frame* (x along the velocity) predicts the swing of a
loss anywhere on a route: :meth:`SwingLibrary.predict`.  A route sample is
*exposed* when the predicted hull of some rotor's loss comes closer than
``margin`` to an obstacle; the route's ``exposure`` is the exposed fraction
of its flight time (:func:`route_exposure`).

The swing axis: at hover the four rotors' swings lie close to one line in
the body frame (for the default vehicle, the diagonal between rotors 1 and
2; tests/planning/test_mission_safety.py).  :attr:`SwingLibrary.track_yaw_offset` turns that
measured axis along the track, so a loss swings the vehicle forward or back
along its route rather than sideways into the pillars it passes.
"""

import copy
import dataclasses as dc
import math
from typing import Dict, List, Sequence, Tuple

import numpy as np

from . import cache, dynamics
from .batch import losses
from .builders import WaypointOptions, build_closed_loop
from .config import Config, KeyedCache, dataclass_key
from .failure import RotorFailure
from .planning.movers import predicted_clearance
from .run import advance, release, start_simulator

DURATION = 3.0  # [s] of swing measured after the failure (the "first 3 s")
T_FAIL = 0.05  # [s] failure time within a swing flight (after the start state settles)
SWING_DT = 0.05  # [s] between the samples of a predicted swing (exposure, swing_clearance)


@dc.dataclass
class SwingFlight:
    """One measured transition: displacement after a loss, in the track frame."""

    rotor: int
    speed: float  # cruise speed along the track at the failure [m/s]
    t: np.ndarray  # time since the failure [s] (N,)
    d: np.ndarray  # horizontal displacement from the failure point, track frame [m] (N, 2)
    altitude_lost_m: float

    @property
    def excursion_m(self) -> float:
        """Largest horizontal distance from the failure point [m]."""
        return float(np.max(np.hypot(self.d[:, 0], self.d[:, 1])))


def fly_swing(config: Config, rotor: int, speed: float = 0.0, yaw_in_track: float = 0.0,
              duration: float = DURATION, detection_delay: float | None = None,
              track_yaw_offset: float | None = None, brake: bool = False) -> SwingFlight:
    """Fly the mission's closed loop from a level cruise along +x at ``speed``
    [m/s], the body turned ``yaw_in_track`` [rad] from the track, lose
    ``rotor`` at once and return the swing (``duration`` s after the loss).

    The set-point leads the vehicle by the distance at which the PD holds
    ``speed`` (kd v / kp), as on a route leg; with ``brake`` it is at the
    vehicle (braking into a waypoint: the PD decelerates at kd v).  At
    detection it holds.
    """

    cfg = config
    if detection_delay is not None:
        cfg = dc.replace(config, controller=dc.replace(config.controller,
                                                       detection_delay=detection_delay))
    x0, goal = _swing_start(cfg, speed, yaw_in_track, brake)
    wps = np.array([goal, goal + [10.0, 0.0, 0.0]])
    route = WaypointOptions(wps, 0.0, hold_on_failure=True,
                            track_yaw_offset=(yaw_in_track if track_yaw_offset is None
                                              else track_yaw_offset))
    diagram, h = build_closed_loop(cfg, failures=[RotorFailure([rotor], T_FAIL)], log="state",
                                   route=route, name="swing")
    sim, ctx = start_simulator(cfg, diagram, h, x0)
    # The first leg's heading is the track's (also at rest, where the leg is too short).
    h.setpoint.set_heading(h.setpoint.GetMyContextFromRoot(ctx), yaw_in_track)
    tr = advance(sim, h, T_FAIL + duration).trajectory
    release(diagram)
    return _swing_of(rotor, speed, tr.t, tr.x)


def fly_swings(config: Config, specs, duration: float = DURATION,
               batched: bool = False, brake: bool = False) -> List[SwingFlight]:
    """:func:`fly_swing` of each (rotor, speed, yaw_in_track) of ``specs``:
    one by one, or with ``batched`` in batched diagrams of up to
    ``simulation.batch_size`` flights when the configuration can be batched
    (:func:`rotorloss_drake.batch.losses.unsupported`); ``brake``: see
    :func:`fly_swing`.  The flights lose
    their rotors at the same time and end together, so the batch agrees
    with the flights one by one to round-off (tests/unit/test_batch_losses.py).
    The swing library flies them one by one: with one vehicle per lost-rotor
    set a batch is slower (benchmarks/bench_swing_library.py, docs/control.md
    §8 "Session 23")."""
    specs = [(int(r), float(v), float(y)) for r, v, y in specs]
    size = int(config.simulation.batch_size)
    if not batched or size <= 1 or len(specs) <= 1 or losses.unsupported(config) is not None:
        return [fly_swing(config, r, v, y, duration, brake=brake) for r, v, y in specs]
    out = []
    for k in range(0, len(specs), size):
        part = specs[k:k + size]
        starts, goals = [], []
        for _, v, y in part:
            x0, goal = _swing_start(config, v, y, brake)
            starts.append(x0)
            goals.append(goal)
        flights = losses.fly_losses(
            config, [(r,) for r, _, _ in part], starts, goals, [T_FAIL] * len(part),
            [config.controller.detection_delay] * len(part), [T_FAIL + duration] * len(part),
            hold_on_failure=True, yaw=[y for _, _, y in part])
        out += [_swing_of(r, v, f.t, f.x) for (r, v, _), f in zip(part, flights)]
    return out


def _swing_start(config: Config, speed: float, yaw_in_track: float, brake: bool = False):
    """A swing flight's start state (17) and its set-point [m] (3): level
    cruise along +x at ``speed``, the set-point leading by kd v / kp (with
    ``brake``: at the vehicle)."""
    g = config.controller.position
    lead = 0.0 if brake else g.kd_xy * speed / g.kp_xy
    alt = 3.0
    x0 = np.array(dynamics.hover_state(config.vehicle, (0.0, 0.0, alt)))
    x0[3] = speed
    x0[6:10] = [math.cos(yaw_in_track / 2), 0.0, 0.0, math.sin(yaw_in_track / 2)]
    return x0, np.array([lead, 0.0, alt])


def _swing_of(rotor: int, speed: float, t, x) -> SwingFlight:
    """The SwingFlight of a flown swing (samples t (N,), x (17, N))."""
    i0 = int(np.searchsorted(t, T_FAIL))
    p0 = x[0:3, i0]
    d = (x[0:2, i0:] - p0[0:2, None]).T
    return SwingFlight(rotor, float(speed), t[i0:] - t[i0], d,
                       float(p0[2] - np.min(x[2, i0:])))


def swing_axis(flights: Sequence[SwingFlight]) -> float:
    """The principal axis (mod pi) of the swings' peak displacements [rad]."""
    P = np.zeros((2, 2))
    for f in flights:
        k = int(np.argmax(np.hypot(f.d[:, 0], f.d[:, 1])))
        P += np.outer(f.d[k], f.d[k])
    w, v = np.linalg.eigh(P)
    a = v[:, int(np.argmax(w))]
    return float(math.atan2(a[1], a[0]))


class SwingLibrary:
    """Measured swings of every single-rotor loss, at cruise speeds along
    the track, with the four-rotor heading turned so the swing axis lies
    along the track.

    Attributes:
      hover_flights_yaw0: the four hover swings at heading 0 (body frame).
      hover_axis: their principal axis in the body frame [rad].
      track_yaw_offset: body heading minus track heading that aligns the
        hover swing axis with the track [rad].
      speeds: the measured cruise speeds [m/s] (0, the four-rotor cruise
        speed and 1.5 times it).
      flights: {(rotor, speed): SwingFlight} in the track frame.
      brake_flights: with ``planner.brake_swings``, the same losses while
        braking at those speeds (the set-point at the vehicle), else empty.
      brake_gain: the deceleration per speed of a braking flight, kd_xy [1/s].
    """

    # What a library is, once flown: kept in the persistent cache (rotorloss_drake.cache).
    _STATE = ("hover_flights_yaw0", "hover_axis", "track_yaw_offset", "speeds", "flights",
              "brake_flights", "brake_gain")
    # A library made by hand (tests, figures) that sets only the cruise fields
    # has no braking swings.
    brake_flights: dict = {}
    brake_gain = 0.0

    def __init__(self, config: Config, speeds: Sequence[float] | None = None,
                 duration: float = DURATION):
        # The flights read the whole configuration (the mission's closed loop).
        material = (dataclass_key(config), None if speeds is None else tuple(map(float, speeds)),
                    float(duration))
        state = cache.fetch("swing_library", material,
                            lambda: self._fly(config, speeds, duration), types=(SwingFlight,))
        for k in self._STATE:
            setattr(self, k, state[k])

    def _fly(self, config: Config, speeds, duration: float, batched: bool = False) -> dict:
        """Fly the swings (see the class doc; ``batched``: see
        :func:`fly_swings`); returns the state (``_STATE``)."""
        hover = fly_swings(config, [(r, 0.0, 0.0) for r in (1, 2, 3, 4)], duration, batched)
        self.hover_flights_yaw0 = hover
        self.hover_axis = swing_axis(hover)
        self.track_yaw_offset = -self.hover_axis
        if speeds is None:
            v = config.controller.position.cruise_speed
            v = v if math.isfinite(v) else 1.0
            speeds = (0.0, v, 1.5 * v)
        self.speeds = sorted(float(s) for s in speeds)
        self.flights: Dict[Tuple[int, float], SwingFlight] = {}
        c, s_ = math.cos(self.hover_axis), math.sin(self.hover_axis)
        cruise = [(r, sp, self.track_yaw_offset) for sp in self.speeds if sp != 0.0
                  for r in (1, 2, 3, 4)]
        flown = dict(zip([(r, sp) for r, sp, _ in cruise],
                         fly_swings(config, cruise, duration, batched)))
        for sp in self.speeds:
            for k, r in enumerate((1, 2, 3, 4)):
                if sp == 0.0:  # the heading-0 hover swing turned into the track frame (exact)
                    f = hover[k]
                    d = np.column_stack([c * f.d[:, 0] + s_ * f.d[:, 1],
                                         -s_ * f.d[:, 0] + c * f.d[:, 1]])
                    self.flights[(r, sp)] = dc.replace(f, d=d)
                else:
                    self.flights[(r, sp)] = flown[(r, sp)]
        self.brake_gain = float(config.controller.position.kd_xy)
        self.brake_flights = {}
        if config.planner.brake_swings:
            braking = dict(zip([(r, sp) for r, sp, _ in cruise],
                               fly_swings(config, cruise, duration, batched, brake=True)))
            self.brake_flights = {k: braking.get(k, f) for k, f in self.flights.items()}
        return {k: getattr(self, k) for k in self._STATE}

    def _all_flights(self):
        return list(self.flights.values()) + list(self.brake_flights.values())

    def excursion_m(self) -> float:
        """The largest swing in the library [m]."""
        return max(f.excursion_m for f in self._all_flights())

    def lateral_at(self, speed: float) -> float:
        """The largest sideways (across-track) swing at a cruise speed [m]
        (linear between the measured speeds, the last one beyond)."""
        tables = [self.flights] + ([self.brake_flights] if self.brake_flights else [])
        lat = [max(float(np.max(np.abs(f[(r, s)].d[:, 1]))) for r in (1, 2, 3, 4)
                   for f in tables) for s in self.speeds]
        return float(np.interp(speed, self.speeds, lat))

    def hover_excursion_m(self) -> float:
        """The largest swing of a loss at hover (heading 0) [m]."""
        return max(f.excursion_m for f in self.hover_flights_yaw0)

    def lateral_m(self) -> float:
        """The largest sideways (across-track) swing in the library [m]."""
        return self.lateral_at(self.speeds[-1])

    def displacement(self, rotor: int, speed: float, dt: float = 0.05,
                     braking: float = 0.0) -> np.ndarray:
        """(N, 2) track-frame swing of ``rotor`` at ``speed`` [m/s], linear
        between the measured speeds (the last one beyond), every ``dt`` s;
        ``braking`` in [0, 1] (with brake flights): linear between the
        cruise (0) and the braking swing (1) at that speed."""
        d = self._between_speeds(rotor, speed, dt, False)
        if braking > 0.0 and self.brake_flights:
            b = self._between_speeds(rotor, speed, dt, True)
            n = min(len(d), len(b))
            w = min(float(braking), 1.0)
            d = (1.0 - w) * d[:n] + w * b[:n]
        return d

    def _between_speeds(self, rotor: int, speed: float, dt: float, brake: bool):
        sp = self.speeds
        speed = min(max(speed, sp[0]), sp[-1])
        j = min(int(np.searchsorted(sp, speed, side="right")), len(sp) - 1)
        i = max(j - 1, 0)
        w = 0.0 if j == i else (speed - sp[i]) / (sp[j] - sp[i])
        a, b = self._on_grid(rotor, sp[i], dt, brake), self._on_grid(rotor, sp[j], dt, brake)
        n = min(len(a), len(b))
        return (1.0 - w) * a[:n] + w * b[:n]

    def _on_grid(self, rotor: int, speed: float, dt: float, brake: bool = False) -> np.ndarray:
        """A measured flight resampled every ``dt`` s (N, 2), made once."""
        cache = self.__dict__.setdefault("_grid", {})
        key = (rotor, speed, dt, brake)
        if key not in cache:
            f = (self.brake_flights if brake else self.flights)[(rotor, speed)]
            ts = np.arange(0.0, f.t[-1] + 1e-9, dt)
            cache[key] = np.column_stack([np.interp(ts, f.t, f.d[:, k]) for k in (0, 1)])
        return cache[key]

    def momentum(self, speed: float, dt: float = 0.05) -> np.ndarray:
        """(N,) along-track displacement that a cruise ``speed`` [m/s] adds to
        the hover swing, averaged over the four rotors [m]."""
        m = [self.displacement(r, speed, dt)[:, 0] - self.displacement(r, 0.0, dt)[:, 0]
             for r in (1, 2, 3, 4)]
        n = min(len(x) for x in m)
        return np.mean([x[:n] for x in m], axis=0)

    def predict(self, p_xy, heading: float, speed: float, dt: float = 0.05,
                lateral_speed: float = 0.0, braking: float = 0.0) -> List[np.ndarray]:
        """Predicted horizontal positions (N, 2) after each rotor's loss at
        ``p_xy`` [m], moving at ``speed`` [m/s] along the track ``heading``
        [rad] (the body heading less ``track_yaw_offset``) and at
        ``lateral_speed`` [m/s] to its left (that momentum is carried
        sideways as the library's along-track momentum is, on average);
        ``braking``: see :meth:`displacement`."""
        c, s = math.cos(heading), math.sin(heading)
        side = None
        if abs(lateral_speed) > 1e-3:
            side = math.copysign(1.0, lateral_speed) * self.momentum(abs(lateral_speed), dt)
        out = []
        for r in (1, 2, 3, 4):
            d = self.displacement(r, speed, dt, braking)
            if side is not None:
                n = min(len(d), len(side))
                d = d[:n].copy()
                d[:, 1] += side[:n]
            out.append(np.column_stack([p_xy[0] + c * d[:, 0] - s * d[:, 1],
                                        p_xy[1] + s * d[:, 0] + c * d[:, 1]]))
        return out


_LIBRARIES = KeyedCache(8)


def swing_library(config: Config) -> SwingLibrary:
    """The (per-process cached) swing library of a configuration."""
    return _LIBRARIES.get(dataclass_key(config), lambda: SwingLibrary(copy.deepcopy(config)))


def route_exposure(world, t, x, library: SwingLibrary, radius: float, margin: float = 0.0,
                   dt: float = 0.1, track_yaw_offset: float | None = None):
    """Exposure of a healthy flight (t (N,), plant state (17, N)) in ``world``:
    the track heading is the body heading less the offset (the swing turns
    with the body, whatever the velocity).  See :func:`exposure`."""
    off = library.track_yaw_offset if track_yaw_offset is None else track_yaw_offset
    return exposure(world, t, x[0:3].T, x[3:5].T, _track_heading(x, off), library, radius,
                    margin, dt)


def _track_heading(x, offset: float) -> np.ndarray:
    """Track heading [rad] (N,) of plant states ``x`` (17, N): the body
    heading less ``offset`` (the swing turns with the body)."""
    return np.array([math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
                     for q in x[6:10].T]) - offset


def planned_exposure(world, flight, library: SwingLibrary, radius: float, margin: float = 0.0,
                     dt: float = 0.1):
    """Exposure estimated from a planned flight's positions alone (N, 4: t,
    x, y, z): velocities by finite differences, the track heading that of
    the velocity (at rest: of the next motion), as the track-turned heading
    flies it.  For ranking candidate routes before one is flown."""
    t, p = flight[:, 0], flight[:, 1:4]
    ts = np.arange(t[0], t[-1] + 1e-9, 0.05)
    p = np.column_stack([np.interp(ts, t, p[:, k]) for k in range(3)])
    v = np.gradient(p[:, 0:2], ts, axis=0)
    hd = np.arctan2(v[:, 1], v[:, 0])  # aligned: along = speed, across = 0
    moving = np.hypot(v[:, 0], v[:, 1]) >= 0.05
    idx = np.flatnonzero(moving)
    if len(idx):  # at rest: the heading of the next (else last) motion
        nxt = np.minimum(np.searchsorted(idx, np.arange(len(ts))), len(idx) - 1)
        hd = np.where(moving, hd, hd[idx[nxt]])
    return exposure(world, ts, p, v, hd, library, radius, margin, dt)


def exposure(world, t, p, v, track_heading, library: SwingLibrary, radius: float,
             margin: float = 0.0, dt: float = 0.1):
    """Exposure of a flight: positions ``p`` (N, 3) [m], horizontal
    velocities ``v`` (N, 2) [m/s] and the track heading [rad] (N,), at times
    ``t`` (N,) [s].

    At every ``dt`` each rotor's loss is predicted by the library (turned to
    the track heading, or its reverse when the velocity points backward -
    the same four swings by the vehicle's half-turn symmetry -, with the
    velocity split along and across it) and checked against the world with the hull
    ``radius``; the sample is exposed if some prediction keeps less than
    ``margin`` [m].  Returns a dict: ``exposure`` (exposed fraction of the
    flight time), ``samples`` (t, exposed, worst predicted clearance [m]) and
    ``intervals`` [[t0, t1], ...] of exposed time.
    """
    rows = []
    for tk, j, paths in _swings(t, p, v, track_heading, library, dt):
        worst = np.inf
        for path in paths:
            pts = np.column_stack([path, np.full(len(path), p[j][2])])
            worst = min(worst, float(np.min(world.clearance(pts, radius))))
        rows.append((float(tk), worst < margin, worst))
    exposed = np.array([r[1] for r in rows], bool)
    intervals = []
    for k, e in enumerate(exposed):
        if e and (k == 0 or not exposed[k - 1]):
            intervals.append([rows[k][0], rows[k][0]])
        if e:
            intervals[-1][1] = rows[k][0] + dt
    return {"exposure": float(np.mean(exposed)) if len(exposed) else 0.0,
            "samples": rows, "intervals": intervals}


def _swings(t, p, v, track_heading, library: SwingLibrary, dt: float,
            swing_dt: float = SWING_DT):
    """Every ``dt`` s of a flight (see :func:`exposure`): (time [s], index
    of the flight sample, the four rotors' predicted swings (N, 2) [m],
    every ``swing_dt`` s from that time)."""
    for tk in np.arange(t[0], t[-1] + 1e-9, dt):
        j = min(int(np.searchsorted(t, tk)), len(t) - 1)
        h = float(track_heading[j])
        along = v[j][0] * math.cos(h) + v[j][1] * math.sin(h)
        across = -v[j][0] * math.sin(h) + v[j][1] * math.cos(h)
        if along < 0.0:
            h, along, across = h + math.pi, -along, -across
        braking = 0.0
        if library.brake_flights and along > 1e-3:
            braking = _braking(t, v, j, h, along, library.brake_gain)
        yield tk, j, library.predict(p[j][0:2], h, along, swing_dt, lateral_speed=across,
                                     braking=braking)


def _braking(t, v, j: int, h: float, along: float, gain: float) -> float:
    """How much a flight brakes at its sample j, in [0, 1]: its along-track
    deceleration (central difference of the velocities ``v`` (N, 2) at the
    times ``t``, along the heading ``h`` [rad]) over ``gain`` times its
    along-track speed (a braking swing flight's deceleration, kd v)."""
    i, k = max(j - 1, 0), min(j + 1, len(t) - 1)
    span = float(t[k] - t[i])
    if span <= 1e-9:
        return 0.0
    a = ((v[k][0] - v[i][0]) * math.cos(h) + (v[k][1] - v[i][1]) * math.sin(h)) / span
    return min(max(-a / (gain * along), 0.0), 1.0)


def swing_clearance(world, t, x, library: SwingLibrary, radius: float, preds=(),
                    dt: float = 0.1) -> float:
    """Least predicted clearance [m] of a loss anywhere along a four-rotor
    flight (t (N,) [s], plant state (17, N)): each rotor's swing from every
    ``dt`` s of it (the library, as :func:`route_exposure` predicts it),
    checked against the pillars and walls and against the movers'
    predictions ``preds`` at the times the swing passes (hull ``radius``
    [m]; no margin, no time tolerance).  inf for an empty flight."""
    t = np.asarray(t, float)
    if len(t) == 0:
        return np.inf
    track = _track_heading(x, library.track_yaw_offset)
    worst = np.inf
    for tk, j, paths in _swings(t, x[0:3].T, x[3:5].T, track, library, dt):
        pts = np.vstack(paths)
        worst = min(worst, float(np.min(world.clearance(
            np.column_stack([pts, np.full(len(pts), x[2, j])]), radius))))
        if preds:
            tau = tk + _swing_times(paths)
            worst = min(worst, float(np.min(predicted_clearance(preds, tau, pts, radius, 0.0))))
    return worst


def _swing_times(paths, swing_dt: float = SWING_DT) -> np.ndarray:
    """Times [s] after the loss of the stacked samples of ``paths`` (each
    every ``swing_dt`` s from 0)."""
    return np.concatenate([swing_dt * np.arange(len(p)) for p in paths])


def in_intervals(t: float, intervals, slack: float = 0.0) -> bool:
    """True if time ``t`` [s] lies in one of ``intervals`` (widened by ``slack``)."""
    return any(a - slack <= t <= b + slack for a, b in intervals)
