"""Planning benchmark (issue 4): RRT_FLY per failure case over seeds, on the
default field and a denser random field, with a straight-line (geometric)
RRT on the same fields in the same run as the reference.

Prints, per field and case: success rate, median and p90 planning time,
FLY calls per second, nodes, edges simulated, path length; and the one-off
calibration time of each case's FLY (delta, T, reusable flights).

Run: python benchmarks/bench_planning.py [--seeds 20]
"""

import argparse
import time

import numpy as np

from rotorloss_drake.config import Config, continuous_form
from rotorloss_drake.planning.planner import edge_checker, plan_case, sampler, steer_for
from rotorloss_drake.planning.rrt import SteerResult, plan
from rotorloss_drake.planning.world import load_world, random_field


def geometric_steer(payload, target):
    p = np.asarray(payload, float)
    s = np.linspace(0.0, 1.0, 21)[:, None]
    xy = p + s * (target - p)
    traj = np.column_stack([s[:, 0], xy, np.full(len(s), 3.0)])
    return SteerResult(True, np.asarray(target, float), np.asarray(target, float), traj,
                       float(np.linalg.norm(target - p)), "reached")


def run_geometric(cfg, world, seed):
    r = cfg.vehicle.radius
    settings = cfg.planner.rrt_settings(seed)
    return plan(np.array(world.start), np.array(world.start), np.array(world.goal),
                geometric_steer, sampler(world, r),
                edge_checker(world, r, cfg.planner.check_interval, cfg.planner.clearance_margin),
                settings)


def summarize(name, results):
    ok = [r for r in results if r.success]
    t = np.array([r.planning_time_s for r in results])
    fly = np.array([r.edges_simulated for r in results])
    print(f"  {name:<22} success {len(ok):2d}/{len(results)}  time median {np.median(t):6.3f} s "
          f"p90 {np.percentile(t, 90):6.3f} s  FLY/s {fly.sum() / max(t.sum(), 1e-9):8.0f}  "
          f"nodes {np.median([r.tree.n for r in results]):5.0f}  edges "
          f"{np.median(fly):5.0f}  length "
          f"{np.median([r.path_length_m for r in ok]) if ok else float('nan'):5.1f} m")
    return {"success": len(ok), "median_s": float(np.median(t))}


def exact_directions_check(bearings: int = 8):
    """Exact extension directions (planner.exact_directions): a reused FLY
    (hold k controller periods, then library flight j) against the same
    hold-and-step simulated afresh, and the bearing error of its end point."""
    import math

    from rotorloss_drake.planning.symmetry import NodeState, transform_state
    cfg = Config()
    cfg.planner.exact_directions = True
    h = cfg.controller.period
    for failed in [(4,), (2, 4)]:
        st = steer_for(cfg, failed, 3.0)
        lib = st.library
        errs, dirs, dirs_old = [], [], []
        for bearing in np.linspace(0, 2 * math.pi, bearings + 1)[:-1] + 0.123:
            center, psi = (4.0, 7.0), 0.7
            x, f = transform_state(lib.canonical.x, lib.canonical.filt, center, psi)
            node = NodeState(x, f, (center, psi))
            target = (center[0] + math.cos(bearing), center[1] + math.sin(bearing))
            r = lib.reuse(node, target)
            j, k = lib.aim(node, target)
            _, _, mid = st.flyer.simulate(NodeState(x, f), center, k * h)
            w = lib.flights[j][0]
            rot = psi + lib.yaw_rate * k * h
            c, s = math.cos(rot), math.sin(rot)
            _, _, end = st.flyer.simulate(
                mid, (center[0] + c * w[0] - s * w[1], center[1] + s * w[0] + c * w[1]),
                st.horizon)
            errs.append(np.linalg.norm(end.x[0:3] - r.payload.x[0:3]))
            d = math.atan2(r.payload.x[1] - center[1], r.payload.x[0] - center[0])
            dirs.append(abs(math.degrees(math.remainder(d - bearing, 2 * math.pi))))
            rel = bearing - psi
            K = len(lib.angles)
            dirs_old.append(abs(math.degrees(math.remainder(
                rel - lib.angles[int(round(rel / (2 * math.pi) * K)) % K], 2 * math.pi))))
        print(f"exact directions, lost {failed}: yaw rate {lib.yaw_rate:.3f} rad/s, holds up to "
              f"{lib.max_hold} periods; |reuse - fresh| max {max(errs):.1e} m; bearing error "
              f"max {max(dirs):.2f} deg (nearest of {K} directions: {max(dirs_old):.2f} deg)")


