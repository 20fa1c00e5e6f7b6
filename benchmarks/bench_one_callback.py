"""What one Python callback per sample would buy (issue 23; docs/control.md
section 8, "Session 28").

Rotor 4 lost, 10 s from its relaxed hover toward (1.5, -1, 3), without the
position loop's integral action and jerk limit (``bench_loop_features.py``'s
"neither" form, so that the chain below holds every law the flight uses),
flown two ways in this process, interleaved, best of ``--repeats``:

- **the diagram**: the project's closed loop (``build_closed_loop``): the
  position controller, the case's attitude controller and mixer, the switch
  and the detector as separate Drake systems behind a C++ zero-order hold;
- **one update**: the same plant and C++ measurement filter, and one Python
  periodic update at the controller's rate that calls the *same law
  functions* the systems call (``position_controller.demand``,
  ``attitude_controller.design_in_force`` / ``point_in_force`` /
  ``reduced_error`` / ``reduced_inputs``, ``mixer.full_thrusts`` /
  ``rotor_speeds``, with the designs taken from the diagram's own systems)
  and holds the rotor-speed command in its discrete state, which a state
  output port (evaluated in C++) passes to the plant.

- **one update, numba**: the same update calling one ``numba.njit``
  function that calls numba-compiled copies of the *same law functions*
  (their code objects, with ``control.columns``' primitives bound to their
  float branches, ``columns.FLOAT``, and the designs as compile-time constants): numba on the
  same functions, issue 23's allowed compiled path.

Printed: the real-time factors, their ratios, microseconds per sample, and
the largest difference of the flown positions [m] (the same laws on the
same samples: round-off).  With ``--compiled`` all fly the compiled plant
(``simulation.compiled_plant``).  A measurement for the issue's decision,
not a second implementation: nothing in the package uses it.  Ratios are
printed, never asserted.  Run:
    python benchmarks/bench_one_callback.py [--repeats 3] [--compiled]
"""

import argparse
import collections
import copy
import dataclasses as dc
import time
import types

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from rotorloss_drake import dynamics
from rotorloss_drake.builders import _measurement_filter, build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.control import attitude_controller as A
from rotorloss_drake.control import columns as C
from rotorloss_drake.control import mixer as X
from rotorloss_drake.control import position_controller as P
from rotorloss_drake.plant import RotorLossQuadrotor
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state

DURATION = 10.0  # [s] simulated
GOAL = (1.5, -1.0, 3.0)  # [m]
FAILED = (4,)


def numba_chain(position, attitude, mixer, vehicle, health):
    """``chain(x (17,), pv (6,)) -> rotor speeds`` compiled by numba from the
    law functions' own code objects (see the module docstring)."""
    import numba

    cols = types.ModuleType("columns_float")  # each primitive as its float branch
    cols.__dict__.update({p.__name__: numba.njit(branch) for p, branch in C.FLOAT.items()})
    dyn = types.ModuleType("dynamics_float")
    dyn.rotation_matrix = numba.njit(dynamics.rotation_matrix)

    def copy_of(f, **names):
        g = dict(f.__globals__)
        g.update(C=cols, **names)
        return numba.njit(types.FunctionType(f.__code__, g, f.__name__, f.__defaults__))
    hr = copy_of(P.horizontal_raw)
    demand = copy_of(P.demand, horizontal_raw=hr)
    error = copy_of(A.reduced_error, dynamics=dyn)
    inputs = copy_of(A.reduced_inputs)
    full_thrusts, speeds = copy_of(X.full_thrusts), copy_of(X.rotor_speeds)
    g = position._g
    gains = collections.namedtuple("Gains", [f.name for f in dc.fields(g)])(
        *[getattr(g, f.name) for f in dc.fields(g)])
    pt = attitude.design.final  # the schedule complete (the rotor lost long ago)
    point = collections.namedtuple("Point", "u_rel K K_i")(pt.u_rel.copy(), pt.K.copy(),
                                                          pt.K_i.copy())
    n_bar, w_bar, n_z = tuple(pt.n_bar.tolist()), tuple(pt.w_bar.tolist()), float(pt.n_z)
    idx, Mc = tuple(attitude.design.state_idx), mixer._Mc.copy()
    active, k, fmax = tuple(mixer._active), mixer._k, mixer._fmax
    h, feasible, goal = tuple(health), position.position_feasible(FAILED), tuple(GOAL)
    mass, grav, failed = vehicle.mass, vehicle.gravity, FAILED

    @numba.njit
    def chain(x, pv):
        (ax, ay, az), _ = demand(gains, pv, goal, None, feasible, failed)
        f = (mass * ax, mass * ay, mass * (az + grav))
        err, T = error(x, f, n_bar, w_bar, n_z, idx, None)
        u = inputs(point, np.array(err), T, None)
        th = Mc @ np.append(u, T)
        return speeds(full_thrusts([th[0], th[1], th[2], th[3]], [h[0], h[1], h[2], h[3]]),
                      active, k, fmax)
    return chain


