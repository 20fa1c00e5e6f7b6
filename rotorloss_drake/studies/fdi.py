"""The failure-detection study's figures (issue 10, docs/control.md section
11).  The study's flights run on the campaign engine (issue 24: one study
engine)::

    rotorloss campaign examples/campaigns/healthy_minutes.yaml --out out/healthy \
        --detector residual --noise default
    rotorloss campaign examples/campaigns/partial_sweep.yaml --out out/sweep_residual \
        --detector residual --noise default
    rotorloss campaign examples/campaigns/partial_sweep.yaml --out out/sweep_oracle
    python -m rotorloss_drake.studies.fdi --sweep out/sweep_residual out/sweep_oracle \
        --figures docs/figures/fdi

- ``healthy_minutes.yaml``: 60 noisy healthy minutes (false alarms);
- ``partial_sweep.yaml``: each rotor weakened to h = 0-0.95 at 1 s into a
  hover, with the residual detector on noisy sensors and with the oracle;
- this module: the sweep figure from those rows (``--sweep``), and two
  time-series figures of noisy flights (true against estimated effectiveness
  with the decision and the switch), flown here (``--figures``).

The study's former engine wrote ``docs/studies/fdi/false_alarms.json`` and
``partial_sweep.json`` (session 8); they are kept as that run's record.
"""

import argparse
import os

import numpy as np

from ..builders import build_closed_loop
from ..campaign.results import ResultStore
from ..config import Config
from ..control.fdi_design import h_star
from ..failure import RotorFailure
from ..run import advance, start_simulator
from ..simulate import start_state


def _config(detector: str, noise: bool, seed: int) -> Config:
    cfg = Config()
    cfg.controller.detector = detector
    cfg.sensors.enabled = noise
    cfg.sensors.seed = int(seed)
    return cfg


