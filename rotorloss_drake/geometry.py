"""Plane geometry of the worlds, pure numpy: boxes (rectangles turned by a
yaw angle) and their signed distances, and the densified polylines the
collision checks walk.  The lowest layer: the world, the movers, the
waypoint follower and the drawings all measure with these."""

import math

import numpy as np


def rectangle_distance(u, v, hx, hy):
    """Signed distance [m] of points at (u, v) in a rectangle's own frame
    (centre at 0, sides along the axes) to the rectangle of half sides
    (hx, hy): |max(q, 0)| outside, max(qx, qy) < 0 inside, q = |(u, v)| - h.
    Broadcasts."""
    qx, qy = np.abs(u) - hx, np.abs(v) - hy
    return np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + \
        np.minimum(np.maximum(qx, qy), 0.0)


def box_array(boxes) -> np.ndarray:
    """Box mappings ({center, size, yaw_deg}) as rows [cx, cy, half sx,
    half sy, yaw [rad]] (an (N, 5) array passes through)."""
    if isinstance(boxes, np.ndarray):
        return boxes.reshape(-1, 5).astype(float)
    rows = [[float(b["center"][0]), float(b["center"][1]), 0.5 * float(b["size"][0]),
             0.5 * float(b["size"][1]), math.radians(float(b.get("yaw_deg", 0.0)))]
            for b in boxes or []]
    return np.array(rows, dtype=float).reshape(-1, 5)


def box_distance(xy: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Signed distance [m] from plane points ``xy`` (N, 2) to the rectangles
    ``boxes`` (M, 5) rows of :func:`box_array`, (N, M): in each box's frame
    q = |p| - half size; outside |max(q, 0)|, inside max(qx, qy) < 0."""
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    if len(boxes) == 0:
        return np.zeros((len(xy), 0))
    dx = xy[:, 0:1] - boxes[None, :, 0]
    dy = xy[:, 1:2] - boxes[None, :, 1]
    c, s = np.cos(boxes[None, :, 4]), np.sin(boxes[None, :, 4])
    return rectangle_distance(c * dx + s * dy, -s * dx + c * dy,
                              boxes[None, :, 2], boxes[None, :, 3])


def box_corners(row) -> np.ndarray:
    """The four corners (4, 2) [m] of a box row [cx, cy, hx, hy, yaw], counter-clockwise."""
    cx, cy, hx, hy, yaw = (float(v) for v in row)
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return np.column_stack([cx + c * local[:, 0] - s * local[:, 1],
                            cy + s * local[:, 0] + c * local[:, 1]])


def box_text(row) -> str:
    """E.g. "centre (4, 6), size 2 x 0.5 m, yaw 30 deg"."""
    cx, cy, hx, hy, yaw = (float(v) for v in row)
    return (f"centre ({cx:g}, {cy:g}), size {2 * hx:g} x {2 * hy:g} m, yaw "
            f"{math.degrees(yaw):g} deg")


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
