"""``rotorloss simulate``: one closed-loop flight, healthy or after rotor loss."""

import math

from ..failure import RotorFailure
from ..failure_cases import FailureCase
from ..simulate import fly

NAME = "simulate"
HELP = ("Fly the closed loop (Drake Simulator) to a goal.  With --failed the vehicle starts at "
        "the relaxed hover of those lost rotors; with --failed and --failure-time it starts "
        "healthy and loses them in flight (detected after controller.detection_delay).")
EXAMPLE = "rotorloss simulate --failed 4 --failure-time 2 --goal 1.5 -1 3 --html out/replay.html"


def add_arguments(p):
    p.add_argument("--failed", default="", metavar="LIST",
                   help="comma list of lost rotors 1-4 (default: none)")
    p.add_argument("--failure-time", type=float, default=None, metavar="T",
                   help="time of the in-flight failure [s] (default: lost from the start)")
    p.add_argument("--goal", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="goal position [m] (default: the start)")
    p.add_argument("--start", type=float, nargs=3, default=(0.0, 0.0, 3.0),
                   metavar=("X", "Y", "Z"), help="start position [m] (default 0 0 3)")
    p.add_argument("--duration", type=float, default=10.0, metavar="S",
                   help="simulated time [s] (default 10)")
    p.add_argument("--plot", metavar="DIR", default=None, help="write the flight's figures")
    from .viz import add_viz_arguments
    add_viz_arguments(p)


def run(args, config):
    case = FailureCase.of(args.failed) if args.failed else FailureCase(())
    for name, v in (("--start", args.start), ("--goal", args.goal or args.start)):
        if not all(math.isfinite(c) for c in v) or v[2] <= 0:
            raise ValueError(f"{name} {' '.join(map(str, v))}: must be finite with z > 0 "
                             "(above the ground)")
    if args.failure_time is not None:
        if not case.failed:
            raise ValueError("--failure-time needs --failed (which rotors fail)")
        if not 0 <= args.failure_time < args.duration:
            raise ValueError(f"--failure-time {args.failure_time}: must be in [0, duration = "
                             f"{args.duration}) s")
        failures, initial = [RotorFailure(list(case.failed), args.failure_time)], ()
    else:
        failures, initial = [], case.failed
    goal = args.goal or args.start
    res = fly(config, goal=goal, start=args.start, failures=failures, initial_failed=initial,
              duration=args.duration)
    out = dict(res.metrics)
    out["failed"] = list(case.failed)
    out["goal"] = list(goal)
    out["start"] = list(args.start)
    from .viz import show
    health = list(failures) + ([RotorFailure(list(initial), 0.0)] if initial else [])
    out.update(show(args, res.t, res.x, health, config.vehicle))
    if args.plot:
        from ..control.design import design_case
        from ..plotting.closed_loop_figures import plot_flight
        d = design_case(tuple(res.metrics["final_case"]), config.vehicle, config.controller)
        # Paper figure names only for the paper's scenarios (a start at the
        # relaxed hover); an in-flight failure gets plain names.
        prefix = ("", "", "") if failures else None
        out["files"] = plot_flight(res, args.plot, n_bar=d.final.n_bar, prefix=prefix)
    return out


def format_human(r):
    def f(v, unit=""):
        if v is None:
            return "never"
        if isinstance(v, list):
            return "(" + ", ".join(f"{x:.3f}" for x in v) + ")" + unit
        if isinstance(v, bool):
            return "yes" if v else "no"
        return f"{v:.3f}{unit}"

    keys = [("final_position", " m"), ("position_error", " m"), ("settling_time", " s"),
            ("min_altitude", " m"), ("crashed", ""), ("max_rotor_saturation", ""),
            ("reduced_attitude_error", ""), ("altitude_lost_m", " m"),
            ("horizontal_excursion_m", " m"), ("settling_time_after_failure", " s"),
            ("thrust_margin", ""), ("position_control_feasible", "")]
    lines = [f"lost rotors: {','.join(map(str, r['failed'])) or 'none'}; goal {f(r['goal'])}"]
    for k, unit in keys:
        if k in r:
            lines.append(f"{k:<28} {f(r[k], unit)}")
    for p in r.get("files", []) + ([r["html"]] if r.get("html") else []):
        lines.append(f"wrote {p}")
    return "\n".join(lines)