def figure_flights(figures):
    """The two time-series figures: a noisy loss of rotor 2 in flight and a
    rotor 3 weakened to h = 0.5, with the residual detector."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(figures, exist_ok=True)
    files = []
    for name, rotors, h, title in (
            ("fdi_rotor2_lost.png", [2], 0.0, "rotor 2 lost at 1 s (noisy sensors)"),
            ("fdi_rotor3_weak.png", [3], 0.5, "rotor 3 at 50 % effectiveness from 1 s "
                                              "(noisy sensors)")):
        cfg = _config("residual", True, 5)
        cfg.simulation.log_period = 0.002
        d, hd = build_closed_loop(cfg, failures=[RotorFailure(rotors, 1.0, h)], goal=(0, 0, 3))
        sim, ctx = start_simulator(cfg, d, hd, start_state(cfg, (0, 0, 3)))
        advance(sim, hd, 2.0, [])
        est = hd.estimate_log.FindLog(ctx)
        dec = hd.detection_log.FindLog(ctx)
        st = hd.state_log.FindLog(ctx)
        t, e, dh, x = est.sample_times(), est.data(), dec.data(), st.data()
        fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        colors = ["C0", "C1", "C2", "C3"]
        for i in range(4):
            true = np.where(t >= 1.0, h if (i + 1) in rotors else 1.0, 1.0)
            axes[0].plot(t, true, color=colors[i], ls=":", lw=1.5)
            axes[0].plot(t, e[i], color=colors[i], lw=1, label=f"rotor {i + 1} estimate")
            axes[0].plot(dec.sample_times(), dh[i], color=colors[i], lw=2, alpha=0.35,
                         drawstyle="steps-post")
        first = np.flatnonzero(np.any(dh < 1.0, axis=0))
        t_dec = float(dec.sample_times()[first[0]]) if len(first) else None
        for ax in axes:
            ax.axvline(1.0, color="k", ls="--", lw=0.8)
            if t_dec is not None:
                ax.axvline(t_dec, color="r", ls="-", lw=0.8)
        axes[0].set_ylabel("effectiveness h [-]")
        axes[0].set_ylim(-0.1, 1.15)
        axes[0].legend(loc="lower left", fontsize=8, ncol=2)
        axes[0].set_title(f"{title}\ndotted: true; thin: estimate; thick: decided; black "
                          f"dashed: failure; red: first decision, "
                          f"{(t_dec - 1.0) * 1000:.0f} ms later"
                          if t_dec is not None else title, fontsize=9)
        for i in range(4):
            axes[1].plot(st.sample_times(), x[13 + i], color=colors[i], lw=1,
                         label=f"rotor {i + 1}")
        axes[1].set_ylabel("rotor speed [rad/s]")
        axes[1].set_xlabel("t [s]")
        axes[1].legend(loc="upper left", fontsize=8, ncol=4)
        for ax in axes:
            ax.set_xlim(0.8, 2.0)
            ax.grid(alpha=0.3)
        fig.tight_layout()
        path = os.path.join(figures, name)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


def sweep_thresholds() -> tuple:
    """(h*, the weak-rotor decision threshold at the default noisy sensors)."""
    cfg = Config()
    _, hd = build_closed_loop(_config("residual", True, 0), log=False)
    return h_star(cfg.vehicle, cfg.controller.fdi.effectiveness_margin), hd.detector.threshold


def figure_sweep(residual_dir, oracle_dir, figures):
    """Final error and the controller flown at the end over h, per rotor,
    from the partial-sweep campaign's rows (residual detector on noisy
    sensors, and the oracle)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(figures, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    runs = (("residual", True, "o-", residual_dir), ("oracle", False, "s--", oracle_dir))
    for k, (det, noise, mk, d) in enumerate(runs):
        rows_all = ResultStore.reader(d).read_rows()
        for rotor in (1, 2, 3, 4):
            rows = sorted((r for r in rows_all if r["failed"] == str(rotor)),
                          key=lambda r: r["health"])
            hs = [r["health"] for r in rows]
            err = [r["final_error_m"] if not r["crashed"] else np.nan for r in rows]
            four = [0 if r["detected_rotors"] else 1 for r in rows]
            axes[0].plot(hs, err, mk, color=f"C{rotor - 1}", ms=4, lw=1,
                         label=f"rotor {rotor}, {det}{' + noise' if noise else ''}"
                         if k == 0 or rotor == 1 else None)
            axes[1].plot(hs, np.array(four) + 0.03 * (rotor - 2.5), mk,
                         color=f"C{rotor - 1}", ms=4, lw=1)
    hstar, thr = sweep_thresholds()
    for ax in axes:
        ax.axvline(hstar, color="k", ls=":", lw=1)
        ax.axvline(thr, color="0.5", ls="-.", lw=1)
        ax.set_xlabel("effectiveness h of the weak rotor [-]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("final position error 7 s after the loss [m]")
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=7)
    axes[0].set_title(f"recovery over h (h* = {hstar:.3f}, dotted; weak-rotor threshold "
                      f"{thr:.3f}, dash-dot)", fontsize=9)
    axes[1].set_yticks([0, 1])
    axes[1].set_yticklabels(["lost-rotor case\n(rotor stopped)", "four rotors,\nmixer over h"])
    axes[1].set_title("controller flown at the end (o residual + noise, s oracle)", fontsize=9)
    fig.tight_layout()
    path = os.path.join(figures, "fdi_partial_sweep.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m rotorloss_drake.studies.fdi",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--figures", default="docs/figures/fdi", help="folder of the figures")
    p.add_argument("--sweep", nargs=2, metavar=("RESIDUAL_DIR", "ORACLE_DIR"),
                   help="draw the sweep figure from these partial_sweep.yaml results")
    p.add_argument("--flights", action="store_true",
                   help="fly and draw the two time-series figures")
    a = p.parse_args(argv)
    if not (a.sweep or a.flights):
        p.error("give --sweep RESIDUAL_DIR ORACLE_DIR and/or --flights")
    if a.sweep:
        print("wrote", figure_sweep(a.sweep[0], a.sweep[1], a.figures))
    if a.flights:
        print("wrote", figure_flights(a.figures))


if __name__ == "__main__":
    main()
