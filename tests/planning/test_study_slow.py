"""The 20-seed study of Figs. 20-21 (slow: `python -m pytest -m slow`)."""

import numpy as np
import pytest

from rotorloss_drake.config import Config
from rotorloss_drake.planning.planner import plan_case
from rotorloss_drake.planning.world import load_world

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("failed", [(4,), (2, 4)])
def test_twenty_seeds_on_the_default_field(failed):
    cfg, world = Config(), load_world()
    res = [plan_case(cfg, world, failed, seed=s).result for s in range(20)]
    ok = [r for r in res if r.success]
    times = np.array([r.planning_time_s for r in res])
    print(f"lost {failed}: success {len(ok)}/20, nodes {np.median([r.tree.n for r in res]):.0f}, "
          f"edges {np.median([r.edges_simulated for r in res]):.0f}, length "
          f"{np.median([r.path_length_m for r in ok]):.1f} m, time median {np.median(times):.3f} s")
    # Measured (docs/planning.md): 20/20 for both.  Planning speed is measured
    # in benchmarks/bench_planning.py, not asserted here.
    assert len(ok) >= 19
