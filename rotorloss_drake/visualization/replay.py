"""Replays of logged flights in Meshcat, and saving them as self-contained HTML."""

from __future__ import annotations

import dataclasses as dc
import math
import os
import time as _time
from typing import Callable

import numpy as np

from .. import dynamics
from ..params import VehicleParams
from .scene import draw_delta_ball, draw_movers, draw_path, draw_world, frame_points, frame_world
from .style import VisualStyle, _as_xyz
from .vehicle import VehicleDrawer


def write_replay(meshcat, path, autoplay: bool = True) -> str:
    """Stop and publish the recording, write Meshcat's self-contained static
    HTML (scene, animation, time slider; opens offline) to ``path``.

    With ``autoplay`` the replay starts playing when opened; without, it
    shows the scene as last drawn (the end of the flight) until played.
    """
    meshcat.StopRecording()
    meshcat.get_mutable_recording().set_autoplay(autoplay)
    meshcat.PublishRecording()
    html = meshcat.StaticHtml()
    path = os.fspath(path)
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(html)
    return path


def wait_for_connection(meshcat, timeout: float = 10.0, poll: float = 0.1) -> bool:
    """Wait up to ``timeout`` [s] for a browser to connect; True if one did."""
    end = _time.monotonic() + timeout
    while meshcat.GetNumActiveConnections() == 0:
        if _time.monotonic() >= end:
            return False
        _time.sleep(poll)
    return True


# -- camera -----------------------------------------------------------------------


def _health_function(spec, t_log) -> Callable[[float], np.ndarray]:
    """None (healthy), a callable t -> (4,), an array (4,) or (4, N) on
    ``t_log``, or a list of RotorFailure."""
    if spec is None:
        return lambda _t: np.ones(4)
    if callable(spec):
        return lambda t: np.asarray(spec(t), dtype=float)
    if isinstance(spec, (list, tuple)) and (not spec or hasattr(spec[0], "rotors")):
        from ..failure import FailureSchedule
        sched = FailureSchedule([dc.replace(f) for f in spec])
        return sched.health_at
    a = np.asarray(spec, dtype=float)
    if a.shape == (4,):
        return lambda _t: a
    if a.ndim == 2 and a.shape[0] == 4 and a.shape[1] == len(t_log):
        def at(t):
            i = int(np.clip(np.searchsorted(t_log, t, side="right") - 1, 0, len(t_log) - 1))
            return a[:, i]
        return at
    raise ValueError(f"health of shape {a.shape}: need (4,), (4, N) with N = len(t) = "
                     f"{len(t_log)}, a function of t or a list of RotorFailure")


def _resample(t, x, tf) -> np.ndarray:
    """States (17, len(tf)) at times ``tf``: linear, quaternion sign-aligned
    and normalised."""
    n = len(t)
    if n == 1:
        return np.repeat(x[:, :1], len(tf), axis=1)
    i = np.clip(np.searchsorted(t, tf, side="right") - 1, 0, n - 2)
    dt = t[i + 1] - t[i]
    a = np.where(dt > 0, (tf - t[i]) / np.where(dt > 0, dt, 1.0), 0.0).clip(0.0, 1.0)
    x0, x1 = x[:, i], x[:, i + 1].copy()
    q0, q1 = x0[dynamics.QUAT], x1[dynamics.QUAT]
    flip = np.sum(q0 * q1, axis=0) < 0
    q1[:, flip] *= -1.0
    x1[dynamics.QUAT] = q1
    out = x0 + a * (x1 - x0)
    q = out[dynamics.QUAT]
    out[dynamics.QUAT] = q / np.linalg.norm(q, axis=0)
    return out


def replay_flight(meshcat, t, x, health=None, vehicle: VehicleParams | None = None,
                  world=None, path=None, rate: float = 1.0, realtime: bool = False,
                  fps: float = 30.0, delta: float | None = None,
                  style: VisualStyle | None = None, camera: bool = True) -> np.ndarray:
    """Animate a logged flight and record it (the saved HTML's time slider).

    Args:
      t: sample times (N,) [s]; x: plant states (17, N), or positions only
        (3, N) [m] (e.g. a planner's flight rows t, x, y, z transposed): the
        vehicle is then drawn level with its rotors at hover speed.
      health: rotor health: None (healthy), a function t -> (4,), an array
        (4,) or (4, N), or a list of RotorFailure (e.g. ``FlightResult.failures``;
        add ``RotorFailure(initial_failed, 0.0)`` for rotors lost from the start).
      world: a World to draw (ground, pillars, start, goal) first.
      path: the chosen path, waypoints (M, 2) at the world's altitude or (M, 3).
      delta: with ``path``, the delta-ball [m] follows the next waypoint (the
        first not yet entered, in order).
      realtime: also play it live, at ``rate`` times real time.
      fps: frames per second of the animation [1/s].
      camera: frame the world, or else the flight.
    Returns:
      the frame times [s].  The frames join any earlier recording on this
      Meshcat (``meshcat.DeleteRecording()`` first for a fresh one); save with
      :func:`write_replay`.
    """
    t = np.asarray(t, dtype=float).ravel()
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[0] not in (3, dynamics.STATE_SIZE) or x.shape[1] != len(t) \
            or not len(t):
        raise ValueError(f"states of shape {x.shape} for {len(t)} times: need "
                         f"({dynamics.STATE_SIZE}, N) or (3, N) with N = len(t) > 0")
    if x.shape[0] == 3:
        hover = np.array(dynamics.hover_state(vehicle if vehicle is not None
                                              else VehicleParams()))
        full = np.repeat(hover[:, None], len(t), axis=1)
        full[dynamics.POS] = x
        x = full
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate {rate!r}: must be a finite number > 0")
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps {fps!r}: must be a finite number > 0")
    health_at = _health_function(health, t)
    altitude = getattr(world, "altitude", None)
    waypoints = _as_xyz(path, altitude) if path is not None and len(path) else None
    if world is not None:
        draw_world(meshcat, world, style, camera=False)
    if waypoints is not None:
        draw_path(meshcat, waypoints, style)
    if camera:
        if world is not None:
            frame_world(meshcat, world, style)
        else:
            frame_points(meshcat, x[dynamics.POS].T)
    drawer = VehicleDrawer(meshcat, vehicle, style)
    drawer.setup()
    tf = np.arange(t[0], t[-1] + 0.5 / fps, 1.0 / fps)
    tf = tf[tf <= t[-1] + 1e-12]
    if tf[-1] < t[-1] - 1e-9:
        tf = np.append(tf, t[-1])
    xf = _resample(t, x, tf)
    if world is not None:  # moving obstacles and the sensing range (issue 13)
        draw_movers(meshcat, world, float(tf[0]), xf[0:2, 0], setup=True)
    meshcat.StartRecording(fps, True)
    wall0, k = _time.monotonic(), 0
    for j, tj in enumerate(tf):
        xj = xf[:, j]
        drawer.draw(float(tj), xj, health_at(float(tj)))
        if world is not None:
            draw_movers(meshcat, world, float(tj), xj[0:2], time=float(tj))
        if waypoints is not None and delta is not None:
            while k < len(waypoints) - 1 and \
                    np.linalg.norm(xj[dynamics.POS] - waypoints[k]) < delta:
                k += 1
            draw_delta_ball(meshcat, waypoints[k], delta, float(tj), style)
        if realtime:
            meshcat.SetSimulationTime(float(tj))
            wait = wall0 + (tj - tf[0]) / rate - _time.monotonic()
            if wait > 0:
                _time.sleep(wait)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    return tf
