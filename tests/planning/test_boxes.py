"""Box obstacles (racks, aisle walls): the signed distance against
hand-computed values (a rotated box, a corner, inside points), validation
errors naming the entry, every consumer (planner checks, pruning, the hold
point, figures, Meshcat), a small RRT_FLY plan around a box, and the CLI."""

import json
import math

import numpy as np
import pytest

from rotorloss_drake.cli import main
from rotorloss_drake.geometry import box_array, box_corners, box_distance
from rotorloss_drake.planning.params import PlannerSettings
from rotorloss_drake.planning.planner import prune_tree
from rotorloss_drake.planning.rrt import SteerResult, Tree, plan
from rotorloss_drake.planning.world import World, WorldError, load_world

RADIUS = 0.25
# Axis-aligned: centre (5, 5), 2 m along x, 1 m along y.
AXIS = {"center": [5.0, 5.0], "size": [2.0, 1.0]}
# Turned 30 deg: centre (9, 3), 2 m along its own x, 1 m along its own y.
YAW = math.radians(30.0)
TURNED = {"center": [9.0, 3.0], "size": [2.0, 1.0], "yaw_deg": 30.0}


def turned_point(lx, ly):
    """The world point at (lx, ly) in TURNED's own frame."""
    c, s = math.cos(YAW), math.sin(YAW)
    return [9.0 + c * lx - s * ly, 3.0 + s * lx + c * ly]


def segment_distance(p, a, b):
    ab, ap = b - a, p - a
    t = np.clip(ap @ ab / (ab @ ab), 0.0, 1.0)
    return float(np.linalg.norm(ap - t * ab))


# -- geometry against hand-computed distances ------------------------------------------
@pytest.mark.parametrize("xy, want", [
    ([7.0, 5.0], 1.0),                      # 1 m right of the +x face
    ([5.0, 6.0], 0.5),                      # 0.5 m above the +y face
    ([3.5, 4.8], 0.5),                      # 0.5 m left of the -x face (y within the face)
    ([7.0, 7.0], math.hypot(1.0, 1.5)),     # beyond the corner (6, 5.5): the hypotenuse
    ([3.0, 3.0], math.hypot(1.0, 1.5)),     # beyond the corner (4, 4.5)
    ([6.0, 5.0], 0.0),                      # on the face
    ([5.0, 5.0], -0.5),                     # the centre: 0.5 m from the nearest face
    ([5.8, 5.1], -0.2),                     # inside, nearest the +x face
])
def test_axis_aligned_box_distance(xy, want):
    d = box_distance(np.array([xy]), box_array([AXIS]))[0, 0]
    assert d == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("local, want", [
    ((2.0, 0.0), 1.0),                      # along the box's own x, 1 m beyond its face
    ((0.0, -1.5), 1.0),                     # along its own -y
    ((2.0, 1.5), math.hypot(1.0, 1.0)),     # beyond its corner (1, 0.5): the hypotenuse
    ((-1.3, -0.9), math.hypot(0.3, 0.4)),   # beyond the opposite corner
    ((0.5, 0.2), -0.3),                     # inside: 0.3 m to the +y face
    ((0.0, 0.0), -0.5),
])
def test_rotated_box_distance(local, want):
    d = box_distance(np.array([turned_point(*local)]), box_array([TURNED]))[0, 0]
    assert d == pytest.approx(want, abs=1e-12)
    # An unturned box at the same point is a different distance (the yaw counts).
    if local == (2.0, 1.5):
        flat = dict(TURNED, yaw_deg=0.0)
        assert box_distance(np.array([turned_point(*local)]), box_array([flat]))[0, 0] \
            != pytest.approx(want, abs=1e-3)


def test_rotated_box_distance_matches_its_edges():
    """Outside, the distance is the least distance to the four edges (the
    corners from box_corners); inside, minus it."""
    corners = box_corners(box_array([TURNED])[0])
    assert np.allclose(corners[2], turned_point(1.0, 0.5))
    rng = np.random.default_rng(5)
    pts = rng.uniform([6.0, 0.0], [12.0, 6.0], size=(300, 2))
    d = box_distance(pts, box_array([TURNED]))[:, 0]
    for p, dk in zip(pts, d):
        edge = min(segment_distance(p, corners[k], corners[(k + 1) % 4]) for k in range(4))
        c, s = math.cos(YAW), math.sin(YAW)
        q = p - [9.0, 3.0]
        inside = abs(c * q[0] + s * q[1]) < 1.0 and abs(-s * q[0] + c * q[1]) < 0.5
        assert dk == pytest.approx(-edge if inside else edge, abs=1e-9)


