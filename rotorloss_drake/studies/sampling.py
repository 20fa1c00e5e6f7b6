"""What sampling the flight controller costs: the linear sampled-data loop
of each case's reduced attitude (with the motor lag), the continuous LQR
gain against Drake's discrete LQR on the sampled model, and nonlinear
in-flight losses flown at falling rates.

Run ``python -m rotorloss_drake.studies.sampling [--out DIR]``; it writes
``summary.md`` and ``results.json`` (docs/control.md quotes them).
"""

import argparse
import copy
import json
import math
import os
import time

import numpy as np

from ..config import Config
from ..control.design import design_case, zoh_discretize
from ..failure import RotorFailure
from ..simulate import simulate_flight, start_state

CASES = {"nominal": (), "one lost (4)": (4,), "two opposing (2, 4)": (2, 4),
         "three lost (2, 3, 4)": (2, 3, 4)}
RATES_HZ = (1000.0, 500.0, 250.0, 100.0, 50.0, 40.0, 30.0, 25.0, 20.0, 15.0, 10.0)


def _with_motor_lag(A, B, tau: float):
    """[x; f] with the reduced inputs f [N] following the command with the
    motors' first-order lag ``tau`` [s] (f = k Omega^2 linearised)."""
    n, m = A.shape[0], B.shape[1]
    Aa = np.zeros((n + m, n + m))
    Aa[:n, :n], Aa[:n, n:] = A, B
    Aa[n:, n:] = -np.eye(m) / tau
    Ba = np.vstack([np.zeros((n, m)), np.eye(m) / tau])
    return Aa, Ba


def spectral_radius(A, B, K, rate_hz: float, tau: float) -> float:
    """Largest |eigenvalue| of the sampled loop u[k] = -K x(kh), held over h,
    on x' = A x + B f with the motor lag; < 1 is stable.  (The integral
    action, where a case has one, is left out: its gain is small.)"""
    Aa, Ba = _with_motor_lag(A, B, tau)
    Ad, Bd = zoh_discretize(Aa, Ba, 1.0 / rate_hz)
    n = A.shape[0]
    Kz = np.hstack([K, np.zeros((K.shape[0], Aa.shape[0] - n))])
    return float(np.max(np.abs(np.linalg.eigvals(Ad - Bd @ Kz))))


def continuous_margin(A, B, K, tau: float) -> float:
    """Largest real part of the continuous loop with the motor lag [1/s]."""
    Aa, Ba = _with_motor_lag(A, B, tau)
    n = A.shape[0]
    Kz = np.hstack([K, np.zeros((K.shape[0], Aa.shape[0] - n))])
    return float(np.max(np.linalg.eigvals(Aa - Ba @ Kz).real))


def _gain(cfg: Config, failed, form: str, rate_hz: float):
    c = copy.deepcopy(cfg.controller)
    c.rate_hz, c.lqr_form = rate_hz, form
    return design_case(failed, cfg.vehicle, c).final


def linear_table(cfg: Config):
    """Per case, rate and gain form: the sampled loop's spectral radius."""
    tau = cfg.vehicle.motor_time_constant
    rows = []
    for name, failed in CASES.items():
        pt_c = _gain(cfg, failed, "continuous", 0.0)
        for rate in RATES_HZ:
            pt_d = _gain(cfg, failed, "discrete", rate)
            rows.append({"case": name, "rate_hz": rate,
                         "rho_continuous_gain": spectral_radius(pt_c.A, pt_c.B, pt_c.K, rate,
                                                                tau),
                         "rho_discrete_gain": spectral_radius(pt_d.A, pt_d.B, pt_d.K, rate, tau)})
    return rows


def lowest_stable_rate(rows, key: str):
    """Per case, the lowest tabulated rate at which it and every faster rate
    are stable (spectral radius < 1)."""
    out = {}
    for name in CASES:
        ok = None
        for r in sorted((r for r in rows if r["case"] == name), key=lambda r: -r["rate_hz"]):
            if r[key] >= 1.0:
                break
            ok = r["rate_hz"]
        out[name] = ok
    return out


def _nominal_recovers(c: Config) -> bool:
    """Four rotors from a perturbed start (0.5 m, 2 rad/s): back within 5 cm
    of the hover in 6 s without ground contact."""
    x0 = start_state(c, (0.5, -0.4, 2.6))
    x0[10:13] = [2.0, -2.0, 1.0]
    try:
        res = simulate_flight(c, goal=(0, 0, 3), x0=x0, duration=6.0)
    except (RuntimeError, ValueError):
        return False
    return (not res.crashed) and bool(res.metrics["position_error"] < 0.05)