class OneUpdate(LeafSystem):
    """The sampled chain of one lost-rotor case in one periodic update (see
    the module docstring): inputs the plant state (17) and the filtered
    position/velocity (6), output the held rotor-speed command (4)."""

    def __init__(self, position, attitude, mixer, vehicle, health, period, kernel=None):
        super().__init__()
        self._kernel = kernel
        self._g, self._feasible = position._g, position.position_feasible(FAILED)
        self._design, self._tp = attitude.design, attitude._tp
        self._k_int = attitude._k_int
        self._Mc, self._active = mixer._Mc, mixer._active
        self._k, self._fmax = mixer._k, mixer._fmax
        self._m, self._grav = vehicle.mass, vehicle.gravity
        self._health, self._period = list(health), period
        self._goal = list(GOAL)
        self._x = self.DeclareVectorInputPort("state", 17)
        self._pv = self.DeclareVectorInputPort("position_velocity", 6)
        self._cmd = self.DeclareDiscreteState(4)
        self._z = self.DeclareDiscreteState(max(self._k_int, 1))
        self.DeclareStateOutputPort("rotor_speed_command", self._cmd)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)

    def _update(self, context, discrete_state):
        x, pv = self._x.Eval(context), self._pv.Eval(context)
        if self._kernel is not None:
            cmd = self._kernel(x, pv)
        else:
            cmd, z = self.laws(x.tolist(), pv.tolist(),
                               context.get_discrete_state(self._z).get_value())
            if z is not None:
                discrete_state.set_value(self._z, z)
        discrete_state.set_value(self._cmd, np.array(cmd))
        return EventStatus.Succeeded()

    def laws(self, x, pv, z_att):
        """(rotor speeds (4), the attitude integral's next value or None)
        from the plant state ``x`` and filtered ``pv`` (lists), by the
        systems' own law functions."""
        (ax, ay, az), _ = P.demand(self._g, pv, self._goal, None, self._feasible, FAILED)
        f = [self._m * ax, self._m * ay, self._m * (az + self._grav)]
        t = 1.0e12  # the schedule complete (the rotor lost long ago, as the diagram's start)
        d = A.design_in_force(self._design, self._tp, t)
        d, pt = A.point_in_force(self._design, d, self._tp, t, x[12])
        err, T = A.reduced_error(x, f, pt.n_bar.tolist(), pt.w_bar.tolist(), pt.n_z,
                                 d.state_idx, None)
        err = np.array(err)
        z, z_next = None, None
        if self._k_int and pt.K_i.shape[1] == self._k_int:
            z = z_att
            if pt.C_int is not None:
                z_next = z + self._period * (pt.C_int @ err)
        u = A.reduced_inputs(pt, err, T, z)
        thrusts = (self._Mc @ np.append(u, T)).tolist()
        full = X.full_thrusts(thrusts, self._health)
        return X.rotor_speeds(full, self._active, self._k, self._fmax), z_next


def neither(cfg: Config) -> Config:
    c = copy.deepcopy(cfg)
    c.controller.position.ki_xy = c.controller.position.ki_z = 0.0
    c.controller.position.max_jerk_xy = 0.0
    return c


def fly_diagram(cfg):
    d, h = build_closed_loop(cfg, initial_failed=FAILED, goal=GOAL, log="state")
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0.0, 0.0, 3.0), FAILED))
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(DURATION)
    wall = time.perf_counter() - t0
    log = h.state_log.FindLog(ctx)
    return wall, log.sample_times().copy(), log.data()[0:3].copy()


