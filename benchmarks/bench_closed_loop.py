"""Closed-loop simulation speed, as ratios against Drake's C++ quadrotor loop
measured in the same process (issues 3 and 9).

(a) Four healthy rotors recovering to a hover from a perturbed start:
    our diagram vs Drake's C++ QuadrotorPlant + StabilizingLQRController.
(b) Rotor 4 lost, flight to (1.5, -1, 3) for 10 s: real-time factor (RTF).
    Targets (issue 9): RTF >= 25, i.e. >= 0.007x the C++ loop; healthy
    recovery >= 0.02x the C++ loop.
    Both in the default form (500 Hz sampled controller, RK2 at 2 ms) and in
    the continuous form (rate_hz 0, error-controlled RK3 at 1e-4, the form
    before sampling) in the same run.
(c) Where a controller sample goes: the plant's derivative, each system of
    the chain (evaluated with the plant state invalidated), and the floor:
    the plant alone behind a zero-order hold at 2 ms RK2 steps.
(d) Integrator error against cost: rotor 4 lost in flight at 1 s, 10 s, each
    scheme against an RK5 reference at accuracy 1e-9 (same sampled loop).

Run: python benchmarks/bench_closed_loop.py [--repeats N] [--skip-integrators]
"""

import argparse
import time

import numpy as np
from pydrake.examples import QuadrotorPlant, StabilizingLQRController
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from rotorloss_drake import dynamics
from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config, continuous_form
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.plant import RotorLossQuadrotor
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state

DURATION = 10.0  # [s] simulated
PERTURB_POS = np.array([0.5, -0.4, -0.4])  # [m] from the hover point (0, 0, 3)
PERTURB_RATES = np.array([1.0, -1.0, 0.5])  # [rad/s]


def _timed(sim, duration):
    integ = sim.get_mutable_integrator()
    integ.ResetStatistics()
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    return {"rtf": duration / wall, "wall_s": wall,
            "derivative_evals": integ.get_num_derivative_evaluations(),
            "steps": integ.get_num_steps_taken(),
            "us_per_step": 1e6 * wall / max(integ.get_num_steps_taken(), 1)}


def drake_reference():
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant())
    ctrl = b.AddNamedSystem("lqr", StabilizingLQRController(plant, [0.0, 0.0, 3.0]))
    b.Connect(plant.get_output_port(0), ctrl.get_input_port())
    b.Connect(ctrl.get_output_port(), plant.get_input_port(0))
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    x0 = np.zeros(12)
    x0[0:3] = np.array([0.0, 0.0, 3.0]) + PERTURB_POS
    x0[9:12] = PERTURB_RATES  # rpy rates at level attitude = body rates
    plant.GetMyContextFromRoot(ctx).SetContinuousState(x0)
    return _timed(sim, DURATION)


def ours(cfg, failed=(), goal=(0.0, 0.0, 3.0), perturb=True):
    d, h = build_closed_loop(cfg, initial_failed=failed, goal=goal, log=False)
    x0 = start_state(cfg, (0.0, 0.0, 3.0), failed)
    if perturb:
        x0[0:3] += PERTURB_POS
        x0[10:13] += PERTURB_RATES
    sim, ctx = start_simulator(cfg, d, h, x0)
    r = _timed(sim, DURATION)
    p = h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()[0:3]
    r["final_error_m"] = float(np.linalg.norm(p - goal))
    return r


def plant_floor(cfg):
    """The plant alone, a constant command behind a zero-order hold, at the
    default integrator: the cost of a sample with a free controller."""
    vp = cfg.vehicle
    b = DiagramBuilder()
    p = b.AddSystem(RotorLossQuadrotor(vp))
    c = b.AddSystem(ConstantVectorSource(np.full(4, vp.hover_rotor_speed())))
    hl = b.AddSystem(ConstantVectorSource(np.ones(4)))
    z = b.AddSystem(ZeroOrderHold(cfg.controller.period, 4))
    b.Connect(hl.get_output_port(), p.get_rotor_health_input_port())
    b.Connect(c.get_output_port(), z.get_input_port())
    b.Connect(z.get_output_port(), p.get_rotor_speed_command_input_port())
    sim = Simulator(b.Build())
    ApplySimulatorConfig(cfg.simulation.simulator, sim)
    p.GetMyContextFromRoot(sim.get_mutable_context()).SetContinuousState(
        dynamics.hover_state(vp, (0, 0, 3)))
    return _timed(sim, DURATION)


def chain_costs(cfg, failed, n=4000):
    """Per-evaluation cost [us] of the plant derivative and of each system of
    the chain, cumulative along it (each Eval recomputes what it pulls)."""
    d, h = build_closed_loop(cfg, initial_failed=failed, goal=(1.5, -1.0, 3.0), log=False)
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3), failed))
    sim.Initialize()
    sim.AdvanceTo(1.0)
    pc = h.plant.GetMyContextFromRoot(ctx)
    fc = h.measurement_filter.GetMyContextFromRoot(ctx)

    def per_call(f, invalidate):
        t0 = time.perf_counter()
        for _ in range(n):
            invalidate()
            f()
        return 1e6 * (time.perf_counter() - t0) / n

    inv_plant = pc.get_mutable_continuous_state_vector

    def inv_both():
        pc.get_mutable_continuous_state_vector()
        fc.get_mutable_continuous_state_vector()

    base = per_call(lambda: None, inv_both)
    out = {"plant derivative": per_call(lambda: h.plant.EvalTimeDerivatives(pc), inv_plant)
           - per_call(lambda: None, inv_plant)}
    chain = [("position controller", h.position_controller, "force_desired"),
             ("attitude controller", h.attitude_controllers[failed], "reduced_command"),
             ("mixer", h.mixers[failed], "rotor_speed_command"),
             ("switch", h.switch, "rotor_speed_command")]
    prev = 0.0
    for name, sys_, port in chain:
        sc = sys_.GetMyContextFromRoot(ctx)
        p = sys_.GetOutputPort(port)
        cum = per_call(lambda p=p, sc=sc: p.Eval(sc), inv_both) - base
        out[name] = cum - prev
        prev = cum
    return out


