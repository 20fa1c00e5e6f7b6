"""Figures of the open-loop studies (paper Figs. 2-8) from an ``OpenLoopResult``.

Matplotlib only, Agg backend (no display needed); no simulation here.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .. import dynamics
from ..openloop import OpenLoopResult

# Case -> (file name, paper's figure title) of the rotor-off angle figures.
ROTOR_OFF_FIGURES = {
    "rotor4": ("fig05_rotor4_angles.png", "Fig. 5: one rotor lost, $\\Omega_4 = 0$"),
    "rotors24": ("fig06_rotors24_angles.png",
                 "Fig. 6: two opposing rotors lost, $\\Omega_2 = \\Omega_4 = 0$"),
    "rotors34": ("fig07_rotors34_angles.png",
                 "Fig. 7: two adjacent rotors lost, $\\Omega_3 = \\Omega_4 = 0$"),
    "rotors234": ("fig08_rotors234_angles.png",
                  "Fig. 8: three rotors lost, $\\Omega_2 = \\Omega_3 = \\Omega_4 = 0$"),
}
PROFILE_FIGURES = ("fig02_rotor_speeds.png", "fig03_angles.png", "fig04_position.png")

_DPI = 120  # [dots per inch] of the saved PNGs
_ANGLE_LABELS = ("roll $\\phi$", "pitch $\\theta$", "yaw $\\psi$")
_RATE_LABELS = ("$p$", "$q$", "$r$")


def _mark_intervals(ax, result: OpenLoopResult):
    for t in result.interval_starts[1:]:
        ax.axvline(t, color="0.6", linestyle=":", linewidth=1.0)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path


def plot_rotor_speeds(result: OpenLoopResult, path) -> Path:
    """Fig. 2: commanded (dashed) and actual (solid) rotor speeds [rad/s] vs time."""
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(7.5, 7.5))
    actual = result.states[:, dynamics.ROTORS]
    for i, ax in enumerate(axes):
        ax.plot(result.times, actual[:, i], color=f"C{i}", label=f"$\\Omega_{i + 1}$ actual")
        ax.plot(result.times, result.commands[:, i], color="k", linestyle="--", linewidth=0.8,
                label=f"$\\Omega_{i + 1}$ command")
        ax.set_ylabel(f"$\\Omega_{i + 1}$ [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        _mark_intervals(ax, result)
    axes[0].set_title("Fig. 2: rotor speed inputs (intervals: z, roll, pitch, yaw)")
    axes[-1].set_xlabel("time [s]")
    return _save(fig, Path(path))


def plot_angles(result: OpenLoopResult, path, title: str, with_rates: bool) -> Path:
    """Roll, pitch, yaw [deg] vs time; optionally a second panel of w_B [rad/s]."""
    n = 2 if with_rates else 1
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7.5, 3.6 * n), squeeze=False)
    ax = axes[0, 0]
    deg = np.degrees(result.euler)
    for i in range(3):
        ax.plot(result.times, deg[:, i], label=_ANGLE_LABELS[i])
    ax.set_ylabel("angle [deg]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    _mark_intervals(ax, result)
    if with_rates:
        ax = axes[1, 0]
        rates = result.states[:, dynamics.RATES]
        for i in range(3):
            ax.plot(result.times, rates[:, i], label=_RATE_LABELS[i])
        ax.set_ylabel("body rate $\\omega_B$ [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    return _save(fig, Path(path))


def plot_position(result: OpenLoopResult, path) -> Path:
    """Fig. 4: position p_W [m] vs time (W: z up); x, y above, altitude z below."""
    fig, (ax_xy, ax_z) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 6.0))
    pos = result.states[:, dynamics.POS]
    ax_xy.plot(result.times, pos[:, 0], color="C0", label="$x_W$")
    ax_xy.plot(result.times, pos[:, 1], color="C1", label="$y_W$")
    ax_xy.set_ylabel("horizontal position [m]")
    ax_xy.set_title("Fig. 4: translational position (world frame, z up)")
    ax_z.plot(result.times, pos[:, 2], color="C2", label="$z_W$ (altitude)")
    ax_z.set_ylabel("altitude $z_W$ [m]")
    ax_z.set_xlabel("time [s]")
    for ax in (ax_xy, ax_z):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
        _mark_intervals(ax, result)
    return _save(fig, Path(path))


def write_case_figures(result: OpenLoopResult, out_dir) -> list[Path]:
    """Write the paper's figures for ``result.case`` into ``out_dir``; return the paths."""
    out = Path(out_dir)
    if result.case == "profile":
        f2, f3, f4 = (out / name for name in PROFILE_FIGURES)
        return [plot_rotor_speeds(result, f2),
                plot_angles(result, f3, "Fig. 3: rotational angles (profile input)",
                            with_rates=False),
                plot_position(result, f4)]
    name, title = ROTOR_OFF_FIGURES[result.case]
    return [plot_angles(result, out / name, title, with_rates=True)]
