"""Three rotors lost at once from hover (issue 22): what our plant says
about catching it, measured (docs/control.md section 7, "Three rotors lost
at once from hover").

- :func:`spin_up_bound`: the least time the one remaining rotor needs to
  spin the body up to the relaxed hover's yaw rate, exact from the plant's
  yaw equation (``Jzz r_dot = d Omega^2 - gamma r``, no other term), and
  what the same full-thrust flight does meanwhile (Drake ``Simulator`` on
  the plant).
- :func:`closed_loop_from_hover`: the three-lost controller switched in
  0.1 s after the loss at hover, flown high above the ground.
- :func:`collocation_attempt`: Drake's ``DirectCollocation`` (SNOPT) on the
  plant, from hover to the relaxed hover at rest, with the rotor-speed
  limit and an optional altitude floor.

Run ``python -m rotorloss_drake.studies.three_at_once [--collocation]``; it
prints one JSON object.
"""

import argparse
import json
import math
import time
from typing import Optional

import numpy as np
from pydrake.planning import DirectCollocation
from pydrake.solvers import SnoptSolver, SolverOptions
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput
from pydrake.trajectories import PiecewisePolynomial

from .. import dynamics
from ..config import Config
from ..equilibrium import equilibrium_state, solve_equilibrium
from ..failure import RotorFailure
from ..params import VehicleParams
from ..plant import RotorLossQuadrotor
from ..simulate import simulate_flight

LOST = (2, 3, 4)
HEALTH = [1.0, 0.0, 0.0, 0.0]


def _full_thrust_flight(vp: VehicleParams, duration: float, step: float = 1e-3):
    """The plant from four-rotor hover with rotors 2-4 gone at t = 0 and rotor
    1 commanded to its limit: (t [s], x (17 x n)), Drake's default
    integrator at accuracy 1e-8."""
    b = DiagramBuilder()
    plant = b.AddSystem(RotorLossQuadrotor(vp))
    cmd = b.AddSystem(ConstantVectorSource([vp.max_rotor_speed, 0.0, 0.0, 0.0]))
    health = b.AddSystem(ConstantVectorSource(HEALTH))
    b.Connect(cmd.get_output_port(), plant.get_rotor_speed_command_input_port())
    b.Connect(health.get_output_port(), plant.get_rotor_health_input_port())
    log = LogVectorOutput(plant.get_state_output_port(), b, step)
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant.GetMyContextFromRoot(ctx).SetContinuousState(
        np.array(dynamics.hover_state(vp, (0.0, 0.0, 0.0))))
    sim.get_mutable_integrator().set_target_accuracy(1e-8)
    sim.AdvanceTo(duration)
    data = log.FindLog(ctx)
    return data.sample_times(), data.data()


def spin_up_bound(vehicle: Optional[VehicleParams] = None) -> dict:
    """The least spin-up time to the relaxed hover's yaw rate r_bar, and the
    tumble that comes with it (SI units; rates in rad/s).

    With Jxx = Jyy the plant's yaw equation is ``Jzz r_dot = d Omega1^2 -
    gamma r`` whatever the attitude, so r rises fastest with rotor 1 at its
    limit from the start: ``t_min = (Jzz / gamma) ln(r_inf / (r_inf -
    r_bar))``, r_inf = d Omega_max^2 / gamma, without the motor lag
    (``spin_up_time_analytic_s``) and flown on the plant with it
    (``spin_up_time_flown_s``).  No recovery reaches the relaxed hover
    sooner.  Every N s of thrust impulse spent brings (Jzz k / d)^-1 rad/s
    of yaw rate and l N m s of transverse angular impulse about body y,
    which only the precession at rate (Jzz - Jxx) r / Jxx + Jr Omega1 / Jxx
    turns away: ``thrust_impulse_for_spin_up_Ns``,
    ``transverse_rate_without_precession`` (what that impulse gives the
    transverse rate if nothing turns it) and ``tumble_rate_at_start`` (the
    circle the transverse rate runs at r = 0, rotor 1 at its limit:
    l k Omega_max^2 / (Jr Omega_max)).
    """
    vp = vehicle or VehicleParams()
    eq = solve_equilibrium(list(LOST), vp)
    r_bar = float(eq.omega_body[2])
    W = vp.max_rotor_speed
    r_inf = vp.d_drag * W ** 2 / vp.gamma_yaw
    t_analytic = vp.Jzz / vp.gamma_yaw * math.log(r_inf / (r_inf - r_bar))
    t, x = _full_thrust_flight(vp, duration=t_analytic + 1.0)
    k = int(np.argmax(x[12] >= r_bar))
    if x[12, k] < r_bar:
        raise RuntimeError("the full-thrust flight did not reach r_bar")
    transverse = np.hypot(x[10, :k + 1], x[11, :k + 1])
    impulse = vp.k_thrust * vp.Jzz * r_bar / vp.d_drag
    return {
        "r_bar": r_bar,
        "r_inf": r_inf,
        "rotor_speed_bar": float(eq.rotor_speeds[0]),
        "spin_up_time_analytic_s": t_analytic,
        "spin_up_time_flown_s": float(t[k]),
        "thrust_impulse_for_spin_up_Ns": impulse,
        "transverse_rate_without_precession": vp.arm_length * impulse / vp.Jyy,
        "tumble_rate_at_start": vp.arm_length * vp.k_thrust * W ** 2 / (vp.Jr * W),
        "full_thrust": {
            "peak_transverse_rate": float(transverse.max()),
            "altitude_lost_m": float(-x[2, k]),
            "vertical_speed": float(x[5, k]),
        },
    }


