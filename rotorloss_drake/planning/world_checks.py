"""The checks of a world's moving obstacles and boxes, each problem a
:class:`WorldError` of one line naming the entry (docs/input_contract.md)."""

import difflib

import numpy as np

from ..yamlio import is_finite, short


class WorldError(ValueError):
    """A world file or a start/goal that cannot be used."""


def check_movers(movers, sensing_range, bounds, where: str) -> None:
    """Raise WorldError naming the first bad moving obstacle or sensing range."""
    if not (is_finite(sensing_range) and 0 < sensing_range <= 1000):
        raise WorldError(f"{where} sensing_range = {short(sensing_range)}: must be a finite "
                         "number > 0 and <= 1000 m")
    if not isinstance(movers, (list, tuple)):
        raise WorldError(f"{where} moving_obstacles = {short(movers)}: need a list of "
                         "{radius, speed, waypoints} (or [])")
    keys = ("radius", "size", "speed", "waypoints")
    for i, m in enumerate(movers):
        here = f"{where} moving_obstacles[{i}]"
        if not isinstance(m, dict):
            raise WorldError(f"{here} = {short(m)}: need a mapping with keys radius [m] (or "
                             "size [sx, sy] [m], a moving box), speed [m/s], waypoints "
                             "[[x, y], ...]")
        extra = sorted(set(m) - set(keys), key=str)
        if extra:
            raise WorldError(f"{here}: unknown key {short(extra[0])}: allowed keys are "
                             f"{', '.join(keys)}")
        if ("radius" in m) == ("size" in m):
            raise WorldError(f"{here}: give either radius [m] (a cylinder) or size [sx, sy] "
                             "[m] (a moving box), not " + ("both" if "radius" in m else
                                                            "neither"))
        missing = [k for k in ("speed", "waypoints") if k not in m]
        if missing:
            raise WorldError(f"{here} has no {missing[0]!r}: need radius [m] (or size), speed "
                             "[m/s], waypoints [[x, y], ...]")
        v, wps = m["speed"], m["waypoints"]
        if "radius" in m:
            r = m["radius"]
            if isinstance(r, bool) or not (is_finite(r) and 0 < r <= 100):
                raise WorldError(f"{here}.radius = {short(r)}: must be a finite number > 0 "
                                 "and <= 100 m")
        else:
            sz = m["size"]
            if not (isinstance(sz, (list, tuple)) and len(sz) == 2 and all(
                    is_finite(x) and not isinstance(x, bool) and 0 < x <= 100 for x in sz)):
                raise WorldError(f"{here}.size = {short(plain_value(sz))}: need [sx, sy], two "
                                 "finite numbers > 0 and <= 100 m (sx along the direction of "
                                 "travel)")
        if isinstance(v, bool) or not (is_finite(v) and 0 <= v <= 100):
            raise WorldError(f"{here}.speed = {short(v)}: must be a finite number >= 0 and "
                             "<= 100 m/s")
        if not isinstance(wps, (list, tuple)) or len(wps) == 0:
            raise WorldError(f"{here}.waypoints = {short(plain_value(wps))}: need a non-empty list "
                             "of [x, y] (one waypoint: standing still)")
        for j, p in enumerate(wps):
            if not (isinstance(p, (list, tuple, np.ndarray)) and len(p) == 2
                    and all(is_finite(x) and not isinstance(x, bool) for x in p)):
                raise WorldError(f"{here}.waypoints[{j}] = {short(plain_value(p))}: need two "
                                 "finite numbers [x, y]")
            if not (bounds[0] <= p[0] <= bounds[1] and bounds[2] <= p[1] <= bounds[3]):
                raise WorldError(f"{here}.waypoints[{j}] ({p[0]:g}, {p[1]:g}) is outside the "
                                 f"workspace x in [{bounds[0]:g}, {bounds[1]:g}], y in "
                                 f"[{bounds[2]:g}, {bounds[3]:g}]")


BOX_KEYS = ("center", "size", "yaw_deg")
# Largest side of a box [m] (a warehouse is tens of metres).
MAX_BOX_SIZE = 1000.0


def check_boxes(boxes, where: str) -> None:
    """Raise WorldError naming the first bad box: a mapping with ``center``
    [x, y] [m], ``size`` [sx, sy] [m] (each > 0) and optionally ``yaw_deg`` [deg]."""
    if not isinstance(boxes, (list, tuple)):
        raise WorldError(f"{where} boxes = {short(boxes)}: need a list of "
                         "{center: [x, y], size: [sx, sy], yaw_deg} (or [])")
    for i, b in enumerate(boxes):
        here = f"{where} boxes[{i}]"
        if not isinstance(b, dict):
            raise WorldError(f"{here} = {short(plain_value(b))}: need a mapping {{center: [x, y], "
                             "size: [sx, sy], yaw_deg}} [m, m, deg]")
        extra = sorted(set(b) - set(BOX_KEYS), key=str)
        if extra:
            close = difflib.get_close_matches(str(extra[0]), BOX_KEYS, n=1, cutoff=0.5)
            raise WorldError(f"{here}: unknown key {short(extra[0])}: "
                             + (f"did you mean {close[0]}?" if close else
                                f"allowed keys are {', '.join(BOX_KEYS)}"))
        for key in ("center", "size"):
            if key not in b:
                raise WorldError(f"{here} has no {key!r}: need center [x, y] [m], size "
                                 "[sx, sy] [m], optionally yaw_deg [deg]")
        c, sz = b["center"], b["size"]
        if not _pair(c):
            raise WorldError(f"{here}.center = {short(plain_value(c))}: need two finite numbers "
                             "[x, y] [m]")
        if not (_pair(sz) and all(0 < v <= MAX_BOX_SIZE for v in sz)):
            raise WorldError(f"{here}.size = {short(plain_value(sz))}: need two finite numbers "
                             f"[sx, sy] > 0 and <= {MAX_BOX_SIZE:g} m (full side lengths)")
        yaw = b.get("yaw_deg", 0.0)
        if isinstance(yaw, bool) or not is_finite(yaw):
            raise WorldError(f"{here}.yaw_deg = {short(yaw)}: must be a finite number [deg]")


def _pair(v) -> bool:
    return (isinstance(v, (list, tuple, np.ndarray)) and len(v) == 2
            and all(is_finite(x) and not isinstance(x, bool) for x in v))


def plain_value(v):
    """``v`` as plain lists (for error messages)."""
    return v.tolist() if isinstance(v, np.ndarray) else v
