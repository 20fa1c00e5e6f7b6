"""A mission among two crossing movers with a rotor loss (the world of
tests/planning/test_moving_obstacles.py), drawn to docs/figures/mission_movers.png;
prints the replans and clearances quoted in docs/planning.md.

    python examples/movers_figure.py [OUT.png]
"""
import json
import sys

from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.mission import run_mission
from rotorloss_drake.planning.world import World
from rotorloss_drake.plotting.planning_figures import plot_mission_movers

out = sys.argv[1] if len(sys.argv) > 1 else "docs/figures/mission_movers.png"
world = World(bounds=[0, 8, 0, 5, 0, 6], pillars=[[4.0, 4.3, 0.5]], start=[1.0, 2.0],
              goal=[7.0, 2.0], route=[[1.0, 2.0], [7.0, 2.0]], sensing_range=3.0,
              moving_obstacles=[
                  {"radius": 0.3, "speed": 0.3, "waypoints": [[3.0, 0.6], [3.0, 3.6]]},
                  {"radius": 0.3, "speed": 0.3, "waypoints": [[5.5, 3.6], [5.5, 0.6]]}],
              name="two crossing movers")
r = run_mission(Config(), world, [RotorFailure([4], 6.0)], seed=0)
plot_mission_movers(world, r, out, f"Rotor 4 lost at 6 s, two movers -> {r.outcome}")
print(json.dumps({"outcome": r.outcome, "replans": r.info["replans"],
                  "min_clearance_m": r.min_clearance_m,
                  "min_clearance_moving_m": r.info["min_clearance_moving_m"],
                  "sensed": r.info["sensed"], "figure": out}))
