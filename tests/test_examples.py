"""Every example runs (as a user would run it), within a timeout."""

import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLES = sorted(f for f in os.listdir(os.path.join(HERE, "examples")) if f.endswith(".py"))


def _args(name, tmp):
    return {
        "fly_closed_loop.py": ["--duration", "4"],
        "fail_rotor_midflight.py": ["--plot", str(tmp)],
        "plan_rrt_fly.py": ["--out", str(tmp / "fig20.png")],
        "reproduce_figure.py": ["--out", str(tmp)],
        "replay_in_meshcat.py": ["--html", str(tmp / "replay.html")],
        "movers_figure.py": [str(tmp / "mission_movers.png")],
        "warehouse_missions.py": ["--only", "one_station", "--out", str(tmp / "warehouse"),
                                  "--json", str(tmp / "warehouse.json")],
    }.get(name, [])


# Each ~2 min on 2 cores; what they fly is tested in the default run
# (tests/planning/test_warehouse.py; test_moving_obstacles.py flies and draws
# the movers figure's mission): they run with -m slow.
SLOW = {"movers_figure.py", "warehouse_missions.py"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n
                                  for n in EXAMPLES])
def test_example_runs(name, tmp_path):
    cmd = [sys.executable, os.path.join(HERE, "examples", name)] + _args(name, tmp_path)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip(), "an example prints what it did"
