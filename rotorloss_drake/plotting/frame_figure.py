"""Top view of the body frame B: arms, rotors, spin directions, moment conventions.

Matplotlib only, Agg backend.  Every position, spin and formula is derived from
:class:`~rotorloss_drake.params.VehicleParams` (rotor azimuths, arm length,
spins), with the same sign rules as :func:`rotorloss_drake.dynamics.rotor_wrench`:
roll ``M_phi = sum_i y_i f_i``, pitch ``M_theta = -sum_i x_i f_i``, yaw
``M_psi = -sum_i s_i d O_i^2``, net rotor speed ``Omega = sum_i s_i O_i``.

Page layout: x_B to the right, y_B up, z_B out of the page (towards the
viewer), i.e. the vehicle seen from above, looking down -z_B.  A rotor with
spin +1 turns counter-clockwise on the page.
"""

from __future__ import annotations

import math
import os

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, FancyArrowPatch

from ..params import VehicleParams

_DPI = 130  # [dots per inch] of the saved PNG
_ZERO = 1e-9  # coefficients below this are left out of a formula


def moment_coefficients(vehicle: VehicleParams | None = None) -> dict:
    """Per-rotor coefficients of the body moments and of the net rotor speed.

    Returns arrays (4,) with ``M_phi = k l sum c_phi_i O_i^2``,
    ``M_theta = k l sum c_theta_i O_i^2``, ``M_psi = d sum c_psi_i O_i^2`` and
    ``Omega = sum c_Omega_i O_i`` (all rotors healthy).
    """
    vp = vehicle or VehicleParams()
    xy = np.array(vp.rotor_positions(), dtype=float)
    spin = np.array(vp.rotor_spin, dtype=float)
    return {
        "M_phi": xy[:, 1] / vp.arm_length,
        "M_theta": -xy[:, 0] / vp.arm_length,
        "M_psi": -spin,
        "Omega": spin.copy(),
    }


def _term(coef: float, body: str, first: bool) -> str:
    mag = abs(coef)
    num = "" if abs(mag - 1.0) < _ZERO else f"{mag:.3g}\\,"
    if first:
        return ("-" if coef < 0 else "") + num + body
    return (" - " if coef < 0 else " + ") + num + body


def _sum(coefs, body_fmt: str, positive_first: bool) -> str:
    idx = [i for i, c in enumerate(coefs) if abs(c) > _ZERO]
    if positive_first:
        idx = [i for i in idx if coefs[i] > 0] + [i for i in idx if coefs[i] < 0]
    if not idx:
        return "0"
    return "".join(_term(coefs[i], body_fmt.format(i=i + 1), n == 0) for n, i in enumerate(idx))


def moment_convention_lines(vehicle: VehicleParams | None = None):
    """The moment conventions as matplotlib mathtext lines, from the vehicle data.

    For the default vehicle: ``M_phi = k l (O2^2 - O4^2)``,
    ``M_theta = k l (O3^2 - O1^2)``, ``M_psi = d (O1^2 + O3^2 - O2^2 - O4^2)``,
    ``Omega = -O1 + O2 - O3 + O4``.
    """
    c = moment_coefficients(vehicle)
    sq, lin = "\\Omega_{i}^2", "\\Omega_{i}"
    return [
        f"$M_\\phi = k\\,l\\,({_sum(c['M_phi'], sq, True)})$",
        f"$M_\\theta = k\\,l\\,({_sum(c['M_theta'], sq, True)})$",
        f"$M_\\psi = d\\,({_sum(c['M_psi'], sq, True)})$",
        f"$\\Omega = {_sum(c['Omega'], lin, False)}$",
    ]


def _spin_arc(ax, centre, radius, spin, color):
    """A 270-degree arc around ``centre``, open towards the vehicle centre (where
    the arm enters), with an arrowhead in the spin direction (+1: CCW on the page)."""
    cx, cy = centre
    inward = math.atan2(-cy, -cx)
    sweep = math.radians(270.0) * (1.0 if spin > 0 else -1.0)
    start = inward + math.radians(45.0) * (1.0 if spin > 0 else -1.0)
    t = np.linspace(start, start + sweep, 80)
    ax.plot(cx + radius * np.cos(t), cy + radius * np.sin(t), color=color, lw=2.0,
            solid_capstyle="round")
    p0 = (cx + radius * math.cos(t[-4]), cy + radius * math.sin(t[-4]))
    p1 = (cx + radius * math.cos(t[-1]), cy + radius * math.sin(t[-1]))
    ax.add_patch(FancyArrowPatch(p0, p1, arrowstyle="-|>", mutation_scale=22, color=color,
                                 lw=2.0, shrinkA=0, shrinkB=0, zorder=4))