def flight_table(cfg: Config, rates=(500.0, 250.0, 100.0, 50.0, 25.0)):
    """Per gain form and rate, the nonlinear closed loop: rotor 4 lost in
    flight at hover (t = 2 s, 12 s flown), and the four-rotor recovery from
    a perturbed start (a loss from an exact hover does not excite the
    four-rotor loop's own modes)."""
    rows = []
    for form in ("continuous", "discrete"):
        for rate in rates:
            c = copy.deepcopy(cfg)
            c.controller.rate_hz, c.controller.lqr_form = rate, form
            c.simulation.simulator.max_step_size = min(0.002, 1.0 / rate)
            t0 = time.perf_counter()
            row = {"form": form, "rate_hz": rate, "nominal_recovers": _nominal_recovers(c)}
            try:
                res = simulate_flight(c, goal=(0, 0, 3), failures=[RotorFailure([4], 2.0)],
                                      duration=12.0)
                m = res.metrics
                bad = (res.crashed or not math.isfinite(m["position_error"])
                       or m["position_error"] > 1.0)
                row.update({"crashed": bool(res.crashed), "recovered": not bad,
                            "excursion_m": m.get("horizontal_excursion_m"),
                            "altitude_lost_m": m.get("altitude_lost_m"),
                            "final_error_m": m["position_error"]})
            except (RuntimeError, ValueError) as e:
                row.update({"crashed": True, "recovered": False,
                            "error": str(e).splitlines()[0][:120]})
            row["wall_s"] = time.perf_counter() - t0
            rows.append(row)
    return rows


def _fmt(v, f="{:.3f}"):
    return "-" if v is None else f.format(v)


def write_summary(out: str, cfg: Config) -> dict:
    os.makedirs(out, exist_ok=True)
    lin = linear_table(cfg)
    res = {"linear": lin,
           "lowest_stable_rate_continuous_gain": lowest_stable_rate(lin, "rho_continuous_gain"),
           "lowest_stable_rate_discrete_gain": lowest_stable_rate(lin, "rho_discrete_gain"),
           "flights": flight_table(cfg)}
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(res, f, indent=1, allow_nan=False)
    lines = ["# Sampled-data control: the linear loop and flights at falling rates", "",
             "Written by `python -m rotorloss_drake.studies.sampling`.  Spectral radius of "
             "the sampled reduced-attitude loop with the motor lag (< 1 stable), with the "
             "continuous LQR gain and with Drake's DiscreteTimeLinearQuadraticRegulator "
             "on the zero-order-hold model at that rate.", "",
             "| case | rate [Hz] | rho, continuous gain | rho, discrete gain |",
             "|---|---:|---:|---:|"]
    for r in lin:
        lines.append(f"| {r['case']} | {r['rate_hz']:g} | {r['rho_continuous_gain']:.4f} | "
                     f"{r['rho_discrete_gain']:.4f} |")
    lines += ["", "Lowest tabulated rate stable at it and every faster rate:", "",
              "| case | continuous gain [Hz] | discrete gain [Hz] |", "|---|---:|---:|"]
    for name in CASES:
        lines.append(f"| {name} | {_fmt(res['lowest_stable_rate_continuous_gain'][name], '{:g}')}"
                     f" | {_fmt(res['lowest_stable_rate_discrete_gain'][name], '{:g}')} |")
    lines += ["", "Nonlinear closed loop: the four-rotor recovery from a perturbed start "
              "(0.5 m, 2 rad/s), and rotor 4 lost at hover at t = 2 s, 12 s flown:", "",
              "| gain | rate [Hz] | four rotors recover | rotor 4 loss recovered | swing [m] | "
              "altitude lost [m] | final error [m] |",
              "|---|---:|---|---|---:|---:|---:|"]
    yn = {True: "yes", False: "no"}
    for r in res["flights"]:
        lines.append(f"| {r['form']} | {r['rate_hz']:g} | {yn[r['nominal_recovers']]} | "
                     f"{yn[r['recovered']]} | "
                     f"{_fmt(r.get('excursion_m'))} | {_fmt(r.get('altitude_lost_m'))} | "
                     f"{_fmt(r.get('final_error_m'))} |")
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/studies/sampling")
    args = ap.parse_args(argv)
    write_summary(args.out, Config())
    print(open(os.path.join(args.out, "summary.md")).read())


if __name__ == "__main__":
    main()
