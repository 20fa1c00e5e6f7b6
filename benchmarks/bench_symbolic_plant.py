"""Could Drake evaluate the plant in C++?  A SymbolicVectorSystem built from
the one source of the dynamics (dynamics.plant_derivatives on pydrake.symbolic
variables: it is scalar-generic, as for autodiff) against the project's
Python LeafSystem plant, in the same process (issue 9, docs/control.md
section 8, "What limits the next factor of ten").

Prints: their agreement at 200 random states and inputs (saturation
exercised, health 0 / 0.3 / 1); the cost of one CalcTimeDerivatives called
from Python for the plant, the symbolic system with [command; health] as its
input, the same with the healthy case fixed when it is built, and Drake's
C++ QuadrotorPlant; and the RTF of each alone over 10 s at RK2 2 ms steps
with the inputs held at hover (the ceiling of a 500 Hz loop on that plant).

Run: python benchmarks/bench_symbolic_plant.py [--n 20000] [--repeats 3]
"""
import argparse
import time

import numpy as np
from pydrake import symbolic as sym
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, SymbolicVectorSystem

from rotorloss_drake import dynamics
from rotorloss_drake.params import VehicleParams
from rotorloss_drake.plant import RotorLossQuadrotor

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=20000)
ap.add_argument("--repeats", type=int, default=3)
args = ap.parse_args()

vp = VehicleParams()


def E(e):
    return e if isinstance(e, sym.Expression) else sym.Expression(e)


x = sym.MakeVectorContinuousVariable(17, "x")
u = sym.MakeVectorContinuousVariable(4, "u")   # rotor_speed_command
h = sym.MakeVectorContinuousVariable(4, "h")   # rotor_health (symbolic input)
t0 = time.perf_counter()
f = np.array([E(e) for e in dynamics.plant_derivatives(list(x), list(u), list(h), vp)])
t_build = time.perf_counter() - t0
# The same with the failure case baked in as floats (healthy): input = command only.
f_h1 = np.array([E(e) for e in dynamics.plant_derivatives(list(x), list(u), [1.0] * 4, vp)])
t0 = time.perf_counter()
svs = SymbolicVectorSystem(state=x, input=np.concatenate([u, h]), dynamics=f)
svs_h1 = SymbolicVectorSystem(state=x, input=u, dynamics=f_h1)
t_sys = time.perf_counter() - t0
print(f"expression build {1e3 * t_build:.1f} ms, two SymbolicVectorSystems {1e3 * t_sys:.1f} ms")

plant = RotorLossQuadrotor(vp)
pc = plant.CreateDefaultContext()
pd = plant.AllocateTimeDerivatives()
sc = svs.CreateDefaultContext()
sd = svs.AllocateTimeDerivatives()
sc1 = svs_h1.CreateDefaultContext()
sd1 = svs_h1.AllocateTimeDerivatives()

# ---- agreement at random states (saturation exercised: commands in [-200, 1300])
rng = np.random.default_rng(0)
worst = 0.0
worst_rel = 0.0
for _ in range(200):
    xs = np.concatenate([rng.normal(size=3), rng.normal(size=3), rng.normal(size=4) * 0.8,
                         rng.normal(size=3) * 3, rng.uniform(0, 1100, 4)])
    cmd = rng.uniform(-200, 1300, 4)
    hl = rng.choice([0.0, 0.3, 1.0], 4)
    pc.SetContinuousState(xs)
    plant.get_input_port(0).FixValue(pc, cmd)
    plant.get_input_port(1).FixValue(pc, hl)
    sc.SetContinuousState(xs)
    svs.get_input_port(0).FixValue(sc, np.concatenate([cmd, hl]))
    plant.CalcTimeDerivatives(pc, pd)
    svs.CalcTimeDerivatives(sc, sd)
    a, b = pd.CopyToVector(), sd.CopyToVector()
    ref = np.array(dynamics.plant_derivatives(xs.tolist(), cmd.tolist(), hl.tolist(), vp))
    worst = max(worst, np.max(np.abs(a - b)), np.max(np.abs(ref - b)))
    worst_rel = max(worst_rel, np.max(np.abs(a - b) / (1.0 + np.abs(a))))
print(f"agreement over 200 random states/inputs: max |plant - symbolic| = {worst:.2e}, "
      f"max rel {worst_rel:.2e}")

