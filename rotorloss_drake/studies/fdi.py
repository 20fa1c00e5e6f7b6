"""The failure-detection study (issue 10, docs/control.md section 11): what
the residual detector does on noisy sensors, beyond the campaigns.

    python -m rotorloss_drake.studies.fdi --out docs/studies/fdi --figures docs/figures/fdi

- ``false_alarms.json``: an hour of noisy healthy flight with the residual
  detector - one-minute flights, half hovering, half cruising 6 m out and
  back at 1 m/s, each with its own noise seed - and every declaration made;
- ``partial_sweep.json``: a weak rotor (effectiveness h from 0 to 0.95, each
  rotor) at hover, lost at 1 s, with the residual detector on noisy sensors
  and with the oracle without noise: what was decided and how it flew;
- figures: true against estimated effectiveness of a noisy in-flight loss
  and of a weak rotor, with the decision and the switch; recovery over h
  with h* marked.

Each flight derives from (study seed, flight id) alone.
"""

import argparse
import concurrent.futures as cf
import json
import os
import time

import numpy as np

from ..builders import build_closed_loop
from ..config import Config
from ..control.fdi import h_star
from ..failure import RotorFailure
from ..params import VehicleParams
from ..run import advance, start_simulator
from ..simulate import simulate_flight, start_state

HS = (0.0, 0.1, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)


def _config(detector: str, noise: bool, seed: int) -> Config:
    cfg = Config()
    cfg.controller.detector = detector
    cfg.sensors.enabled = noise
    cfg.sensors.seed = int(seed)
    return cfg


def _seed(study_seed: int, kind: int, i: int) -> int:
    return int(np.random.SeedSequence([study_seed, kind, i]).generate_state(1)[0])


def healthy_flight(args) -> dict:
    """One noisy healthy minute: ``cruise`` out to (6, 0) and back, or hover."""
    study_seed, i, cruise, minutes = args
    cfg = _config("residual", True, _seed(study_seed, 1, i))
    rows = []
    legs = [((0, 0, 3), (6, 0, 3)), ((6, 0, 3), (0, 0, 3))] if cruise else \
        [((0, 0, 3), (0, 0, 3))]
    per = 60.0 * minutes / len(legs)
    cfg.controller.position.cruise_speed = 1.0
    t0 = time.perf_counter()
    for start, goal in legs:
        m = simulate_flight(cfg, goal=goal, start=start, duration=per).metrics
        rows.append({"declared": m["detected_faulty"], "false_alarms": m["false_alarms"],
                     "min_estimate": None, "crashed": m["crashed"]})
    return {"flight": i, "kind": "cruise" if cruise else "hover", "seed": cfg.sensors.seed,
            "simulated_s": 60.0 * minutes,
            "false_alarms": sum(r["false_alarms"] for r in rows),
            "declared": sorted({r for row in rows for r in row["declared"]}),
            "crashed": any(r["crashed"] for r in rows), "wall_s": time.perf_counter() - t0}


def partial_flight(args) -> dict:
    """Rotor ``rotor`` drops to effectiveness ``h`` at 1 s, at hover."""
    study_seed, i, rotor, h, detector, noise, duration = args
    cfg = _config(detector, noise, _seed(study_seed, 2, i))
    res = simulate_flight(cfg, goal=(0, 0, 3), failures=[RotorFailure([rotor], 1.0, h)],
                          duration=duration)
    m = res.metrics
    return {"rotor": rotor, "h": h, "detector": detector, "noise": noise,
            "final_case": m["final_case"], "detected_rotors": m["detected_rotors"],
            "detected_faulty": m["detected_faulty"],
            "estimated_h": m["estimated_health"][rotor - 1],
            "detection_delay_s": m["detection_delay_s"], "false_alarms": m["false_alarms"],
            "isolation_correct": m["isolation_correct"], "crashed": m["crashed"],
            "final_error_m": m["position_error"], "altitude_lost_m": m.get("altitude_lost_m"),
            "excursion_m": m.get("horizontal_excursion_m"),
            "saturation": m["max_rotor_saturation"]}


def _pool(fn, tasks, workers):
    if workers <= 1:
        return [fn(t) for t in tasks]
    with cf.ProcessPoolExecutor(workers) as ex:
        return list(ex.map(fn, tasks))


