"""The certificate of a failure case's position loop: model, V, level, the
sampled check (:mod:`.position`), and the stop test of a certified FLY."""

from __future__ import annotations

import dataclasses as dc
import math
from typing import List, Optional

import numpy as np

from .. import cache
from ..builders import set_initial_conditions
from ..config import Config, dataclass_key
from ..control.design import design_case
from ..control.detector import FailureDetector
from ..failure_cases import FailureCase
from ..planning.flyer import ClosedLoopFlyer
from ..run import advance, ground_contact
from .certify import _log_volume, _vdot_max
from .flights import is_converged, sample_in_set
from .gram import sos_level_gram, whitened_series
from .lyapunov import decay_rate, saturation_level
from .position import (
    PositionLoopModel,
    caps_level,
    checked_caps_level,
    coordinates_of,
    position_loop_model,
    state_of,
)

# Default SDP solver of the position loop's program: SCS (first order).
# Clarabel's and CSDP's interior-point steps hold a dense matrix of the
# 252 x 252 Gram block's 31,878 entries squared and exhausted 24 GB.
POSITION_SOLVER = "SCS"
# Weight scales of the Lyapunov equation's Q per coordinate [coordinate units].
_SCALES = {"n_x": 0.05, "n_y": 0.05, "yaw": 0.1, "p": 1.0, "q": 1.0, "r": 1.0}


@dc.dataclass
class PositionRoaResult:
    """The certified region of one case's position loop (the CLI's JSON and
    the docs' table read this one record)."""

    failed: List[int]
    coordinates: List[str]  # names of x~ (errors from the fixed point x*)
    fixed_point: List[float]  # x* in the absolute coordinates (position.py module doc)
    solver: str
    solve_time_s: float
    lyapunov_matrix: List[List[float]]  # S of V = x~^T S x~
    lyapunov_q: str  # the Q of A^T S + S A = -Q: "identity" or "scaled"
    decay_rate: float  # of V along the linearisation [1/s]
    level: float  # certified rho: min(level_sos, level_caps, level_saturation)
    level_sos: float
    level_caps: float  # largest rho keeping every clip and gate inactive (checked)
    cap: str  # the cap that sets level_caps
    level_saturation: float
    limited_by: str  # "sos", "caps" or "saturation"
    position_radius_m: float  # largest |p - p_set| over the set [m]: the certified delta
    circle_radius_m: float  # |p*|: the spinning hover's circle about the set-point [m]
    semi_axes: dict
    vdot_max: float  # max of V_dot / V over 2000 states of the set (polynomial model) [1/s]
    sampled: dict  # {flown, converged, crashed, duration_s}: full closed-loop flights
    note: str = ""

    def to_dict(self) -> dict:
        return dc.asdict(self)


def _candidates(model: PositionLoopModel):
    """(name, S) from A^T S + S A = -Q, normalised to lambda_max(S) = 1."""
    from scipy.linalg import solve_continuous_lyapunov
    n = model.size
    d = np.array([_SCALES.get(c, 0.05 if c.startswith("z_") else 0.1)
                  for c in model.coordinates])
    out = []
    for name, Q in (("identity", np.eye(n)), ("scaled", np.diag(1.0 / d ** 2))):
        S = solve_continuous_lyapunov(model.A.T, -Q)
        S = 0.5 * (S + S.T)
        out.append((name, S / float(np.max(np.linalg.eigvalsh(S)))))
    return out


