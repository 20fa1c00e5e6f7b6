"""Meshcat visualisation: the recorded replay holds the flight, a lost rotor
turns red and stops, and a real browser draws the saved HTML.

The saved HTML embeds every Meshcat command as base64 msgpack; the tests
decode them (a small msgpack reader below) and check what the browser will
be given.  The browser test runs Debian's headless Chromium (``.ci/run``
installs it) on the replay and inspects the screenshot's colours.
"""

import base64
import math
import os
import re
import shutil
import struct
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from rotorloss_drake import dynamics
from rotorloss_drake.failure import FailureSchedule, RotorFailure
from rotorloss_drake.params import VehicleParams
from rotorloss_drake.planning.world import load_world
from rotorloss_drake.plant import RotorLossQuadrotor
from rotorloss_drake.visualization import (
    PREFIX,
    VisualStyle,
    add_visualizer,
    create_meshcat,
    draw_delta_ball,
    draw_tree,
    draw_world,
    replay_flight,
    write_replay,
)

FAIL_TIME = 0.2  # [s] rotor 4 is lost
DURATION = 0.5  # [s] simulated
FPS = 30.0  # [1/s] publish rate = recording frame rate
START = (1.0, 1.0, 3.0)  # [m] the default world's start, at its altitude
VEHICLE = PREFIX + "/vehicle"


# -- a minimal msgpack reader (what Meshcat embeds in its static HTML) -------------
def _unpack(b, i=0):
    c = b[i]
    i += 1
    if c <= 0x7F:
        return c, i
    if c >= 0xE0:
        return c - 0x100, i
    if 0x80 <= c <= 0x8F:
        return _seq(b, i, c & 0x0F, True)
    if 0x90 <= c <= 0x9F:
        return _seq(b, i, c & 0x0F, False)
    if 0xA0 <= c <= 0xBF:
        n = c & 0x1F
        return b[i:i + n].decode(), i + n
    if c in (0xC0, 0xC2, 0xC3):
        return {0xC0: None, 0xC2: False, 0xC3: True}[c], i
    scalars = {0xCA: ">f", 0xCB: ">d", 0xCC: ">B", 0xCD: ">H", 0xCE: ">I", 0xCF: ">Q",
               0xD0: ">b", 0xD1: ">h", 0xD2: ">i", 0xD3: ">q"}
    if c in scalars:
        return struct.unpack_from(scalars[c], b, i)[0], i + struct.calcsize(scalars[c])
    fixext = {0xD4: 1, 0xD5: 2, 0xD6: 4, 0xD7: 8, 0xD8: 16}
    if c in fixext:
        n = fixext[c]
        return ("ext", b[i], bytes(b[i + 1:i + 1 + n])), i + 1 + n
    sized = {0xC4: ">B", 0xC5: ">H", 0xC6: ">I", 0xC7: ">B", 0xC8: ">H", 0xC9: ">I",
             0xD9: ">B", 0xDA: ">H", 0xDB: ">I", 0xDC: ">H", 0xDD: ">I", 0xDE: ">H", 0xDF: ">I"}
    if c not in sized:
        raise ValueError(f"msgpack byte {c:#x} not understood")
    n = struct.unpack_from(sized[c], b, i)[0]
    i += struct.calcsize(sized[c])
    if c in (0xC4, 0xC5, 0xC6):
        return bytes(b[i:i + n]), i + n
    if c in (0xC7, 0xC8, 0xC9):
        return ("ext", b[i], bytes(b[i + 1:i + 1 + n])), i + 1 + n
    if c in (0xD9, 0xDA, 0xDB):
        return b[i:i + n].decode(), i + n
    return _seq(b, i, n, c in (0xDE, 0xDF))


def _seq(b, i, n, is_map):
    out = {} if is_map else []
    for _ in range(n):
        if is_map:
            k, i = _unpack(b, i)
            out[k], i = _unpack(b, i)
        else:
            v, i = _unpack(b, i)
            out.append(v)
    return out, i


def embedded_commands(html):
    """The Meshcat commands (dicts) embedded in a static HTML, in order."""
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)', html)
    return [_unpack(base64.b64decode(s))[0] for s in blobs]


