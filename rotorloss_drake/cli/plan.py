"""``rotorloss plan``: RRT_FLY for a failure case in a pillar field."""

from ..planning.params import MAX_PLAN_ITERATIONS, MAX_PLAN_TIME
from .checks import number, rotor_case, seed_type

NAME = "plan"
HELP = ("Plan a collision-free path with RRT_FLY: every edge is a closed-loop flight of the "
        "damaged vehicle simulated by Drake, collision-checked along the flight.  Budgets: "
        f"planner.rrt.max_iterations <= {MAX_PLAN_ITERATIONS} and planner.rrt.max_time <= "
        f"{MAX_PLAN_TIME:g} s (--config).")
EXAMPLE = "rotorloss plan --failed 4 --seed 1 --plot out/fig20.png"
# The replayed execution of a plan may last this many times the plan's own
# flight time, plus this slack [s] (stop-and-go at each waypoint is slower
# than the tree's edges); it ends earlier at the goal.
EXECUTE_TIME_FACTOR, EXECUTE_SLACK_S = 2.0, 20.0


def add_arguments(p):
    p.add_argument("--failed", default="4", metavar="LIST",
                   help="comma list of lost rotors (one rotor or two opposing; default 4; "
                        "'none' for four healthy rotors)")
    p.add_argument("--world", metavar="FILE", default=None,
                   help="world YAML (bounds, pillars, boxes, start, goal); default: the built-in "
                   "field")
    p.add_argument("--start", type=number(), nargs=2, default=None, metavar=("X", "Y"),
                   help="start [m] (default: the world's); must be free in the workspace")
    p.add_argument("--goal", type=number(), nargs=2, default=None, metavar=("X", "Y"),
                   help="goal [m] (default: the world's); must be free in the workspace")
    p.add_argument("--seed", type=seed_type(), default=None,
                   help="seed of the planner (>= 0; default: planner.rrt.seed of --config, 0)")
    p.add_argument("--rrt-star", action="store_true", help="asymptotically optimal variant")
    p.add_argument("--plot", metavar="FILE", default=None,
                   help="write the tree figure (PNG; .png is added to a name without suffix)")
    from .viz import add_viz_arguments
    add_viz_arguments(p)


def failed_from_arg(text):
    if text.strip().lower() in ("", "none"):
        return ()
    case = rotor_case("--failed", text)
    if case.kind == "three":
        raise ValueError(f"--failed {text}: rotors {case.label()} lost: position control is "
                         "infeasible (thrust margin below controller.position.min_thrust_margin)"
                         "; the planner cannot steer - use `rotorloss mission` for "
                         "hover-and-land")
    if case.kind == "two_adjacent":
        from ..failure_cases import adjacent_refusal
        raise ValueError(f"--failed {text}: {adjacent_refusal(case, 'the planner')}")
    return case.failed


def check(args, config, outputs):
    from ..planning.world import load_world
    from .checks import Resolved
    r = Resolved()
    r.seed = config.planner.rrt.seed if args.seed is None else args.seed
    r.failed = failed_from_arg(args.failed)
    radius = config.vehicle.radius
    world = r.world = load_world(args.world, radius)
    for name in ("start", "goal"):
        if getattr(args, name) is not None:
            world.check_point(getattr(args, name), radius, f"--{name}")
    # (a --plot name without a suffix gets .png: plot_target.final is the name written)
    r.plot_target = outputs.file("--plot", args.plot, image=True) if args.plot is not None \
        else None
    from .viz import check_viz_arguments
    check_viz_arguments(args, outputs, r)
    return r


def run(args, config, outputs, resolved):
    from ..failure import RotorFailure
    from ..planning.planner import plan_case
    world = resolved.world
    failed = resolved.failed
    if args.rrt_star:
        config.planner.rrt.rrt_star = True
    from .progress import progress_bar
    with progress_bar("planning", config.planner.rrt.max_iterations, args.quiet) as bar:
        case_plan = plan_case(config, world, failed, args.start, args.goal, resolved.seed,
                              progress=bar)
    out = case_plan.to_dict(config.vehicle.radius)
    out["seed"] = resolved.seed
    out["rrt_star"] = bool(config.planner.rrt.rrt_star)
    from .viz import show, wanted
    if wanted(args) and case_plan.result.success:
        # Replay the plan flown in one continuous closed-loop simulation (the
        # true, spinning attitude), over the explored tree and the path.
        from ..planning.execute import execute
        from ..planning.planner import waypoint_targets
        fl = case_plan.result.flight()
        ex = execute(config, world, failed, case_plan.result.tree.payload[0],
                     waypoint_targets(case_plan), case_plan.steer.delta,
                     duration=EXECUTE_TIME_FACTOR * fl[-1, 0] + EXECUTE_SLACK_S)
        out["executed"] = {"reached_goal": ex.reached_goal, "collision_free": ex.collision_free,
                           "min_clearance_m": ex.min_clearance_m, "duration_s": float(ex.t[-1])}
        health = [RotorFailure(list(failed), 0.0)] if failed else None
        out.update(show(args, resolved, outputs, ex.t, ex.x, health, config.vehicle, world,
                        case_plan.result.waypoints,
                        case_plan.result.tree.edges[:case_plan.result.tree.n],
                        case_plan.steer.delta))
    if resolved.plot_target is not None:
        from ..plotting.planning_figures import plot_plan
        label = ",".join(map(str, failed)) or "none"
        fig = {(4,): "Fig. 20", (2, 4): "Fig. 21"}.get(failed, "RRT_FLY")
        plot_plan(world, case_plan.result.tree, case_plan.result.path,
                  outputs.stage(resolved.plot_target),
                  f"{fig}: rotors lost {label}; {case_plan.result.tree.n} nodes, "
                  f"delta = {case_plan.steer.delta:.2f} m")
        out["files"] = [resolved.plot_target.final]
    return out


def format_human(r):
    lines = [f"{'path found' if r['success'] else r['message']}",
             f"nodes {r['nodes']}, edges simulated {r['edges_simulated']} "
             f"(rejected {r['edges_rejected']}), planning {r['planning_time_s']:.2f} s",
             f"delta {r['delta_m']:.3f} m, horizon {r['horizon_s']:.2f} s"]
    if r["success"]:
        lines.append(f"path length {r['path_length_m']:.2f} m over {len(r['path'])} waypoints")
    for f in r.get("files", []) + ([r["html"]] if r.get("html") else []):
        lines.append(f"wrote {f}")
    return "\n".join(lines)