def exact_vs_quantised(seeds: int = 10):
    """RRT_FLY with exact extension directions against the 16 quantised ones,
    on the default field and three random fields, the same seeds: success,
    nodes, path length and planning time (medians), per case."""
    fields = [load_world()] + [random_field(12, np.random.default_rng(k)) for k in (1, 2, 3)]
    names = ["default"] + [f"random (12 pillars, rng {k})" for k in (1, 2, 3)]
    for case in [(4,), (2, 4)]:
        cfgs = {}
        for exact in (False, True):
            cfg = Config()
            cfg.planner.exact_directions = exact
            steer_for(cfg, case, 3.0)  # calibrations before the clock
            cfgs[exact] = cfg
        for world, name in zip(fields, names):
            for exact in (False, True):
                rs = []
                for seed in range(seeds):
                    try:
                        rs.append(plan_case(cfgs[exact], world, case, seed=seed).result)
                    except ValueError:
                        pass
                if not rs:
                    print(f"  lost {case} {name}: start or goal blocked")
                    break
                summarize(f"lost {case} {'exact' if exact else 'quantised'}"[:22], rs)
            print(f"    ^ {name}")


def batched_rounds(n: int, sizes=(1, 8, 16, 32)):
    """RRT_FLY with every FLY simulated (default field, rotor 4 lost, n
    seeds): one extension per iteration against rounds of batched FLYs."""
    world = load_world()
    out = {}
    for k in sizes:
        cfg = Config()
        cfg.planner.use_library = False
        cfg.planner.extensions_per_round = k
        steer_for(cfg, (4,), 3.0)  # calibration outside the timing
        res = [plan_case(cfg, world, (4,), seed=s).result for s in range(n)]
        out[k] = summarize(f"no reuse, {k:2d} per round", res)
    for k in sizes[1:]:
        print(f"  {k:2d} per round: median time / one per iteration = "
              f"{out[k]['median_s'] / out[sizes[0]]['median_s']:.2f} (target: median <= 3 s)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--no-reuse-only", action="store_true",
                    help="only the no-reuse comparison (the speed issue's target)")
    ap.add_argument("--batched-only", action="store_true",
                    help="only every FLY simulated, one extension per iteration against "
                         "planner.extensions_per_round 8, 16, 32 (batched FLYs)")
    ap.add_argument("--exact-directions-only", action="store_true",
                    help="only the exact-extension-direction check")
    ap.add_argument("--exact-vs-quantised-only", action="store_true",
                    help="only RRT_FLY with exact against quantised directions on the "
                         "default and random fields")
    args = ap.parse_args()
    if args.batched_only:
        batched_rounds(min(args.seeds, 10))
        return
    if args.exact_directions_only:
        exact_directions_check()
        return
    if args.exact_vs_quantised_only:
        exact_vs_quantised(min(args.seeds, 10))
        return
    cfg = Config()
    # A denser random field (16 pillars against 10; seed 1 leaves a passage:
    # the geometric RRT finds it in 10/10 seeds).
    fields = [load_world(), random_field(16, np.random.default_rng(1))]
    for case in [] if args.no_reuse_only else [(4,), (2, 4), ()]:
        t0 = time.perf_counter()
        steer_for(cfg, case, 3.0)
        print(f"calibration of FLY for lost {case or 'none'}: {time.perf_counter() - t0:.1f} s")
    for world in [] if args.no_reuse_only else fields:
        print(f"field {world.name}: {len(world.pillars)} pillars")
        summarize("geometric RRT (ref)", [run_geometric(cfg, world, s) for s in range(args.seeds)])
        for case in [(4,), (2, 4), ()]:
            res = [plan_case(cfg, world, case, seed=s).result for s in range(args.seeds)]
            summarize(f"RRT_FLY lost {','.join(map(str, case)) or 'none'}", res)
    # Without reuse: every FLY a fresh Simulator run (fewer seeds: slow), with
    # the 500 Hz sampled controller (default) and, as the reference, the
    # continuous controller with the former FLY integrator (error-controlled
    # RK3 at accuracy 1e-2).
    world = fields[0]
    n = min(args.seeds, 5)
    slow = Config()
    slow.planner.use_library = False
    ref = continuous_form(slow)
    ref.simulation.simulator.accuracy = 1e-2
    out = {}
    for name, cfg_i in (("continuous, RK3 1e-2 (ref)", ref), ("sampled 500 Hz (default)", slow)):
        steer_for(cfg_i, (4,), 3.0)  # calibration outside the timing
        res = [plan_case(cfg_i, world, (4,), seed=s).result for s in range(n)]
        out[name] = summarize(f"no reuse, {name}", res)
    a, b = out.values()
    print(f"  no-reuse median ratio sampled / continuous = {b['median_s'] / a['median_s']:.2f} "
          "(target: median <= 5 s)")


if __name__ == "__main__":
    main()