def float32_array(ext):
    assert ext[0] == "ext"
    return np.frombuffer(ext[2], dtype="<f4")


def animation_tracks(commands):
    """{(path, property): [(frame, value), ...]} of the last set_animation."""
    anims = [c for c in commands if c["type"] == "set_animation"]
    assert anims, "the replay has no animation"
    out = {}
    for a in anims[-1]["animations"]:
        for track in a["clip"]["tracks"]:
            out[(a["path"], track["name"])] = [(k["time"], k["value"]) for k in track["keys"]]
    return out


def last_object(commands, path):
    objs = [c for c in commands if c["type"] == "set_object" and c["path"] == path]
    assert objs, f"no object at {path}"
    return objs[-1]["object"]


def z_angle(q_xyzw):
    """Rotation angle about +z of a quaternion (x, y, z, w) that is a z-rotation [rad]."""
    x, y, z, w = q_xyzw
    assert abs(x) < 1e-9 and abs(y) < 1e-9
    return 2.0 * math.atan2(z, w)


# -- the recorded flight -----------------------------------------------------------------
@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    """Open loop at hover speed; rotor 4 lost at 0.2 s; recorded at 30 fps
    over the default world; camera close to the vehicle."""
    vp = VehicleParams()
    meshcat = create_meshcat()  # loopback only
    draw_world(meshcat, load_world(), camera=False)
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", RotorLossQuadrotor(vp))
    schedule = b.AddNamedSystem("failure_schedule", FailureSchedule([RotorFailure([4], FAIL_TIME)]))
    command = b.AddNamedSystem("rotor_command",
                               ConstantVectorSource(np.full(4, vp.hover_rotor_speed())))
    b.Connect(command.get_output_port(), plant.get_rotor_speed_command_input_port())
    b.Connect(schedule.GetOutputPort("rotor_health"), plant.get_rotor_health_input_port())
    vis = add_visualizer(b, plant, schedule.GetOutputPort("rotor_health"), meshcat, vp,
                         publish_period=1.0 / FPS)
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant.GetMyContextFromRoot(ctx).SetContinuousState(np.array(dynamics.hover_state(vp, START)))
    meshcat.StartRecording(FPS, True)
    sim.Initialize()
    sim.AdvanceTo(DURATION)
    x_end = plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
    meshcat.SetCameraPose([0.6, 0.3, 3.6], [1.0, 1.0, 2.95])
    out = tmp_path_factory.mktemp("replay")
    path = write_replay(meshcat, out / "replay.html")
    # The same recording, not autoplaying: a browser shows the end of the
    # flight at once (a playing replay's first frames race the screenshot).
    still = write_replay(meshcat, out / "replay_still.html", autoplay=False)
    with open(path, encoding="utf-8") as f:
        html = f.read()
    return {"path": path, "still": still, "html": html, "commands": embedded_commands(html),
            "x_end": x_end, "vis": vis, "meshcat": meshcat, "vehicle": vp}


def test_visualizer_ports_and_name(replay):
    vis = replay["vis"]
    assert vis.get_name() == "visualizer"
    assert vis.GetInputPort("state").size() == dynamics.STATE_SIZE
    assert vis.GetInputPort("rotor_health").size() == 4
    assert vis.num_output_ports() == 0


def test_replay_is_self_contained(replay):
    html = replay["html"]
    # Drake's static export inlines meshcat.js (~2 MB) and the scene.
    assert os.path.getsize(replay["path"]) > 100_000
    assert not re.search(r'<script[^>]+src=', html), "an external script would need a network"
    assert not re.search(r'<link[^>]+href=["\']https?:', html)
    assert "MeshCat.Viewer" in html
    types = {c["type"] for c in replay["commands"]}
    assert {"set_object", "set_transform", "set_animation"} <= types
    anim = [c for c in replay["commands"] if c["type"] == "set_animation"][-1]
    assert anim["options"]["play"] is True


