"""The live flight's event handling (``rotorloss live``), through Drake's own
Meshcat test hook: ``Meshcat._InjectWebsocketMessage`` delivers the message a
browser sends when a button is clicked or a slider moved.  The sessions run
as fast as they can (target real-time rate 0); the real-time runs are in
tests/test_live_browser.py."""

import json
import os
import signal
import subprocess
import sys
import time

import msgpack  # a dependency of distributed (pyproject), as Meshcat's wire format
import numpy as np
import pytest

from rotorloss_drake.cli import main
from rotorloss_drake.config import Config
from rotorloss_drake.planning.world import load_world
from rotorloss_drake.visualization.controls import FAIL_BUTTON, GOAL_SLIDERS
from rotorloss_drake.visualization.live import CONTROLLABLE_CASES, LiveSession
from rotorloss_drake.visualization.server import create_meshcat

ALTITUDE_LOSS_M = 0.5  # the bound on the altitude lost after a click [m]


def click(meshcat, name):
    meshcat._InjectWebsocketMessage(message=msgpack.packb({"type": "button", "name": name}))


def slide(meshcat, name, value):
    meshcat._InjectWebsocketMessage(
        message=msgpack.packb({"type": "slider", "name": name, "value": float(value)}))


def fly_until(session, t):
    while session.time < t - 1e-9:
        assert session.step()


@pytest.fixture
def session():
    meshcat = create_meshcat("localhost", 0)
    s = LiveSession(Config(), load_world(None), meshcat, realtime_rate=0.0)
    s.start()
    yield s
    s.close()


def test_every_case_with_a_controller_is_built():
    # 1 nominal + 4 single + 2 opposing pairs + 4 triples; never adjacent pairs or all four.
    assert len(CONTROLLABLE_CASES) == 11
    assert (1, 2) not in CONTROLLABLE_CASES and (1, 3) in CONTROLLABLE_CASES
    assert all(len(c) < 4 for c in CONTROLLABLE_CASES)


def test_a_click_loses_the_rotor_at_the_click_time_and_the_switch_catches_it(session):
    m, cfg = session.meshcat, session.config
    fly_until(session, 1.0)
    z0 = session._view.x[2]
    click(m, FAIL_BUTTON.format(k=3))
    fly_until(session, 5.0)
    fail = [e for e in session.events if e.kind == "fail"]
    assert len(fail) == 1 and fail[0].rotors == [3] and fail[0].source == "button"
    # Applied at the sim time of the click (the step boundary it came in).
    assert fail[0].time == pytest.approx(1.0, abs=1e-9)
    det = [e for e in session.events if e.kind == "detected"]
    delay, period = cfg.controller.detection_delay, cfg.controller.period
    assert len(det) == 1 and det[0].rotors == [3]
    assert 1.0 + delay - 1e-9 <= det[0].time <= 1.0 + delay + period + 1e-9
    assert session.health.tolist() == [1.0, 1.0, 0.0, 1.0]
    # The click came in through the closed loop's input port, not by writing
    # the schedule's state: the schedule itself still holds four rotors.
    port = session.diagram.GetInputPort("health_command")
    assert port.Eval(session.ctx).tolist() == [1.0, 1.0, 0.0, 1.0]
    sched = session.h.failure_schedule.GetMyContextFromRoot(session.ctx)
    assert sched.get_discrete_state_vector().get_value().tolist() == [1.0] * 4
    assert session.active_case == (3,)
    r = session.result()
    assert r.metrics["failure_time"] == pytest.approx(1.0, abs=1e-9)
    assert not r.metrics["crashed"]
    assert 0.0 < r.metrics["altitude_lost_m"] < ALTITUDE_LOSS_M, r.metrics["altitude_lost_m"]
    assert r.metrics["min_altitude"] > z0 - ALTITUDE_LOSS_M
    assert r.metrics["outcome"] == "recovered"
    assert session.controls.readout[:2] == ["controller: rotor 3 lost",
                                            "detection: 3 lost, switched"]
    # The lost rotor is drawn red in the browser's scene.
    assert m.HasPath("/rotorloss/vehicle/rotor_3/disc_lost")


def test_a_set_without_controller_is_refused_with_a_visible_message(session):
    m = session.meshcat
    fly_until(session, 0.5)
    click(m, FAIL_BUTTON.format(k=3))
    fly_until(session, 1.0)
    click(m, FAIL_BUTTON.format(k=4))  # 3 and 4 are adjacent: not flown live
    fly_until(session, 1.5)
    refused = [e for e in session.events if e.kind == "refused"]
    assert len(refused) == 1 and refused[0].rotors == [4]
    assert "adjacent" in refused[0].message
    assert session.lost == (3,)
    assert "refused: 3,4 adjacent, not flown here" in session.controls.readout
    assert "refused: 3,4 adjacent, not flown here" in m.GetButtonNames()  # on the page
    click(m, FAIL_BUTTON.format(k=1))  # 1 and 3 are opposing: caught
    fly_until(session, 4.0)
    assert session.lost == (1, 3) and session.active_case == (1, 3)
    assert not session.result().metrics["crashed"]


