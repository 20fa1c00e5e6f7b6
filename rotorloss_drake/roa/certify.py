"""The certificate of one case: model, V, level, the sampled check
(see the package doc)."""

from __future__ import annotations

import dataclasses as dc
import math
from typing import List, Optional

import numpy as np

from ..config import Config
from ..failure_cases import FailureCase
from .flights import (
    FullLoopFlights,
    converged_batch,
    domain_level,
    flight_duration,
    is_converged,
    quadratic_form,
    sample_in_set,
    simulated_level,
)
from .lyapunov import lyapunov_candidates, saturation_level, sos_level
from .model import DEFAULT_ORDER, DEFAULT_SAMPLES, closed_loop_model


@dc.dataclass
class RoaResult:
    """The certified region of one failure case and its checks (the CLI's
    JSON, the docs' table and the figure read this one record)."""

    failed: List[int]  # lost rotors ([] = four rotors)
    coordinates: List[str]  # names of the reduced coordinates (errors from x_bar)
    equilibrium: dict  # n (3) [-], omega_body (3) [rad/s], rotor_speeds (4) [rad/s]
    order: int  # Taylor order of the polynomial model [-]
    solver: str  # the SDP solver of the SOS program
    solve_time_s: float  # wall time of the SOS program(s) [s]
    multiplier_degree: int  # degree of the SOS multiplier lambda [-]
    lyapunov_matrix: List[List[float]]  # S of V = x~^T S x~ [1 / coordinate units^2]
    lyapunov_source: str  # "riccati", or "riccati+lyapunov" (blend > 0)
    lyapunov_blend: float  # share of the closed-loop Lyapunov solution in S [-]
    extra_weight: Optional[float]  # S entry of a coordinate the design leaves out
    decay_rate: float  # of V along the linearisation [1/s]
    level: float  # the certified rho of V <= rho [-]: min(level_sos, level_saturation)
    level_sos: float  # rho certified by the SOS program for the polynomial model [-]
    level_saturation: float  # largest rho in which no rotor thrust saturates [-]
    limited_by: str  # "saturation" or "sos": which of the two sets the level
    ball_radius: float  # largest ball |x~| <= r inside the set: sqrt(rho / lambda_max(S))
    volume_radius: float  # radius of the ball of the set's volume: (rho^n / det S)^(1/2n)
    semi_axes: dict  # per coordinate, the set's extent |x_i| <= sqrt(rho (S^-1)_ii)
    vdot_max: float  # max of V_dot / V over 2000 states in the set (polynomial model) [1/s]
    sampled: dict  # {flown, converged, crashed, duration_s}: full closed-loop flights
    # Largest level whose sampled boundary states all converge [-]: in the
    # polynomial model and in the true reduced loop (saturating mixer);
    # None when not computed.
    level_simulated_polynomial: Optional[float] = None
    level_simulated_reduced: Optional[float] = None
    simulated_at_chart_limit: bool = False  # a simulated level reached domain_level
    note: str = ""

    def to_dict(self) -> dict:
        return dc.asdict(self)


def _log_volume(S, level) -> float:
    """log of the volume of {x^T S x <= level}, up to a constant."""
    if level <= 0:
        return -math.inf
    return 0.5 * S.shape[0] * math.log(level) - 0.5 * float(np.linalg.slogdet(S)[1])


def _vdot_max(model, S, level, rng, count=2000) -> float:
    X = sample_in_set(S, level, count, rng)
    V = quadratic_form(S, X)
    Vd = 2.0 * np.einsum("ni,ij,nj->n", X, S, model.evaluate(X))
    return float(np.max(Vd / np.maximum(V, 1e-300)))


