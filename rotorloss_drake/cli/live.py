"""``rotorloss live``: fly in real time in Meshcat; fail rotors, steer and plan from the browser."""

from .checks import MAX_DURATION, MAX_WAIT, number
from .outputs import format_value

NAME = "live"
HELP = ("Fly the closed loop in real time in a Meshcat browser view (its URL is printed) and "
        "steer it there: buttons 'Fail rotor 1'..'Fail rotor 4' (keys 1-4), goal sliders, "
        "'Fly to goal', 'Plan to goal' (RRT_FLY around the pillars for the lost rotors), "
        "'Reset' and 'Stop'; a readout shows the active controller, the detection and the "
        "real-time factor.  Two adjacent lost rotors (not flown here) or all four are "
        "refused.  --failed with --failure-time scripts the same failures.  Runs until "
        "--duration, 'Stop' or Ctrl-C (which writes nothing).  Meshcat listens on localhost "
        f"unless --host says otherwise.  Limits: --duration <= {MAX_DURATION:g} s.")
EXAMPLE = "rotorloss live --failed 3 --failure-time 2 --duration 6 --json"

MIN_PORT, MAX_PORT = 1024, 65535  # Drake's Meshcat refuses 1-1023


def add_arguments(p):
    p.add_argument("--world", metavar="FILE", default=None,
                   help="world YAML (bounds, pillars, boxes, start, goal, altitude); default: the "
                        "built-in field.  The vehicle starts hovering over its start")
    p.add_argument("--failed", action="append", default=None, metavar="LIST",
                   help="comma list of rotors that fail at --failure-time; repeat for "
                        "staged failures")
    p.add_argument("--failure-time", action="append", type=number(0.0, MAX_DURATION, unit="s"),
                   default=None, metavar="T",
                   help="time of each scripted failure [s], one per --failed, increasing")
    p.add_argument("--duration", type=number(0.0, MAX_DURATION, lo_open=True, unit="s"),
                   default=None, metavar="S",
                   help="end after S s (default: run until 'Stop' in the browser or Ctrl-C)")
    p.add_argument("--host", metavar="HOST", default=None,
                   help="the interface Meshcat listens on (default localhost: this machine "
                        "only).  Meshcat has no authentication: '*', 0.0.0.0 or an external "
                        "address lets anyone who can reach the port watch the flight and "
                        "press its buttons (a warning is printed)")
    p.add_argument("--port", type=number(0, MAX_PORT, integer=True), default=None, metavar="N",
                   help=f"Meshcat's port, {MIN_PORT}-{MAX_PORT} (default: the first free "
                        "from 7000; 0: any free port)")
    p.add_argument("--html", metavar="FILE", default=None,
                   help="at the end, save what was flown as a self-contained HTML replay")
    p.add_argument("--wait", type=number(0.0, MAX_WAIT, unit="s"), default=0.0, metavar="S",
                   help="wait up to S s for a browser before the clock starts (default 0)")


def _failures(args):
    from ..visualization.live_cases import refusal
    from .mission import failures_from_args
    if args.failure_time and not args.failed:
        raise ValueError("--failure-time needs --failed (which rotors fail)")
    if not args.failed:
        return []
    if not args.failure_time:
        raise ValueError(f"--failed {args.failed[0]}: give its --failure-time T (a live flight "
                         "starts on four rotors)")
    failures = failures_from_args(args.failed, args.failure_time)
    lost = set()
    for text, f in zip(args.failed, failures):
        lost |= set(f.rotors)
        why = refusal(lost)
        if why:
            raise ValueError(f"--failed {text}: {why}")
        if args.duration is not None and not f.time < args.duration:
            raise ValueError(f"--failure-time {f.time:g}: must be before the end (--duration "
                             f"{args.duration:g} s)")
    return failures


def check(args, config, outputs):
    from ..planning.world import load_world
    from .checks import Resolved
    from .viz import check_host, start_meshcat
    r = Resolved()
    r.world = load_world(args.world, config.vehicle.radius)
    r.failures = _failures(args)
    check_host(args.host)
    if args.port is not None and 0 < args.port < MIN_PORT:
        raise ValueError(f"--port {args.port}: must be 0 (any free port) or {MIN_PORT}-"
                         f"{MAX_PORT} (Meshcat does not use privileged ports)")
    r.html_target = outputs.file("--html", args.html) if args.html is not None else None
    # The live view's own server (closed with the session, not held after it).
    r.live_meshcat = start_meshcat(args.host, args.port, purpose="fly")
    return r


def run(args, config, outputs, resolved):
    from ..visualization.live import LiveSession
    from ..visualization.replay import wait_for_connection
    meshcat = resolved.live_meshcat
    session = LiveSession(config, resolved.world, meshcat, failures=resolved.failures,
                          record=args.html is not None)
    try:
        session.show()
        if args.wait > 0:
            wait_for_connection(meshcat, args.wait)
        res = session.run(args.duration)
    finally:
        session.close()
    out = res.to_dict()
    out["meshcat_url"] = meshcat.web_url()
    out["scripted_failures"] = [{"rotors": f.rotors, "time": f.time}
                                for f in resolved.failures]
    if args.html:
        session.write_html(outputs.stage(resolved.html_target))
        out["html"] = resolved.html_target.final
    return out


def format_human(r):
    f = format_value

    lines = [f"outcome: {r['outcome']}; lost rotors: {','.join(map(str, r['failed'])) or 'none'}"
             f"; real-time factor {r['realtime_factor_achieved']:.2f} over "
             f"{r['wall_time_s']:.1f} s"]
    for e in r["events"]:
        if e["kind"] in ("waypoint",):
            continue
        lines.append(f"  {e['time']:8.3f} s  {e['kind']:<15} {e['message']}")
    for k, unit in [("final_position", " m"), ("position_error", " m"), ("min_altitude", " m"),
                    ("crashed", ""), ("altitude_lost_m", " m"), ("horizontal_excursion_m", " m"),
                    ("settling_time_after_failure", " s")]:
        if k in r:
            lines.append(f"{k:<28} {f(r[k], unit)}")
    if r.get("html"):
        lines.append(f"wrote {r['html']}")
    return "\n".join(lines)
