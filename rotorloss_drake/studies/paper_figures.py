"""Regenerate every figure of the paper that our code produces (Figs. 2-21).

``rotorloss figures --out DIR`` calls :func:`generate_all`.  Names follow the
paper's figure numbers; docs/gallery.md shows them with captions.
"""

import os

import numpy as np

from .. import dynamics
from ..config import Config
from ..control.design import design_case
from ..equilibrium import minimum_rate_equilibrium, sweep_lambda
from ..openloop import CASES, equilibrium_open_loop, simulate_case
from ..planning.planner import plan_case
from ..planning.world import load_world
from ..plotting.closed_loop_figures import plot_flight
from ..plotting.equilibrium_figures import plot_lambda_sweep
from ..plotting.openloop_figures import write_case_figures
from ..plotting.planning_figures import plot_plan
from ..simulate import simulate_flight, start_state


def _angles_figure(t, x, path, title):
    import matplotlib.pyplot as plt

    eul = np.degrees(np.unwrap(np.array([dynamics.euler_angles(x[6:10, i].tolist())
                                         for i in range(x.shape[1])]), axis=0))
    fig, axs = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
    for i, c in enumerate(("roll φ", "pitch θ")):
        axs[0].plot(t, eul[:, i], label=c)
    axs[0].set(ylabel="angle [deg]", title=title)
    axs[1].plot(t, eul[:, 2], color="tab:green", label="yaw ψ (unwrapped)")
    axs[1].set(xlabel="time [s]", ylabel="yaw [deg]")
    for a in axs:
        a.grid(alpha=0.3)
        a.legend(loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def generate_all(out_dir, config: Config | None = None, seed: int = 0, progress=None) -> list:
    """Write Figs. 2-21 into ``out_dir``; returns the file paths."""

    cfg = config or Config()
    os.makedirs(out_dir, exist_ok=True)
    files = []
    steps = list(CASES) + ["sweep", "fig12", "fig13", "fig14", "fig16", "fig17", "fig20",
                           "fig21"]

    def tick(i):
        if progress:
            progress(i + 1, len(steps))

    for i, case in enumerate(CASES):  # Figs. 2-8
        files += [str(p) for p in write_case_figures(simulate_case(case, cfg), out_dir)]
        tick(i)
    k = len(CASES)
    sweep = sweep_lambda([4], cfg.vehicle)  # Figs. 9-11
    files += plot_lambda_sweep(sweep, minimum_rate_equilibrium([4], cfg.vehicle).lam, out_dir)
    tick(k)
    t, x, _ = equilibrium_open_loop([4], cfg, 5.0, lam=0.82, level_start=True)  # Fig. 12
    files.append(_angles_figure(t, x, os.path.join(out_dir, "fig12_equilibrium1_angles.png"),
                                "Fig. 12: open loop at the inputs and rates of (10), "
                                "level start, rotor 4 lost"))
    tick(k + 1)
    t, x, _ = equilibrium_open_loop([2, 3, 4], cfg, 5.0, level_start=True)  # Fig. 13
    files.append(_angles_figure(t, x, os.path.join(out_dir, "fig13_equilibrium3_angles.png"),
                                "Fig. 13: open loop at Ω1 = 915 rad/s and the rates of (12), "
                                "level start"))
    tick(k + 2)
    # Figs. 14, 15, 18: one lost, perturbed start, then to (1.5, -1, 3).
    res = simulate_flight(cfg, goal=(1.5, -1.0, 3.0), start=(0, 0, 3), initial_failed=[4],
                          duration=10.0)
    files += plot_flight(res, out_dir, design_case((4,), cfg.vehicle, cfg.controller).final.n_bar)
    tick(k + 3)
    res = simulate_flight(cfg, goal=(0.0, -1.0, 3.0), start=(0, 0, 3), initial_failed=[2, 4],
                          duration=10.0)
    files += plot_flight(res, out_dir,  # Figs. 16, 19
                         design_case((2, 4), cfg.vehicle, cfg.controller).final.n_bar)
    tick(k + 4)
    x0 = start_state(cfg, (0, 0, 3), (2, 3, 4))  # Fig. 17, with a body-rate kick
    x0[10:13] += [2.0, -2.0, 0.0]
    res = simulate_flight(cfg, goal=(0, 0, 3), x0=x0, initial_failed=[2, 3, 4], duration=15.0)
    files += plot_flight(res, out_dir, design_case((2, 3, 4), cfg.vehicle, cfg.controller)
                         .final.n_bar)
    tick(k + 5)
    world = load_world()
    for j, (case, fig) in enumerate((((4,), "fig20"), ((2, 4), "fig21"))):  # Figs. 20, 21
        case_plan = plan_case(cfg, world, case, seed=seed)
        path = os.path.join(out_dir, f"{fig}_rrt_{'_'.join(map(str, case))}.png")
        plot_plan(world, case_plan.result.tree, case_plan.result.path, path,
                  f"Fig. {fig[3:]}: rotors {','.join(map(str, case))} lost; "
                  f"{case_plan.result.tree.n} nodes, δ = {case_plan.steer.delta:.2f} m")
        files.append(path)
        tick(k + 6 + j)
    # plot_flight also writes figures the paper does not have (rotor speeds;
    # Euler angles and position of the two- and three-rotor runs): keep only
    # the paper's figures.
    for f in set(files):
        if not os.path.basename(f).startswith("fig") and os.path.exists(f):
            os.remove(f)
    return sorted({f for f in files if os.path.basename(f).startswith("fig")})


__all__ = ["generate_all"]