def fly_one_update(cfg, compiled_laws=False):
    # The designs, gains and mixer are those of the project's own systems.
    _, h = build_closed_loop(cfg, initial_failed=FAILED, goal=GOAL, log=False)
    att, mix = h.attitude_controllers[FAILED], h.mixers[FAILED]
    health = [0.0 if i + 1 in FAILED else 1.0 for i in range(4)]
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", RotorLossQuadrotor(
        cfg.vehicle, compiled=cfg.simulation.compiled_plant))
    hsrc = b.AddSystem(ConstantVectorSource(np.array(health)))
    meas, filt = _measurement_filter(cfg.controller.position.velocity_filter_time_constant)
    b.AddSystem(meas)
    kernel = (numba_chain(h.position_controller, att, mix, cfg.vehicle, health)
              if compiled_laws else None)
    chain = b.AddNamedSystem("one_update", OneUpdate(h.position_controller, att, mix,
                                                     cfg.vehicle, health,
                                                     cfg.controller.period, kernel))
    b.Connect(hsrc.get_output_port(), plant.get_rotor_health_input_port())
    b.Connect(plant.get_state_output_port(), meas.get_input_port(0))
    b.Connect(plant.get_state_output_port(), chain.GetInputPort("state"))
    b.Connect(meas.get_output_port(0), chain.GetInputPort("position_velocity"))
    b.Connect(chain.get_output_port(0), plant.get_rotor_speed_command_input_port())
    logger = b.AddSystem(VectorLogSink(17, cfg.simulation.log_period))
    b.Connect(plant.get_state_output_port(), logger.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    ApplySimulatorConfig(cfg.simulation.simulator, sim)
    ctx = sim.get_mutable_context()
    x0 = start_state(cfg, (0.0, 0.0, 3.0), FAILED)
    plant.GetMyContextFromRoot(ctx).SetContinuousState(x0)
    filt.set_initial_output_value(filt.GetMyContextFromRoot(ctx), x0[:6])
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(DURATION)
    wall = time.perf_counter() - t0
    log = logger.FindLog(ctx)
    fly_one_update.last = (chain, x0)
    return wall, log.sample_times().copy(), log.data()[0:3].copy()


def _us_per_call(f, n=20000) -> float:
    f()
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return 1e6 * (time.perf_counter() - t0) / n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--compiled", action="store_true",
                    help="both with simulation.compiled_plant: true")
    a = ap.parse_args(argv)
    cfg = neither(Config())
    cfg.simulation.compiled_plant = bool(a.compiled)
    forms = {"diagram": lambda: fly_diagram(cfg),
             "one update": lambda: fly_one_update(cfg),
             "one update, numba": lambda: fly_one_update(cfg, compiled_laws=True)}
    for fly in forms.values():  # designs and caches, imports, numba's compilation
        fly()
    best = {k: np.inf for k in forms}
    flown = {}
    for _ in range(a.repeats):
        for k, fly in forms.items():
            w, t, p = fly()
            best[k] = min(best[k], w)
            flown[k] = (t, p)
    samples = DURATION * cfg.controller.rate_hz
    print(f"rotor {FAILED} lost, {DURATION:g} s, no integral action or jerk limit, "
          f"compiled plant {a.compiled}; best of {a.repeats}")
    td, pd = flown["diagram"]
    for k, w in best.items():
        t, p = flown[k]
        n = min(pd.shape[1], p.shape[1])
        diff = float(np.max(np.abs(pd[:, :n] - p[:, :n])))
        print(f"  {k:18s} RTF {DURATION / w:6.1f}  {1e6 * w / samples:7.1f} us/sample  "
              f"x{best['diagram'] / w:4.2f} the diagram's  largest position difference "
              f"{diff:.1e} m (log to {t[-1]:.2f} s)")
    # The chain alone, in process, on the start state nudged off its hover.
    chain, x0 = fly_one_update.last
    x = x0.copy()
    x[0] += 0.3
    x[11] += 0.2
    pv = x[:6].copy()
    z = np.zeros(1)
    py = chain.laws(x.tolist(), pv.tolist(), z)[0]
    nb = list(chain._kernel(x, pv))
    t_py = _us_per_call(lambda: chain.laws(x.tolist(), pv.tolist(), z))
    t_nb = _us_per_call(lambda: chain._kernel(x, pv))
    print(f"  the chain alone: Python {t_py:.1f} us, numba {t_nb:.1f} us per call; largest "
          f"difference of the rotor speeds {max(abs(p - q) for p, q in zip(py, nb)):.1e} rad/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