def test_sliders_fly_to_the_goal_and_reset_returns_to_the_start(session):
    m = session.meshcat
    slide(m, GOAL_SLIDERS[0], 2.0)
    slide(m, GOAL_SLIDERS[2], 3.5)
    fly_until(session, 0.5)
    assert session.controls.goal == pytest.approx((2.0, 11.0, 3.5))
    assert np.allclose(session.setpoint, session.start_position)  # sliders alone: no move
    slide(m, GOAL_SLIDERS[1], 1.0)
    click(m, "Fly to goal")
    fly_until(session, 8.0)
    assert np.allclose(session.setpoint, [2.0, 1.0, 3.5])
    assert np.linalg.norm(session._view.x[0:3] - [2.0, 1.0, 3.5]) < 0.3
    click(m, FAIL_BUTTON.format(k=2))
    fly_until(session, 9.0)
    click(m, "Reset")
    fly_until(session, 9.5)
    assert session.lost == () and session.detected == () and session.active_case == ()
    assert np.allclose(session.setpoint, session.start_position)
    assert np.linalg.norm(session._view.x[0:3] - session.start_position) < 0.05
    r = session.result()  # the flight since the reset
    assert r.resets == 1 and r.metrics["outcome"] == "hovering"
    assert r.t[0] == pytest.approx(9.0, abs=1e-9)
    assert [e.kind for e in r.events].count("reset") == 1


def _wait_for_the_planner(session, timeout=60.0):
    # The reply comes from the planner process (the first for a case includes
    # its FLY calibration, ~5 s); the flight goes on, about in real time here.
    t_wall = time.monotonic()
    while session.planning:
        assert time.monotonic() - t_wall < timeout, f"no plan within {timeout:g} s"
        session.step()
        time.sleep(0.04)


def test_plan_to_goal_flies_an_rrt_fly_plan_for_the_lost_rotor(session):
    m, cfg = session.meshcat, session.config
    fly_until(session, 0.5)
    click(m, FAIL_BUTTON.format(k=4))
    fly_until(session, 3.0)
    slide(m, GOAL_SLIDERS[0], 3.0)
    slide(m, GOAL_SLIDERS[1], 4.0)
    click(m, "Plan to goal")
    session.step()
    assert session.planning
    # A reset while planning: that plan is dropped when it comes.
    click(m, "Reset")
    _wait_for_the_planner(session)
    assert [e.kind for e in session.events if e.kind.startswith("plan")] == \
        ["plan_requested", "plan_discarded"]
    assert not m.HasPath("/rotorloss/plan/tree")
    # Lose rotor 4 again and plan: now the plan is flown.
    click(m, FAIL_BUTTON.format(k=4))
    fly_until(session, session.time + 2.0)
    click(m, "Plan to goal")
    session.step()
    _wait_for_the_planner(session)
    ready = [e for e in session.events if e.kind == "plan_ready"]
    assert len(ready) == 1, [e.to_dict() for e in session.events[-3:]]
    assert ready[0].rotors == [4]
    assert m.HasPath("/rotorloss/plan/tree") and m.HasPath("/rotorloss/plan/path")
    t_plan = session.time
    while not any(e.kind == "arrived" for e in session.events):
        assert session.time < t_plan + 60.0, "the plan was not flown within 60 s"
        session.step()
    # Arrived: within delta of the last waypoint, itself within the planner's
    # goal tolerance (at least delta) of the goal.
    x = session._view.x
    delta = ready[0].data["delta"]
    tol = max(cfg.planner.rrt.goal_tolerance, delta) + delta
    assert np.hypot(x[0] - 3.0, x[1] - 4.0) < tol
    assert abs(x[2] - session.world.altitude) < 0.3
    r = session.result()
    assert not r.metrics["crashed"] and r.metrics["final_case"] == [4]


def test_three_lost_rotors_land_and_reset_flies_again(session):
    m, cfg = session.meshcat, session.config
    # Staged as in the mission's hover-and-land example: 2, then 4 (opposing),
    # then 3, each after the vehicle has settled.  (A third loss within a
    # second of the second, mid-transition, drops the vehicle.)
    for k, t in ((2, 0.5), (4, 5.0), (3, 12.0)):
        fly_until(session, t)
        click(m, FAIL_BUTTON.format(k=k))
    fly_until(session, 13.0)
    assert session.lost == (2, 3, 4) and session.active_case == (2, 3, 4)
    click(m, "Plan to goal")  # no plan: position control is infeasible
    session.step()
    assert session.events[-1].kind == "plan_failed" and not session.planning
    assert "three rotors" in session.events[-1].message
    for name, v in zip(GOAL_SLIDERS, (1.0, 1.0, 0.0)):  # land where it hovers
        slide(m, name, v)
    click(m, "Fly to goal")  # ... but it lands: a goal on the ground is a landing
    while not any(e.kind == "ground_contact" for e in session.events):
        assert session.time < 80.0, "no touchdown within 80 s"
        session.step()
    touch = [e for e in session.events if e.kind == "ground_contact"][0]
    assert touch.data["landed"]
    assert touch.data["touchdown_speed_m_s"] <= cfg.planner.safe_touchdown_speed
    assert session.result().metrics["outcome"] == "landed"
    # On the ground the flight waits and the session clock runs on.
    t_ground, s_ground = session.time, session.session_time
    for _ in range(4):
        session.step()
    assert session.time == t_ground and session.session_time > s_ground
    click(m, "Reset")
    fly_until(session, t_ground + 1.0)
    assert session.lost == () and np.linalg.norm(
        session._view.x[0:3] - session.start_position) < 0.05
    assert session.result().metrics["outcome"] == "hovering"