def plot_body_frame(path, vehicle: VehicleParams | None = None) -> str:
    """Write the top view of the body frame to ``path`` (PNG); return the path."""
    vp = vehicle or VehicleParams()
    xy = vp.rotor_positions()
    l = vp.arm_length
    # Propeller radius: the bounding radius minus the arm (params.py: 0.25 - 0.17).
    r_prop = vp.radius - l if vp.radius > l else 0.45 * l
    r_prop = min(r_prop, 0.6 * l)
    span = l + 2.6 * r_prop

    fig, ax = plt.subplots(figsize=(7.2, 7.6))
    ax.set_aspect("equal")
    ax.set_xlim(-span - 0.1 * l, span + 0.1 * l)
    ax.set_ylim(-span - 0.7 * l, span + 0.1 * l)
    ax.axis("off")

    # Body axes through the centre: x_B right, y_B up (dashed, behind the arms).
    for (dx, dy, name, off) in ((1.0, 0.0, "$x_B$", (0.0, -0.16 * l)),
                                (0.0, 1.0, "$y_B$", (0.12 * l, -0.03 * l))):
        ax.add_patch(FancyArrowPatch((-span * dx, -span * dy), (span * dx, span * dy),
                                     arrowstyle="-|>", mutation_scale=20, color="k", lw=1.0,
                                     linestyle=(0, (6, 4)), shrinkA=0, shrinkB=0, zorder=0))
        ax.text(span * dx + off[0], span * dy + off[1], name, fontsize=15, ha="center",
                va="center")

    # Centre body and arms.
    for (x, y) in xy:
        ax.plot([0.0, x], [0.0, y], color="0.3", lw=6, solid_capstyle="round", zorder=1)
    ax.add_patch(Circle((0.0, 0.0), 0.2 * l, facecolor="0.85", edgecolor="0.3", lw=1.5,
                        zorder=2))
    # z_B out of the page: a dot in a circle at the centre.
    ax.add_patch(Circle((0.0, 0.0), 0.08 * l, facecolor="white", edgecolor="k", lw=1.6,
                        zorder=7))
    ax.add_patch(Circle((0.0, 0.0), 0.025 * l, color="k", zorder=8))
    ax.text(0.2 * l, -0.2 * l, "$z_B$", fontsize=14, ha="left", va="top", zorder=6)

    for i, ((x, y), s) in enumerate(zip(xy, vp.rotor_spin)):
        ccw = s > 0
        color = "tab:blue" if ccw else "tab:red"
        face = "#dbe8f4" if ccw else "#f6dada"
        ax.add_patch(Circle((x, y), r_prop, facecolor=face, edgecolor=color, lw=1.2,
                            zorder=3))
        ax.text(x, y, str(i + 1), ha="center", va="center", fontsize=22, fontweight="bold",
                color=color, zorder=5)
        _spin_arc(ax, (x, y), 1.22 * r_prop, s, color)
        # Spin label outside the arc, 45 degrees off the arm (clear of the axes).
        b = math.atan2(y, x) + math.radians(45.0)
        ax.text(x + 2.0 * r_prop * math.cos(b), y + 2.0 * r_prop * math.sin(b),
                f"$s_{i + 1} = {int(s):+d}$\n{'CCW' if ccw else 'CW'}",
                ha="center", va="center", fontsize=11, color=color, zorder=5)

    # Conventions box.
    lines = moment_convention_lines(vp) + [
        "$f_i = k\\,\\Omega_i^2$ along $+z_B$; "
        "reaction torque $-s_i\\,d\\,\\Omega_i^2$ about $z_B$",
        f"$l$ = {l:g} m; $s_i = +1$: CCW seen from above ($+z_B$)",
    ]
    ax.text(0.0, -span - 0.02 * l, "\n".join(lines), ha="center", va="top", fontsize=10.5,
            linespacing=1.6, bbox=dict(boxstyle="round,pad=0.5", facecolor="white",
                                       edgecolor="0.5"))
    ax.set_title("Body frame B seen from above: $z_B$ out of the page", fontsize=13)

    d = os.path.dirname(os.fspath(path))
    if d:
        os.makedirs(d, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return os.fspath(path)