def certify_position(failed, config: Config, *, solver: str = POSITION_SOLVER,
                     samples: int = 100, seed: int = 0, duration: Optional[float] = None,
                     progress=None) -> PositionRoaResult:
    """Certify a region of attraction of one case's position loop about its
    hover, and fly ``samples`` states of it in the full closed loop.

    V: the closed-loop Lyapunov solution of the linearisation (two choices
    of Q, the one whose capped level encloses more volume); level: the SOS
    program of :mod:`.gram`, capped by the clips and gates and the rotor
    thrusts (:func:`.position.checked_caps_level`).
    """
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    model = position_loop_model(case, config)
    rng = np.random.default_rng(seed)

    def levels():
        scored = []
        for name, S in _candidates(model):
            caps, which = caps_level(model, S)
            sat = saturation_level(model, S)
            scored.append((name, S, caps, which, sat))
        name, S, caps, which, sat = max(scored,
                                        key=lambda c: _log_volume(c[1], min(c[2], c[4])))
        g = whitened_series(model.rates_fn, S, model.x_star)
        rho_sos, t_sos = sos_level_gram(g, model.size, solver)
        caps_checked, _ = checked_caps_level(model, S, min(caps, sat),
                                             np.random.default_rng(0))
        return {"q": name, "S": S, "rho_sos": rho_sos, "t_sos": t_sos,
                "caps": caps_checked, "cap": which, "sat": sat}
    # The SOS program (about a minute) read only the configuration: kept in
    # the persistent cache, shared by `rotorloss roa --loop position` and
    # the planner's certified delta.
    material = ("position_levels", tuple(case.failed), dataclass_key(config.vehicle),
                dataclass_key(config.controller), solver)
    lv = cache.fetch("position_levels", material, levels)
    name, S, rho_sos, t_sos = lv["q"], np.asarray(lv["S"]), lv["rho_sos"], lv["t_sos"]
    caps_checked, which, sat = lv["caps"], lv["cap"], lv["sat"]
    level = min(rho_sos, caps_checked, sat)
    limited = min((rho_sos, "sos"), (caps_checked, "caps"), (sat, "saturation"))[1]
    note = ""
    if rho_sos <= 0:
        note = "no SOS certificate found"
    Si = np.linalg.inv(S)
    if duration is None:
        slow = float(np.min(np.abs(np.linalg.eigvals(model.A).real)))
        # V of the position loop decays at its worst at decay_rate (0.05 1/s
        # for rotor 4): 5 time constants of the slowest mode, 6-20 s.
        duration = float(np.clip(5.0 / max(slow, 1e-9), 6.0, 20.0))
    sampled = {"flown": 0, "converged": 0, "crashed": 0, "duration_s": duration}
    vdot = float("nan")
    if level > 0:
        vdot = _vdot_max(model, S, level, rng)
        if samples:
            flights = PositionLoopFlights(model, config)
            for i, x in enumerate(sample_in_set(S, level, samples, rng)):
                crashed, xe = flights.fly(x, duration)
                sampled["flown"] += 1
                sampled["crashed"] += int(crashed)
                ok = (not crashed) and bool(is_converged(float(x @ S @ x), float(xe @ S @ xe),
                                                         level))
                sampled["converged"] += int(ok)
                if progress:
                    progress(i + 1, samples)
    pos = [model.coordinates.index(c) for c in ("x", "y", "z")]
    return PositionRoaResult(
        failed=list(case.failed), coordinates=list(model.coordinates),
        fixed_point=model.x_star.tolist(), solver=solver, solve_time_s=float(t_sos),
        lyapunov_matrix=S.tolist(), lyapunov_q=name, decay_rate=decay_rate(model.A, S),
        level=float(level), level_sos=float(rho_sos), level_caps=float(caps_checked), cap=which,
        level_saturation=float(sat), limited_by=limited,
        position_radius_m=model.position_radius(S, level),
        circle_radius_m=float(np.linalg.norm(model.x_star[pos])),
        semi_axes={c: float(math.sqrt(max(level, 0.0) * Si[i, i]))
                   for i, c in enumerate(model.coordinates)},
        vdot_max=vdot, sampled=sampled, note=note)


class PositionLoopFlights:
    """Flights of the full closed loop (plant with motors and saturation,
    sampled controller with its clips and gates) from model coordinates
    about a set-point: one diagram and Simulator, reused."""

    def __init__(self, model: PositionLoopModel, config: Config, altitude: float = 3.0):
        self.model = model
        self.flyer = ClosedLoopFlyer(config, model.case.failed, altitude)
        self.base = self.flyer.hover_node((0.0, 0.0)).x
        self.setpoint = (0.0, 0.0, altitude)

    def fly(self, x: np.ndarray, duration: float):
        """(crashed, x~ at the end) of a flight from model coordinates x."""
        fl, h, ctx = self.flyer, self.flyer.h, self.flyer.ctx
        x17, filt, z_att, z_pos = state_of(self.model, x, self.base, self.setpoint)
        ctx.SetTime(0.0)
        set_initial_conditions(fl.diagram, h, ctx, x17, goal=self.setpoint, filt=filt)
        if fl.failed:
            h.detector.set_detected(h.detector.GetMyContextFromRoot(ctx),
                                    self.model.case.health, FailureDetector.NEVER)
        set_integrals(h, ctx, fl.failed, z_att, z_pos, self.setpoint)
        fl._log.Clear()
        flight = advance(fl.sim, h, duration, [ground_contact()], log=fl._log)
        return flight.reason == "ground contact", flown_coordinates(
            self.model, h, ctx, fl.failed, self.setpoint)