def certify(failed, config: Config, *, solver: str = "Clarabel", order: int = DEFAULT_ORDER,
            samples: int = DEFAULT_SAMPLES, seed: int = 0, duration: Optional[float] = None,
            simulated: bool = False, simulated_samples: int = 60,
            progress=None) -> RoaResult:
    """Certify the region of attraction of one case and fly ``samples``
    states inside it in the full closed loop (module doc).

    The multiplier degree is 0 unless that certifies less than the
    saturation level, then 2.  ``simulated``: also the levels up to which
    sampled boundary states converge in the polynomial model and in the
    true reduced loop (:func:`simulated_level`).  ``progress(i, n)`` is
    called per flight.
    """
    case = failed if isinstance(failed, FailureCase) else FailureCase.of(failed)
    model = closed_loop_model(case, config, order)
    rng = np.random.default_rng(seed)
    cands = lyapunov_candidates(model, config)
    note = ""
    if not cands:
        raise ValueError(f"rotors {case.label()} lost: no quadratic V decreases along the "
                         "linearised closed loop")
    # Pass 1, multiplier degree 0 (a fraction of a second each): the Riccati
    # V if it certifies a level, else the candidate of largest certified volume.
    t_total, scored = 0.0, []
    for lyap in cands:
        sat = saturation_level(model, lyap.S)
        rho, t = sos_level(model, lyap.S, solver, 0)
        t_total += t
        scored.append((lyap, sat, rho))
        if lyap.blend == 0 and rho > 0:
            break
    riccati = [c for c in scored if c[0].blend == 0 and c[2] > 0]
    lyap, sat, rho_sos = riccati[0] if riccati else max(
        scored, key=lambda c: _log_volume(c[0].S, min(c[1], c[2])))
    deg = 0
    # Pass 2, degree 2, where degree 0 certifies less than the saturation
    # level (at most 5 coordinates: with 6 the program takes minutes).
    if rho_sos < sat and model.size <= 5:
        rho, t = sos_level(model, lyap.S, solver, 2)
        t_total += t
        if rho > rho_sos:
            rho_sos, deg = rho, 2
    if rho_sos <= 0:
        note = "no SOS certificate found for any candidate V"
    elif lyap.blend > 0:
        note = (f"the Riccati V alone certifies nothing; S adds {lyap.blend:g} x the "
                "closed-loop Lyapunov solution")
    S = lyap.S
    level = min(rho_sos, sat)
    n = model.size
    eig = np.linalg.eigvalsh(S)
    Si = np.linalg.inv(S)
    if duration is None:
        duration = flight_duration(model)
    sampled = {"flown": 0, "converged": 0, "crashed": 0, "duration_s": duration}
    vdot = float("nan")
    lvl_poly = lvl_red = None
    sim_capped = False
    if level > 0:
        vdot = _vdot_max(model, S, level, rng)
        if samples:
            flights = FullLoopFlights(model, config)
            X0 = sample_in_set(S, level, samples, rng)
            for i, x in enumerate(X0):
                crashed, xe = flights.fly(x, duration)
                sampled["flown"] += 1
                sampled["crashed"] += int(crashed)
                ok = (not crashed) and bool(is_converged(float(x @ S @ x), float(xe @ S @ xe),
                                                         level))
                sampled["converged"] += int(ok)
                if progress:
                    progress(i + 1, samples)
        if simulated:
            upper = domain_level(model, S)
            lvl_poly, cap_p = simulated_level(model, S, level, upper, True, rng,
                                              simulated_samples)
            lvl_red, cap_r = simulated_level(model, S, level, upper, False, rng,
                                             simulated_samples)
            capped = [m for m, c in (("polynomial", cap_p), ("reduced", cap_r)) if c]
            sim_capped = bool(capped)
            if capped:
                note = (note + "; " if note else "") + (
                    f"simulated level ({', '.join(capped)}) reached the chart limit "
                    "|n_x|, |n_y| < 0.99 - |n_bar_xy| (a lower bound)")
    eq = {"n": model.x_bar["n"].tolist(), "omega_body": model.x_bar["w"].tolist(),
          "rotor_speeds": model.x_bar["rotor_speeds"].tolist()}
    return RoaResult(
        failed=list(case.failed), coordinates=list(model.coordinates), equilibrium=eq,
        order=order, solver=solver, solve_time_s=t_total, multiplier_degree=deg,
        lyapunov_matrix=S.tolist(), lyapunov_source=lyap.source, lyapunov_blend=lyap.blend,
        extra_weight=lyap.extra_weight, decay_rate=lyap.decay_rate, level=float(level),
        level_sos=float(rho_sos), level_saturation=float(sat),
        limited_by="saturation" if sat <= rho_sos else "sos",
        ball_radius=float(math.sqrt(level / eig[-1])),
        volume_radius=float((level ** n / float(np.prod(eig))) ** (0.5 / n)) if level > 0
        else 0.0,
        semi_axes={c: float(math.sqrt(level * Si[i, i])) for i, c in enumerate(model.coordinates)},
        vdot_max=vdot, sampled=sampled, level_simulated_polynomial=lvl_poly,
        level_simulated_reduced=lvl_red, simulated_at_chart_limit=sim_capped, note=note)


# --- Figure data, the table ----------------------------------------------

def slice_data(result: RoaResult, config: Config, points: int = 25) -> dict:
    """The (n_x, n_y) slice of a result's sets (the other coordinates at
    their equilibrium) and a ``points`` x ``points`` grid of states on it
    flown in the true reduced loop (saturating mixer): what the figure draws.

    Returns {"S2": 2x2 slice of S, "level", "level_simulated" (or None),
    "nx", "ny" (grid axes [-]), "converged" (points x points bool),
    "label"}.
    """
    model = closed_loop_model(result.failed, config, result.order)
    S = np.array(result.lyapunov_matrix)
    i, j = model.coordinates.index("n_x"), model.coordinates.index("n_y")
    S2 = S[np.ix_([i, j], [i, j])]
    top = max(result.level, result.level_simulated_reduced or 0.0)
    Si2 = np.linalg.inv(S2)
    ext = [1.6 * math.sqrt(top * Si2[k, k]) for k in range(2)]
    room = 0.95 - float(np.linalg.norm(model.x_bar["n"][:2]))
    ext = [min(e, room) for e in ext]
    gx, gy = np.linspace(-ext[0], ext[0], points), np.linspace(-ext[1], ext[1], points)
    X0 = np.zeros((points * points, model.size))
    XX, YY = np.meshgrid(gx, gy)
    X0[:, i], X0[:, j] = XX.ravel(), YY.ravel()
    ok = converged_batch(model, S, X0, flight_duration(model), False, result.level)
    return {"S2": S2, "level": result.level, "level_simulated": result.level_simulated_reduced,
            "nx": gx, "ny": gy, "converged": ok.reshape(points, points),
            "label": FailureCase(tuple(result.failed)).label()}
