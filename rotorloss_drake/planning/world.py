"""Worlds as data: bounds, pillars, start, goal; and collision checking.

Pure numpy (no pydrake).  The configuration space is the plane at the
flight altitude (paper section VIII); the checker still tests full 3-D
positions along simulated flights: the ground (z below the vehicle radius)
and the workspace box count as obstacles.
"""

import dataclasses as dc
import math
import os
from typing import List

import numpy as np

from ..yamlio import read_yaml

DEFAULT_WORLD = os.path.join(os.path.dirname(os.path.dirname(__file__)), "worlds", "default.yaml")


class WorldError(ValueError):
    """A world file or a start/goal that cannot be used."""


@dc.dataclass
class World:
    """A pillar field.  Lengths in metres, in the world frame W (z up)."""

    # Workspace box [x_min, x_max, y_min, y_max, z_min, z_max] [m].
    bounds: List[float] = dc.field(default_factory=lambda: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0])
    # Ceiling-high cylinders [x, y, radius] [m].
    pillars: List[List[float]] = dc.field(default_factory=list)
    # Start and goal in the plane [x, y] [m].
    start: List[float] = dc.field(default_factory=lambda: [1.0, 1.0])
    goal: List[float] = dc.field(default_factory=lambda: [11.0, 11.0])
    # Flight altitude [m].
    altitude: float = 3.0
    # Route of the healthy mission [[x, y], ...]; empty = plan one.
    route: List[List[float]] = dc.field(default_factory=list)
    name: str = "world"

    def __post_init__(self):
        self._p = np.array(self.pillars, dtype=float).reshape(-1, 3)

    @property
    def pillar_array(self) -> np.ndarray:
        return self._p

    def to_dict(self) -> dict:
        return {"bounds": list(self.bounds), "pillars": [list(p) for p in self.pillars],
                "start": list(self.start), "goal": list(self.goal), "altitude": self.altitude}

    # -- validation ---------------------------------------------------------
    def validate(self, radius: float) -> None:
        b = self.bounds
        if len(b) != 6 or not all(math.isfinite(v) for v in b) or b[0] >= b[1] or \
                b[2] >= b[3] or b[4] >= b[5]:
            raise WorldError(f"world bounds {b}: need [x_min, x_max, y_min, y_max, z_min, "
                             "z_max] with each min < max")
        for p in self.pillars:
            if len(p) != 3 or not all(math.isfinite(v) for v in p) or p[2] <= 0:
                raise WorldError(f"pillar {p}: need [x, y, radius] with radius > 0")
        if not b[4] + radius <= self.altitude <= b[5] - radius:
            raise WorldError(f"altitude {self.altitude} m: must keep the vehicle (radius "
                             f"{radius} m) inside z in [{b[4]}, {b[5]}]")
        for name in ("start", "goal"):
            self.check_point(getattr(self, name), radius, name)

    def check_point(self, xy, radius: float, name: str = "point") -> None:
        """Raise WorldError if the plane point ``xy`` is not free."""
        if len(xy) != 2 or not all(math.isfinite(v) for v in xy):
            raise WorldError(f"{name} {xy}: need two finite numbers [x, y]")
        b = self.bounds
        inside_x = b[0] + radius <= xy[0] <= b[1] - radius
        if not (inside_x and b[2] + radius <= xy[1] <= b[3] - radius):
            raise WorldError(f"{name} ({xy[0]:g}, {xy[1]:g}) is outside the workspace "
                             f"x in [{b[0]:g}, {b[1]:g}], y in [{b[2]:g}, {b[3]:g}] (less the "
                             f"vehicle radius {radius:g} m)")
        d = self.clearance(np.array([[xy[0], xy[1], self.altitude]]), radius)[0]
        if d < 0:
            i = int(np.argmin(np.hypot(self._p[:, 0] - xy[0], self._p[:, 1] - xy[1])
                              - self._p[:, 2]))
            raise WorldError(f"{name} ({xy[0]:g}, {xy[1]:g}) is inside pillar {i} at "
                             f"({self._p[i, 0]:g}, {self._p[i, 1]:g}) radius {self._p[i, 2]:g} m "
                             f"(with the vehicle radius {radius:g} m)")

    # -- collision checking ---------------------------------------------------
    def pillar_clearance(self, xyz: np.ndarray, radius: float) -> np.ndarray:
        """Distance from the vehicle's hull (a sphere) to the nearest pillar [m], per point."""
        xyz = np.atleast_2d(xyz)
        if len(self._p) == 0:
            return np.full(len(xyz), np.inf)
        d = np.hypot(xyz[:, 0:1] - self._p[None, :, 0], xyz[:, 1:2] - self._p[None, :, 1])
        return np.min(d - self._p[None, :, 2], axis=1) - radius

    def clearance(self, xyz: np.ndarray, radius: float) -> np.ndarray:
        """Signed clearance to pillars, the ground and the workspace walls [m].

        Negative = collision.  The ground is z = bounds[4]; a point at the
        flight altitude is far from it.
        """
        xyz = np.atleast_2d(xyz)
        b = self.bounds
        walls = np.minimum.reduce([xyz[:, 0] - b[0], b[1] - xyz[:, 0], xyz[:, 1] - b[2],
                                   b[3] - xyz[:, 1], xyz[:, 2] - b[4], b[5] - xyz[:, 2]]) - radius
        return np.minimum(walls, self.pillar_clearance(xyz, radius))

    def segment_free(self, xyz: np.ndarray, radius: float, max_gap: float = 0.05) -> bool:
        """True if a sampled flight (N x 3, consecutive points <= max_gap
        apart, else it is densified linearly) keeps a clearance >= 0."""
        xyz = densify(np.atleast_2d(xyz), max_gap)
        return bool(np.all(self.clearance(xyz, radius) >= 0.0))