# -- the command line -----------------------------------------------------------------
@pytest.mark.parametrize("argv, fragment", [
    (["--failed", "3,4", "--failure-time", "1"], "adjacent"),
    (["--failed", "3", "--failure-time", "1", "--failed", "4", "--failure-time", "2"],
     "adjacent"),
    (["--failed", "1,2,3", "--failure-time", "1", "--failed", "4", "--failure-time", "2"],
     "all four"),
    (["--failed", "3", "--failure-time", "5", "--duration", "4"], "before the end"),
    (["--failed", "3", "--failure-time", "2", "--failed", "1", "--failure-time", "1"],
     "increasing"),
    (["--failed", "3", "--failure-time", "-1"], "--failure-time -1"),
    (["--failed", "3", "--failure-time", "nan"], "--failure-time nan"),
    (["--failure-time", "2"], "needs --failed"),
    (["--failed", "3"], "--failure-time"),
    (["--failed", "5", "--failure-time", "1"], "1-4"),
    (["--duration", "0"], "--duration 0"),
    (["--port", "70000"], "--port 70000"),
    (["--port", "80"], "--port 80"),
    (["--host", "no such host!"], "--host"),
    (["--world", "/nonexistent/world.yaml"], "world file"),
])
def test_bad_input_is_one_line_exit_2_before_any_work(argv, fragment, capsys, monkeypatch):
    import rotorloss_drake.visualization.live as live

    def tripwire(*a, **k):
        raise AssertionError("work started before the bad input was rejected")
    monkeypatch.setattr(live, "LiveSession", tripwire)
    try:
        code = main(["live"] + argv)
    except SystemExit as e:  # argparse's own usage errors
        code = e.code
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err


def _live_cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "rotorloss_drake", "live", "--port", "0",
                             *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            **kw)


def test_scripted_failure_runs_in_real_time_and_recovers(tmp_path):
    """The issue's demo: ``rotorloss live --failed 3 --failure-time 2 --duration 6 --json``
    flies 6 s of wall time (+-20 %), loses rotor 3 at 2 s and recovers; with
    --html it saves the flight as the self-contained replay."""
    html = tmp_path / "live.html"
    t0 = time.monotonic()
    p = _live_cli("--failed", "3", "--failure-time", "2", "--duration", "6", "--json",
                  "--html", str(html))
    out, err = p.communicate(timeout=120)
    elapsed = time.monotonic() - t0
    assert p.returncode == 0, err
    r = json.loads(out)
    # The flight's own wall clock (from the clock's start to the end).
    assert 0.8 * 6.0 <= r["wall_time_s"] <= 1.2 * 6.0, r["wall_time_s"]
    assert 0.8 <= r["realtime_factor_achieved"] <= 1.2
    # The whole process is that plus its start-up (imports, 11 LQR designs):
    # it cannot be faster than real time.
    assert elapsed >= 0.8 * 6.0
    fail = [e for e in r["events"] if e["kind"] == "fail"]
    assert len(fail) == 1 and fail[0]["rotors"] == [3] and fail[0]["source"] == "script"
    assert fail[0]["time"] == pytest.approx(2.0, abs=1e-9)
    assert r["outcome"] == "recovered" and not r["crashed"]
    assert r["altitude_lost_m"] < ALTITUDE_LOSS_M and r["final_case"] == [3]
    assert "Meshcat: http://localhost:" in err
    assert r["html"] == str(html)
    text = html.read_text(encoding="utf-8")
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:2000]
    assert len(text) > 100_000  # the scene and 6 s of animation at 30 frames/s


def test_ctrl_c_exits_130_and_writes_nothing(tmp_path):
    html = tmp_path / "live.html"
    # A CI shell may start us with SIGINT ignored, which the child would
    # inherit: give it the default disposition.
    p = _live_cli("--json", "--html", str(html),
                  preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    line = p.stderr.readline()  # the URL: the session is starting
    assert "Meshcat:" in line
    time.sleep(3.0)  # into the flight
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 130, err
    assert out == "" and "interrupted" in err and len(err.strip().splitlines()) == 1
    assert os.listdir(tmp_path) == []
