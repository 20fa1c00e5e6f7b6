"""The certified region of attraction against sampled convergence, on the
(n_x, n_y) slice of each case (data from :func:`rotorloss_drake.roa.slice_data`)."""

import math
import os

import matplotlib.pyplot as plt
import numpy as np


def _ellipse(S2, level, count=200):
    """Points (2, count) of the ellipse x^T S2 x = level."""
    t = np.linspace(0.0, 2 * math.pi, count)
    L = np.linalg.cholesky(S2)
    return np.linalg.solve(L.T, math.sqrt(level) * np.vstack([np.cos(t), np.sin(t)]))


def plot_roa_slices(slices, path):
    """One panel per case: grid states converged (dots) or not (crosses) in
    the true reduced loop, the certified set (solid) and the largest level
    all sampled boundary states converged at (dashed).  Returns ``path``."""
    k = len(slices)
    cols = min(4, k)
    rows = int(math.ceil(k / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.4 * rows), squeeze=False)
    for ax, d in zip(axes.ravel(), slices):
        XX, YY = np.meshgrid(d["nx"], d["ny"])
        ok = d["converged"]
        ax.plot(XX[ok], YY[ok], ".", color="tab:green", ms=3, label="converged (reduced loop)")
        ax.plot(XX[~ok], YY[~ok], "x", color="tab:red", ms=3, label="not converged")
        e = _ellipse(d["S2"], d["level"])
        ax.plot(e[0], e[1], "k-", lw=1.6, label="certified V ≤ ρ")
        if d.get("level_simulated"):
            e = _ellipse(d["S2"], d["level_simulated"])
            ax.plot(e[0], e[1], "b--", lw=1.2, label="simulated level")
        ax.set_title(f"rotors lost: {d['label']}")
        ax.set_xlabel("n_x error [-]")
        ax.set_ylabel("n_y error [-]")
        ax.grid(True, alpha=0.3)
    for ax in axes.ravel()[k:]:
        ax.axis("off")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    narrow = cols < 3
    fig.legend(handles, labels, loc="lower center", ncol=2 if narrow else 4, fontsize=8)
    fig.tight_layout(rect=(0, (0.16 if narrow else 0.06) / rows, 1, 1))
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_position_slice(d, delta_simulated: float, path, label: str = ""):
    """Two panels of a case's position loop on the (x, y) slice of the body
    frame (other coordinates at the fixed point), positions from the
    set-point (+): left, the planner's simulated delta-ball (dashed) and a
    grid of states flown in the full closed loop, converged (dots) or not
    (crosses); right, zoomed, the certified set (solid) about the fixed
    point (the spinning hover's place on its circle, dot).  Returns ``path``."""
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 4.4))
    XX, YY = np.meshgrid(d["x"], d["y"])
    ok = np.asarray(d["converged"], bool)
    cx, cy = d["center"]
    e = _ellipse(np.asarray(d["S2"]), d["level"])
    t = np.linspace(0.0, 2 * math.pi, 200)
    for k, ax in enumerate(axes):
        if k == 0:
            ax.plot(XX[ok], YY[ok], ".", color="tab:green", ms=4,
                    label="converged (full closed loop)")
            ax.plot(XX[~ok], YY[~ok], "x", color="tab:red", ms=4, label="not converged")
        ax.plot(delta_simulated * np.cos(t), delta_simulated * np.sin(t), "b--", lw=1.2,
                label=f"simulated delta, {delta_simulated:.2f} m")
        ax.plot(cx + e[0], cy + e[1], "k-", lw=1.6, label="certified V ≤ ρ (slice)")
        ax.plot([0.0], [0.0], "+", color="k", ms=9, label="set-point")
        ax.plot([cx], [cy], "o", color="tab:orange", ms=4,
                label=f"fixed point ({math.hypot(cx, cy) * 100:.1f} cm off)")
        ax.set_aspect("equal")
        ax.set_xlabel("x in B from the set-point [m]")
        ax.set_ylabel("y in B [m]")
        ax.grid(True, alpha=0.3)
        if k == 1:
            r = 1.4 * max(math.hypot(cx, cy) + float(np.max(np.abs(e))), 1e-3)
            ax.set_xlim(-r, r)
            ax.set_ylim(-r, r)
            ax.set_title("zoomed: the certified set")
        else:
            ax.set_title(f"rotors lost: {label}")
    h0, l0 = axes[0].get_legend_handles_labels()
    fig.legend(h0, l0, loc="lower center", ncol=3, fontsize=8)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