def test_recording_animates_the_vehicle(replay):
    """One key frame per publish (0 .. 15 at 30 fps over 0.5 s), and the
    last one is the simulated end pose (float64 in the animation)."""
    tracks = animation_tracks(replay["commands"])
    pos = tracks[(VEHICLE, ".position")]
    quat = tracks[(VEHICLE, ".quaternion")]
    frames = [k for k, _ in pos]
    assert frames == list(range(int(round(DURATION * FPS)) + 1))
    x = replay["x_end"]
    np.testing.assert_allclose(pos[-1][1], x[dynamics.POS], atol=1e-9)
    q = x[dynamics.QUAT] / np.linalg.norm(x[dynamics.QUAT])  # w, x, y, z
    q_anim = np.array(quat[-1][1])  # x, y, z, w
    assert abs(abs(np.dot(q_anim, [q[1], q[2], q[3], q[0]])) - 1.0) < 1e-9
    # The vehicle really moved (it tumbles after the loss): not a still picture.
    assert np.linalg.norm(np.array(pos[-1][1]) - np.array(pos[0][1])) > 0.05


def test_lost_rotor_turns_red_and_stops(replay):
    cmds = replay["commands"]
    tracks = animation_tracks(cmds)
    fail_frame = FAIL_TIME * FPS  # 6
    for i in range(1, 5):
        rp = f"{VEHICLE}/rotor_{i}"
        red = last_object(cmds, rp + "/disc_lost")["materials"][0]["color"]
        assert red == 0xFF0000, f"rotor {i}'s lost disc is #{red:06x}, not red"
        lost = tracks[(rp + "/disc_lost", ".visible")]
        ok = tracks[(rp + "/disc", ".visible")]
        for (f, v_lost), (f2, v_ok) in zip(lost, ok):
            assert f == f2
            assert v_ok == (not v_lost)
            if f != fail_frame:  # the publish at the failure time may precede the event
                assert v_lost == (i == 4 and f > fail_frame), (i, f)
    # Blades: rotor 4's angle is frozen from the failure on; the others turn in
    # their spin direction (+1 CCW = increasing angle about +z_B).
    spin = VehicleParams().rotor_spin
    for i in range(1, 5):
        keys = tracks[(f"{VEHICLE}/rotor_{i}/blades", ".quaternion")]
        ang = np.unwrap([z_angle(v) for _, v in keys])
        steps = np.diff(ang)
        into = np.array([f for f, _ in keys][1:])  # the frame each step leads into
        if i == 4:
            assert np.all(np.abs(steps[into > fail_frame]) < 1e-12)
            assert np.all(np.sign(steps[into < fail_frame]) == spin[3])
        else:
            # 4 rad/s at hover: 0.133 rad per 1/30 s frame, never above the cap.
            assert np.all(np.sign(steps) == spin[i - 1]), i
            assert np.all(np.abs(steps) <= VisualStyle().spin_rate_max / FPS + 1e-9)
            assert abs(steps[0]) == pytest.approx(VisualStyle().spin_rate_at_hover / FPS, rel=1e-3)


def test_trail_follows_the_flight(replay):
    """The trail polyline (float32 vertices) holds one point per publish and
    ends at the simulated end position."""
    cmds = replay["commands"]
    chunks = sorted({c["path"] for c in cmds if c["type"] == "set_object"
                     and c["path"].startswith(PREFIX + "/trail/")})
    pts = []
    for p in chunks:
        obj = last_object(cmds, p)
        assert obj["object"]["type"] == "Line"
        v = float32_array(obj["geometries"][0]["data"]["attributes"]["position"]["array"])
        pts.append(v.reshape(-1, 3) if not pts else v.reshape(-1, 3)[1:])
    pts = np.vstack(pts)
    assert len(pts) == int(round(DURATION * FPS)) + 1
    np.testing.assert_allclose(pts[0], START, atol=1e-6)
    np.testing.assert_allclose(pts[-1], replay["x_end"][dynamics.POS], atol=1e-5)


