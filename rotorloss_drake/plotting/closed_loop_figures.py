"""Closed-loop figures (paper Figs. 14-19) from a FlightResult."""

import os

import matplotlib.pyplot as plt
import numpy as np  # noqa: E402

from .. import dynamics  # noqa: E402

# Paper figure numbers by failure case: (reduced attitude, Euler angles, position).
FIGURES = {(4,): ("fig14", "fig15", "fig18"), (2, 4): ("fig16", None, "fig19"),
           (2, 3, 4): ("fig17", None, None)}


def _label(case):
    return "no rotor" if not case else "rotor" + ("s " if len(case) > 1 else " ") + \
        ",".join(map(str, case))


def plot_flight(result, out_dir, n_bar=None, prefix=None, title=""):
    """Write reduced attitude, Euler angles, position and rotor speeds as PNGs.

    ``n_bar``: the equilibrium reduced attitude to draw dashed.  ``prefix``
    (e.g. ("fig14", "fig15", "fig18")) names files after the paper's figures.
    """
    os.makedirs(out_dir, exist_ok=True)
    case = tuple(result.metrics.get("final_case", ()))
    prefix = prefix if prefix is not None else FIGURES.get(case, (None, None, None))
    names = [f"{p}_" if p else "" for p in prefix]
    t, x = result.t, result.x
    files = []
    lost = _label(case) + " lost"

    def save(fig, name):
        path = os.path.join(out_dir, name)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)

    n = np.array([dynamics.vertical_in_body(x[6:10, i].tolist()) for i in range(x.shape[1])])
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for i, c in enumerate("xyz"):
        line, = ax.plot(t, n[:, i], label=f"n_{c}")
        if n_bar is not None:
            ax.axhline(n_bar[i], color=line.get_color(), ls="--", lw=0.9)
    ax.set(xlabel="time [s]", ylabel="n = e3_W in body frame [-]",
           title=f"{title or 'Reduced attitude'}: {lost} (dashed: n̄)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    save(fig, f"{names[0]}reduced_attitude.png")

    eul = np.degrees(np.array([dynamics.euler_angles(x[6:10, i].tolist())
                               for i in range(x.shape[1])]))
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for i, c in enumerate(("roll φ", "pitch θ", "yaw ψ")):
        ax.plot(t, eul[:, i], label=c, lw=1.0 if i == 2 else 1.5)
    ax.set(xlabel="time [s]", ylabel="angle [deg]", title=f"Euler angles: {lost}")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    save(fig, f"{names[1]}euler_angles.png")

    fig, axs = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
    for i, c in enumerate("xy"):
        line, = axs[0].plot(t, x[i], label=f"{c}_E")
        axs[0].axhline(result.goal[i], color=line.get_color(), ls="--", lw=0.9)
    axs[0].set(ylabel="position [m]", title=f"Position: {lost} (dashed: goal)")
    axs[0].legend(loc="best")
    axs[1].plot(t, x[2], color="tab:green", label="z_E")
    axs[1].axhline(result.goal[2], color="tab:green", ls="--", lw=0.9)
    axs[1].set(xlabel="time [s]", ylabel="altitude [m]")
    for a in axs:
        a.grid(alpha=0.3)
    save(fig, f"{names[2]}position.png")

    fig, ax = plt.subplots(figsize=(7, 3.8))
    for i in range(4):
        ax.plot(t, x[13 + i], label=f"Ω_{i + 1}")
    sat = np.max(result.saturation, axis=0) > 0.5
    if sat.any():
        ax.fill_between(t, 0, 1, where=sat, color="red", alpha=0.15,
                        transform=ax.get_xaxis_transform(), label="a rotor saturates")
    ax.set(xlabel="time [s]", ylabel="rotor speed [rad/s]", title=f"Rotor speeds: {lost}")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", ncol=2)
    save(fig, "rotor_speeds.png")
    return files
