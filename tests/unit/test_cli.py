"""The command line: JSON keys, one-line errors with exit status 2."""

import json
import subprocess
import sys

import pytest

from rotorloss_drake.cli import main


def _run(args, capsys):
    rc = main(args)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_equilibrium_json_keys(capsys):
    rc, out, _ = _run(["equilibrium", "--failed", "4", "--lambda", "0.82", "--json"], capsys)
    assert rc == 0
    r = json.loads(out)
    for k in ("failed", "lambda", "n", "omega_body", "rotor_speeds", "omega_norm", "stable",
              "controllable_rank"):
        assert k in r
    assert r["failed"] == [4] and r["controllable_rank"] == 5
    assert abs(r["omega_norm"] - 18.60) < 0.19


def test_equilibrium_sweep_json(capsys, tmp_path):
    rc, out, _ = _run(["equilibrium", "--failed", "4", "--sweep", "--json", "--plot",
                       str(tmp_path)], capsys)
    r = json.loads(out)
    assert rc == 0 and abs(r["lambda_min"] - 0.82) < 0.005
    assert all({"lambda", "omega_norm"} <= set(s) for s in r["sweep"])
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fig09_reduced_attitude.png", "fig10_body_rates.png", "fig11_rotor_speeds.png"]


@pytest.mark.parametrize("args, fragment", [
    (["equilibrium", "--failed", "5"], "out of range"),
    (["equilibrium", "--failed", "2,2"], "repeats"),
    (["equilibrium", "--failed", "1,2,3,4"], "all four"),
    (["equilibrium", "--lambda", "-1"], "must be a finite number > 0"),
    (["equilibrium", "--lambda", "0"], "must be a finite number > 0"),
    (["plan", "--failed", "1,2"], "adjacent"),
    (["simulate", "--failure-time", "1"], "needs --failed"),
    (["simulate", "--goal", "0", "0", "-1"], "z > 0"),
])
def test_bad_input_is_one_line_exit_2(capsys, args, fragment):
    try:
        rc, out, err = _run(args, capsys)
    except SystemExit as e:  # rejected by the argument parser
        rc, (out, err) = e.code, capsys.readouterr()
    assert rc == 2 and out == ""
    assert fragment in err and err.count("\n") == 1, err


def test_unknown_config_key_names_it(capsys, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("vehicle:\n  mas: 0.6\n")
    rc, _, err = _run(["equilibrium", "--config", str(cfg)], capsys)
    assert rc == 2 and "vehicle.mas" in err and "mass" in err


def test_config_overrides_a_parameter(capsys, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("vehicle:\n  mass: 0.6\n")
    rc, out, _ = _run(["equilibrium", "--failed", "2,4", "--json", "--config", str(cfg)], capsys)
    r = json.loads(out)
    # Heavier vehicle: the hover rotor speeds scale with sqrt(m).
    assert rc == 0 and abs(r["rotor_speeds"][0] - 618.55 * (0.6 / 0.5) ** 0.5) < 1.0


def test_simulate_json_keys(capsys, tmp_path):
    rc, out, _ = _run(["simulate", "--failed", "2,4", "--goal", "0", "-1", "3", "--duration",
                       "6", "--json", "--plot", str(tmp_path)], capsys)
    r = json.loads(out)
    assert rc == 0
    for k in ("final_position", "position_error", "settling_time", "min_altitude", "crashed",
              "max_rotor_saturation", "reduced_attitude_error"):
        assert k in r
    assert r["position_error"] < 0.1 and r["crashed"] is False
    assert (tmp_path / "fig19_position.png").stat().st_size > 10_000


def test_console_script_help():
    out = subprocess.run([sys.executable, "-m", "rotorloss_drake", "--help"],
                         capture_output=True, text=True, check=True).stdout
    for cmd in ("equilibrium", "openloop", "simulate", "diagrams"):
        assert cmd in out


def test_simulate_writes_an_html_replay(capsys, tmp_path):
    html = tmp_path / "replay.html"
    rc = main(["simulate", "--failed", "2,4", "--duration", "2", "--json", "--html", str(html)])
    r = json.loads(capsys.readouterr().out)
    assert rc == 0 and r["html"] == str(html)
    text = html.read_text()
    # Meshcat's static export: self-contained (no script fetched from a network).
    assert len(text) > 100_000 and "<script" in text and 'src="http' not in text


def test_config_reaches_controller_and_planner(capsys, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("controller:\n  detection_delay: -1\n")
    rc, _, err = _run(["simulate", "--config", str(cfg)], capsys)
    assert rc == 2 and "controller.detection_delay" in err
    cfg.write_text("planner:\n  stepp: 0.5\n")
    rc, _, err = _run(["plan", "--config", str(cfg)], capsys)
    assert rc == 2 and "planner.stepp" in err and "step" in err


def test_simulate_meshcat_flies_live_or_says_it_replays(capsys):
    import json

    from rotorloss_drake.cli import main
    base = ["simulate", "--failed", "4", "--failure-time", "0.2", "--duration", "0.6",
            "--meshcat", "--wait", "0", "--json"]
    # 2 s at real time: a late step on a loaded machine (the suite runs a
    # worker per core) costs little of the achieved rate.
    assert main(base + ["--rate", "1", "--duration", "2"]) == 0
    cap = capsys.readouterr()
    r = json.loads(cap.out)
    # The browser watched the simulation itself, paced at real time.
    assert r["meshcat_mode"] == "live" and r["meshcat_url"].startswith("http://localhost")
    assert 0.9 <= r["realtime_factor_achieved"] <= 1.1
    assert "replaying" not in cap.err
    # 100 x real time (the limit of --rate) is beyond this loop (about x25):
    # it says so and replays.
    assert main(base + ["--rate", "100"]) == 0
    cap = capsys.readouterr()
    r = json.loads(cap.out)
    assert r["meshcat_mode"] == "replay" and "replaying the computed flight" in cap.err


def test_noise_flags_fly_on_the_sensors_and_bad_ones_are_one_line(capsys, tmp_path):
    import json

    from rotorloss_drake.cli import main
    base = ["simulate", "--failed", "4", "--duration", "1", "--json"]
    assert main(base) == 0
    clean = json.loads(capsys.readouterr().out)
    assert main(base + ["--noise", "default", "--noise-seed", "5"]) == 0
    noisy = json.loads(capsys.readouterr().out)
    assert noisy["position_error"] != clean["position_error"]  # the noise reached the loop
    assert main(base + ["--noise", "default", "--noise-seed", "5"]) == 0
    assert json.loads(capsys.readouterr().out) == noisy  # a seed reproduces the flight
    f = tmp_path / "n.yaml"
    f.write_text("position_noise_std: 0.002\nseed: 2\n")
    assert main(base + ["--noise", str(f)]) == 0
    capsys.readouterr()
    for bad, fragment in ((["--noise-seed", "1"], "without noise"),
                          (["--noise", str(tmp_path / "x.yaml")], "does not exist"),
                          (["--noise", "default", "--noise-seed", "-1"], "sensors.seed")):
        assert main(base + bad) == 2
        err = capsys.readouterr().err
        assert fragment in err and err.count("\n") == 1
    f.write_text("gyro: 1\n")
    assert main(base + ["--noise", str(f)]) == 2
    assert "unknown key 'gyro'" in capsys.readouterr().err
