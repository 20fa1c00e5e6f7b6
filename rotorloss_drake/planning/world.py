"""Worlds as data: bounds, pillars, boxes, start, goal; and collision checking.

Pure numpy (no pydrake).  The configuration space is the plane at the
flight altitude (paper section VIII); the checker still tests full 3-D
positions along simulated flights: the ground (z below the vehicle radius)
and the workspace box count as obstacles.  Pillars (cylinders) and boxes
(racks, aisle walls: rectangles in the plane, axis-aligned or turned by a
yaw angle) both reach from the ground to the ceiling.
"""

import dataclasses as dc
import math
import os
from typing import List

import numpy as np

from ..geometry import box_array, box_distance, box_text, densify
from ..yamlio import check_types, is_finite, one_line, read_yaml, short
from .movers import movers_of
from .world_checks import WorldError, check_boxes, check_movers, plain_value

DEFAULT_WORLD = os.path.join(os.path.dirname(os.path.dirname(__file__)), "worlds", "default.yaml")


@dc.dataclass
class World:
    """A pillar field.  Lengths in metres, in the world frame W (z up)."""

    # Workspace box [x_min, x_max, y_min, y_max, z_min, z_max] [m].
    bounds: List[float] = dc.field(default_factory=lambda: [0.0, 12.0, 0.0, 12.0, 0.0, 6.0])
    # Ceiling-high cylinders [x, y, radius] [m].
    pillars: List[List[float]] = dc.field(default_factory=list)
    # Ceiling-high boxes (racks, aisle walls) {center: [x, y] [m], size: [sx, sy]
    # [m] (full side lengths along the box's own axes), yaw_deg: the turn of
    # those axes from x, y about z [deg] (optional, 0: axis-aligned)}.
    boxes: List[dict] = dc.field(default_factory=list)
    # Start and goal in the plane [x, y] [m].
    start: List[float] = dc.field(default_factory=lambda: [1.0, 1.0])
    goal: List[float] = dc.field(default_factory=lambda: [11.0, 11.0])
    # Flight altitude [m].
    altitude: float = 3.0
    # Route of the healthy mission [[x, y], ...], flown as given (the paper's
    # "predefined trajectory"); empty = plan one with RRT_FLY.
    route: List[List[float]] = dc.field(default_factory=list)
    # Inspection points [[x, y], ...] [m] the healthy vehicle visits in order
    # between start and goal, RRT_FLY planning each leg (issue 25); empty: none.
    inspection: List[List[float]] = dc.field(default_factory=list)
    # The control station [x, y] [m] a damaged vehicle returns to
    # (``mission --on-loss station``); empty: none.
    station: List[float] = dc.field(default_factory=list)
    name: str = "world"
    # Moving obstacles {radius [m] (or size [sx, sy] [m]: a moving box, sx along
    # its travel), speed [m/s], waypoints [[x, y], ...] [m]}
    # (rotorloss_drake.planning.movers): unknown until sensed.
    moving_obstacles: List[dict] = dc.field(default_factory=list)
    # A mover is known while its surface is within this distance of the vehicle [m].
    sensing_range: float = 3.0

    def __post_init__(self):
        self._p = np.array(self.pillars, dtype=float).reshape(-1, 3)
        self._b = None
        self._movers = None
        self._validated = None

    @property
    def box_array(self) -> np.ndarray:
        """The boxes as rows [cx, cy, half sx, half sy, yaw [rad]] (see :func:`box_array`)."""
        if self._b is None:
            self._b = box_array(self.boxes)
        return self._b

    @property
    def movers(self):
        """The moving obstacles as :class:`~.movers.Mover` (checked by :meth:`validate`)."""
        if self._movers is None:
            self._movers = movers_of(self.moving_obstacles)
        return self._movers

    # -- validation ---------------------------------------------------------
    def validate(self, radius: float) -> None:
        """Raise WorldError naming the first bad key: types, finiteness,
        min < max, radii > 0, and start, goal and route free in the workspace."""
        b = self.bounds
        if not (isinstance(b, (list, tuple)) and len(b) == 6 and all(is_finite(v) for v in b)
                and b[0] < b[1] and b[2] < b[3] and b[4] < b[5]):
            raise WorldError(f"world bounds = {short(b)}: need [x_min, x_max, y_min, y_max, "
                             "z_min, z_max], finite numbers with each min < max")
        if not isinstance(self.pillars, (list, tuple)):
            raise WorldError(f"world pillars = {short(self.pillars)}: need a list of "
                             "[x, y, radius] (or [])")
        for i, p in enumerate(self.pillars):
            if not (isinstance(p, (list, tuple)) and len(p) == 3
                    and all(is_finite(v) for v in p) and p[2] > 0):
                raise WorldError(f"world pillars[{i}] = {short(p)}: need [x, y, radius], "
                                 "finite numbers with radius > 0")
        check_boxes(self.boxes, "world")
        self._b = None
        if not (is_finite(self.altitude) and b[4] + radius <= self.altitude <= b[5] - radius):
            raise WorldError(f"world altitude = {short(self.altitude)} m: must keep the vehicle "
                             f"(radius {radius} m) inside z in [{b[4]:g}, {b[5]:g}]")
        for name in ("start", "goal"):
            self.check_point(getattr(self, name), radius, f"world {name}")
        if not isinstance(self.route, (list, tuple)):
            raise WorldError(f"world route = {short(self.route)}: need a list of [x, y] "
                             "waypoints (or [] to plan one)")
        if len(self.route) == 1:
            raise WorldError(f"world route = {short(self.route)}: need at least two "
                             "waypoints (or [] to plan one)")
        for i, p in enumerate(self.route):
            self.check_point(p, radius, f"world route[{i}]")
        if not isinstance(self.inspection, (list, tuple)):
            raise WorldError(f"world inspection = {short(self.inspection)}: need a list of "
                             "[x, y] points (or leave it out)")
        if self.inspection and self.route:
            raise WorldError("world has both route (flown as given) and inspection (points "
                             "visited with RRT_FLY legs): give one of them")
        for i, p in enumerate(self.inspection):
            self.check_point(p, radius, f"world inspection[{i}]")
        if not isinstance(self.station, (list, tuple)) or len(self.station) not in (0, 2):
            raise WorldError(f"world station = {short(self.station)}: need [x, y] (or leave "
                             "it out)")
        if self.station:
            self.check_point(self.station, radius, "world station")
        check_movers(self.moving_obstacles, self.sensing_range, b, "world")
        self._movers = None
        self._validated = self._fingerprint(radius)

    def _fingerprint(self, radius: float) -> str:
        """What :meth:`validate` checked, as text (a changed world differs)."""
        return repr((float(radius), self.bounds, self.pillars, self.boxes, self.start,
                     self.goal, self.altitude, self.route, self.inspection, self.station,
                     self.moving_obstacles, self.sensing_range))

    def require_valid(self, radius: float) -> None:
        """Validate, unless this world was validated for ``radius`` where it
        was loaded (:func:`load_world` with a radius) and has not changed
        since.  The library's entry points (the mission, the route, the
        planner, the live view) call this: a world is checked once."""
        if self._validated != self._fingerprint(radius):
            self.validate(radius)

    def check_point(self, xy, radius: float, name: str = "point") -> None:
        """Raise WorldError if the plane point ``xy`` is not free."""
        if not (isinstance(xy, (list, tuple, np.ndarray)) and len(xy) == 2
                and all(is_finite(v) for v in xy)):
            raise WorldError(f"{name} = {short(plain_value(xy))}: need two finite numbers [x, y]")
        b = self.bounds
        inside_x = b[0] + radius <= xy[0] <= b[1] - radius
        if not (inside_x and b[2] + radius <= xy[1] <= b[3] - radius):
            raise WorldError(f"{name} ({xy[0]:g}, {xy[1]:g}) is outside the workspace "
                             f"x in [{b[0]:g}, {b[1]:g}], y in [{b[2]:g}, {b[3]:g}] (less the "
                             f"vehicle radius {radius:g} m)")
        d = self.clearance(np.array([[xy[0], xy[1], self.altitude]]), radius)[0]
        if d < 0:
            dp = np.hypot(self._p[:, 0] - xy[0], self._p[:, 1] - xy[1]) - self._p[:, 2]
            db = box_distance(np.array([[xy[0], xy[1]]], float), self.box_array)[0]
            if len(db) and (len(dp) == 0 or np.min(db) < np.min(dp)):
                i = int(np.argmin(db))
                raise WorldError(f"{name} ({xy[0]:g}, {xy[1]:g}) is inside box {i} "
                                 f"({box_text(self.box_array[i])}) (with the vehicle radius "
                                 f"{radius:g} m)")
            i = int(np.argmin(dp))
            raise WorldError(f"{name} ({xy[0]:g}, {xy[1]:g}) is inside pillar {i} at "
                             f"({self._p[i, 0]:g}, {self._p[i, 1]:g}) radius {self._p[i, 2]:g} m "
                             f"(with the vehicle radius {radius:g} m)")

    # -- collision checking ---------------------------------------------------
    def pillar_clearance(self, xyz: np.ndarray, radius: float) -> np.ndarray:
        """Signed distance from the vehicle's hull (a sphere) to the nearest
        fixed obstacle - a pillar or a box (:meth:`box_clearance`) - [m], per
        point (inf without any)."""
        xyz = np.atleast_2d(xyz)
        if len(self._p) == 0:
            d = np.full(len(xyz), np.inf)
        else:
            d = np.hypot(xyz[:, 0:1] - self._p[None, :, 0], xyz[:, 1:2] - self._p[None, :, 1])
            d = np.min(d - self._p[None, :, 2], axis=1) - radius
        if self.boxes:
            d = np.minimum(d, self.box_clearance(xyz, radius))
        return d

    def box_clearance(self, xyz: np.ndarray, radius: float) -> np.ndarray:
        """Signed distance from the hull to the nearest box [m], per point:
        the exact distance in the plane from the point to the rectangle (to
        a corner: the hypotenuse), negative inside, less ``radius``."""
        xyz = np.atleast_2d(xyz)
        if len(self.box_array) == 0:
            return np.full(len(xyz), np.inf)
        return np.min(box_distance(xyz[:, 0:2], self.box_array), axis=1) - radius

    def clearance(self, xyz: np.ndarray, radius: float) -> np.ndarray:
        """Signed clearance to pillars, boxes, the ground and the workspace walls [m].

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


WORLDS_DIR = os.path.dirname(DEFAULT_WORLD)


def packaged_worlds() -> List[str]:
    """The names of the worlds that ship with the package."""
    return sorted(os.path.splitext(f)[0] for f in os.listdir(WORLDS_DIR) if f.endswith(".yaml"))


def resolve_world(path):
    """``path`` itself, or for a bare name that is not a file (``warehouse``)
    the packaged world of that name; None: the default world."""
    if path is None:
        return DEFAULT_WORLD
    p = os.fspath(path)
    if not os.path.exists(p) and os.sep not in p and not p.endswith((".yaml", ".yml")):
        q = os.path.join(WORLDS_DIR, p + ".yaml")
        if os.path.exists(q):
            return q
        raise WorldError(f"world {one_line(p, 80)!r} is neither a file nor a packaged world "
                         f"({', '.join(packaged_worlds())})")
    return path


def load_route(path) -> List[List[float]]:
    """Inspection points from YAML: a list of [x, y] [m] (or a mapping with
    the key ``inspection``).  Raises WorldError naming the bad entry."""
    where = f"route file {one_line(os.fspath(path), 160)}"
    data = read_yaml(path, "route file", WorldError)
    if isinstance(data, dict) and set(data) == {"inspection"}:
        data = data["inspection"]
    if not isinstance(data, list) or not data:
        raise WorldError(f"{where}: need a non-empty list of [x, y] points [m], got "
                         f"{short(data)}")
    for i, p in enumerate(data):
        if not (isinstance(p, list) and len(p) == 2 and all(is_finite(x) for x in p)):
            raise WorldError(f"{where}: point {i} = {short(p)}: need [x, y], 2 finite numbers")
    return [[float(x) for x in p] for p in data]


def load_world(path=None, radius: float | None = None, route_file=None) -> World:
    """A world from YAML (keys: bounds, pillars, boxes, start, goal, altitude,
    route, inspection, station, name, moving_obstacles, sensing_range).

    Read by the strict reader (size cap, UTF-8, no aliases or duplicate
    keys); every key's type is checked (a list of 6 numbers for ``bounds``,
    ...).  ``route_file`` (a YAML list of [x, y] points, :func:`load_route`)
    replaces the world's route by those inspection points.  With the vehicle
    ``radius`` [m] the geometry is checked here too (start, goal and route
    free, altitude inside the box: :meth:`World.validate`), the one place a
    loaded world is validated.
    """
    w = _read_world(path)
    if route_file is not None:
        w.inspection = load_route(route_file)
        w.route = []
    if radius is not None:
        w.validate(radius)
    return w


def _read_world(path) -> World:
    path = resolve_world(path)
    where = f"world file {one_line(os.fspath(path), 160)}"
    data = read_yaml(path, "world file", WorldError)
    if not isinstance(data, dict) or not data:
        raise WorldError(f"{where} is empty or not a mapping; needs at least "
                         "'pillars' (list of [x, y, radius])")
    check_types(data, World, where, WorldError)
    if "pillars" not in data and "boxes" not in data:
        raise WorldError(f"{where} has no 'pillars' (list of [x, y, radius], or []) nor "
                         "'boxes'")
    shapes = {"bounds": (6, "[x_min, x_max, y_min, y_max, z_min, z_max]"),
              "start": (2, "[x, y]"), "goal": (2, "[x, y]")}
    for key, (n, text) in shapes.items():
        v = data.get(key)
        if v is not None and not (len(v) == n and all(is_finite(x) for x in v)):
            raise WorldError(f"{where} is malformed: {key} = {short(v)}: need {text}, {n} "
                             "finite numbers")
    if "inspection" in data and not data["inspection"]:
        raise WorldError(f"{where} is malformed: inspection = {short(data['inspection'])}: "
                         "need at least one [x, y] point (or leave the key out)")
    if "station" in data and not (isinstance(data["station"], list)
                                  and len(data["station"]) == 2
                                  and all(is_finite(x) for x in data["station"])):
        raise WorldError(f"{where} is malformed: station = {short(data['station'])}: need "
                         "[x, y], 2 finite numbers")
    for key, (n, text) in {"pillars": (3, "[x, y, radius]"), "route": (2, "[x, y]"),
                           "inspection": (2, "[x, y]")}.items():
        for i, p in enumerate(data.get(key) or []):
            if not (len(p) == n and all(is_finite(x) for x in p)):
                raise WorldError(f"{where} is malformed: {key}[{i}] = {short(p)}: need {text}, "
                                 f"{n} finite numbers")
    if "altitude" in data and not is_finite(data["altitude"]):
        raise WorldError(f"{where} is malformed: altitude = {short(data['altitude'])}: must "
                         "be a finite number [m]")
    if "sensing_range" in data and (isinstance(data["sensing_range"], bool)
                                    or not is_finite(data["sensing_range"])):
        raise WorldError(f"{where} is malformed: sensing_range = "
                         f"{short(data['sensing_range'])}: must be a finite number [m]")
    bounds = data.get("bounds") or World().bounds
    check_movers(data.get("moving_obstacles") or [], data.get("sensing_range", 3.0), bounds,
                 where + ":")
    check_boxes(data.get("boxes") or [], where + ":")
    if "boxes" in data:
        data["boxes"] = [{"center": [float(x) for x in b["center"]],
                          "size": [float(x) for x in b["size"]],
                          "yaw_deg": float(b.get("yaw_deg", 0.0))} for b in data["boxes"] or []]
    if "moving_obstacles" in data:
        data["moving_obstacles"] = [
            {**({"radius": float(m["radius"])} if "radius" in m else
                {"size": [float(x) for x in m["size"]]}),
             "speed": float(m["speed"]),
             "waypoints": [[float(x) for x in p] for p in m["waypoints"]]}
            for m in data["moving_obstacles"] or []]
    data = {k: ([list(map(float, p)) for p in v] if k in ("pillars", "route", "inspection") else
                v if k in ("moving_obstacles", "boxes") else
                [float(x) for x in v] if isinstance(v, list) else
                float(v) if k in ("altitude", "sensing_range") else v) for k, v in data.items()}
    w = World(**data)
    w.name = data.get("name", os.path.splitext(os.path.basename(os.fspath(path)))[0])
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