def test_world_clearance_includes_boxes():
    w = World(bounds=[0, 12, 0, 8, 0, 6], pillars=[[2.0, 2.0, 0.5]], boxes=[AXIS, TURNED],
              goal=[11.0, 7.0])
    w.validate(RADIUS)
    p = np.array([[7.0, 5.0, 3.0], [5.0, 5.0, 3.0], turned_point(2.0, 1.5) + [3.0],
                  [2.0, 3.0, 3.0]])
    assert np.allclose(w.box_clearance(p, RADIUS)[:3],
                       [1.0 - RADIUS, -0.5 - RADIUS, math.sqrt(2) - RADIUS])
    # pillar_clearance is the nearest fixed obstacle: pillar or box.
    assert np.allclose(w.pillar_clearance(p, RADIUS),
                       [1.0 - RADIUS, -0.5 - RADIUS, math.sqrt(2) - RADIUS, 0.5 - RADIUS])
    assert np.all(w.clearance(p, RADIUS) <= w.pillar_clearance(p, RADIUS))
    assert not w.segment_free(np.array([[3.0, 5.0, 3.0], [7.0, 5.0, 3.0]]), RADIUS)
    assert w.segment_free(np.array([[3.0, 6.0, 3.0], [7.0, 6.0, 3.0]]), RADIUS)


def test_pillar_only_world_is_unchanged():
    """No boxes: the clearances are the pillar formula, exactly."""
    w = load_world()
    rng = np.random.default_rng(0)
    p = np.column_stack([rng.uniform(0, 12, (200, 2)), np.full(200, 3.0)])
    P = np.array(w.pillars)
    d = np.min(np.hypot(p[:, 0:1] - P[None, :, 0], p[:, 1:2] - P[None, :, 1])
               - P[None, :, 2], axis=1) - RADIUS
    assert np.array_equal(w.pillar_clearance(p, RADIUS), d)
    assert np.all(np.isinf(w.box_clearance(p, RADIUS)))
    assert w.boxes == []


# -- validation ----------------------------------------------------------------------
@pytest.mark.parametrize("boxes, fragment", [
    ([AXIS, {"center": [3.0, 3.0], "size": [-1.0, 2.0]}], "boxes[1].size = [-1.0, 2.0]"),
    ([{"center": [3.0, 3.0], "size": [1.0, 0.0]}], "boxes[0].size"),
    ([{"center": [3.0, 3.0]}], "boxes[0] has no 'size'"),
    ([{"center": [3.0], "size": [1.0, 1.0]}], "boxes[0].center"),
    ([{"center": [3.0, 3.0], "size": [1.0, 1.0], "yaw_deg": float("nan")}], "boxes[0].yaw_deg"),
    ([{"center": [3.0, 3.0], "size": [1.0, 1.0], "yaw": 30}], "did you mean yaw_deg?"),
    ([[3.0, 3.0, 1.0, 1.0]], "boxes[0] = [3.0, 3.0, 1.0, 1.0]: need a mapping"),
    ({"center": [3.0, 3.0]}, "need a list"),
])
def test_validate_names_the_bad_box(boxes, fragment):
    with pytest.raises(WorldError) as e:
        World(boxes=boxes).validate(RADIUS)
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_start_inside_a_box_names_it():
    w = World(boxes=[TURNED], start=turned_point(0.9, 0.0), goal=[11.0, 7.0])
    with pytest.raises(WorldError, match=r"world start .* is inside box 0 \(centre \(9, 3\), "
                                         r"size 2 x 1 m, yaw 30 deg\)"):
        w.validate(RADIUS)
    # Within the hull's radius of the face counts too.
    w.start = turned_point(1.0 + 0.2, 0.0)
    with pytest.raises(WorldError, match="inside box 0"):
        w.validate(RADIUS)
    w.start = turned_point(1.0 + 0.3, 0.0)
    w.validate(RADIUS)


