"""``rotorloss simulate`` as a user runs it (issue 23): its real-time factor,
against Drake's C++ quadrotor loop sampled at the same 500 Hz in this run.

Each flight is run as two fresh subprocesses of the CLI (``--json --quiet``,
loggers, measures and JSON included), ``--duration 1`` and ``--duration
31``; the difference of their wall clocks is the cost of 30 simulated
seconds, so interpreter start-up, imports, designs and the first sample
cancel out.  The flights:

- ``healthy``: four rotors, hover at (0, 0, 3) to the goal (1.5, -1, 3);
- ``rotor 4 lost``: ``--failed 4``, from the relaxed hover to the same goal;
- ``rotor 4 in flight``: ``--failed 4 --failure-time 0.5``;
- with ``--sensed``, also ``rotor 4, sensed``: the same in-flight loss flown
  on noisy sensors and decided by the residual detector (``--detector
  residual --noise default``).

The reference, in this process: Drake's C++ ``QuadrotorPlant`` with its
``StabilizingLQRController`` behind a C++ ``ZeroOrderHold`` at the project's
``controller.rate_hz`` (500 Hz) and the project's integrator (RK2 at 2 ms),
30 s from a perturbed hover: the cost of a 500 Hz loop with no Python in
it.  Also in this process, the bare closed loop (``build_closed_loop`` with
no loggers) of each flight: what the CLI adds to the loop itself.

Printed per flight: the CLI's RTF, the bare loop's RTF, their ratio, and
the CLI's RTF over the C++ reference's.  Ratios are printed, never
asserted; the machine's other load shows in every time, so compare the
ratios of one run.  Run:
    python benchmarks/bench_cli_simulate.py [--rounds 3] [--compiled] [--sensed]
        [--against DIR]

``--against DIR`` runs the CLI of another checkout too (for example ``git
worktree add /tmp/before HEAD~1``), interleaved with this one's, and prints
the ratio of their RTFs: a change's speed-up measured in one run.

``--compiled`` also runs the CLI with ``simulation.compiled_plant: true``
(rotorloss_drake.codegen) and prints its RTF, its ratio to the Python
plant's, and the wall clock of each ``--duration 1`` run (what a short
command waits: numba's import and machine code load are in it).

``--fused`` also runs the CLI with ``simulation.fused_controller: true``
(the sampled controller as one system, control/fused_controller.py), then
with ``compiled_controller: true`` too (its sample compiled by numba), then
with ``compiled_plant: true`` as well; each printed as its RTF, its ratio to
the default CLI's and the wall clock of its ``--duration 1`` run.  With
``--against`` too, the other checkout's fused and all-compiled forms run
interleaved as well, and their ratios are printed.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from pydrake.examples import QuadrotorPlant, StabilizingLQRController
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ZeroOrderHold

from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state

RUN = "import sys; from rotorloss_drake.cli import main; sys.exit(main(sys.argv[1:]))"
GOAL = ("1.5", "-1", "3")
SHORT, LONG = 1.0, 31.0  # [s] simulated; the difference is what is timed
FLIGHTS = {
    "healthy": [],
    "rotor 4 lost": ["--failed", "4"],
    "rotor 4 in flight": ["--failed", "4", "--failure-time", "0.5"],
}
SENSED = {"rotor 4, sensed": ["--failed", "4", "--failure-time", "0.5", "--detector",
                              "residual", "--noise", "default"]}


def cli_wall(extra, duration: float, code=None) -> float:
    """Wall clock of one CLI run; ``code``: run another checkout's package
    (its directory first on PYTHONPATH) instead of this one."""
    argv = ["simulate", "--goal", *GOAL, "--duration", str(duration), "--json", "--quiet",
            *extra]
    env = dict(os.environ)
    if code is not None:
        env["PYTHONPATH"] = os.pathsep.join([code] + [q for q in [env.get("PYTHONPATH")] if q])
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", RUN, *argv], capture_output=True, text=True,
                       check=False, env=env, cwd=code)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"rotorloss {' '.join(argv)} failed ({p.returncode}): {p.stderr}")
    return wall


def cli_rtf(extra, walls=None, code=None) -> float:
    short = cli_wall(extra, SHORT, code)
    if walls is not None:
        walls.append(short)
    return (LONG - SHORT) / (cli_wall(extra, LONG, code) - short)


def bare_rtf(cfg, extra) -> float:
    """The same flight through the closed loop without loggers, in process."""
    if "--detector" in extra:  # the sensed flight: residual detector, default noise
        import copy

        from rotorloss_drake.cli.checks import apply_noise
        cfg = copy.deepcopy(cfg)
        cfg.controller.detector = "residual"
        apply_noise(argparse.Namespace(noise="default", noise_seed=None), cfg)  # as the CLI
    goal = tuple(float(g) for g in GOAL)
    failed = (4,) if "--failed" in extra else ()
    inflight = "--failure-time" in extra
    kw = ({"failures": [RotorFailure((4,), 0.5)]} if inflight
          else {"initial_failed": failed})
    d, h = build_closed_loop(cfg, goal=goal, log=False, **kw)
    x0 = start_state(cfg, (0.0, 0.0, 3.0), () if inflight else failed)
    sim, _ = start_simulator(cfg, d, h, x0)
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(LONG - SHORT)
    return (LONG - SHORT) / (time.perf_counter() - t0)


def cpp_rtf(cfg) -> float:
    """Drake's C++ quadrotor and LQR, the command held at the project's rate."""
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant())
    ctrl = b.AddSystem(StabilizingLQRController(plant, [0.0, 0.0, 3.0]))
    hold = b.AddSystem(ZeroOrderHold(cfg.controller.period, 4))
    b.Connect(plant.get_output_port(0), ctrl.get_input_port())
    b.Connect(ctrl.get_output_port(), hold.get_input_port())
    b.Connect(hold.get_output_port(), plant.get_input_port(0))
    sim = Simulator(b.Build())
    ApplySimulatorConfig(cfg.simulation.simulator, sim)
    x0 = np.zeros(12)
    x0[0:3] = [0.5, -0.4, 2.6]
    x0[9:12] = [1.0, -1.0, 0.5]
    plant.GetMyContextFromRoot(sim.get_mutable_context()).SetContinuousState(x0)
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(LONG - SHORT)
    return (LONG - SHORT) / (time.perf_counter() - t0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--compiled", action="store_true",
                    help="also the CLI with simulation.compiled_plant: true")
    ap.add_argument("--fused", action="store_true",
                    help="also the CLI with simulation.fused_controller: true")
    ap.add_argument("--against", metavar="DIR", default=None,
                    help="also run the CLI of another checkout (e.g. a git worktree of an "
                         "earlier commit), interleaved, and print this code's RTF over its")
    ap.add_argument("--sensed", action="store_true",
                    help="also an in-flight loss on noisy sensors, residual detector")
    a = ap.parse_args(argv)
    flights = dict(FLIGHTS, **(SENSED if a.sensed else {}))
    if a.rounds < 1:
        ap.error(f"--rounds must be at least 1, got {a.rounds}")
    cfg = Config()
    for extra in flights.values():  # designs into the process's caches
        bare_rtf(cfg, extra)
    if a.against is not None and not os.path.isdir(os.path.join(a.against, "rotorloss_drake")):
        ap.error(f"--against {a.against!r}: not a checkout (no rotorloss_drake/ in it)")
    res = {k: {"cli": [], "bare": [], "cpp": [], "comp": [], "short": [], "short_comp": [],
               "ref": [], "fused": [], "fused_cc": [], "fused_all": [], "short_fused": [],
               "short_fused_cc": [], "short_fused_all": []}
           for k in flights}
    tmp = tempfile.TemporaryDirectory()
    compiled = os.path.join(tmp.name, "compiled.yaml")
    with open(compiled, "w") as f:
        f.write("simulation:\n  compiled_plant: true\n")
    fused = os.path.join(tmp.name, "fused.yaml")
    with open(fused, "w") as f:
        f.write("simulation:\n  fused_controller: true\n")
    fused_cc = os.path.join(tmp.name, "fused_cc.yaml")
    with open(fused_cc, "w") as f:
        f.write("simulation:\n  fused_controller: true\n  compiled_controller: true\n")
    fused_all = os.path.join(tmp.name, "fused_all.yaml")
    with open(fused_all, "w") as f:
        f.write("simulation:\n  fused_controller: true\n  compiled_controller: true\n"
                "  compiled_plant: true\n")
    if a.fused:  # every phase's kernels compiled once, into numba's cache
        for extra in flights.values():
            cli_wall(extra + ["--config", fused_all], LONG)
    if a.compiled:
        cli_wall(["--config", compiled], SHORT)  # the kernel generated and compiled once
    for _ in range(a.rounds):  # interleaved: a slow moment hits every form alike
        for k, extra in flights.items():
            res[k]["cli"].append(cli_rtf(extra, res[k]["short"]))
            if a.against is not None:
                res[k]["ref"].append(cli_rtf(extra, code=os.path.abspath(a.against)))
            if a.compiled:
                res[k]["comp"].append(cli_rtf(extra + ["--config", compiled],
                                              res[k]["short_comp"]))
            if a.fused:
                for form, path in (("fused", fused), ("fused_cc", fused_cc),
                                   ("fused_all", fused_all)):
                    res[k][form].append(cli_rtf(extra + ["--config", path],
                                                res[k]["short_" + form]))
                    if a.against is not None and form != "fused_cc":
                        res[k].setdefault("ref_" + form, []).append(cli_rtf(
                            extra + ["--config", path], code=os.path.abspath(a.against)))
            res[k]["bare"].append(bare_rtf(cfg, extra))
            res[k]["cpp"].append(cpp_rtf(cfg))
    print(f"`rotorloss simulate`, {LONG - SHORT:.0f} simulated s "
          f"(--duration {LONG:g} minus --duration {SHORT:g}), median of {a.rounds} round(s);")
    print(f"reference: Drake's C++ QuadrotorPlant + LQR behind a {cfg.controller.rate_hz:g} Hz "
          "ZeroOrderHold, same integrator")
    for k, r in res.items():
        cli, bare, cpp = (statistics.median(r[x]) for x in ("cli", "bare", "cpp"))
        print(f"  {k:<18} CLI RTF {cli:6.1f}   bare loop RTF {bare:6.1f}   CLI / bare "
              f"{cli / bare:5.2f}   C++ RTF {cpp:7.1f}   CLI / C++ {cli / cpp:.4f}")
    if a.against is not None:
        print(f"against the CLI of {a.against} (median of the same rounds):")
        for k, r in res.items():
            cli, ref = statistics.median(r["cli"]), statistics.median(r["ref"])
            print(f"  {k:<18} CLI RTF {cli:6.1f}   {a.against} RTF {ref:6.1f}   "
                  f"this / that {cli / ref:5.2f}")
    if a.compiled:
        print("with simulation.compiled_plant: true (median of the same rounds):")
        for k, r in res.items():
            cli, comp = statistics.median(r["cli"]), statistics.median(r["comp"])
            s0, s1 = statistics.median(r["short"]), statistics.median(r["short_comp"])
            print(f"  {k:<18} CLI RTF {comp:6.1f}   compiled / Python {comp / cli:5.2f}   "
                  f"--duration 1 wall: Python {s0:5.2f} s, compiled {s1:5.2f} s")
    if a.fused:
        print("with the fused controller (median of the same rounds; ratios to the default "
              "CLI; --duration 1 wall):")
        for k, r in res.items():
            cli, s0 = statistics.median(r["cli"]), statistics.median(r["short"])
            line = f"  {k:<18} default RTF {cli:5.1f} ({s0:4.2f} s)"
            for form, label in (("fused", "fused"), ("fused_cc", "+ compiled controller"),
                                ("fused_all", "+ compiled plant")):
                v, w = statistics.median(r[form]), statistics.median(r["short_" + form])
                line += f"   {label} RTF {v:5.1f} x{v / cli:4.2f} ({w:4.2f} s)"
            print(line)
    if a.fused and a.against is not None:
        print(f"the fused forms against those of {a.against} (median of the same rounds):")
        for k, r in res.items():
            line = f"  {k:<18}"
            for form, label in (("fused", "fused"), ("fused_all", "all compiled")):
                v, w = statistics.median(r[form]), statistics.median(r["ref_" + form])
                line += f"   {label} RTF {v:5.1f} against {w:5.1f}, this / that {v / w:4.2f}"
            print(line)
    tmp.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