# ---- per-derivative cost at hover, python loop calling CalcTimeDerivatives
Oh = vp.hover_rotor_speed()
xh = np.array(dynamics.hover_state(vp, (0, 0, 3)))
xh[10:13] = [0.3, -0.2, 0.1]
cmd = np.full(4, Oh)
ones = np.ones(4)
pc.SetContinuousState(xh)
plant.get_input_port(0).FixValue(pc, cmd)
plant.get_input_port(1).FixValue(pc, ones)
sc.SetContinuousState(xh)
svs.get_input_port(0).FixValue(sc, np.concatenate([cmd, ones]))
sc1.SetContinuousState(xh)
svs_h1.get_input_port(0).FixValue(sc1, cmd)


def per_call(fn, n=args.n):
    best = np.inf
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return 1e6 * best


empty = per_call(lambda: sc.get_time())  # python->C++ call floor
us_p = per_call(lambda: plant.CalcTimeDerivatives(pc, pd))
us_s = per_call(lambda: svs.CalcTimeDerivatives(sc, sd))
us_s1 = per_call(lambda: svs_h1.CalcTimeDerivatives(sc1, sd1))
print(f"CalcTimeDerivatives from a Python loop (best of {args.repeats} x {args.n}):")
print(f"  Python LeafSystem plant            {us_p:7.2f} us")
print(f"  SymbolicVectorSystem (u,h input)   {us_s:7.2f} us   plant/symbolic = {us_p / us_s:.1f}x")
print(f"  SymbolicVectorSystem (healthy baked){us_s1:6.2f} us   "
      f"plant/symbolic = {us_p / us_s1:.1f}x")
print(f"  (a trivial pybind call costs {empty:.2f} us)")
from pydrake.examples import QuadrotorPlant  # noqa: E402

cq = QuadrotorPlant()
cqc = cq.CreateDefaultContext()
cqd = cq.AllocateTimeDerivatives()
cq.get_input_port(0).FixValue(cqc, np.full(4, 0.25 * cq.m() * cq.g()))
us_c = per_call(lambda: cq.CalcTimeDerivatives(cqc, cqd))
print(f"  Drake's C++ QuadrotorPlant         {us_c:7.2f} us   plant/C++ = {us_p / us_c:.0f}x")


# ---- 10 s simulations, RK2 fixed 2 ms, inputs constant at hover
def sim_rtf(kind):
    b = DiagramBuilder()
    if kind == "plant":
        p = b.AddSystem(RotorLossQuadrotor(vp))
        c = b.AddSystem(ConstantVectorSource(cmd))
        hl = b.AddSystem(ConstantVectorSource(ones))
        b.Connect(c.get_output_port(), p.get_rotor_speed_command_input_port())
        b.Connect(hl.get_output_port(), p.get_rotor_health_input_port())
    elif kind == "symbolic":
        p = b.AddSystem(SymbolicVectorSystem(state=x, input=np.concatenate([u, h]), dynamics=f))
        c = b.AddSystem(ConstantVectorSource(np.concatenate([cmd, ones])))
        b.Connect(c.get_output_port(), p.get_input_port(0))
    else:
        p = b.AddSystem(SymbolicVectorSystem(state=x, input=u, dynamics=f_h1))
        c = b.AddSystem(ConstantVectorSource(cmd))
        b.Connect(c.get_output_port(), p.get_input_port(0))
    sim = Simulator(b.Build())
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta2",
                                         use_error_control=False, max_step_size=0.002), sim)
    ctx = sim.get_mutable_context()
    pcx = p.GetMyContextFromRoot(ctx)
    pcx.SetContinuousState(xh)
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(10.0)
    wall = time.perf_counter() - t0
    integ = sim.get_integrator()
    return 10.0 / wall, integ.get_num_derivative_evaluations(), wall, \
        pcx.get_continuous_state_vector().CopyToVector()


res = {}
for kind in ("plant", "symbolic", "symbolic_h1"):
    runs = [sim_rtf(kind) for _ in range(args.repeats)]
    res[kind] = max(runs, key=lambda r: r[0])
for kind, (rtf, nd, wall, _) in res.items():
    print(f"10 s sim {kind:<12} RTF {rtf:8.1f}  derivs {nd}  "
          f"{1e6 * wall / nd:6.2f} us per derivative (incl. stepping)")
print(f"RTF ratio symbolic/plant = {res['symbolic'][0] / res['plant'][0]:.1f}x, "
      f"healthy-baked/plant = {res['symbolic_h1'][0] / res['plant'][0]:.1f}x")
d_sym = np.max(np.abs(res['plant'][3] - res['symbolic'][3]))
d_h1 = np.max(np.abs(res['plant'][3] - res['symbolic_h1'][3]))
print(f"final-state max |plant - symbolic| = {d_sym:.2e}, |plant - healthy-baked| = {d_h1:.2e}")