def test_load_world_with_boxes(tmp_path):
    p = tmp_path / "racks.yaml"
    p.write_text("boxes:\n  - {center: [5, 5], size: [2, 1]}\n"
                 "  - {center: [9, 3], size: [2, 1], yaw_deg: 30}\nstart: [1, 1]\n")
    w = load_world(p)  # boxes only: no pillars key needed
    assert w.pillars == [] and w.name == "racks"
    assert w.boxes == [{"center": [5.0, 5.0], "size": [2.0, 1.0], "yaw_deg": 0.0},
                       {"center": [9.0, 3.0], "size": [2.0, 1.0], "yaw_deg": 30.0}]
    w.validate(RADIUS)
    assert w.box_clearance([[7.0, 5.0, 3.0]], 0.0)[0] == pytest.approx(1.0)


@pytest.mark.parametrize("text, fragment", [
    ("pillars: []\nboxes:\n  - {center: [5, 5], size: [2, 1]}\n"
     "  - {center: [8, 8], size: [-1, 2]}\n", "boxes[1].size = [-1, 2]"),
    ("boxes:\n  - {center: [5, 5], size: [2, 1], colour: red}\n", "boxes[0]: unknown key 'colour'"),
    ("boxes:\n  - {center: [1, 1], size: [1, 1]}\n", "world start (1, 1) is inside box 0"),
    ("boxes: {center: [5, 5]}\n", "boxes"),
])
def test_cli_bad_box_is_one_line_exit_2(capsys, tmp_path, text, fragment):
    p = tmp_path / "w.yaml"
    p.write_text(text)
    rc = main(["plan", "--world", str(p)])
    out, err = capsys.readouterr()
    assert rc == 2 and fragment in err and err.count("\n") == 1 and not out, err


# -- consumers -----------------------------------------------------------------------
def test_hold_point_retreats_from_a_box():
    from rotorloss_drake.control.waypoints import WaypointFollower
    # The vehicle 0.5 m right of AXIS's +x face (x = 6); hold_clearance 1.2 m.
    follower = WaypointFollower([[9.0, 5.0, 3.0]], 0.3, hold_on_failure=True, boxes=[AXIS],
                                hold_clearance=1.2)
    h = follower.hold_point(np.array([6.5, 5.0, 3.0]))
    assert h[0] == pytest.approx(7.2) and h[1] == pytest.approx(5.0) and h[2] == 3.0
    # Without the box it holds where it is.
    plain = WaypointFollower([[9.0, 5.0, 3.0]], 0.3, hold_on_failure=True, hold_clearance=1.2)
    assert np.allclose(plain.hold_point(np.array([6.5, 5.0, 3.0])), [6.5, 5.0, 3.0])


def test_prune_tree_drops_edges_through_a_new_box():
    w0 = World(bounds=[0, 10, 0, 8, 0, 6], start=[1.0, 4.0], goal=[9.0, 4.0])
    t = Tree.rooted([1.0, 4.0], None)
    s = np.linspace(0, 1, 40)[:, None]
    for (a, b), parent in ((([1.0, 4.0], [5.0, 4.0]), 0), (([5.0, 4.0], [8.0, 4.0]), 1),
                           (([1.0, 4.0], [1.0, 7.0]), 0)):
        xy = np.array(a) + s * (np.array(b) - a)
        t.add(np.array(b), None, parent, 0.0, np.column_stack([s[:, 0], xy, np.full(40, 3.0)]))
    kept, n = prune_tree(t, w0, RADIUS, 0.0, 0.05)
    assert n == 0 and len(kept) == 4
    w1 = World(bounds=w0.bounds, boxes=[{"center": [3.0, 4.5], "size": [0.4, 2.0],
                                         "yaw_deg": 45.0}])
    kept, n = prune_tree(t, w1, RADIUS, 0.0, 0.05)
    assert n == 2 and t.valid == [True, False, False, True]  # the edge and its child


