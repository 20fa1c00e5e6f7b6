"""``rotorloss mission``: route on four rotors, rotor loss, switch, replan, goal or landing."""

from ..planning.params import MAX_PLAN_ITERATIONS, MAX_PLAN_TIME
from .checks import MAX_FAILURE_TIME, number, rotor_case, seed_type

NAME = "mission"
HELP = ("The whole mission: fly the route on four rotors; at --failure-time the rotors of "
        "--failed are lost; after the detection delay the controller switches, the vehicle "
        "spins up, and RRT_FLY replans from the current state (repairing the healthy tree) "
        "to the goal, the station, the rest of an inspection route or a landing spot "
        "(--on-loss) - or, with three rotors lost, it hovers and lands.  --failed and "
        "--failure-time may be repeated for staged failures.  Limits: --failure-time <= "
        f"{MAX_FAILURE_TIME:g} s; planner.rrt.max_iterations <= {MAX_PLAN_ITERATIONS}, "
        f"planner.rrt.max_time <= {MAX_PLAN_TIME:g} s (--config).")
EXAMPLE = "rotorloss mission --failed 4 --failure-time 15 --seed 0 --json"
ON_LOSS_CHOICES = ("station", "goal", "continue", "land")  # = mission.on_loss.ON_LOSS


def add_arguments(p):
    p.add_argument("--failed", action="append", default=None, metavar="LIST",
                   help="comma list of rotors that fail (default 4); repeat for staged failures")
    p.add_argument("--failure-time", action="append",
                   type=number(0.0, MAX_FAILURE_TIME, unit="s"), default=None, metavar="T",
                   help=f"time of each failure [s], 0-{MAX_FAILURE_TIME:g} (default 15); one per "
                        "--failed, in increasing order")
    p.add_argument("--world", metavar="FILE", default=None,
                   help="world YAML, or the name of a packaged world (default, field_a, "
                        "field_b, movers, racks, warehouse)")
    p.add_argument("--route", metavar="FILE", default=None,
                   help="inspection route: a YAML list of [x, y] points [m] visited in order "
                        "between start and goal, RRT_FLY planning each leg (replaces the "
                        "world's inspection points)")
    p.add_argument("--on-loss", choices=ON_LOSS_CHOICES, default=None,
                   help="after a loss: 'station' returns to the world's station (the default "
                        "when it has one), 'goal' goes to the goal (the default otherwise), "
                        "'continue' finishes the inspection route, 'land' lands at the "
                        "nearest clear spot; three lost rotors always land")
    p.add_argument("--seed", type=seed_type(), default=None,
                   help="seed of the planner (>= 0; default: planner.rrt.seed of --config, 0)")
    p.add_argument("--plot", metavar="FILE", default=None,
                   help="write the mission figure (PNG; .png is added to a name without suffix)")
    from .viz import add_viz_arguments
    add_viz_arguments(p)


def failures_from_args(failed, times):
    from ..failure import RotorFailure
    from ..failure_cases import FailureCase
    failed = failed or ["4"]
    times = times or [15.0] * len(failed)
    if len(times) != len(failed):
        raise ValueError(f"{len(failed)} --failed but {len(times)} --failure-time: give one "
                         "time per failure")
    out = []
    for f, t in zip(failed, times):
        if not (0 <= t <= MAX_FAILURE_TIME):
            raise ValueError(f"--failure-time {t}: must be a finite time >= 0 s and <= "
                             f"{MAX_FAILURE_TIME:g} s")
        case = rotor_case("--failed", f, allow_none=False)
        if out and not t > out[-1].time:
            raise ValueError(f"--failure-time {t:g}: staged failures must come in increasing "
                             f"time (the one before is at {out[-1].time:g} s)")
        again = sorted(set(case.failed) & {r for o in out for r in o.rotors})
        if again:
            raise ValueError(f"--failed {f}: rotor {','.join(map(str, again))} already failed "
                             "at an earlier stage")
        out.append(RotorFailure(list(case.failed), float(t)))
    all_lost = sorted({r for f in out for r in f.rotors})
    try:
        FailureCase.of(all_lost)  # all four lost is an error
    except ValueError as e:
        raise ValueError(f"--failed {' --failed '.join(failed)}: {e}")
    from ..failure_cases import check_no_adjacent_stage
    try:
        check_no_adjacent_stage(out, "a mission")
    except ValueError as e:
        raise ValueError(f"--failed {' --failed '.join(failed)}: {e}")
    return out


def check(args, config, outputs):
    from ..planning.world import load_world
    from .checks import Resolved
    r = Resolved()
    r.seed = config.planner.rrt.seed if args.seed is None else args.seed
    r.failures = failures_from_args(args.failed, args.failure_time)
    world = r.world = load_world(args.world, config.vehicle.radius, args.route)
    from ..mission.on_loss import resolve_on_loss
    try:
        r.on_loss = resolve_on_loss(world, args.on_loss)
    except ValueError as e:
        raise ValueError(f"--on-loss {args.on_loss}: {e}") from None
    # (a --plot name without a suffix gets .png: plot_target.final is the name written)
    r.plot_target = outputs.file("--plot", args.plot, image=True) if args.plot is not None \
        else None
    from .viz import check_viz_arguments
    check_viz_arguments(args, outputs, r)
    return r


