"""Failure detection and isolation (FDI) from measured signals.

:class:`ResidualDetector` estimates each rotor's effectiveness h_i (the
fraction of its modelled thrust and torque it delivers) from the gyro, the
accelerometer and the commanded rotor speeds, with the plant's own
equations (:mod:`rotorloss_drake.dynamics`):

- per controller sample k (period dt), over the last interval,
  ``J (w_k - w_{k-1}) + dt (w x J w + gamma r e3) = dt sum_i h_i (M_i + G_i)``
  (the rotor moments M_i and the gyroscopic terms G_i at the modelled speed
  of rotor i) and ``m f_z + drag = sum_i h_i k O_i^2`` (the thrust from the
  accelerometer's specific force): four equations, linear in h;
- the modelled speed O_i is the first-order motor lag of the commanded
  speed (the detector does not read the true rotor speeds);
- weighted least squares with exponential forgetting (time constant
  ``fdi.window_time_constant``), each row weighted by its noise variance;
- h is normalised by its largest active entry, so a uniform error (mass,
  thrust coefficient) does not read as a fault.

With rotor-speed telemetry (``sensors.telemetry``) a second residual
compares measured and modelled speeds: a rotor whose motor does not follow
its command is lost.

Decision (:func:`decide`): a rotor is *lost* (its case's controller takes
over and stops it) once its normalised estimate has stayed below h*
(:func:`h_star`), or its speed residual above the allowance, for
``fdi.persistence_time``; it is *weak* once the estimate has stayed below
``1 - (z sigma + fdi.model_allowance)`` for ``fdi.partial_persistence_time``,
and the mixers then allocate with the estimate.  sigma is the
standard deviation of the estimate at hover, computed from the configured
sensor noise (:func:`estimate_sigma`), and z from the false-alarm budget.

Revision: a new faulty rotor that makes the lost set one without a
controller (two adjacent rotors) replaces the earlier decision - the
earlier rotor was misisolated, and the new evidence comes from a rotor the
controller still commands.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from .. import dynamics
from ..failure_cases import controllable_lost_sets
from ..params import VehicleParams

NEVER = -1.0e9  # [s] "long ago"


def h_star(vp: VehicleParams, margin: float) -> float:
    """The effectiveness below which a rotor cannot carry its hover share
    f_hover = m g / 4 with ``margin`` x f_hover of headroom left:
    ``h* = (1 + margin) f_hover / (k O_max^2)`` [-] (capped at 1)."""
    f_hover = vp.mass * vp.gravity / 4.0
    return min(1.0, (1.0 + margin) * f_hover / (vp.k_thrust * vp.max_rotor_speed ** 2))


def _regressor(w, om2, om, vp: VehicleParams, geo):
    """(4, 4): per rotor (column), its moment about x, y, z [N m] and thrust
    [N] per unit effectiveness at rates ``w`` and speeds ``om`` (om2 = om^2)."""
    A = np.empty((4, 4))
    p, q, _ = w
    for i, (k, yk, mxk, msd, s) in enumerate(geo.coef):
        A[0, i] = yk * om2[i] - vp.Jr * q * s * om[i]
        A[1, i] = mxk * om2[i] + vp.Jr * p * s * om[i]
        A[2, i] = msd * om2[i]
        A[3, i] = k * om2[i]
    return A


def _row_variances(vp: VehicleParams, gyro_std: float, accel_std: float, dt: float):
    """Variances of the four residual rows per sample (moment rows in
    (N m s)^2 from the gyro difference, the thrust row in (N s)^2)."""
    J = (vp.Jxx, vp.Jyy, vp.Jzz)
    floor = 1e-12
    v = [2.0 * (J[i] * gyro_std) ** 2 + floor for i in range(3)]
    v.append((vp.mass * accel_std * dt) ** 2 + floor)
    return np.array(v)


def estimate_sigma(vp: VehicleParams, gyro_std: float, accel_std: float, dt: float,
                   tau: float) -> float:
    """Standard deviation of a rotor's effectiveness estimate at hover [-]
    (the largest over the four), for the filter of :class:`ResidualDetector`
    driven by white gyro noise ``gyro_std`` [rad/s] and accelerometer noise
    ``accel_std`` [m/s^2] per sample of ``dt`` [s].  Exact for the linear
    filter at the fixed hover regressor: the estimate error is
    ``P^-1 sum_k lam^(n-k) A^T W e_k``, with e_k the row noise (the gyro
    enters as a difference of successive samples)."""
    geo = dynamics.RotorGeometry(vp)
    oh = vp.hover_rotor_speed()
    A = _regressor((0.0, 0.0, 0.0), [oh * oh] * 4, [oh] * 4, vp, geo)
    A = A * np.array([dt, dt, dt, dt])[:, None]
    var = _row_variances(vp, gyro_std, accel_std, dt)
    W = np.diag(1.0 / var)
    lam = math.exp(-dt / tau)
    n = int(8 * tau / dt) + 2
    wts = lam ** np.arange(n)[::-1]  # weight of sample k = 0..n-1 at step n-1
    P = (wts.sum()) * A.T @ W @ A
    G = np.linalg.solve(P, A.T @ W)  # (4 h, 4 rows) per unit weighted residual
    J = np.array([vp.Jxx, vp.Jyy, vp.Jzz])
    # Gyro: row r of sample k is J_r (g_k - g_{k-1}); g_j enters sample j with
    # +w_j and sample j + 1 with -w_{j+1}.
    gw = np.append(wts, 0.0) - np.insert(wts, 0, 0.0)  # coefficient of g_j, j=-1..n-1
    cov = np.zeros((4, 4))
    for r in range(3):
        cov += np.outer(G[:, r], G[:, r]) * (J[r] * gyro_std) ** 2 * np.sum(gw ** 2)
    cov += np.outer(G[:, 3], G[:, 3]) * (vp.mass * accel_std * dt) ** 2 * np.sum(wts ** 2)
    return float(np.sqrt(np.max(np.diag(cov))))


def decision_threshold(sigma: float, rate_hz: float, fp) -> tuple:
    """(threshold on the normalised estimate, z) for the false-alarm budget
    ``fp.false_alarm_rate_per_hour`` over 4 rotors sampled at ``rate_hz``."""
    p = fp.false_alarm_rate_per_hour / (3600.0 * rate_hz * 4.0)
    z = NormalDist().inv_cdf(1.0 - min(p, 0.5))
    return 1.0 - (z * sigma + fp.model_allowance), z


def decide(lost: tuple, new_faulty, suspect, allowed) -> tuple:
    """The lost set after ``new_faulty`` rotors (persistently below h*) join
    ``lost``.

    In order: the union with the ``suspect`` rotors (below h* now, not yet
    for long: a simultaneous loss seen a few samples apart), if it has a
    controller (``allowed``); the union; the new rotors alone (a revision:
    the earlier rotor was misisolated); else ``lost`` unchanged."""
    union = tuple(sorted(set(lost) | set(new_faulty)))
    wider = tuple(sorted(set(union) | set(suspect)))
    for candidate in (wider, union, tuple(sorted(new_faulty))):
        if candidate in allowed:
            return candidate
    return lost


class ResidualDetector(LeafSystem):
    """Decides which rotors failed from measured signals (see the module
    docstring).

    .. pydrake_system::

        name: ResidualDetector
        input_ports:
        - measured_state
        - specific_force
        - rotor_speed_command
        output_ports:
        - detected_health
        - switch_time
        - estimated_health
        - decision_record

    - ``measured_state`` (17): the sensors' measured state held at the
      detector's period (the gyro rates w_B [rad/s]; with telemetry the
      rotor speeds [rad/s]); ``specific_force`` (3) [m/s^2, B]: the
      accelerometer; ``rotor_speed_command`` (4) [rad/s]: what the
      controller commands (the held command).
    - ``detected_health`` (4): 0 for a lost rotor, the estimated
      effectiveness for a faulty one still flown, 1 otherwise: what the
      switch, the position controller and the mixers read.
    - ``switch_time`` (1) [s]: time of the last change of the lost set.
    - ``estimated_health`` (4): the normalised least-squares estimate.
    - ``decision_record`` (6): first decision time [s] (NaN: none), number
      of decisions, and per rotor 1 if it was ever declared faulty.
    """

    def __init__(self, vehicle: VehicleParams, sensors, fdi, period: float,
                 allowed_sets=None):
        super().__init__()
        if not period > 0:
            raise ValueError(f"residual detector period {period!r} s: must be > 0")
        self.vehicle, self.fp, self.period = vehicle, fdi, float(period)
        self._geo = dynamics.RotorGeometry(vehicle)
        self.telemetry = bool(sensors.enabled and sensors.telemetry)
        gstd = sensors.gyro_noise_std if sensors.enabled else 0.0
        astd = sensors.accel_noise_std if sensors.enabled else 0.0
        self.sigma = estimate_sigma(vehicle, max(gstd, 1e-6), max(astd, 1e-5), self.period,
                                    fdi.window_time_constant)
        self.threshold, self.z = decision_threshold(self.sigma, 1.0 / self.period, fdi)
        self.hstar = h_star(vehicle, fdi.effectiveness_margin)
        if self.threshold <= self.hstar:
            self.threshold = self.hstar  # a weaker loss is not told from noise
        sstd = sensors.rotor_speed_noise_std if self.telemetry else 0.0
        lam = math.exp(-self.period / fdi.window_time_constant)
        # EWMA of a white speed residual: std sqrt((1 - lam) / (1 + lam)).
        self.speed_threshold = (self.z * sstd * math.sqrt((1 - lam) / (1 + lam))
                                + fdi.speed_allowance * vehicle.max_rotor_speed)
        self._lam = lam
        self._alpha = 1.0 - math.exp(-self.period / vehicle.motor_time_constant)
        self._var = _row_variances(vehicle, max(gstd, 1e-6), max(astd, 1e-5), self.period)
        self._W = 1.0 / self._var
        oh = vehicle.hover_rotor_speed()
        Ah = _regressor((0.0, 0.0, 0.0), [oh * oh] * 4, [oh] * 4, vehicle, self._geo) * \
            self.period
        # Ridge weight: 1 % of the steady information at hover along its
        # weakest direction (the yaw row's (h1 + h3) - (h2 + h4)).
        info = (Ah.T * self._W) @ Ah / (1.0 - self._lam)
        self._mu = 0.01 * float(np.min(np.linalg.eigvalsh(info)))
        self._spin_floor = 0.05 * vehicle.max_rotor_speed  # [rad/s]
        self._persist = max(1, int(round(fdi.persistence_time / self.period)))
        self._persist_weak = max(1, int(round(fdi.partial_persistence_time / self.period)))
        self.allowed = set(allowed_sets if allowed_sets is not None else controllable_lost_sets())
        self._meas = self.DeclareVectorInputPort("measured_state", 17)
        self._force = self.DeclareVectorInputPort("specific_force", 3)
        self._cmd = self.DeclareVectorInputPort("rotor_speed_command", 4)
        # Discrete state.
        self._h = self.DeclareDiscreteState(np.ones(4))            # detected health
        self._sw = self.DeclareDiscreteState(np.array([NEVER]))    # switch time
        self._est = self.DeclareDiscreteState(np.ones(4))          # normalised estimate
        self._hraw = self.DeclareDiscreteState(np.ones(4))         # least-squares estimate
        self._rec = self.DeclareDiscreteState(np.array([np.nan, 0.0, 0, 0, 0, 0]))
        # Filter: P (16), r (4), previous gyro (3), modelled speeds at the
        # last two samples (4 + 4), speed residual EWMA (4), persistence
        # counters below the threshold and below h* (4 + 4), samples since
        # the estimate (re)started (1).
        self._P = self.DeclareDiscreteState(np.zeros(16))
        self._r = self.DeclareDiscreteState(np.zeros(4))
        self._w0 = self.DeclareDiscreteState(np.zeros(3))
        self._om = self.DeclareDiscreteState(np.zeros(8))
        self._sres = self.DeclareDiscreteState(np.zeros(4))
        self._cnt = self.DeclareDiscreteState(np.zeros(8))
        self._age = self.DeclareDiscreteState(np.zeros(1))
        # No decision before the estimate has seen this many samples.
        self._warmup = int(math.ceil(2.0 * fdi.window_time_constant / self.period))
        self.DeclareStateOutputPort("detected_health", self._h)
        self.DeclareStateOutputPort("switch_time", self._sw)
        self.DeclareStateOutputPort("estimated_health", self._est)
        self.DeclareStateOutputPort("decision_record", self._rec)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    # -- set-up -------------------------------------------------------------
    def set_detected(self, context, health, switch_time=NEVER):
        """Start with ``health`` already decided (rotors lost before the
        flight), the filter cold."""
        h = np.asarray(health, dtype=float)
        context.SetDiscreteState(self._h, h)
        context.SetDiscreteState(self._sw, np.array([float(switch_time)]))
        context.SetDiscreteState(self._est, np.where(h > 0, 1.0, 0.0))
        context.SetDiscreteState(self._hraw, np.where(h > 0, 1.0, 0.0))
        context.SetDiscreteState(self._age, np.zeros(1))
        context.SetDiscreteState(self._rec, np.array([np.nan, 0.0, 0, 0, 0, 0]))
        for i, n in ((self._P, 16), (self._r, 4), (self._sres, 4), (self._cnt, 8),
                     (self._w0, 3)):
            context.SetDiscreteState(i, np.zeros(n))

    def set_initial_speeds(self, context, speeds):
        """The modelled rotor speeds at the start [rad/s] (the plant's)."""
        om = np.asarray(speeds, dtype=float)
        context.SetDiscreteState(self._om, np.concatenate([om, om]))

    # -- the update ---------------------------------------------------------
    def _update(self, context, ds):
        vp = self.vehicle
        x = self._meas.Eval(context)
        w = x[10:13]
        f = self._force.Eval(context)
        cmd = self._cmd.Eval(context)
        det = context.get_discrete_state(self._h).get_value()
        lost = tuple(i + 1 for i in range(4) if det[i] <= 0.0)
        om = context.get_discrete_state(self._om).get_value()
        om_a, om_b = om[:4], om[4:]  # at the previous and the current sample
        age = context.get_discrete_state(self._age).get_value()[0]
        primed = age > 0
        w0 = context.get_discrete_state(self._w0).get_value()
        P = context.get_discrete_state(self._P).get_value().reshape(4, 4)
        r = context.get_discrete_state(self._r).get_value()
        est = context.get_discrete_state(self._est).get_value().copy()
        hraw = context.get_discrete_state(self._hraw).get_value()
        cnt = context.get_discrete_state(self._cnt).get_value().copy()
        sres = context.get_discrete_state(self._sres).get_value().copy()
        dt, lam = self.period, self._lam
        active = [i for i in range(4) if det[i] > 0.0]
        if primed:
            wm = 0.5 * (w + w0)
            om2 = 0.5 * (om_a ** 2 + om_b ** 2)
            A = _regressor(wm, om2, 0.5 * (om_a + om_b), vp, self._geo) * dt
            Jw = np.array([vp.Jxx * wm[0], vp.Jyy * wm[1], vp.Jzz * wm[2]])
            y = np.empty(4)
            y[0:3] = np.array([vp.Jxx, vp.Jyy, vp.Jzz]) * (w - w0) + dt * np.cross(wm, Jw)
            y[2] += dt * vp.gamma_yaw * wm[2]
            # Thrust: m f_z plus the drag's z_B share (drag from mocap velocity).
            R = np.array(dynamics.rotation_matrix(x[6:10].tolist()))
            drag_b = R.T @ (np.asarray(vp.b_drag) * x[3:6])
            y[3] = dt * vp.mass * (f[2] + drag_b[2])
            A[3] = _regressor(w, om_b ** 2, om_b, vp, self._geo)[3] * dt
            P = lam * P + (A.T * self._W) @ A
            r = lam * r + (A.T * self._W) @ y
            # Ridge toward the last estimate: a rotor the data do not excite
            # (commanded to rest, or barely turning in a hard manoeuvre) keeps
            # it, instead of the others absorbing what it made meanwhile.
            hraw = np.linalg.solve(P + self._mu * np.eye(4), r + self._mu * hraw)
            flown = [i for i in range(4) if det[i] > 0.0 or om_b[i] > self._spin_floor]
            top = max(max((float(hraw[i]) for i in flown), default=1.0), 1e-6)
            est = np.clip(hraw / top, -1.0, 1.0)
            for i in range(4):
                if det[i] <= 0.0 and om_b[i] <= self._spin_floor:
                    est[i] = 0.0
            if self.telemetry:
                sres = lam * sres + (1 - lam) * (x[13:17] - om_b)
        # Propagate the motor model with the command held over the next interval.
        c = np.clip(cmd, 0.0, vp.max_rotor_speed)
        om_next = om_b + self._alpha * (c - om_b)
        ds.set_value(self._om, np.concatenate([om_b, om_next]))
        ds.set_value(self._w0, w)
        ds.set_value(self._age, np.array([age + 1]))
        ds.set_value(self._P, P.reshape(-1))
        ds.set_value(self._r, r)
        ds.set_value(self._est, est)
        ds.set_value(self._hraw, hraw)
        ds.set_value(self._sres, sres)
        if age < self._warmup:
            return EventStatus.Succeeded()
        # Decide.
        slow = [self.telemetry and abs(sres[i]) > self.speed_threshold for i in range(4)]
        low = [est[i] < self.threshold or slow[i] for i in range(4)]
        gone = [est[i] < self.hstar or slow[i] for i in range(4)]
        for i in range(4):
            cnt[i] = cnt[i] + 1 if (low[i] and det[i] > 0.0) else 0
            cnt[4 + i] = cnt[4 + i] + 1 if (gone[i] and det[i] > 0.0) else 0
        ds.set_value(self._cnt, cnt)
        p = self._persist
        new = det.copy()
        for i in active:  # weak rotors still flown: allocate with the estimate
            if det[i] < 1.0 or cnt[i] >= self._persist_weak:
                new[i] = min(1.0, max(est[i], self.hstar))
        to_lose = [i + 1 for i in active if cnt[4 + i] >= p]
        suspect = [i + 1 for i in active if gone[i] and cnt[4 + i] < p]
        new_lost = decide(lost, to_lose, suspect, self.allowed) if to_lose else lost
        t = context.get_time()
        if new_lost != lost:
            for i in range(4):
                if (i + 1) in new_lost:
                    new[i] = 0.0
                elif (i + 1) in lost:  # revised: flown again, re-estimated
                    new[i] = 1.0
            ds.set_value(self._sw, np.array([t]))
            # Restart the estimate of the rotors flown now.
            ds.set_value(self._P, np.zeros(16))
            ds.set_value(self._r, np.zeros(4))
            ds.set_value(self._cnt, np.zeros(8))
            ds.set_value(self._age, np.ones(1))
        if not np.array_equal(new, det):
            rec = context.get_discrete_state(self._rec).get_value().copy()
            if rec[0] != rec[0]:
                rec[0] = t
            rec[1] += 1
            for i in range(4):
                if new[i] < 1.0:
                    rec[2 + i] = 1.0
            ds.set_value(self._rec, rec)
            ds.set_value(self._h, new)
        return EventStatus.Succeeded()
