"""``rotorloss simulate``: one closed-loop flight, healthy or after rotor loss."""

import sys

from .checks import MAX_COORDINATE, MAX_DURATION, MAX_FAILURE_TIME, number, rotor_case
from .outputs import format_value

NAME = "simulate"
HELP = ("Fly the closed loop (Drake Simulator) to a goal.  With --failed the vehicle starts at "
        "the relaxed hover of those lost rotors; with --failed and --failure-time it starts "
        "healthy and loses them in flight (detected after controller.detection_delay).  "
        f"Limits: --duration <= {MAX_DURATION:g} s.")
EXAMPLE = "rotorloss simulate --failed 4 --failure-time 2 --goal 1.5 -1 3 --html out/replay.html"

_coordinate = number(-MAX_COORDINATE, MAX_COORDINATE, unit="m")


def add_arguments(p):
    p.add_argument("--failed", default="", metavar="LIST",
                   help="comma list of lost rotors 1-4 (default: none)")
    p.add_argument("--failure-time", type=number(0.0, MAX_FAILURE_TIME, unit="s"), default=None,
                   metavar="T",
                   help="time of the in-flight failure [s], in [0, duration) (default: lost "
                        "from the start)")
    p.add_argument("--health", type=number(0.0, 1.0, hi_open=True), default=0.0, metavar="H",
                   help="remaining effectiveness of the --failed rotors in [0, 1) (default 0: "
                        "lost); below h* (docs/control.md section 11) the vehicle flies the "
                        "lost-rotor case and stops them")
    p.add_argument("--goal", type=_coordinate, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="goal position [m] (default: the start)")
    p.add_argument("--start", type=_coordinate, nargs=3, default=(0.0, 0.0, 3.0),
                   metavar=("X", "Y", "Z"),
                   help=f"start position [m] (default 0 0 3; |x|, |y|, z <= "
                        f"{MAX_COORDINATE:g}, z > 0)")
    p.add_argument("--duration", type=number(0.0, MAX_DURATION, lo_open=True, unit="s"),
                   default=10.0, metavar="S",
                   help=f"simulated time [s] (default 10, at most {MAX_DURATION:g})")
    p.add_argument("--plot", metavar="DIR", default=None,
                   help="write the flight's figures into DIR (created if missing)")
    from .viz import add_viz_arguments
    add_viz_arguments(p)


def check(args, config, outputs):
    from ..failure import RotorFailure
    from ..failure_cases import FailureCase
    from .checks import Resolved
    r = Resolved()
    case = r.case = rotor_case("--failed", args.failed) if args.failed.strip() \
        else FailureCase(())
    for name, v in (("--start", args.start), ("--goal", args.goal or args.start)):
        if not v[2] > 0:
            raise ValueError(f"{name} {' '.join(f'{c:g}' for c in v)}: must have z > 0 "
                             "(above the ground)")
    if not 0.0 <= args.health < 1.0:
        raise ValueError(f"--health {args.health:g}: must be in [0, 1) (0: lost; 1 would be "
                         "no failure)")
    if args.health > 0 and not case.failed:
        raise ValueError("--health needs --failed (which rotors lose effectiveness)")
    failure_time = args.failure_time
    if failure_time is None and args.health > 0:
        failure_time = 0.0  # weak from the start: flown from the four-rotor hover
    if failure_time is not None:
        if not case.failed:
            raise ValueError("--failure-time needs --failed (which rotors fail)")
        if not 0 <= failure_time < args.duration:
            raise ValueError(f"--failure-time {failure_time:g}: must be in [0, duration = "
                             f"{args.duration:g}) s")
        r.failures, r.initial = [RotorFailure(list(case.failed), failure_time, args.health)], ()
    else:
        r.failures, r.initial = [], case.failed
    r.plot_target = outputs.directory("--plot", args.plot) if args.plot is not None else None
    from .viz import check_viz_arguments
    check_viz_arguments(args, outputs, r)
    return r


def run(args, config, outputs, resolved):
    from ..failure import RotorFailure
    from ..simulate import simulate_flight
    case, failures, initial = resolved.case, resolved.failures, resolved.initial
    goal = args.goal or args.start
    live = None
    if args.meshcat:
        # Fly with the visualiser in the loop, paced at --rate: the browser
        # shows the simulation as it runs.
        from ..visualization import wait_for_connection
        live = resolved.meshcat_server
        wait_for_connection(live, args.wait)
    res = simulate_flight(config, goal=goal, start=args.start, failures=failures,
                          initial_failed=initial, duration=args.duration, meshcat=live,
                          realtime_rate=args.rate if live is not None else 0.0)
    out = dict(res.metrics)
    out["failed"] = list(case.failed)
    out["goal"] = list(goal)
    out["start"] = list(args.start)
    from .viz import show
    health = list(failures) + ([RotorFailure(list(initial), 0.0)] if initial else [])
    flown_live = False
    if live is not None:
        achieved = res.metrics["realtime_factor_achieved"] or 0.0
        flown_live = achieved >= 0.9 * args.rate
        out["meshcat_mode"] = "live" if flown_live else "replay"
        if not flown_live:
            print(f"rotorloss: the simulation ran at x{achieved:.2f} of real time, below the "
                  f"asked x{args.rate:g}: replaying the computed flight", file=sys.stderr)
    out.update(show(args, resolved, outputs, res.t, res.x, health, config.vehicle,
                    flown_live=flown_live))
    if args.plot:
        from ..control.design import design_case
        from ..plotting.closed_loop_figures import plot_flight
        d = design_case(tuple(res.metrics["final_case"]), config.vehicle, config.controller)
        # Paper figure names only for the paper's scenarios (a start at the
        # relaxed hover); an in-flight failure gets plain names.
        prefix = ("", "", "") if failures else None
        t = resolved.plot_target
        files = plot_flight(res, outputs.stage(t), n_bar=d.final.n_bar, prefix=prefix)
        out["files"] = [t.final_of(f) for f in files]
    return out


def format_human(r):
    f = format_value

    keys = [("final_position", " m"), ("position_error", " m"), ("settling_time", " s"),
            ("min_altitude", " m"), ("crashed", ""), ("max_rotor_saturation", ""),
            ("reduced_attitude_error", ""), ("altitude_lost_m", " m"),
            ("horizontal_excursion_m", " m"), ("settling_time_after_failure", " s"),
            ("thrust_margin", ""), ("position_control_feasible", ""), ("detector", ""),
            ("detected_rotors", ""), ("detection_delay_s", " s"), ("false_alarms", ""),
            ("isolation_correct", ""), ("estimated_health", "")]
    lines = [f"lost rotors: {','.join(map(str, r['failed'])) or 'none'}; goal {f(r['goal'])}"]
    for k, unit in keys:
        if k in r:
            v = r[k]
            if k == "detected_rotors":
                v = ",".join(map(str, v)) or "none"
            elif isinstance(v, int) and not isinstance(v, bool):
                v = str(v)
            elif not isinstance(v, str):
                v = f(v, unit)
            lines.append(f"{k:<28} {v}")
    for p in r.get("files", []) + ([r["html"]] if r.get("html") else []):
        lines.append(f"wrote {p}")
    return "\n".join(lines)