def run(args, config, outputs, resolved):
    import numpy as np

    from ..mission import run_mission
    world, failures = resolved.world, resolved.failures
    from .progress import progress_bar
    with progress_bar("replanning", config.planner.rrt.max_iterations, args.quiet) as bar:
        r = run_mission(config, world, failures, resolved.seed, progress=bar,
                        on_loss=resolved.on_loss)
    flight = r.flight()
    out = {
        "success": r.success,
        "outcome": r.outcome,
        "crashed": r.outcome == "crashed",
        "failed": list(r.lost),
        "failures": [{"rotors": f.rotors, "time": f.time} for f in failures],
        "failure_time": r.failure_time,
        "replan_time_s": r.replan_time_s,
        "min_clearance_m": r.min_clearance_m,
        "vehicle_radius_m": config.vehicle.radius,
        "flight": np.round(flight, 4).tolist(),
        "world": {"bounds": world.bounds, "pillars": world.pillars, "start": world.start,
                  "goal": world.goal, "altitude": world.altitude,
                  "moving_obstacles": world.moving_obstacles,
                  "sensing_range": world.sensing_range,
                  **({"boxes": world.boxes} if world.boxes else {}),
                  **({"inspection": world.inspection} if world.inspection else {}),
                  **({"station": world.station} if world.station else {})},
        "seed": resolved.seed,
    }
    out.update({k: v for k, v in r.info.items()})
    if out["min_clearance_m"] is None and not world.pillars and not world.boxes:
        out["min_clearance_note"] = "no pillars in the world: no closest approach to measure"
    from .viz import show, wanted
    if wanted(args):
        from ..mission.segments import join_segments
        t, x = join_segments(r.segments)
        path = r.info.get("replan_path")
        out.update(show(args, resolved, outputs, t, x, failures, config.vehicle, world,
                        path if path else None, None, r.info.get("delta_m")))
    if resolved.plot_target is not None:
        from ..plotting.planning_figures import plot_mission
        colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:olive"]
        order = list(dict.fromkeys(label for label, _, _ in r.segments))  # one colour a label
        segs = [(x[0:2].T, label, colours[order.index(label) % len(colours)])
                for label, t, x in r.segments]
        where = {"station": "the station", "goal": "the goal", "continue": "the route's end",
                 "land": "a landing spot"}[r.info.get("on_loss", "goal")]
        plot_mission(world, segs, outputs.stage(resolved.plot_target),
                     f"Mission: rotors {','.join(map(str, r.lost))} lost at "
                     f"{r.failure_time:g} s -> {r.outcome} (on loss: {where})",
                     route=r.info.get("route"))
        out["files"] = [resolved.plot_target.final]
    return out


def format_human(r):
    lines = [f"outcome {r['outcome']} ({'success' if r['success'] else 'failure'}); rotors "
             f"{','.join(map(str, r['failed']))} lost from {r['failure_time']:g} s",
             f"replanning {r['replan_time_s']:.2f} s; closest approach to a pillar "
             + ("-" if r['min_clearance_m'] is None else f"{r['min_clearance_m']:.3f} m")
             + f"; flight {r['flight'][-1][0]:.1f} s",
             f"route exposure {r['exposure']:.2f} (failure "
             f"{'inside' if r['failure_in_exposure'] else 'outside'} it); transition swing "
             f"{r.get('transition_excursion_m') or 0.0:.2f} m"]
    if r.get("min_clearance_moving_m") is not None:
        n_obs = sum(1 for e in r["replans"] if e["reason"] == "obstacle")
        lines.append(f"moving obstacles: closest approach {r['min_clearance_moving_m']:.3f} m; "
                     f"{n_obs} obstacle replan(s), {r.get('evasions', 0)} evasion(s), "
                     f"{len(r.get('obstacle_resumes') or [])} resume(s), "
                     f"{r.get('blocked_time_s', 0.0):.1f} s held")
    if r.get("inspection_visits"):
        v = r["inspection_visits"]
        done = [e for e in v if e["time_s"] is not None]
        lines.append(f"inspection: {len(done)} of {len(v)} points visited"
                     + (" (" + ", ".join(f"{e['point']} at {e['time_s']:.1f} s" for e in done)
                        + ")" if done else ""))
    if r.get("on_loss"):
        targets = r.get("loss_targets") or []
        lines.append(f"after the loss: {r['on_loss']}"
                     + (" -> " + " -> ".join(f"({p[0]:g}, {p[1]:g})" for p in targets)
                        if targets else ""))
    if r.get("strike_time_s") is not None:
        sm = r.get("strike_mover") or {}
        turn = ("" if sm.get("turned_s_before") is None else
                f" (mover {sm['mover']}, {sm['turned_s_before']:.2f} s after it turned "
                f"{sm['turn_deg']:.0f} deg)")
        lines.append(f"struck a {r['strike_with']} at {r['strike_time_s']:.2f} s{turn}")
    if "touchdown_speed_m_s" in r:
        lines.append(f"touchdown speed {r['touchdown_speed_m_s']:.2f} m/s at "
                     f"({r['landing_spot'][0]:.2f}, {r['landing_spot'][1]:.2f})")
    for f in r.get("files", []) + ([r["html"]] if r.get("html") else []):
        lines.append(f"wrote {f}")
    return "\n".join(lines)
