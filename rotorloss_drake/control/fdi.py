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
and the mixers then allocate with the estimate (on four rotors only: with a
rotor lost, only a further loss is decided).  sigma is the
standard deviation of the estimate at hover, computed from the configured
sensor noise (:func:`estimate_sigma`), and z from the false-alarm budget.

Revision: a new faulty rotor that makes the lost set one without a
controller (two adjacent rotors) replaces the earlier decision - the
earlier rotor was misisolated, and the new evidence comes from a rotor the
controller still commands.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from .. import dynamics
from ..failure_cases import controllable_lost_sets
from ..params import VehicleParams
from ..sensors.params import SensorParams
from .fdi_design import (
    decide,
    decision_threshold,
    estimate_sigma,
    h_star,
    regressor,
    row_variances,
)

NEVER = -1.0e9  # [s] "long ago"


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
        # Without sensors (the true state, sampled) the filter is weighted
        # and thresholded for the default sensors: the same detector, noise-free.
        ref = sensors if sensors.enabled else SensorParams()
        gstd = max(ref.gyro_noise_std, 1e-6)
        astd = max(ref.accel_noise_std, 1e-5)
        self.sigma = estimate_sigma(vehicle, gstd, astd, self.period,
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
        self._var = row_variances(vehicle, gstd, astd, self.period)
        self._W = 1.0 / self._var
        oh = vehicle.hover_rotor_speed()
        Ah = regressor((0.0, 0.0, 0.0), [oh * oh] * 4, [oh] * 4, vehicle, self._geo) * \
            self.period
        # Ridge weight: 1 % of the steady information at hover along its
        # weakest direction (the yaw row's (h1 + h3) - (h2 + h4)).
        info = (Ah.T * self._W) @ Ah / (1.0 - self._lam)
        self._mu = 0.01 * float(np.min(np.linalg.eigvalsh(info)))
        self._spin_floor = 0.05 * vehicle.max_rotor_speed  # [rad/s]
        # A rotor is judged only above this modelled speed [rad/s] (0.47 of
        # the hover thrust for the paper's vehicle).
        self._obs_floor = 0.3 * vehicle.max_rotor_speed
        # Per-rotor wrench coefficients as arrays (the update's regressor).
        coef = np.array(self._geo.coef)
        k, yk, mxk, msd, s = (coef[:, j].tolist() for j in range(5))
        self._coef = (yk, mxk, msd, k, s)
        self._Wl = self._W.tolist()
        self._persist = max(1, int(round(fdi.persistence_time / self.period)))
        self._persist_weak = max(1, int(round(fdi.partial_persistence_time / self.period)))
        self.allowed = set(allowed_sets if allowed_sets is not None else controllable_lost_sets())
        self._meas = self.DeclareVectorInputPort("measured_state", 17)
        self._force = self.DeclareVectorInputPort("specific_force", 3)
        self._cmd = self.DeclareVectorInputPort("rotor_speed_command", 4)
        # Discrete state: what the outputs show ...
        self._h = self.DeclareDiscreteState(np.ones(4))            # detected health
        self._sw = self.DeclareDiscreteState(np.array([NEVER]))    # switch time
        self._est = self.DeclareDiscreteState(np.ones(4))          # normalised estimate
        self._rec = self.DeclareDiscreteState(np.array([np.nan, 0.0, 0, 0, 0, 0]))
        # ... and the filter, one vector (one read and one write per sample):
        # least-squares estimate (4), P (16), r (4), previous gyro (3),
        # modelled speeds at the last two samples (4 + 4), speed residual
        # EWMA (4), persistence counters below the threshold and below h*
        # (4 + 4), samples since the estimate (re)started (1).
        self._f = self.DeclareDiscreteState(self._cold(np.ones(4), np.zeros(4)))
        # No decision before the estimate has seen this many samples.
        self._warmup = int(math.ceil(2.0 * fdi.window_time_constant / self.period))
        self.DeclareStateOutputPort("detected_health", self._h)
        self.DeclareStateOutputPort("switch_time", self._sw)
        self.DeclareStateOutputPort("estimated_health", self._est)
        self.DeclareStateOutputPort("decision_record", self._rec)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    # -- set-up -------------------------------------------------------------
    # (_OM_A, _OM_B: the two samples of _OM; _PR: P and r together.)
    _OM_A, _OM_B, _PR = slice(27, 31), slice(31, 35), slice(4, 24)
    _HRAW, _P, _R, _W0, _OM, _SRES, _CNT, _AGE = (slice(0, 4), slice(4, 20), slice(20, 24),
                                                  slice(24, 27), slice(27, 35), slice(35, 39),
                                                  slice(39, 47), 47)
    _SIZE = 48

    @classmethod
    def _cold(cls, hraw, speeds):
        z = np.zeros(cls._SIZE)
        z[cls._HRAW] = hraw
        z[cls._OM] = np.concatenate([speeds, speeds])
        return z

    def set_detected(self, context, health, switch_time=NEVER):
        """Start with ``health`` already decided (rotors lost before the
        flight), the filter cold."""
        h = np.asarray(health, dtype=float)
        speeds = context.get_discrete_state(self._f).get_value()[self._OM][4:]
        context.SetDiscreteState(self._h, h)
        context.SetDiscreteState(self._sw, np.array([float(switch_time)]))
        context.SetDiscreteState(self._est, np.where(h > 0, 1.0, 0.0))
        context.SetDiscreteState(self._rec, np.array([np.nan, 0.0, 0, 0, 0, 0]))
        context.SetDiscreteState(self._f, self._cold(np.where(h > 0, 1.0, 0.0), speeds))

    def set_initial_speeds(self, context, speeds):
        """The modelled rotor speeds at the start [rad/s] (the plant's)."""
        z = context.get_discrete_state(self._f).get_value().copy()
        om = np.asarray(speeds, dtype=float)
        z[self._OM] = np.concatenate([om, om])
        context.SetDiscreteState(self._f, z)

    # -- the update ---------------------------------------------------------
    # On plain floats (lists): it runs at every detector sample, and numpy's
    # per-call cost on 4-vectors was most of it (docs/control.md, session 27).
    def _update(self, context, ds):
        vp = self.vehicle
        x = self._meas.Eval(context).tolist()
        w = x[10:13]
        f2 = self._force.Eval(context).tolist()[2]
        cmd = self._cmd.Eval(context).tolist()
        detl = context.get_discrete_state(self._h).get_value().tolist()
        lost = tuple(i + 1 for i in range(4) if detl[i] <= 0.0)
        z = context.get_discrete_state(self._f).get_value().tolist()
        # Modelled speeds at the two samples the measurements read now were
        # taken at (every held input is one period old at an update).
        om_a, om_b = z[self._OM_A], z[self._OM_B]
        age = z[self._AGE]
        hraw = z[self._HRAW]
        estl0 = context.get_discrete_state(self._est).get_value().tolist()
        est = estl0
        dt, lam = self.period, self._lam
        active = [i for i in range(4) if detl[i] > 0.0]
        if age > 0:
            w0 = z[self._W0]
            p, q, rr = (0.5 * (w[0] + w0[0]), 0.5 * (w[1] + w0[1]), 0.5 * (w[2] + w0[2]))
            om2 = [0.5 * (a * a + b * b) for a, b in zip(om_a, om_b)]
            om1 = [0.5 * (a + b) for a, b in zip(om_a, om_b)]
            Jrq, Jrp = vp.Jr * q, vp.Jr * p
            yk, mxk, msd, kk, s = self._coef
            A = ([(yk[i] * om2[i] - Jrq * s[i] * om1[i]) * dt for i in range(4)],
                 [(mxk[i] * om2[i] + Jrp * s[i] * om1[i]) * dt for i in range(4)],
                 [msd[i] * om2[i] * dt for i in range(4)],
                 [kk[i] * (om_b[i] * om_b[i]) * dt for i in range(4)])
            Jx, Jy, Jz = vp.Jxx, vp.Jyy, vp.Jzz
            dw = [w[0] - w0[0], w[1] - w0[1], w[2] - w0[2]]
            # Thrust: m f_z plus the drag's z_B share (drag from mocap velocity).
            qw, qx, qy, qz = x[6:10]
            n2 = qw * qw + qx * qx + qy * qy + qz * qz
            b = vp.b_drag
            vx, vy, vz = x[3:6]
            drag_z = (2.0 * (qx * qz + qw * qy) * b[0] * vx + 2.0 * (qy * qz - qw * qx) * b[1] * vy
                      + (qw * qw - qx * qx - qy * qy + qz * qz) * b[2] * vz) / n2
            y = (Jx * dw[0] + dt * (Jz - Jy) * q * rr,
                 Jy * dw[1] + dt * (Jx - Jz) * rr * p,
                 Jz * dw[2] + dt * ((Jy - Jx) * p * q + vp.gamma_yaw * rr),
                 dt * vp.mass * (f2 + drag_z))
            W = self._Wl
            # A jump of the residual (a rotor failing, chi^2 of the sample
            # against the current estimate above fdi.reset_chi2) restarts the
            # least squares on the new data alone: mixed with the samples
            # before it, the weakly seen direction would swing.
            chi2 = 0.0
            for k in range(4):
                Ak = A[k]
                e = y[k] - (Ak[0] * hraw[0] + Ak[1] * hraw[1] + Ak[2] * hraw[2]
                            + Ak[3] * hraw[3])
                chi2 += W[k] * e * e
            keep = 0.0 if chi2 > self.fp.reset_chi2 else lam
            P, r = z[self._P], z[self._R]
            # P = keep P + A^T W A, r = keep r + A^T W y (P kept symmetric).
            for i in range(4):
                wa = [W[k] * A[k][i] for k in range(4)]
                r[i] = keep * r[i] + (wa[0] * y[0] + wa[1] * y[1] + wa[2] * y[2]
                                      + wa[3] * y[3])
                for j in range(i, 4):
                    v = keep * P[4 * i + j] + (wa[0] * A[0][j] + wa[1] * A[1][j]
                                               + wa[2] * A[2][j] + wa[3] * A[3][j])
                    P[4 * i + j] = P[4 * j + i] = v
            # Ridge toward the last estimate: a rotor the data do not excite
            # (commanded to rest, or barely turning in a hard manoeuvre) keeps
            # it, instead of the others absorbing what it made meanwhile.
            mu = self._mu
            hl = solve_spd4([P[0] + mu, P[1], P[2], P[3], P[4], P[5] + mu, P[6], P[7],
                             P[8], P[9], P[10] + mu, P[11], P[12], P[13], P[14], P[15] + mu],
                            [r[i] + mu * hraw[i] for i in range(4)])
            floor = self._spin_floor
            # Only a rotor turning fast enough is judged: at a few tens of
            # rad/s (stopped by its case, or starting again) it makes a few
            # mN, and any model error reads as a large change of h.
            seen = [om_b[i] > self._obs_floor for i in range(4)]
            top = max(max((hl[i] for i in range(4) if seen[i]), default=1.0), 1e-6)
            est = [min(1.0, max(-1.0, hl[i] / top)) if seen[i]
                   else (0.0 if (detl[i] <= 0.0 and om_b[i] <= floor) else estl0[i])
                   for i in range(4)]
            z[self._P] = P
            z[self._R] = r
            z[self._HRAW] = hl
            if self.telemetry:
                z[self._SRES] = [lam * v + (1 - lam) * (x[13 + i] - om_b[i])
                                 for i, v in enumerate(z[self._SRES])]
        # Propagate the motor model over the interval that just ended, with
        # the command held over it.  At the first update (the start) nothing
        # has been applied yet: the held command is the one about to be.
        omax, alpha = vp.max_rotor_speed, self._alpha
        z[self._OM_A] = om_b
        if age > 0:
            z[self._OM_B] = [ob + alpha * (min(max(c, 0.0), omax) - ob) for ob, c in zip(om_b, cmd)]
        z[self._W0] = w
        z[self._AGE] = age + 1
        ds.set_value(self._est, np.array(est))
        if age < self._warmup:
            ds.set_value(self._f, np.array(z))
            return EventStatus.Succeeded()
        # Decide.
        estl = est
        sres = z[self._SRES]
        cnt = z[self._CNT]
        slow = [self.telemetry and abs(sres[i]) > self.speed_threshold for i in range(4)]
        seen = [om_b[i] > self._obs_floor for i in range(4)]
        low = [(estl[i] < self.threshold and seen[i]) or slow[i] for i in range(4)]
        gone = [(estl[i] < self.hstar and seen[i]) or slow[i] for i in range(4)]
        for i in range(4):
            cnt[i] = cnt[i] + 1 if (low[i] and detl[i] > 0.0) else 0
            cnt[4 + i] = cnt[4 + i] + 1 if (gone[i] and detl[i] > 0.0) else 0
        z[self._CNT] = cnt
        pl = self._persist
        new = list(detl)
        # Weak rotors still flown: allocate with the estimate - on four
        # rotors only.  With a rotor lost the vehicle spins up, and the yaw
        # row (the weakest) reads an inertia error times the spin-up as a
        # loss of effectiveness; the reduced-attitude laws carry a modest
        # thrust error anyway (docs/control.md section 11).
        for i in (active if not lost else ()):
            if detl[i] < 1.0 or cnt[i] >= self._persist_weak:
                new[i] = min(1.0, max(estl[i], self.hstar))
        to_lose = [i + 1 for i in active if cnt[4 + i] >= pl]
        suspect = [i + 1 for i in active if gone[i] and cnt[4 + i] < pl]
        # The rotor opposite a lost one, if its estimate is below h* too: an
        # opposing pair lost reads, on the roll, pitch and thrust rows, as a
        # uniform loss; only the weak yaw row tells it, so the second rotor
        # lags the first.  (A single loss leaves the opposite rotor the
        # largest estimate.)  Decided alone, the single-loss spin-up would
        # stop it, unseen, until its lambda ramp ~4 s later.
        # Its last estimate counts even if it is too slow to judge now (the
        # four-rotor loop may have turned it down against the yaw the pair's
        # loss makes).  Below h*, not the weak threshold: in a single loss
        # the opposite rotor's estimate dips to ~0.6 for a few samples while
        # the least squares sorts the shared roll (or pitch) row out.
        for r in to_lose:
            o = (r + 1) % 4 + 1  # the opposite rotor
            if o - 1 in active and estl[o - 1] < self.hstar and o not in suspect:
                suspect.append(o)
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
            z[self._PR] = [0.0] * 20
            z[self._CNT] = [0.0] * 8
            z[self._AGE] = 1
        ds.set_value(self._f, np.array(z))
        if new != detl:
            rec = context.get_discrete_state(self._rec).get_value().copy()
            if rec[0] != rec[0]:
                rec[0] = t
            rec[1] += 1
            for i in range(4):
                if new[i] < 1.0:
                    rec[2 + i] = 1.0
            ds.set_value(self._rec, rec)
            ds.set_value(self._h, np.array(new))
        return EventStatus.Succeeded()


def solve_spd4(M, b):
    """x with M x = b for a symmetric positive definite 4 x 4 ``M`` (16
    floats, row-major) and ``b`` (4): Cholesky on plain floats (the
    detector's least squares, at every sample).  Raises ValueError if ``M``
    is not positive definite."""
    L = [0.0] * 16
    for i in range(4):
        for j in range(i + 1):
            s = M[4 * i + j]
            for k in range(j):
                s -= L[4 * i + k] * L[4 * j + k]
            if i == j:
                if not s > 0.0:
                    raise ValueError(f"solve_spd4: matrix not positive definite (pivot {s!r})")
                L[4 * i + i] = math.sqrt(s)
            else:
                L[4 * i + j] = s / L[4 * j + j]
    y = [0.0] * 4
    for i in range(4):
        s = b[i]
        for k in range(i):
            s -= L[4 * i + k] * y[k]
        y[i] = s / L[4 * i + i]
    x = [0.0] * 4
    for i in range(3, -1, -1):
        s = y[i]
        for k in range(i + 1, 4):
            s -= L[4 * k + i] * x[k]
        x[i] = s / L[4 * i + i]
    return x