def run_false_alarms(out, seed=10, flights=60, minutes=1.0, workers=1) -> dict:
    tasks = [(seed, i, i % 2 == 1, minutes) for i in range(flights)]
    rows = _pool(healthy_flight, tasks, workers)
    summary = {"flights": len(rows), "simulated_hours": sum(r["simulated_s"] for r in rows) / 3600,
               "hover_flights": sum(r["kind"] == "hover" for r in rows),
               "cruise_flights": sum(r["kind"] == "cruise" for r in rows),
               "false_alarms": sum(r["false_alarms"] for r in rows),
               "flights_with_a_declaration": [r["flight"] for r in rows if r["declared"]],
               "crashed": sum(r["crashed"] for r in rows), "seed": seed,
               "command": f"python -m rotorloss_drake.studies.fdi --false-alarms-only "
                          f"--flights {flights}"}
    doc = {"summary": summary, "flights": rows}
    _write(out, "false_alarms.json", doc)
    return doc


def run_partial_sweep(out, seed=20, hs=HS, workers=1, duration=8.0) -> dict:
    tasks = []
    for rotor in (1, 2, 3, 4):
        for h in hs:
            for detector, noise in (("residual", True), ("oracle", False)):
                tasks.append((seed, len(tasks), rotor, h, detector, noise, duration))
    rows = _pool(partial_flight, tasks, workers)
    cfg = Config()
    doc = {"h_star": h_star(VehicleParams(), cfg.controller.fdi.effectiveness_margin),
           "decision_threshold_default_sensors": None, "rows": rows}
    _, hd = build_closed_loop(_config("residual", True, 0), log=False)
    doc["decision_threshold_default_sensors"] = hd.detector.threshold
    doc["sigma_default_sensors"] = hd.detector.sigma
    _write(out, "partial_sweep.json", doc)
    return doc


def _write(out, name, doc):
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, name), "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1, allow_nan=False)
        f.write("\n")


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


def figure_sweep(doc, figures):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(figures, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for k, (det, noise, mk) in enumerate((("residual", True, "o-"), ("oracle", False, "s--"))):
        for rotor in (1, 2, 3, 4):
            rows = sorted((r for r in doc["rows"] if r["rotor"] == rotor and
                           r["detector"] == det), key=lambda r: r["h"])
            hs = [r["h"] for r in rows]
            err = [r["final_error_m"] if not r["crashed"] else np.nan for r in rows]
            four = [0 if r["final_case"] else 1 for r in rows]
            axes[0].plot(hs, err, mk, color=f"C{rotor - 1}", ms=4, lw=1,
                         label=f"rotor {rotor}, {det}{' + noise' if noise else ''}"
                         if k == 0 or rotor == 1 else None)
            axes[1].plot(hs, np.array(four) + 0.03 * (rotor - 2.5) + 0.2 * k * 0, mk,
                         color=f"C{rotor - 1}", ms=4, lw=1)
    hstar = doc["h_star"]
    thr = doc["decision_threshold_default_sensors"]
    for ax in axes:
        ax.axvline(hstar, color="k", ls=":", lw=1)
        ax.axvline(thr, color="0.5", ls="-.", lw=1)
        ax.set_xlabel("effectiveness h of the weak rotor [-]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("final position error after 8 s [m]")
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
    p.add_argument("--out", default="docs/studies/fdi")
    p.add_argument("--figures", default="docs/figures/fdi")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--flights", type=int, default=60)
    p.add_argument("--false-alarms-only", action="store_true")
    p.add_argument("--sweep-only", action="store_true")
    p.add_argument("--figures-only", action="store_true")
    p.add_argument("--sweep-figure-only", action="store_true",
                   help="redraw the sweep figure from OUT/partial_sweep.json")
    a = p.parse_args(argv)
    if a.sweep_figure_only:
        with open(os.path.join(a.out, "partial_sweep.json"), encoding="utf-8") as f:
            print("wrote", figure_sweep(json.load(f), a.figures))
        return
    if not (a.sweep_only or a.figures_only):
        s = run_false_alarms(a.out, flights=a.flights, workers=a.workers)["summary"]
        print(json.dumps(s))
    if not (a.false_alarms_only or a.figures_only):
        doc = run_partial_sweep(a.out, workers=a.workers)
        print("wrote", figure_sweep(doc, a.figures))
    if not (a.false_alarms_only or a.sweep_only):
        print("wrote", figure_flights(a.figures))


if __name__ == "__main__":
    main()
