"""The input contract (docs/input_contract.md), tried as a hostile user would.

A table of bad inputs - every subcommand, config files, world files, numbers
and output paths - goes through the real entry point ``rotorloss_drake.cli.main``.
Each must give exit status 2, exactly one line on stderr naming what to fix,
no traceback, nothing on stdout and no new file, and must be rejected before
any simulation or planning starts: the library's entry points are replaced by
a tripwire for these cases, so a check that only fires during the work fails
here.  Then: strict JSON on valid input, Meshcat on the loopback interface by
default, and Ctrl-C on a running mission (exit 130, one line, no files).
"""

import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from rotorloss_drake.cli import main, to_json

BIG = "vehicle:\n  mass: 0.5\n" + "#" * 1_100_000 + "\n"
BOMB = ("a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
        "b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
        "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\n"
        "d: [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n")
WORLD = "pillars: [[5, 5, 1]]\n"


def cfg(text):
    return {"c.yaml": text}


def world(text):
    return {"w.yaml": text}


# (id, argv, files to create first, a fragment the one stderr line must contain)
CASES = [
    # -- config files: the file itself --------------------------------------
    ("config-dir", ["equilibrium", "--config", "adir"], {}, "is a directory"),
    ("config-missing", ["simulate", "--config", "nope.yaml"], {}, "does not exist"),
    ("config-unreadable", ["equilibrium", "--config", "/proc/self/mem"], {}, "cannot be read"),
    ("config-binary", ["plan", "--config", "c.yaml"],
     {"c.yaml": b"\x89PNG\r\n\x1a\n\xff\xfe\x00binary"}, "not UTF-8"),
    ("config-nul", ["equilibrium", "--config", "c.yaml"], cfg("vehicle:\x00 1\n"), "NUL"),
    ("config-control-char", ["equilibrium", "--config", "c.yaml"], cfg("a: \x07\n"),
     "control character"),
    ("config-too-big", ["equilibrium", "--config", "c.yaml"], cfg(BIG), "limit"),
    ("config-alias-bomb", ["equilibrium", "--config", "c.yaml"], cfg(BOMB), "aliases"),
    ("config-anchor", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle: &v\n  mass: 0.6\n"), "anchors"),
    ("config-merge-key", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  <<: {mass: 0.6}\n"), "merge keys"),
    ("config-duplicate-key", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  mass: 0.6\n  mass: 0.7\n"), "duplicate key 'mass'"),
    ("config-syntax", ["equilibrium", "--config", "c.yaml"], cfg("vehicle: [1\n"),
     "not valid YAML"),
    ("config-two-documents", ["equilibrium", "--config", "c.yaml"], cfg("a: 1\n---\nb: 2\n"),
     "not valid YAML"),
    ("config-deep", ["equilibrium", "--config", "c.yaml"], cfg("[" * 50_000), "nested"),
    ("config-list", ["equilibrium", "--config", "c.yaml"], cfg("[1, 2]\n"), "mapping"),
    ("config-vehicle-null", ["equilibrium", "--config", "c.yaml"], cfg("vehicle: null\n"),
     "vehicle must be a mapping"),
    ("config-group-null", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  one: null\n"), "controller.one must be a mapping"),
    ("config-unknown-key", ["equilibrium", "--config", "c.yaml"], cfg("vehicle:\n  mas: 1\n"),
     "vehicle.mas"),
    ("config-unknown-group", ["equilibrium", "--config", "c.yaml"], cfg("vehicles: {}\n"),
     "unknown key 'vehicles'"),
    # -- config values: types, NaN, infinity, ranges ------------------------------
    ("vehicle-mass-text", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  mass: heavy\n"), "vehicle.mass = 'heavy': must be a number"),
    ("vehicle-long-value", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  mass: '" + "x" * 5000 + "'\n"), "vehicle.mass"),
    ("vehicle-mass-huge-int", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  mass: " + "9" * 400 + "\n"), "vehicle.mass"),
    ("vehicle-mass-negative", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  mass: -1\n"), "vehicle.mass"),
    ("vehicle-b-drag-nan", ["simulate", "--config", "c.yaml"],
     cfg("vehicle:\n  b_drag: [.nan, 0.1, 0.1]\n"), "vehicle.b_drag[0] = nan"),
    ("vehicle-b-drag-scalar", ["simulate", "--config", "c.yaml"],
     cfg("vehicle:\n  b_drag: 5\n"), "vehicle.b_drag"),
    ("vehicle-azimuth-nan", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  rotor_azimuth_deg: [0, 90, .nan, 270]\n"), "rotor_azimuth_deg[2]"),
    ("vehicle-azimuth-same", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  rotor_azimuth_deg: [0, 0, 0, 0]\n"), "different azimuths"),
    ("vehicle-spin", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  rotor_spin: [1, 1, 1, 2]\n"), "rotor_spin"),
    ("vehicle-below-hover", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  max_rotor_speed: 400\n"), "hover speed"),
    ("vehicle-k-inf", ["equilibrium", "--config", "c.yaml"],
     cfg("vehicle:\n  k_thrust: .inf\n"), "vehicle.k_thrust"),
    ("position-gain-nan", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  position:\n    kp_xy: .nan\n"), "controller.position.kp_xy"),
    ("position-gain-negative", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  position:\n    kd_z: -1\n"), "controller.position.kd_z"),
    ("detection-delay-nan", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  detection_delay: .nan\n"), "controller.detection_delay"),
    ("lqr-horizon-inf", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  lqr_horizon: .inf\n"), "controller.lqr_horizon"),
    ("transition-samples-0", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  transition:\n    samples: 0\n"), "controller.transition.samples"),
    ("lqr-weights-length", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  one:\n    R: [1]\n"), "controller.one.R"),
    ("linearization", ["simulate", "--config", "c.yaml"],
     cfg("controller:\n  linearization: exact\n"), "controller.linearization"),
    ("planner-max-time-inf", ["plan", "--config", "c.yaml"],
     cfg("planner:\n  rrt:\n    max_time: .inf\n"), "planner.rrt.max_time"),
    ("planner-iterations-huge", ["plan", "--config", "c.yaml"],
     cfg("planner:\n  rrt:\n    max_iterations: 100000000\n"), "planner.rrt.max_iterations"),
    ("planner-iterations-float", ["mission", "--config", "c.yaml"],
     cfg("planner:\n  rrt:\n    max_iterations: 1e8\n"), "must be an integer"),
    ("planner-settle-negative", ["plan", "--config", "c.yaml"],
     cfg("planner:\n  settle_margin: -0.5\n"), "planner.settle_margin"),
    ("planner-bool", ["plan", "--config", "c.yaml"], cfg("planner:\n  use_library: 3\n"),
     "planner.use_library"),
    ("planner-goal-bias", ["plan", "--config", "c.yaml"],
     cfg("planner:\n  rrt:\n    goal_bias: 1.5\n"), "planner.rrt.goal_bias"),
    ("planner-flat-rrt-key", ["plan", "--config", "c.yaml"], cfg("planner:\n  max_time: 5\n"),
     "unknown key 'planner.max_time'"),
    # -- world files ------------------------------------------------------------------
    ("world-dir", ["plan", "--world", "adir"], {}, "is a directory"),
    ("world-missing", ["mission", "--world", "nope.yaml"], {}, "does not exist"),
    ("world-empty", ["plan", "--world", "w.yaml"], world(""), "empty"),
    ("world-no-pillars", ["plan", "--world", "w.yaml"], world("start: [1, 1]\n"), "pillars"),
    ("world-unknown-key", ["plan", "--world", "w.yaml"], world("pilars: []\n"), "unknown key"),
    ("world-bounds-text", ["plan", "--world", "w.yaml"],
     world("bounds: [0, 12, 0, 12, 0, six]\npillars: []\n"), "bounds[5] = 'six'"),
    ("world-bounds-null", ["plan", "--world", "w.yaml"], world("bounds: null\npillars: []\n"),
     "bounds = null"),
    ("world-bounds-order", ["plan", "--world", "w.yaml"],
     world("bounds: [12, 0, 0, 12, 0, 6]\npillars: []\n"), "min < max"),
    ("world-start-scalar", ["plan", "--world", "w.yaml"], world("start: 5\npillars: []\n"),
     "start = 5"),
    ("world-pillar-text", ["plan", "--world", "w.yaml"], world("pillars: [[5, 5, '1']]\n"),
     "pillars[0][2]"),
    ("world-huge-int", ["plan", "--world", "w.yaml"],
     world("pillars: [[" + "9" * 400 + ", 1, 1]]\n"), "pillars[0]"),
    ("world-pillar-short", ["plan", "--world", "w.yaml"], world("pillars: [[1, 2]]\n"),
     "malformed"),
    ("world-pillar-radius", ["plan", "--world", "w.yaml"], world("pillars: [[5, 5, -1]]\n"),
     "pillars[0]"),
    ("world-altitude-nan", ["plan", "--world", "w.yaml"],
     world("pillars: []\naltitude: .nan\n"), "altitude"),
    ("world-start-in-pillar", ["plan", "--world", "w.yaml"],
     world("pillars: [[5, 5, 1]]\nstart: [5, 5]\n"), "inside pillar"),
    ("world-route-scalar", ["mission", "--world", "w.yaml"], world("pillars: []\nroute: 5\n"),
     "route = 5"),
    ("world-route-nan", ["mission", "--world", "w.yaml"],
     world("pillars: []\nroute: [[1, 1], [.nan, 3]]\n"), "route[1]"),
    ("world-route-outside", ["mission", "--world", "w.yaml"],
     world("pillars: []\nroute: [[1, 1], [30, 3]]\n"), "outside the workspace"),
    ("world-inspection-empty", ["mission", "--world", "w.yaml"],
     world("pillars: []\ninspection: []\n"), "inspection = []"),
    ("world-inspection-in-pillar", ["mission", "--world", "w.yaml"],
     world("pillars: [[5, 5, 1]]\ninspection: [[3, 3], [5, 5]]\n"), "inspection[1]"),
    ("world-inspection-outside", ["mission", "--world", "w.yaml"],
     world("pillars: []\ninspection: [[30, 3]]\n"), "outside the workspace"),
    ("world-station-in-rack", ["mission", "--world", "w.yaml"],
     world("boxes: [{center: [6, 6], size: [2, 2]}]\nstation: [6, 6]\n"), "station"),
    ("world-station-short", ["mission", "--world", "w.yaml"],
     world("pillars: []\nstation: [1]\n"), "station"),
    ("world-box-negative", ["mission", "--world", "w.yaml"],
     world("boxes: [{center: [6, 6], size: [-2, 2]}]\n"), "boxes[0]"),
    ("world-mover-radius-and-size", ["mission", "--world", "w.yaml"],
     world("pillars: []\nmoving_obstacles: [{radius: 0.4, size: [1, 1], speed: 1, "
           "waypoints: [[5, 5]]}]\n"), "not both"),
    ("world-mover-size-negative", ["mission", "--world", "w.yaml"],
     world("pillars: []\nmoving_obstacles: [{size: [1, -1], speed: 1, "
           "waypoints: [[5, 5]]}]\n"), "size"),
    ("world-unknown-name", ["mission", "--world", "warehose"], {}, "packaged world"),
    ("route-file-empty", ["mission", "--route", "r.yaml"], {"r.yaml": "[]\n"},
     "non-empty list"),
    ("route-file-point-in-pillar", ["mission", "--route", "r.yaml"],
     {"r.yaml": "[[1, 3], [5.6, 4.4]]\n"}, "inspection[1]"),
    ("on-loss-station-without-one", ["mission", "--on-loss", "station"], {}, "no station"),
    ("on-loss-unknown", ["mission", "--on-loss", "home"], {}, "--on-loss"),
    ("world-alias", ["plan", "--world", "w.yaml"],
     world("p: &p [5, 5, 1]\npillars: [*p]\n"), "aliases"),
    # -- numbers on the command line ------------------------------------------------
    ("duration-huge", ["simulate", "--duration", "1e9"], {}, "--duration"),
    ("duration-nan", ["simulate", "--duration", "nan"], {}, "--duration"),
    ("duration-zero", ["simulate", "--duration", "0"], {}, "--duration"),
    ("sim-failure-time-inf", ["simulate", "--failed", "4", "--failure-time", "inf"], {},
     "--failure-time"),
    ("sim-failure-after-end", ["simulate", "--failed", "4", "--failure-time", "5",
                               "--duration", "3"], {}, "duration"),
    ("sim-failure-time-alone", ["simulate", "--failure-time", "1"], {}, "needs --failed"),
    ("sim-goal-nan", ["simulate", "--goal", "0", "0", "nan"], {}, "--goal"),
    ("sim-goal-far", ["simulate", "--goal", "1e300", "0", "3"], {}, "--goal"),
    ("sim-start-underground", ["simulate", "--start", "0", "0", "-1"], {}, "z > 0"),
    ("wait-nan", ["simulate", "--meshcat", "--wait", "nan"], {}, "--wait"),
    ("rate-zero", ["simulate", "--rate", "0"], {}, "--rate"),
    ("rate-inf", ["mission", "--rate", "inf"], {}, "--rate"),
    ("sim-rotor-5", ["simulate", "--failed", "5"], {}, "out of range"),
    ("mission-adjacent", ["mission", "--failed", "3,4"], {}, "adjacent"),
    ("lambda-huge", ["equilibrium", "--lambda", "1e308"], {}, "--lambda"),
    ("lambda-nan", ["equilibrium", "--lambda", "nan"], {}, "--lambda"),
    ("lambda-negative", ["equilibrium", "--lambda", "-1"], {}, "--lambda"),
    ("lambda-unused", ["equilibrium", "--failed", "2,4", "--lambda", "0.5"], {}, "not used"),
    ("eq-failed-empty", ["equilibrium", "--failed", ""], {}, "--failed"),
    ("eq-sweep-no-lambda", ["equilibrium", "--failed", "2,4", "--sweep"], {}, "--sweep"),
    ("eq-plot-without-sweep", ["equilibrium", "--plot", "out"], {}, "--plot needs --sweep"),
    ("plan-seed-negative", ["plan", "--seed", "-1"], {}, "--seed"),
    ("plan-seed-huge", ["plan", "--seed", "9" * 30], {}, "--seed"),
    ("plan-seed-float", ["plan", "--seed", "1.5"], {}, "--seed"),
    ("plan-start-nan", ["plan", "--start", "nan", "1"], {}, "--start"),
    ("plan-goal-outside", ["plan", "--goal", "13", "1"], {}, "outside the workspace"),
    ("plan-three-lost", ["plan", "--failed", "2,3,4"], {}, "infeasible"),
    ("plan-rotor-text", ["plan", "--failed", "four"], {}, "not an integer"),
    ("mission-failed-empty", ["mission", "--failed", ""], {}, "--failed"),
    ("mission-failure-time-huge", ["mission", "--failure-time", "1e6"], {}, "--failure-time"),
    ("mission-failure-time-nan", ["mission", "--failure-time", "nan"], {}, "--failure-time"),
    ("mission-times-count", ["mission", "--failed", "4", "--failed", "2",
                             "--failure-time", "1"], {}, "one time per failure"),
    ("mission-staged-order", ["mission", "--failed", "4", "--failure-time", "9",
                              "--failed", "2", "--failure-time", "3"], {}, "increasing"),
    ("mission-staged-again", ["mission", "--failed", "4", "--failure-time", "3",
                              "--failed", "4", "--failure-time", "9"], {}, "already failed"),
    ("mission-all-four", ["mission", "--failed", "1,2", "--failure-time", "3",
                          "--failed", "3,4", "--failure-time", "9"], {}, "all four"),
    ("mission-seed-negative", ["mission", "--seed", "-1"], {}, "--seed"),
    ("figures-seed-negative", ["figures", "--seed", "-1", "--out", "figs"], {}, "--seed"),
    # -- output paths ---------------------------------------------------------------------
    ("sim-plot-proc", ["simulate", "--duration", "1", "--plot", "/proc/x"], {}, "cannot write"),
    ("sim-plot-file", ["simulate", "--plot", "afile"], {}, "not a directory"),
    ("sim-html-dir", ["simulate", "--html", "adir"], {}, "is a directory"),
    ("sim-html-then-bad-plot", ["simulate", "--html", "r.html", "--plot", "/proc/x"], {},
     "--plot /proc/x"),
    ("sim-same-output", ["simulate", "--plot", "same", "--html", "same"], {}, "same path"),
    ("figures-out-proc", ["figures", "--out", "/proc/x"], {}, "cannot write"),
    ("figures-out-file", ["figures", "--out", "afile"], {}, "not a directory"),
    ("openloop-out-file", ["openloop", "--case", "rotor4", "--out", "afile"], {},
     "not a directory"),
    ("openloop-out-device", ["openloop", "--case", "rotor4", "--out", "/dev/null"], {},
     "not a directory"),
    ("diagrams-out-file", ["diagrams", "--out", "afile"], {}, "not a directory"),
    ("eq-plot-file", ["equilibrium", "--sweep", "--plot", "afile"], {}, "not a directory"),
    ("plan-plot-dir", ["plan", "--plot", "adir"], {}, "is a directory"),
    ("plan-plot-suffix", ["plan", "--plot", "tree.txt"], {}, "image type"),
    ("plan-plot-device", ["plan", "--plot", "/dev/null"], {}, "not a regular file"),
    ("plan-plot-empty", ["plan", "--plot", ""], {}, "give a file name"),
    ("plan-plot-real-name", ["plan", "--plot", "fig20", "--html", "fig20.png"], {},
     "same path"),
    ("mission-html-under-file", ["mission", "--html", "afile/m.html"], {}, "not a directory"),
    ("mission-plot-proc", ["mission", "--plot", "/proc/m.png"], {}, "cannot write"),
    # -- Meshcat -------------------------------------------------------------------------
    ("host-without-meshcat", ["plan", "--host", "0.0.0.0"], {}, "--host"),
    ("host-garbage", ["simulate", "--meshcat", "--host", "a b"], {}, "--host"),
    ("host-not-ours", ["simulate", "--meshcat", "--host", "192.0.2.1"], {}, "could not listen"),
    # -- usage -----------------------------------------------------------------------
    ("no-command", [], {}, "required"),
    ("unknown-command", ["fly"], {}, "invalid choice"),
    ("unknown-option", ["simulate", "--bogus"], {}, "unrecognized"),
    ("openloop-bad-case", ["openloop", "--case", "rotor5", "--out", "o"], {}, "invalid choice"),
    ("cache-bad-action", ["cache", "flush"], {}, "invalid choice"),
    ("no-cache-not-here", ["equilibrium", "--no-cache"], {}, "unrecognized"),
]


def _tree(root):
    """Every path under ``root`` (hidden ones too), with sizes."""
    out = {}
    for d, dirs, files in os.walk(root):
        for n in dirs + files:
            p = os.path.join(d, n)
            out[os.path.relpath(p, root)] = os.path.getsize(p) if n in files else None
    return out


@pytest.fixture
def no_work(monkeypatch):
    """Replace every entry point of real work by a tripwire."""
    import rotorloss_drake.diagrams
    import rotorloss_drake.equilibrium
    import rotorloss_drake.mission
    import rotorloss_drake.openloop
    import rotorloss_drake.planning.planner
    import rotorloss_drake.simulate
    import rotorloss_drake.studies.paper_figures

    def tripwire(*a, **k):
        raise AssertionError("work started before the bad input was rejected")

    for mod, names in ((rotorloss_drake.simulate, ["simulate_flight"]),
                       (rotorloss_drake.planning.planner, ["plan_case"]),
                       (rotorloss_drake.mission, ["run_mission"]),
                       (rotorloss_drake.studies.paper_figures, ["generate_all"]),
                       (rotorloss_drake.openloop, ["simulate_case"]),
                       (rotorloss_drake.diagrams, ["write_diagrams"]),
                       (rotorloss_drake.equilibrium, ["solve_equilibrium", "sweep_lambda",
                                                      "minimum_rate_equilibrium"])):
        for n in names:
            monkeypatch.setattr(mod, n, tripwire)


def _main(argv):
    try:
        return main(argv)
    except SystemExit as e:  # argparse usage errors
        return e.code


def test_the_table_has_at_least_60_kinds():
    assert len(CASES) >= 60 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("argv, files, fragment", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_bad_input_is_one_clear_line(argv, files, fragment, tmp_path, monkeypatch, capsys,
                                     no_work):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")
    for name, content in files.items():
        p = tmp_path / name
        p.write_bytes(content) if isinstance(content, bytes) else p.write_text(content)
    before = _tree(tmp_path)
    t0 = time.monotonic()
    rc = _main(argv)
    elapsed = time.monotonic() - t0
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err and "warning" not in err.lower()
    assert fragment in err, err
    assert len(err) < 700, err  # values quoted in errors are shortened
    assert _tree(tmp_path) == before  # no new (or partial) file, nothing changed
    assert elapsed < 5.0  # rejected at once


def test_an_empty_config_file_means_the_defaults(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for text in ("", "# only a comment\n", "---\n", "{}\n"):
        (tmp_path / "c.yaml").write_text(text)
        rc = main(["equilibrium", "--failed", "2,4", "--json", "--config", "c.yaml"])
        assert rc == 0 and json.loads(capsys.readouterr().out)["failed"] == [2, 4]


def _strict(text):
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    return json.loads(text, parse_constant=refuse)


def test_json_output_is_strict_on_valid_input(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["equilibrium", "--failed", "4", "--sweep", "--json"]) == 0
    r = _strict(capsys.readouterr().out)
    assert abs(r["lambda_min"] - 0.82) < 0.005
    # simulate reports never-settled times and the like: all strict
    assert main(["simulate", "--failed", "2,4", "--duration", "1", "--json"]) == 0
    r = _strict(capsys.readouterr().out)
    assert r["failed"] == [2, 4]


def test_non_finite_values_become_null_with_a_reason():
    import numpy as np
    text = to_json({"a": math.inf, "b": [1.0, float("nan")], "c": np.float64(-np.inf),
                    "d": np.array([1.0, np.inf]), "e": 2.5})
    r = _strict(text)
    assert r["a"] is None and r["b"] == [1.0, None] and r["c"] is None
    assert r["d"] == [1.0, None] and r["e"] == 2.5
    assert r["non_finite"] == {"a": "inf", "b[1]": "nan", "c": "-inf", "d[1]": "inf"}


@pytest.mark.slow  # a whole mission, ~20-30 s
def test_mission_without_pillars_gives_strict_json(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.yaml").write_text("pillars: []\n")
    assert main(["mission", "--world", "w.yaml", "--failure-time", "3", "--json"]) == 0
    r = _strict(capsys.readouterr().out)
    assert r["min_clearance_m"] is None and "no pillars" in r["min_clearance_note"]


def test_plot_without_suffix_reports_the_file_it_writes(tmp_path):
    from rotorloss_drake.cli.outputs import Outputs
    with Outputs() as o:
        t = o.file("--plot", str(tmp_path / "fig20"), image=True)
        assert t.final == str(tmp_path / "fig20.png")
        with open(o.stage(t), "w") as f:
            f.write("png")
        assert os.listdir(tmp_path) == [os.path.basename(t.stage_dir)]  # staged, hidden
        o.commit()
    assert sorted(os.listdir(tmp_path)) == ["fig20.png"]


def _listening(port):
    """Local addresses (hex, as in /proc/net/tcp*) listening on ``port``."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(table):
            continue
        with open(table) as f:
            for line in f.readlines()[1:]:
                cols = line.split()
                addr, hexport = cols[1].split(":")
                if cols[3] == "0A" and int(hexport, 16) == port:
                    found.append(addr)
    return found


LOOPBACK = {"0100007F", "00000000000000000000000001000000"}  # 127.0.0.1, ::1


@pytest.mark.skipif(not os.path.exists("/proc/net/tcp"), reason="needs Linux /proc/net")
def test_meshcat_listens_on_loopback_only_by_default(monkeypatch):
    from rotorloss_drake.cli import viz
    meshcat = viz.create_meshcat()  # what --meshcat uses with no --host
    addrs = _listening(meshcat.port())
    assert addrs and set(addrs) <= LOOPBACK, addrs
    replay = viz.create_meshcat("localhost", 0)  # what --html uses
    addrs = _listening(replay.port())
    assert addrs and set(addrs) <= LOOPBACK, addrs
    # The check can fail: a server on every interface is seen as such.
    everywhere = viz.create_meshcat("*", 0)
    addrs = _listening(everywhere.port())
    assert addrs and not set(addrs) <= LOOPBACK, addrs
    del everywhere
    # And the command line asks for localhost unless --host is given.
    hosts = []
    monkeypatch.setattr(viz, "create_meshcat", lambda host="localhost", port=None:
                        hosts.append(host) or meshcat)
    from rotorloss_drake.cli import build_parser
    args = build_parser().parse_args(["simulate", "--meshcat"])

    class NoOutputs:
        pass
    from rotorloss_drake.cli.checks import Resolved
    r = Resolved()
    viz.check_viz_arguments(args, NoOutputs(), r)
    assert hosts == ["localhost"] and r.meshcat_server is meshcat and r.html_target is None


def test_host_prints_one_warning(monkeypatch, capsys):
    from rotorloss_drake.cli import build_parser, viz

    class FakeMeshcat:
        def port(self):
            return 7123

        def web_url(self):
            return "http://0.0.0.0:7123"
    monkeypatch.setattr(viz, "create_meshcat", lambda host="localhost", port=None: FakeMeshcat())
    from rotorloss_drake.cli.checks import Resolved
    args = build_parser().parse_args(["simulate", "--meshcat", "--host", "0.0.0.0"])
    viz.check_viz_arguments(args, None, Resolved())
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "warning" in err[0] and "no authentication" in err[0]
    args = build_parser().parse_args(["simulate", "--meshcat"])
    viz.check_viz_arguments(args, None, Resolved())
    assert "warning" not in capsys.readouterr().err


def test_sigint_during_a_mission_exits_130_and_leaves_nothing(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "rotorloss_drake", "mission", "--failed", "4",
                          "--failure-time", "15", "--html", "OUT.html", "--plot", "OUT.png",
                          "--json"], cwd=tmp_path, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True,
                         # A CI shell may start us with SIGINT ignored, which the
                         # child would inherit: give it the default back, as a
                         # terminal would.
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(5.0)  # imports and checks take ~1 s; the mission ~25 s
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert out == "" and err.count("\n") == 1 and "interrupted" in err, err
    assert "Traceback" not in err
    assert os.listdir(tmp_path) == []  # no partial HTML, PNG or staging directory