INTEGRATORS = [
    ("RK3, error control 1e-4", SimulatorConfig(accuracy=1e-4)),
    ("RK3, error control 1e-2", SimulatorConfig(accuracy=1e-2)),
    ("RK3, fixed 2 ms", SimulatorConfig(use_error_control=False, max_step_size=0.002)),
    ("RK2, fixed 2 ms (default)", SimulatorConfig(integration_scheme="runge_kutta2",
                                                  use_error_control=False, max_step_size=0.002)),
    ("RK2, fixed 1 ms", SimulatorConfig(integration_scheme="runge_kutta2",
                                        use_error_control=False, max_step_size=0.001)),
    ("Euler, fixed 1 ms", SimulatorConfig(integration_scheme="explicit_euler",
                                          use_error_control=False, max_step_size=0.001)),
    ("Euler, fixed 2 ms", SimulatorConfig(integration_scheme="explicit_euler",
                                          use_error_control=False, max_step_size=0.002)),
]


def integrator_curve():
    def run(sc):
        cfg = Config()
        cfg.simulation.simulator = sc
        d, h = build_closed_loop(cfg, failures=[RotorFailure([4], 1.0)], log="state")
        sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3)))
        r = _timed(sim, DURATION)
        log = h.state_log.FindLog(ctx)
        return r, log.data()[0:3]
    _, ref = run(SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-9,
                                 max_step_size=0.002))
    rows = []
    for name, sc in INTEGRATORS:
        r, p = run(sc)
        n = min(p.shape[1], ref.shape[1])
        r["max_error_m"] = float(np.max(np.linalg.norm(p[:, :n] - ref[:, :n], axis=0)))
        rows.append((name, r))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-integrators", action="store_true")
    args = ap.parse_args()
    best = lambda f: max((f() for _ in range(args.repeats)), key=lambda r: r["rtf"])  # noqa
    ref = best(drake_reference)
    rows = []
    for form, cfg in (("sampled 500 Hz (default)", Config()), ("continuous", continuous_form())):
        rows.append((form, best(lambda cfg=cfg: ours(cfg)),
                     best(lambda cfg=cfg: ours(cfg, (4,), (1.5, -1.0, 3.0), perturb=False))))
    print(f"Drake C++ QuadrotorPlant + LQR, healthy recovery: RTF {ref['rtf']:.1f}, "
          f"{ref['steps']} steps, {ref['us_per_step']:.1f} us/step")
    print("(a) healthy recovery and (b) rotor 4 lost, 10 s simulated; ratio = RTF / C++ RTF")
    for form, nom, one in rows:
        for what, r in (("healthy", nom), ("rotor 4 lost", one)):
            print(f"  {form:<26} {what:<13} RTF {r['rtf']:7.1f}  ratio {r['rtf'] / ref['rtf']:.4f}"
                  f"  steps {r['steps']:6d}  derivs {r['derivative_evals']:6d}  "
                  f"{r['us_per_step']:6.1f} us/step  final error {r['final_error_m']:.3f} m")
    (_, nom_s, one_s), (_, nom_c, one_c) = rows
    print(f"  targets: rotor 4 lost RTF >= 25 and ratio >= 0.007 -> {one_s['rtf']:.1f}, "
          f"{one_s['rtf'] / ref['rtf']:.4f};  healthy ratio >= 0.02 -> "
          f"{nom_s['rtf'] / ref['rtf']:.4f}")
    print(f"  sampled / continuous RTF: healthy {nom_s['rtf'] / nom_c['rtf']:.2f}, "
          f"rotor 4 lost {one_s['rtf'] / one_c['rtf']:.2f}")
    floor = best(lambda: plant_floor(Config()))
    print("(c) one controller sample (2 ms), rotor 4 lost:")
    for name, us in chain_costs(Config(), (4,)).items():
        print(f"  {name:<22} {us:6.1f} us per evaluation")
    print(f"  total per sample in (b) {one_s['us_per_step']:.1f} us;  plant alone behind a "
          f"hold: {floor['us_per_step']:.1f} us (RTF {floor['rtf']:.1f}, ratio "
          f"{floor['rtf'] / ref['rtf']:.4f}: the ceiling of a 500 Hz loop with this plant)")
    if not args.skip_integrators:
        print("(d) integrator error against cost: rotor 4 fails at 1 s, 10 s, sampled loop")
        for name, r in integrator_curve():
            print(f"  {name:<26} wall {r['wall_s']:6.3f} s  derivs {r['derivative_evals']:6d}  "
                  f"steps {r['steps']:6d}  max |p - p_ref| {r['max_error_m']:.1e} m")


if __name__ == "__main__":
    main()
