"""Rendered block diagrams of every builder, kept in the repository's ``diagrams/``.

``rotorloss diagrams`` writes ``<out>/<name>.dot`` (default ``./diagrams``,
relative to the working directory - never inside the installed package; Drake's
``GetGraphvizString``, with Drake's run-dependent system ids renumbered in
order of appearance so the file is reproducible) and ``<name>.svg``
(Graphviz ``dot``).  ``tests/unit/test_diagrams.py`` fails when a
committed ``.dot`` differs from what the code builds now.
"""

import copy
import os
import re
import shutil
import subprocess

from .batch.losses import build_batched_losses
from .builders import build_batched_loop, build_closed_loop
from .config import Config
from .failure import RotorFailure
from .openloop import build_openloop_diagram

DIAGRAMS_DIR = "diagrams"  # default output, relative to the working directory


def _form(cfg, fused: bool):
    """``cfg`` with the controller as separate systems or fused."""
    cfg = copy.deepcopy(cfg)
    cfg.simulation.fused_controller = fused
    cfg.simulation.compiled_controller = False
    return cfg


def _closed_loop_nominal(cfg):
    return build_closed_loop(_form(cfg, False), log=False)[0]


def _closed_loop_rotor4(cfg):
    return build_closed_loop(_form(cfg, False), failures=[RotorFailure([4], 2.0)],
                             log=False)[0]


def _closed_loop_rotors24(cfg):
    return build_closed_loop(_form(cfg, False), failures=[RotorFailure([2, 4], 2.0)],
                             log=False)[0]


def _closed_loop_rotor4_fused(cfg):
    # The same flight with simulation.fused_controller: one controller system.
    return build_closed_loop(_form(cfg, True), failures=[RotorFailure([4], 2.0)],
                             log=False, name="rotorloss_closed_loop_fused")[0]


def _batched_rotor4(cfg):
    return build_batched_loop(cfg, (4,), n=4, name="fly_batch_rotor4")[0]


def _losses_rotor4(cfg):
    return build_batched_losses(cfg, (4,), [1.0, 1.5, 2.0, 2.5], [0.1, 0.05, 0.2, 0.1],
                                name="losses_batch_rotor4")[0]


def _openloop(cfg):
    return build_openloop_diagram("rotor4", cfg.vehicle)[0]


BUILDERS = {
    "closed_loop_nominal": _closed_loop_nominal,
    "closed_loop_rotor4_fails": _closed_loop_rotor4,
    "closed_loop_rotors24_fail": _closed_loop_rotors24,
    "closed_loop_rotor4_fails_fused": _closed_loop_rotor4_fused,
    "openloop_rotor4": _openloop,
    "fly_batch_rotor4": _batched_rotor4,
    "losses_batch_rotor4": _losses_rotor4,
}


def normalized_dot(diagram, max_depth: int = 1) -> str:
    """Graphviz text of ``diagram``, reproducible across runs: system ids
    renumbered from 1 in order of appearance, and edges (which Drake emits
    in memory-address order) sorted."""
    text = diagram.GetGraphvizString(max_depth=max_depth)
    ids = {}

    def renumber(m):
        key = m.group(2)
        ids.setdefault(key, str(len(ids) + 1))
        return m.group(1) + ids[key]

    lines = re.sub(r"(\bs|\b_|cluster)(\d+)", renumber, text).splitlines()
    out, edges = [], []
    for line in lines + [""]:
        if "->" in line:
            edges.append(line)
            continue
        out.extend(sorted(edges))
        edges = []
        out.append(line)
    return "\n".join(out[:-1]) + "\n"


def write_diagrams(out_dir: str = DIAGRAMS_DIR, config: Config | None = None) -> list:
    """Write every builder's .dot and (if Graphviz is installed) .svg."""
    cfg = config or Config()
    os.makedirs(out_dir, exist_ok=True)
    dot = shutil.which("dot")
    files = []
    for name, build in BUILDERS.items():
        text = normalized_dot(build(cfg))
        path = os.path.join(out_dir, f"{name}.dot")
        with open(path, "w") as f:
            f.write(text)
        files.append(path)
        if dot:
            svg = os.path.join(out_dir, f"{name}.svg")
            subprocess.run([dot, "-Tsvg", path, "-o", svg], check=True)
            files.append(svg)
    return files