def densify(xyz: np.ndarray, max_gap: float) -> np.ndarray:
    """Insert points so consecutive ones are at most ``max_gap`` apart."""
    if len(xyz) < 2:
        return xyz
    seg = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    if np.all(seg <= max_gap):
        return xyz
    out = [xyz[:1]]
    for i, s in enumerate(seg):
        k = max(1, int(math.ceil(s / max_gap)))
        f = np.arange(1, k + 1)[:, None] / k
        out.append(xyz[i] + f * (xyz[i + 1] - xyz[i]))
    return np.vstack(out)


def load_world(path=None) -> World:
    """A world from YAML (keys: bounds, pillars, start, goal, altitude, route)."""
    path = path or DEFAULT_WORLD
    data = read_yaml(path, "world file", WorldError)
    if not isinstance(data, dict) or not data:
        raise WorldError(f"world file {path} is empty or not a mapping; needs at least "
                         "'pillars' (list of [x, y, radius])")
    allowed = {f.name for f in dc.fields(World)}
    for k in data:
        if k not in allowed:
            raise WorldError(f"world file {path}: unknown key {k!r}; allowed: "
                             f"{', '.join(sorted(allowed))}")
    if "pillars" not in data:
        raise WorldError(f"world file {path} has no 'pillars' (list of [x, y, radius])")
    try:
        w = World(**{k: v for k, v in data.items()})
        w.name = data.get("name", os.path.splitext(os.path.basename(path))[0])
        float(w.altitude)
        _ = np.array(w.pillars, dtype=float).reshape(-1, 3)
    except (TypeError, ValueError) as e:
        raise WorldError(f"world file {path} is malformed: {e}")
    return w


def random_field(n_pillars: int, rng: np.random.Generator, base: World | None = None,
                 radius: float = 1.0, keep_clear: float = 1.5) -> World:
    """A denser random pillar field with the same bounds, start and goal
    (pillars kept ``keep_clear`` m away from the start and the goal)."""
    base = base or World()
    b = base.bounds
    pillars = []
    while len(pillars) < n_pillars:
        x, y = rng.uniform(b[0] + 1, b[1] - 1), rng.uniform(b[2] + 1, b[3] - 1)
        if min(math.hypot(x - base.start[0], y - base.start[1]),
               math.hypot(x - base.goal[0], y - base.goal[1])) < radius + keep_clear:
            continue
        pillars.append([round(x, 3), round(y, 3), radius])
    return World(bounds=list(b), pillars=pillars, start=list(base.start), goal=list(base.goal),
                 altitude=base.altitude, name=f"random{n_pillars}")