def test_replay_flight_of_a_logged_flight(tmp_path):
    """replay_flight animates logged samples at fixed frame times, with the
    health from a failure list, the path and the delta-ball."""
    vp = VehicleParams()
    meshcat = create_meshcat()  # loopback only
    t = np.linspace(0.0, 2.0, 57)  # [s], not on the frame grid
    x = np.repeat(np.array(dynamics.hover_state(vp, (1.0, 1.0, 3.0)))[:, None], len(t), axis=1)
    x[0] = 1.0 + t  # 1 m/s along x
    path = np.array([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]])
    frames = replay_flight(meshcat, t, x, [RotorFailure([2], 0.99)], vp, world=load_world(),
                           path=path, fps=FPS, delta=0.3)
    assert frames[0] == 0.0 and frames[-1] == pytest.approx(2.0)
    assert np.allclose(np.diff(frames), 1.0 / FPS)
    with open(write_replay(meshcat, tmp_path / "r.html"), encoding="utf-8") as f:
        cmds = embedded_commands(f.read())
    tracks = animation_tracks(cmds)
    pos = tracks[(VEHICLE, ".position")]
    assert len(pos) == len(frames)
    np.testing.assert_allclose([v[0] for _, v in pos], 1.0 + frames, atol=1e-9)
    lost = dict(tracks[(f"{VEHICLE}/rotor_2/disc_lost", ".visible")])
    assert not lost[0] and not lost[29] and lost[30] and lost[60]
    # The delta-ball sits on the next waypoint: (2, 1) until the vehicle is
    # within 0.3 m of it (x > 1.7 m, t > 0.7 s), then (3, 1).
    ball = dict(tracks[(PREFIX + "/plan/delta_ball", ".position")])
    assert ball[0][:2] == pytest.approx([2.0, 1.0])
    assert ball[int(0.6 * FPS)][:2] == pytest.approx([2.0, 1.0])
    assert ball[int(0.8 * FPS)][:2] == pytest.approx([3.0, 1.0])
    assert ball[max(ball)][2] == pytest.approx(load_world().altitude)


def test_trail_is_capped_and_restarts():
    """At most trail_max_points are kept (whole chunks dropped, oldest
    first); time going back (a new flight) clears the trail."""
    from rotorloss_drake.visualization import VehicleDrawer
    vp = VehicleParams()
    meshcat = create_meshcat()  # loopback only
    style = VisualStyle(trail_chunk_points=10, trail_max_points=50)
    d = VehicleDrawer(meshcat, vp, style)
    d.setup()
    x = np.array(dynamics.hover_state(vp, START))
    for k in range(200):
        x[0] = START[0] + 0.01 * k
        d.draw(k / FPS, x)
    trail = PREFIX + "/trail"
    kept = [k for k in range(40) if meshcat.HasPath(f"{trail}/{k}")]
    # 200 points; chunk 0 holds 10, every later chunk repeats one and adds 9:
    # chunks 0 .. 22 were made, only whole chunks are dropped, oldest first.
    assert kept == list(range(kept[0], 23))
    assert style.trail_max_points - style.trail_chunk_points < d.trail_points \
        <= style.trail_max_points
    assert d.trail_points == 10 * (len(kept) - 1) + 1 + (200 - 10 - 9 * 21)  # last: 1 + 1
    d.draw(0.0, x)  # back to t = 0: a new flight
    assert not any(meshcat.HasPath(f"{trail}/{k}") for k in kept)
    assert d.trail_points == 1


def test_tree_and_ball_drawing(tmp_path):
    meshcat = create_meshcat()  # loopback only
    # A planner edge: rows t [s], x, y, z [m].
    edge = np.array([[0.0, 1.0, 1.0, 3.0], [0.5, 1.5, 1.2, 3.0], [1.0, 2.0, 1.5, 3.0]])
    draw_tree(meshcat, [None, edge], np.array([[1.0, 1.0, 3.0], [2.0, 1.5, 3.0]]))
    assert meshcat.HasPath(PREFIX + "/plan/tree")
    assert meshcat.HasPath(PREFIX + "/plan/path/segment_0")
    draw_delta_ball(meshcat, [2.0, 1.5, 3.0], 0.3)
    assert meshcat.HasPath(PREFIX + "/plan/delta_ball")
    with pytest.raises(ValueError, match="altitude"):
        draw_tree(meshcat, [np.array([[0.0, 0.0], [1.0, 1.0]])])


