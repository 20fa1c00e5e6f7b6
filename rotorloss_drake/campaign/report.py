"""Figures of a campaign: the recovery map, histograms, the failing cases.

- ``recovery_map.png``: one panel per rotor set; each case at (failure
  time, cruise speed) - for missions (failure time, world) - coloured by its
  outcome; crashes are red crosses and every case that did not recover is
  labelled with its id (up to :data:`MAX_LABELS` per panel).
- ``histograms.png``: altitude lost and horizontal excursion after the
  failure, stacked per rotor set.
- ``failing_cases.md``: every case that did not recover, by id, with its
  parameters and cause.

Uses matplotlib's object API on the backend the caller chose (the CLI sets
Agg); this module never calls ``matplotlib.use``.
"""

import os

from .summary import cause

STYLE = {"recovered": dict(marker="o", color="tab:green", s=14, alpha=0.6),
         "not_settled": dict(marker="^", color="tab:orange", s=30),
         "crashed": dict(marker="x", color="tab:red", s=46, linewidths=1.8),
         "error": dict(marker="s", color="black", s=26)}
MAX_LABELS = 40


def _sets(rows):
    return sorted({r["failed"] for r in rows}, key=lambda k: (len(k.split(",")), k))


def _jitter(case_id: int) -> float:
    return ((case_id * 0.618034) % 1.0 - 0.5) * 0.5


def recovery_map(rows, path: str, mission: bool = False) -> str:
    import matplotlib.pyplot as plt
    sets = _sets(rows)
    ncol = min(3, max(1, len(sets)))
    nrow = (len(sets) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.8 * nrow), squeeze=False,
                             sharex=True, sharey=True)
    worlds = sorted({str(r["world"]) for r in rows}) if mission else []
    for ax in axes.flat[len(sets):]:
        ax.set_visible(False)
    for ax, k in zip(axes.flat, sets):
        g = [r for r in rows if r["failed"] == k]
        for o, st in STYLE.items():
            pts = [r for r in g if r["outcome"] == o and r["failure_time"] is not None]
            if not pts:
                continue
            xs = [r["failure_time"] for r in pts]
            ys = [worlds.index(str(r["world"])) + _jitter(r["case_id"]) if mission
                  else r["speed"] for r in pts]
            ax.scatter(xs, ys, label=f"{o} ({len(pts)})", **st)
            if o != "recovered":
                for r, x, y in list(zip(pts, xs, ys))[:MAX_LABELS]:
                    ax.annotate(str(r["case_id"]), (x, y), fontsize=6, xytext=(3, 3),
                                textcoords="offset points")
        n_ok = sum(1 for r in g if r["outcome"] == "recovered")
        ax.set_title(f"rotors {k} lost: {n_ok}/{len(g)} recovered", fontsize=10)
        ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
    for ax in axes.flat[:len(sets)]:  # every visible panel: its own x labels
        ax.tick_params(labelbottom=True)
        ax.set_xlabel("failure time [s]" + (" along the route" if mission else
                                            " (after the start of the cruise)"))
    for ax in axes[:, 0]:
        if mission:
            ax.set_yticks(range(len(worlds)))
            ax.set_yticklabels(worlds)
            ax.set_ylabel("world")
        else:
            ax.set_ylabel("cruise speed [m/s]")
    fig.suptitle("Recovery map: outcome per case (ids of the cases that did not recover)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def histograms(rows, path: str) -> str:
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.ticker import MaxNLocator
    sets = _sets(rows)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, key, label in ((axes[0], "altitude_lost_m", "altitude lost after the failure [m]"),
                           (axes[1], "max_excursion_m",
                            "horizontal excursion from the failure point [m]")):
        data = [[r[key] for r in rows if r["failed"] == k and r[key] is not None]
                for k in sets]
        flat = [v for d in data for v in d]
        if not flat:
            ax.text(0.5, 0.5, "no values", ha="center", va="center", transform=ax.transAxes)
        else:
            bins = np.linspace(min(0.0, min(flat)), max(flat) * 1.02 + 1e-9, 30)
            ax.hist([d for d in data], bins=bins, stacked=True,
                    label=[f"rotors {k} ({len(d)})" for k, d in zip(sets, data)])
            ax.legend(fontsize=8)
        ax.set_xlabel(label)
        ax.set_ylabel("cases")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    fig.suptitle("After the failure (crashed cases included; error rows have no values)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def failing_cases(rows, path: str, mission: bool = False) -> str:
    bad = [r for r in rows if r["outcome"] != "recovered"]
    if mission:
        head = "| case | rotors | world | route seed | failure time [s] | outcome | cause |"
        cols = lambda r: [r["world"], r["route_seed"], _g(r["failure_time"])]  # noqa: E731
    else:
        head = ("| case | rotors | failure time [s] | speed [m/s] | heading [deg] | "
                "delay [s] | mass | inertia | k | outcome | cause |")
        cols = lambda r: [_g(r[k]) for k in ("failure_time", "speed", "heading_deg",  # noqa
                                             "detection_delay", "mass_scale",
                                             "inertia_scale", "thrust_coefficient_scale")]
    lines = [f"# Failing cases ({len(bad)} of {len(rows)})", "",
             "Rerun one with `rotorloss campaign SPEC.yaml --case ID --json` "
             "(`--html FILE` for its replay).", "", head,
             "|" + "---|" * (head.count("|") - 1)]
    for r in bad:
        cells = [str(r["case_id"]), r["failed"]] + [str(c) for c in cols(r)] + \
            [r["outcome"], cause(r).replace("|", "/")]
        lines.append("| " + " | ".join(cells) + " |")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return path


def _g(v) -> str:
    return "-" if v is None else f"{v:.3g}"


def write_report(rows, out_dir: str, mission: bool = False) -> list:
    """Write the three files into ``out_dir``; returns their paths."""
    os.makedirs(out_dir, exist_ok=True)
    if not rows:
        raise ValueError("no finished cases to draw")
    return [recovery_map(rows, os.path.join(out_dir, "recovery_map.png"), mission),
            histograms(rows, os.path.join(out_dir, "histograms.png")),
            failing_cases(rows, os.path.join(out_dir, "failing_cases.md"), mission)]