def set_integrals(h, ctx, failed, z_att, z_pos, setpoint) -> None:
    """Write the attitude and position integrals into a closed loop's context."""
    if h.has_attitude_integral(failed):
        h.set_attitude_integral(ctx, failed, list(z_att))
    if h.has_position_integral:
        h.set_position_integral(ctx, np.zeros(3) if z_pos is None else z_pos, setpoint)


def flown_coordinates(model: PositionLoopModel, h, ctx, failed, setpoint,
                      yaw_desired: float = 0.0) -> np.ndarray:
    """x~ of a closed loop's context (plant, filter, integrals)."""
    x17 = h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
    filt = h.measurement_filter.GetMyContextFromRoot(ctx).get_continuous_state_vector() \
        .CopyToVector()
    z_att = h.attitude_integral(ctx, failed) if h.has_attitude_integral(failed) else ()
    z_pos = h.position_integral(ctx) if h.has_position_integral else None
    return coordinates_of(model, x17, filt, z_att, z_pos, setpoint, yaw_desired)


# --- What the planner reads: the certified set, cached ----------------------

@dc.dataclass
class PositionCertificate:
    """The certified set {x~^T S x~ <= level} of a case's position loop."""

    failed: tuple
    S: np.ndarray
    level: float
    position_radius: float  # [m]
    x_star: np.ndarray  # the fixed point (absolute coordinates)
    coordinates: tuple
    n_bar: np.ndarray  # the design point's world vertical in B [-]
    w_bar: np.ndarray  # ... and body rates [rad/s]

    @property
    def x_bar(self) -> dict:
        """As :class:`~.model.ClosedLoopModel` names it (for :func:`coordinates_of`)."""
        return {"n": self.n_bar, "w": self.w_bar}


def position_certificate(failed, config: Config,
                         result: Optional[PositionRoaResult] = None) -> PositionCertificate:
    """The case's certified set, from the persistent cache when it holds one
    for this configuration, else certified (no sampled flights; or taken
    from ``result``, a :func:`certify_position` of the same configuration)."""
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)

    def compute():
        r = result if result is not None else certify_position(case, config, samples=0)
        if r.level <= 0:
            raise ValueError(f"rotors {case.label() or 'none'} lost: no certified region "
                             f"of the position loop ({r.note or r.limited_by})")
        pt = design_case(case, config.vehicle, config.controller).final
        return PositionCertificate(tuple(case.failed), np.array(r.lyapunov_matrix), r.level,
                                   r.position_radius_m, np.array(r.fixed_point),
                                   tuple(r.coordinates), pt.n_bar.copy(), pt.w_bar.copy())
    material = ("position_certificate", tuple(case.failed), dataclass_key(config.vehicle),
                dataclass_key(config.controller))
    return cache.fetch("position_certificate", material, compute, types=(PositionCertificate,))


def certified_stop(cert: PositionCertificate, failed, yaw_desired: float = 0.0):
    """A FLY's stop on entering the certified set of its target: a factory
    ``stop(handles, target (3))`` -> StopCondition for
    :meth:`~rotorloss_drake.planning.flyer.ClosedLoopFlyer.simulate`.  V is
    evaluated only within ``position_radius`` of the target (the set lies
    inside that ball)."""
    r2 = cert.position_radius ** 2

    def factory(h, target):
        target = np.asarray(target, float)

        def cond(view):
            e = view.x[0:3] - target
            if e.dot(e) > r2:
                return None
            xt = flown_coordinates(cert, h, view.root, failed, target, yaw_desired)
            return "arrived" if float(xt @ cert.S @ xt) <= cert.level else None
        return cond
    return factory