def test_meshcat_is_opt_in():
    """Importing the package, the builders, the simulator and the planner
    does not import the visualisation."""
    code = ("import sys, rotorloss_drake, rotorloss_drake.builders, rotorloss_drake.simulate, "
            "rotorloss_drake.planning.planner; "
            "assert 'rotorloss_drake.visualization' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# -- the real browser ------------------------------------------------------------------
def _chromium_cmd(chromium, profile_dir, size, timeout_ms):
    # --timeout (wall clock) rather than --virtual-time-budget: with Chromium
    # 156 the virtual-time budget left 3 to 6 of 10 runs of an animated replay
    # hanging; --timeout rendered every run in 2-4 s.
    return [chromium, "--headless", "--no-sandbox", "--disable-gpu",
            "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--no-first-run", f"--user-data-dir={profile_dir}",
            f"--window-size={size[0]},{size[1]}", f"--timeout={timeout_ms}"]


def run_chromium(chromium, args, html_path, profile_dir, size=(1024, 768), timeout_ms=6000):
    """Headless Chromium (software WebGL, no network) on a local HTML file;
    returns its stdout.  A hung run (60 s) is retried once."""
    cmd = _chromium_cmd(chromium, profile_dir, size, timeout_ms) + list(args) + \
        ["file://" + os.path.abspath(html_path)]
    for attempt in range(2):
        try:
            return subprocess.run(cmd, check=True, timeout=60, stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, text=True).stdout
        except subprocess.TimeoutExpired:
            if attempt == 1:
                raise
            shutil.rmtree(profile_dir, ignore_errors=True)


def colour_fraction(rgb, hue_deg, sat, val):
    """Fraction of pixels with hue in ``hue_deg`` [deg], saturation and value in ranges."""
    from matplotlib.colors import rgb_to_hsv
    hsv = rgb_to_hsv(np.clip(rgb, 0.0, 1.0))
    h = hsv[..., 0] * 360.0
    m = (h >= hue_deg[0]) & (h <= hue_deg[1]) & (hsv[..., 1] >= sat[0]) & \
        (hsv[..., 1] <= sat[1]) & (hsv[..., 2] >= val[0]) & (hsv[..., 2] <= val[1])
    return float(np.mean(m))


# Colour classes of the screenshot, from VisualStyle's defaults under Meshcat's
# lights: the body is orange (hue 26 deg), the pillars grey-green (hue 137 deg,
# saturation 0.22); the background, ground and grid are grey (saturation < 0.1).
BODY = dict(hue_deg=(12.0, 40.0), sat=(0.6, 1.0), val=(0.3, 1.0))
PILLAR = dict(hue_deg=(110.0, 165.0), sat=(0.08, 0.6), val=(0.1, 0.9))


def test_browser_draws_the_replay(replay, tmp_path, chromium):
    from matplotlib.image import imread
    png = tmp_path / "replay.png"
    run_chromium(chromium, [f"--screenshot={png}"], replay["still"], tmp_path / "profile")
    img = imread(str(png))[..., :3]
    assert img.shape[:2] == (768, 1024)
    # Not blank: a flat page has a pixel standard deviation near 0.
    assert float(np.std(img)) > 0.05
    body = colour_fraction(img, **BODY)
    pillar = colour_fraction(img, **PILLAR)
    # The close camera puts the 0.12 m body at ~60 x 30 px (~0.2 % of the
    # image) and pillars over a fifth of it; a blank or black page has neither.
    assert body > 5e-4, f"vehicle orange on {body:.2%} of the pixels"
    assert pillar > 0.05, f"pillar grey-green on {pillar:.2%} of the pixels"
    # The lost rotor's red disc is drawn too (hue near 0 deg, saturated).
    red = colour_fraction(img, (0.0, 8.0), (0.7, 1.0), (0.25, 1.0)) + \
        colour_fraction(img, (352.0, 360.0), (0.7, 1.0), (0.25, 1.0))
    assert red > 1e-4, f"lost-rotor red on {red:.2%} of the pixels"


def test_browser_shows_the_time_slider(replay, tmp_path, chromium):
    """The autoplaying replay, opened offline: Meshcat's animation controls
    (play, pause, reset, the time slider) are in the page."""
    dom = run_chromium(chromium, ["--dump-dom"], replay["path"], tmp_path / "profile")
    assert "Animations" in dom
    for control in ("play", "pause", "reset", "time", "timeScale"):
        assert f'<span class="property-name">{control}</span>' in dom, control
