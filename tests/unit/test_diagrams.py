"""diagrams/ holds the current rendering of every builder.

Changed on purpose in the code-health round: the set-points gained a
``yaw_desired`` output wired to the four-rotor attitude controller (the
track-turned heading of the mission), and the plant lost its ``pose``
output, which nothing read."""

import os
import shutil

import pytest

from rotorloss_drake.config import Config
from rotorloss_drake.diagrams import BUILDERS, normalized_dot

# The committed renderings, in the repository (not the installed package).
DIAGRAMS_DIR = os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, "diagrams")


@pytest.mark.parametrize("name", sorted(BUILDERS))
def test_committed_dot_is_current(name):
    path = os.path.join(DIAGRAMS_DIR, f"{name}.dot")
    assert os.path.exists(path), f"{path} missing: run `rotorloss diagrams`"
    with open(path) as f:
        committed = f.read()
    assert committed == normalized_dot(BUILDERS[name](Config())), \
        f"{path} is out of date: run `rotorloss diagrams`"


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` not installed")
def test_svg_renders_every_named_system():
    for name in BUILDERS:
        with open(os.path.join(DIAGRAMS_DIR, f"{name}.svg")) as f:
            svg = f.read()
        with open(os.path.join(DIAGRAMS_DIR, f"{name}.dot")) as f:
            dot = f.read()
        for line in dot.splitlines():
            if line.startswith("name="):
                assert line[len("name="):] in svg, (name, line)
