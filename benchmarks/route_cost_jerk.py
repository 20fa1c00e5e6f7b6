"""What the four-rotor loop's jerk limit costs in route time (docs/control.md,
section 4): the main job's healthy route (default world, planned once with the
default configuration) flown again without failures with
``controller.position.max_jerk_xy`` 0 (no limit) and at other values, the
same waypoints each time.

    python benchmarks/route_cost_jerk.py [J ...]
"""

import copy
import sys

import numpy as np

from rotorloss_drake import dynamics
from rotorloss_drake.config import Config
from rotorloss_drake.mission.route import prepare_route, yaw_offset
from rotorloss_drake.planning.execute import execute
from rotorloss_drake.planning.symmetry import NodeState
from rotorloss_drake.planning.world import load_world


def main(jerks):
    base = Config()
    world = load_world()
    rp = prepare_route(base, world)
    route = rp.route
    x0 = np.array(dynamics.hover_state(base.vehicle, (route[0][0], route[0][1], world.altitude)))
    times = {}
    for j in [0.0] + [float(v) for v in jerks]:
        cfg = copy.deepcopy(base)
        cfg.controller.position.max_jerk_xy = j
        pp = cfg.planner
        ex = execute(cfg, world, (), NodeState(x0, x0[0:6].copy()), route, pp.min_delta,
                     pp.max_route_time, track_yaw_offset=yaw_offset(cfg))
        times[j] = float(ex.t[-1])
        print(f"max_jerk_xy {j:5.1f} m/s^3: route {times[j]:7.2f} s "
              f"({times[j] / times[0.0]:.4f} of no limit), reached {ex.reached_goal}, "
              f"least pillar clearance {ex.min_clearance_m:.3f} m")


if __name__ == "__main__":
    main(sys.argv[1:] or ["8"])
