"""Unknown configuration keys: one that is close to a real one says "did you
mean ...?" (the same name in a group below, a close spelling, the same
name in another group); one that is close to nothing lists the allowed keys.
One line, exit status 2 through the CLI."""

import pytest

from rotorloss_drake.cli import main
from rotorloss_drake.config import Config, ConfigError, load_config
from rotorloss_drake.planning.world import WorldError, load_world
from rotorloss_drake.yamlio import suggest_key


@pytest.mark.parametrize("text, fragment", [
    # The same name in a group below the key's own.
    ("planner:\n  seed: 3\n", "unknown key 'planner.seed': did you mean planner.rrt.seed?"),
    ("planner:\n  max_time: 5\n",
     "unknown key 'planner.max_time': did you mean planner.rrt.max_time?"),
    ("simulation:\n  accuracy: 1e-4\n", "did you mean simulation.simulator.accuracy?"),
    # Typos at the key's own level (difflib).
    ("vehicle:\n  mas: 0.5\n", "unknown key 'vehicle.mas': did you mean vehicle.mass?"),
    ("vehicles:\n  mass: 0.5\n", "unknown key 'vehicles': did you mean vehicle?"),
    ("planner:\n  rrt:\n    sed: 1\n", "did you mean planner.rrt.seed?"),
    ("simulation:\n  simulator:\n    max_step: 0.1\n",
     "did you mean simulation.simulator.max_step_size?"),
    # A dash for an underscore, and a typo of a name in a group below.
    ("planner:\n  max-time: 5\n", "did you mean planner.rrt.max_time?"),
    ("planner:\n  goal_bais: 0.1\n", "did you mean planner.rrt.goal_bias?"),
    # The same name in another group.
    ("simulation:\n  hold_clearance: 1.0\n", "did you mean planner.hold_clearance?"),
])
def test_close_keys_are_suggested(tmp_path, text, fragment):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        load_config(p)
    msg = str(e.value)
    assert fragment in msg and "\n" not in msg and "allowed keys" not in msg, msg


def test_a_key_close_to_nothing_lists_the_allowed_keys(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("planner:\n  zzzz: 1\n")
    with pytest.raises(ConfigError, match="unknown key 'planner.zzzz': allowed keys under "
                                          "'planner' are rrt, min_delta"):
        load_config(p)


def test_suggest_key_directly():
    assert suggest_key("seed", Config, "") == ["planner.rrt.seed", "sensors.seed"]
    from rotorloss_drake.planning.params import PlannerParams
    assert suggest_key("seed", PlannerParams, "planner", Config, "") == ["planner.rrt.seed"]
    assert suggest_key("qqqq", PlannerParams, "planner", Config, "") == []
    assert suggest_key(5, PlannerParams, "planner") == []


def test_world_keys_are_suggested(tmp_path):
    p = tmp_path / "w.yaml"
    p.write_text("pilars: []\n")
    with pytest.raises(WorldError, match="unknown key 'pilars': did you mean pillars?"):
        load_world(p)
    p.write_text("pillars: []\nbox: []\n")
    with pytest.raises(WorldError, match="did you mean boxes?"):
        load_world(p)


def test_cli_one_line_exit_2(capsys, tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("planner:\n  seed: 3\n")
    assert main(["plan", "--config", str(p)]) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and not out
    assert "unknown key 'planner.seed': did you mean planner.rrt.seed?" in err