def test_pure_planner_goes_around_a_box():
    """The planner alone (straight-line steer) keeps its edges off a wall box."""
    wall = {"center": [5.0, 4.0], "size": [0.6, 6.0], "yaw_deg": 20.0}
    w = World(bounds=[0, 10, 0, 8, 0, 6], boxes=[wall], start=[1.5, 4.0], goal=[8.5, 4.0])
    w.validate(RADIUS)

    def steer(payload, target):
        p = np.asarray(payload, float)
        xy = p + np.linspace(0, 1, 30)[:, None] * (target - p)
        return SteerResult(True, target, target, np.column_stack(
            [np.linspace(0, 1, 30), xy, np.full(30, 3.0)]), float(np.linalg.norm(target - p)),
            "reached")

    r = plan(np.array(w.start), np.array(w.start), np.array(w.goal), steer,
             lambda rng: rng.uniform([0, 0], [10, 8]),
             lambda res: w.segment_free(res.trajectory[:, 1:4], RADIUS), PlannerSettings(seed=0))
    assert r.success
    for i in r.path[1:]:
        assert np.min(w.box_clearance(r.tree.edges[i][:, 1:4], RADIUS)) >= 0


def test_exposure_of_a_passage_between_two_racks():
    """Racks 1 m along x (x in [5.5, 6.5]) with faces at y = 4 and y = 6; the
    vehicle (hull 0.25 m) flies along y = 5 at 1 m/s from x = 1 to 11 and a
    loss swings it 0.8 m sideways (a library of pure lateral swings).  The
    swung centre passes 0.2 m from a face: exposed over the face (|x - 6| <=
    0.5) and past the corners while hypot(|x - 6| - 0.5, 0.2) < 0.25, i.e.
    |x - 6| < 0.65: 1.3 s of 10 s."""
    from rotorloss_drake.envelope import SwingFlight, SwingLibrary, route_exposure
    def lateral(m):
        lib = SwingLibrary.__new__(SwingLibrary)
        lib.track_yaw_offset, lib.speeds, lib.flights = 0.0, [0.0], {}
        for r in (1, 2, 3, 4):
            side = 1.0 if r in (1, 2) else -1.0
            lib.flights[(r, 0.0)] = SwingFlight(r, 0.0, np.array([0.0, 1.0]),
                                                np.array([[0.0, 0.0], [0.0, side * m]]), 0.0)
        return lib

    racks = [{"center": [6.0, 7.0], "size": [1.0, 2.0]}, {"center": [6.0, 3.0], "size": [1.0, 2.0]}]
    world = World(bounds=[0, 12, 0, 10, 0, 6], boxes=racks, start=[1.0, 5.0], goal=[11.0, 5.0])
    t = np.linspace(0.0, 10.0, 2001)
    x = np.zeros((17, len(t)))
    x[0], x[1], x[2], x[3], x[6] = 1.0 + t, 5.0, 3.0, 1.0, 1.0
    res = route_exposure(world, t, x, lateral(0.8), RADIUS, margin=0.0, dt=0.01)
    half = 0.5 + math.sqrt(0.25 ** 2 - 0.2 ** 2)
    assert res["exposure"] == pytest.approx(2 * half / 10.0, abs=0.003)
    (a, b), = res["intervals"]
    assert a == pytest.approx(5.0 - half, abs=0.02) and b == pytest.approx(5.0 + half, abs=0.02)
    # A swing of 0.6 m leaves 0.15 m to the racks: nothing is exposed.
    assert route_exposure(world, t, x, lateral(0.6), RADIUS)["exposure"] == 0.0


