"""Figs. 9-11: the relaxed-hover family over lambda (one lost rotor)."""

import os

import matplotlib.pyplot as plt
import numpy as np  # noqa: E402


def plot_lambda_sweep(sweep, lambda_min, out_dir, failed=(4,)):
    """Write fig09_reduced_attitude.png, fig10_body_rates.png, fig11_rotor_speeds.png."""
    os.makedirs(out_dir, exist_ok=True)
    label = ",".join(map(str, failed))
    lam = np.array([s["lambda"] for s in sweep])
    n = np.array([s["n"] if s["n"] is not None else [np.nan] * 3 for s in sweep], dtype=float)
    w = np.array([s["omega_body"] if s["omega_body"] is not None else [np.nan] * 3
                  for s in sweep], dtype=float)
    O = np.array([s["rotor_speeds"] if s["rotor_speeds"] is not None else [np.nan] * 4
                  for s in sweep], dtype=float)
    bad = np.array([not s["within_limits"] for s in sweep])
    files = []

    def finish(ax, title, ylabel, name):
        if bad.any():
            ax.fill_between(lam, 0, 1, where=bad, color="0.85", transform=ax.get_xaxis_transform(),
                            label="rotor speed > Ω_max")
        ax.axvline(lambda_min, color="k", ls="--", lw=0.8, label=f"λ_min = {lambda_min:.3f}")
        ax.set_xlabel("λ (speed ratio of the constrained rotor, see failure_cases.py) [-]"
                      if len(failed) != 1 else
                      "λ (speed ratio of the rotor opposite the lost one) [-]")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend()
        path = os.path.join(out_dir, name)
        ax.figure.tight_layout()
        ax.figure.savefig(path, dpi=120)
        plt.close(ax.figure)
        files.append(path)

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for i, c in enumerate("xyz"):
        ax.plot(lam, n[:, i], label=f"n̄_{c}")
    finish(ax, f"Fig. 9: reduced attitude at relaxed hover, rotor {label} lost",
           "n̄ (world vertical in body frame) [-]", "fig09_reduced_attitude.png")

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for i, c in enumerate("pqr"):
        ax.plot(lam, w[:, i], label=f"{c}̄")
    ax.plot(lam, np.linalg.norm(w, axis=1), "k", lw=2, label="|ω̄|")
    finish(ax, f"Fig. 10: body rates at relaxed hover, rotor {label} lost",
           "body rate [rad/s]", "fig10_body_rates.png")

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for i, ls in enumerate(("-", "--", ":", "-.")):
        ax.plot(lam, O[:, i], ls=ls, lw=2.2 - 0.4 * i, label=f"Ω̄_{i + 1}")
    finish(ax, f"Fig. 11: rotor speeds at relaxed hover, rotor {label} lost",
           "rotor speed [rad/s]", "fig11_rotor_speeds.png")
    return files
