"""Plan with RRT_FLY on the default pillar field and draw the tree (like Fig. 20).

    python examples/plan_rrt_fly.py --failed 4 --seed 1 --out out/fig20.png
"""

import argparse

from rotorloss_drake.config import Config
from rotorloss_drake.planning.planner import plan_case
from rotorloss_drake.planning.world import load_world
from rotorloss_drake.plotting.planning_figures import plot_plan


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--failed", type=int, nargs="*", default=[4])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="out/fig20.png")
    args = ap.parse_args()
    world = load_world()
    plan = plan_case(Config(), world, args.failed, seed=args.seed)
    r = plan.result
    print(f"{r.message}: {r.tree.n} nodes, {r.edges_simulated} flights "
          f"({r.edges_rejected} rejected), {r.planning_time_s:.2f} s, delta {plan.steer.delta} m")
    import os
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    title = f"RRT_FLY, rotors {args.failed} lost"
    print("wrote", plot_plan(world, r.tree, r.path, args.out, title))


if __name__ == "__main__":
    main()