def test_figure_draws_a_rotated_box(tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    from rotorloss_drake.plotting.planning_figures import _field_axes, plot_mission
    w = World(pillars=[[2.0, 2.0, 0.5]], boxes=[AXIS, TURNED])
    fig, ax = _field_axes(w)
    polys = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(polys) == 2
    assert np.allclose(polys[1].get_xy()[:4], box_corners(box_array([TURNED])[0]))
    plt.close(fig)
    out = plot_mission(w, [(np.array([[1.0, 1.0], [11.0, 11.0]]), "route", "tab:blue")],
                       str(tmp_path / "m.png"))
    assert (tmp_path / "m.png").stat().st_size > 10_000 and out.endswith("m.png")


class RecordingMeshcat:
    """Records draw_world's calls (SetObject, SetTransform, ...) by path."""

    def __init__(self):
        self.objects, self.transforms = {}, {}

    def SetObject(self, path, shape, *args, **kw):
        self.objects[path] = shape

    def SetTransform(self, path, X, *args, **kw):
        self.transforms[path] = X

    def __getattr__(self, name):
        return lambda *a, **k: None


def test_meshcat_draws_boxes_with_their_yaw():
    from pydrake.geometry import Box

    from rotorloss_drake.visualization.scene import draw_world
    from rotorloss_drake.visualization.style import WORLD_PATH
    w = World(bounds=[0, 12, 0, 8, 0, 6], pillars=[[2.0, 2.0, 0.5]], boxes=[AXIS, TURNED])
    m = RecordingMeshcat()
    draw_world(m, w, camera=False)
    shape = m.objects[WORLD_PATH + "/boxes/1"]
    assert isinstance(shape, Box)
    assert (shape.width(), shape.depth(), shape.height()) == (2.0, 1.0, 6.0)
    X = m.transforms[WORLD_PATH + "/boxes/1"]
    assert np.allclose(X.translation(), [9.0, 3.0, 3.0])
    assert np.allclose(X.rotation().matrix()[0:2, 0], [math.cos(YAW), math.sin(YAW)])
    assert np.allclose(m.transforms[WORLD_PATH + "/boxes/0"].rotation().matrix(), np.eye(3))
    assert WORLD_PATH + "/pillars/0" in m.objects
    # A real (loopback) Meshcat takes the same calls.
    from rotorloss_drake.visualization import create_meshcat
    meshcat = create_meshcat()
    draw_world(meshcat, w, camera=False)
    assert meshcat.HasPath(WORLD_PATH + "/boxes/1")


def test_shipped_racks_world():
    """worlds/racks.yaml loads and validates; its straight start-goal line
    runs through a rack, so a plan must go around."""
    import os

    from rotorloss_drake.planning.world import DEFAULT_WORLD
    w = load_world(os.path.join(os.path.dirname(DEFAULT_WORLD), "racks.yaml"))
    w.validate(RADIUS)
    assert len(w.boxes) == 3 and w.boxes[2]["yaw_deg"] == 45.0
    line = np.column_stack([np.linspace(1, 11, 200), np.linspace(1, 11, 200), np.full(200, 3.0)])
    assert np.min(w.box_clearance(line, RADIUS)) < 0
    assert not w.segment_free(line, RADIUS)


# -- RRT_FLY on the closed loop --------------------------------------------------------
@pytest.fixture(scope="module")
def wall_world(tmp_path_factory):
    p = tmp_path_factory.mktemp("boxes") / "wall.yaml"
    p.write_text("name: wall\nbounds: [0.0, 10.0, 0.0, 8.0, 0.0, 6.0]\naltitude: 3.0\n"
                 "start: [1.5, 4.0]\ngoal: [8.5, 4.0]\npillars: []\n"
                 "boxes:\n  - {center: [5.0, 4.0], size: [0.6, 4.0], yaw_deg: 30.0}\n")
    return p


def test_rrt_fly_plans_around_a_box(capsys, tmp_path, wall_world):
    """One lost rotor: the plan from one side of a turned wall to the other
    succeeds, and its flown (simulated) path keeps the hull off the box."""
    rc = main(["plan", "--world", str(wall_world), "--failed", "4", "--seed", "1", "--json",
               "--plot", str(tmp_path / "wall.png")])
    r = json.loads(capsys.readouterr().out)
    assert rc == 0 and r["success"]
    assert r["world"]["boxes"] == [{"center": [5.0, 4.0], "size": [0.6, 4.0], "yaw_deg": 30.0}]
    w = World(bounds=r["world"]["bounds"], boxes=r["world"]["boxes"])
    flight = np.array(r["flight"])[:, 1:4]
    assert w.segment_free(flight, r["vehicle_radius_m"])
    assert np.min(w.box_clearance(flight, r["vehicle_radius_m"])) >= 0
    # It did go past the wall: from x < 4 to x > 6.
    assert flight[0, 0] < 4.0 and flight[-1, 0] > 6.0
    assert (tmp_path / "wall.png").stat().st_size > 20_000