def closed_loop_from_hover(config: Optional[Config] = None, altitude: float = 150.0,
                           duration: float = 10.0) -> dict:
    """The three-lost controller after an at-once loss at hover, ``altitude``
    m up (the oracle's delay of config.controller.detection_delay): the
    altitude lost and the peak body rate over ``duration`` s."""
    config = config or Config()
    goal = (0.0, 0.0, altitude)
    r = simulate_flight(config, goal=goal, start=goal,
                        failures=[RotorFailure(list(LOST), 1.0)], duration=duration)
    x = r.x
    rates = np.linalg.norm(x[10:13], axis=0)
    return {"altitude_m": altitude, "duration_s": duration,
            "altitude_lost_m": float(altitude - x[2].min()),
            "peak_body_rate": float(rates.max()),
            "final_body_rate": float(rates[-1]),
            "final_vertical_speed": float(x[5, -1]), "crashed": bool(r.crashed)}


def collocation_attempt(vehicle: Optional[VehicleParams] = None, knots: int = 60,
                        horizon_s: float = 6.0, floor_m: Optional[float] = None,
                        iterations: int = 3000) -> dict:
    """DirectCollocation on the plant: from four-rotor hover with rotors 2-4
    gone, rotor 1 commanded in [0, Omega_max], to the relaxed hover at rest
    (reduced attitude n and body rates of the equilibrium, rotor 1 at its
    speed, v_z = 0) within ``horizon_s`` s, maximising the lowest altitude
    (never below ``-floor_m`` when given).  The initial guess is the straight
    line from hover to the relaxed hover 30 m lower, at 0.95 Omega_max.
    Returns the solver's verdict, its time and the lowest altitude of the
    last iterate."""
    vp = vehicle or VehicleParams()
    plant = RotorLossQuadrotor(vp)
    ctx = plant.CreateDefaultContext()
    plant.get_rotor_health_input_port().FixValue(ctx, HEALTH)
    dc = DirectCollocation(plant, ctx, knots, 1.0 / knots, horizon_s / (knots - 1),
                           input_port_index=plant.get_rotor_speed_command_input_port().get_index())
    prog = dc.prog()
    dc.AddEqualTimeIntervalsConstraints()
    u = dc.input()
    W = vp.max_rotor_speed
    dc.AddConstraintToAllKnotPoints(u[0] >= 0.0)
    dc.AddConstraintToAllKnotPoints(u[0] <= W)
    for i in (1, 2, 3):
        dc.AddConstraintToAllKnotPoints(u[i] == 0.0)
    x0 = np.array(dynamics.hover_state(vp, (0.0, 0.0, 0.0)))
    prog.AddBoundingBoxConstraint(x0, x0, dc.initial_state())
    eq = solve_equilibrium(list(LOST), vp)
    xf = dc.final_state()
    n = dynamics.vertical_in_body(list(xf[6:10]))
    # Two components of n (its norm is the quaternion's, kept by the dynamics).
    for j in range(2):
        prog.AddConstraint(n[j] == eq.n[j])
    prog.AddConstraint(n[2] >= 0.5)
    for j in range(3):
        prog.AddConstraint(xf[10 + j] == eq.omega_body[j])
    prog.AddConstraint(xf[13] == eq.rotor_speeds[0])
    prog.AddConstraint(xf[5] == 0.0)
    lowest = prog.NewContinuousVariables(1, "lowest_altitude")
    for k in range(knots):
        prog.AddLinearConstraint(dc.state(k)[2] >= lowest[0])
    if floor_m is not None:
        prog.AddBoundingBoxConstraint(-floor_m, 0.0, lowest)
    prog.AddLinearCost(-lowest[0])
    xe = equilibrium_state(eq, (0.0, 0.0, -30.0), vp)
    xe[13:] = [eq.rotor_speeds[0], 0.0, 0.0, 0.0]
    guess_t = [0.0, 0.7 * horizon_s]
    dc.SetInitialTrajectory(
        PiecewisePolynomial.FirstOrderHold(guess_t, np.array([[0.95 * W] * 2, [0.0] * 2,
                                                              [0.0] * 2, [0.0] * 2])),
        PiecewisePolynomial.FirstOrderHold(guess_t, np.c_[x0, xe]))
    solver = SnoptSolver()
    opts = SolverOptions()
    opts.SetOption(solver.id(), "Major iterations limit", iterations)
    opts.SetOption(solver.id(), "Iterations limit", 100 * iterations)
    t0 = time.perf_counter()
    res = solver.Solve(prog, None, opts)
    wall = time.perf_counter() - t0
    X = dc.ReconstructStateTrajectory(res)
    xN = X.value(X.end_time()).ravel()
    return {"knots": knots, "horizon_s": horizon_s, "floor_m": floor_m,
            "solver": solver.solver_id().name(), "solve_time_s": wall,
            "result": res.get_solution_result().name, "success": bool(res.is_success()),
            "lowest_altitude_m": float(res.GetSolution(lowest)[0]),
            "final_vertical_speed": float(xN[5]),
            "infeasible": [c.evaluator().get_description()
                           for c in res.GetInfeasibleConstraints(prog)][:10]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rotorloss_drake.studies.three_at_once",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--collocation", action="store_true",
                    help="also run DirectCollocation with no floor and with a 20 m floor "
                         "(about a minute each)")
    args = ap.parse_args(argv)
    out = {"spin_up": spin_up_bound(), "closed_loop_150m": closed_loop_from_hover()}
    if args.collocation:
        out["collocation"] = [collocation_attempt(), collocation_attempt(floor_m=20.0)]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
