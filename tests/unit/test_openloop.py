"""Open-loop studies (paper section V.B, Figs. 2-8): the paper's qualitative findings.

Every threshold below is stated with the value measured on the default vehicle
(pydrake 1.51, integrator accuracy 1e-6) so the margin is visible.
"""

import json
import math

import numpy as np
import pytest

from rotorloss_drake import dynamics
from rotorloss_drake.cli import main
from rotorloss_drake.config import Config
from rotorloss_drake.openloop import (
    CASES,
    CSV_COLUMNS,
    profile_speeds,
    simulate_case,
)
from rotorloss_drake.params import ProfileParams

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def runs():
    """All five cases, simulated once for the module (~1 s in total)."""
    return {case: simulate_case(case, Config()) for case in CASES}


def _at(result, t):
    """Index of the sample nearest to time t [s]."""
    return int(np.argmin(np.abs(result.times - t)))


def _rates(result, i):
    return result.states[i, dynamics.RATES]


# ---- the input profile (Fig. 2) --------------------------------------------

def test_profile_moments_act_on_one_axis_per_interval():
    vp = Config().vehicle
    Oh = vp.hover_rotor_speed()
    p = ProfileParams()
    for t in np.arange(0.0, p.duration(), 0.01):
        O2 = profile_speeds(t, Oh, p) ** 2
        roll, pitch = O2[1] - O2[3], O2[2] - O2[0]
        yaw = O2[0] + O2[2] - O2[1] - O2[3]
        k = int(t // p.interval)
        # Roll and pitch are bitwise zero outside their intervals (same float
        # expression on both sides).  Yaw is zero outside interval 4 only to
        # first order: +-a on a pair leaves -+2 a^2 sin^2 in the yaw sum of
        # O^2, a / (2 Oh) = 1.7 % of the roll/pitch term 4 Oh a sin.
        assert k == 1 or roll == 0.0
        assert k == 2 or pitch == 0.0
        if k == 0:
            assert yaw == 0.0
        elif k in (1, 2):
            a = max(p.roll_amplitude, p.pitch_amplitude)
            assert abs(yaw) <= 2 * a**2 * (1 + 1e-9)
        if k >= 1:
            # Thrust near hover in intervals 2-4: sum O^2 = 4 Oh^2 + 2 or 4 a^2 sin^2,
            # at most +5.3 % with the 100 rad/s yaw amplitude.
            assert abs(O2.sum() / (4 * Oh**2) - 1.0) < 0.06
    assert np.all(profile_speeds(p.duration(), Oh, p) == Oh)


def test_profile_interval1_climbs_without_rotating(runs):
    r = runs["profile"]
    first = r.times < 0.5
    # Equal rotor speeds give bitwise-zero moments: measured exactly 0 rad.
    assert np.max(np.abs(r.euler[first])) < 1e-6
    assert np.max(np.abs(r.states[first][:, dynamics.RATES])) < 1e-6
    # Altitude rises: measured +0.094 m over interval 1, never moving down.
    z = r.states[:, 2]
    assert z[_at(r, 0.5)] - z[0] > 0.05
    assert np.min(r.states[first, 5]) >= -1e-9


def test_profile_interval2_rolls_to_about_20_deg_pitch_stays_small(runs):
    r = runs["profile"]
    second = (r.times >= 0.5) & (r.times <= 1.0)
    roll = r.euler[second, 0]
    # Roll grows (never decreases; measured min step +1.8e-7 rad) and settles
    # near the paper's 20 deg: measured 20.35 deg at t = 1 s.
    assert np.all(np.diff(roll) >= 0.0)
    assert 15 * DEG < r.euler[_at(r, 1.0), 0] < 25 * DEG
    # Pitch stays small: measured max 0.0037 deg.  Its source is not gyroscopic
    # (O2 + O4 = 2 Oh keeps the net rotor speed 0) but the second-order yaw
    # moment -2 d a^2 sin^2 seen through theta_dot = q cos(phi) - r sin(phi).
    assert np.max(np.abs(r.euler[second, 1])) < 0.1 * DEG


def test_profile_later_intervals_couple_and_drift(runs):
    r = runs["profile"]
    i10, i15, i20 = _at(r, 1.0), _at(r, 1.5), _at(r, 2.0)
    e = r.euler
    # Interval 3: pitch like roll (measured 19.0 deg), yaw appears by coupling
    # (measured 7.3 deg).
    assert e[i15, 1] > 15 * DEG
    assert e[i15, 2] - e[i10, 2] > 3 * DEG
    # Interval 4: yaw moment only, yet all three angles move (measured
    # changes +3.7, -5.6, +13.3 deg).
    assert np.all(np.abs(e[i20] - e[i15]) > 1 * DEG)
    # Fig. 4: positive roll drives -y (measured -0.109 m at 1 s), positive
    # pitch +x (measured +0.109 m at 1.5 s); tilted thrust makes it descend
    # (measured 0.49 m below its t = 0.5 s altitude at 2 s).
    pos = r.states[:, dynamics.POS]
    assert pos[i10, 1] < -0.05
    assert pos[i15, 0] > 0.05
    assert pos[i20, 2] < pos[_at(r, 0.5), 2] - 0.2


# ---- rotors lost from hover (Figs. 5-8) -------------------------------------

def test_opposing_rotors_lost_only_yaws(runs):
    r = runs["rotors24"]
    vp = Config().vehicle
    # Rotors 1 and 3 are identical: roll/pitch moments are bitwise zero
    # (measured exactly 0).
    assert np.max(np.abs(r.euler[:, :2])) < 1e-6
    assert np.max(np.abs(r.states[:, dynamics.RATES][:, :2])) < 1e-6
    # Yaw drifts from the unbalanced drag torque 2 d Oh^2 of rotors 1 and 3:
    # Jzz r_dot = 2 d Oh^2 - gamma r, so psi = r_ss (t - tau (1 - exp(-t/tau)))
    # with tau = Jzz/gamma.  Measured error 2e-11 rad; 12.9 deg at 0.25 s.
    tau = vp.Jzz / vp.gamma_yaw
    r_ss = 2 * vp.d_drag * vp.hover_rotor_speed() ** 2 / vp.gamma_yaw
    t = r.times
    np.testing.assert_allclose(r.euler[:, 2], r_ss * (t - tau * (1 - np.exp(-t / tau))),
                               atol=1e-6)
    assert r.euler[-1, 2] > 10 * DEG
    # "Much slower than the first case": yaw rate 1.77 rad/s against the
    # rotor-4 roll rate 15.8 rad/s at 0.25 s (ratio 0.11).
    assert _rates(r, -1)[2] < 0.2 * _rates(runs["rotor4"], -1)[0]


def test_one_rotor_lost_rolls_without_bound_pitch_follows(runs):
    r = runs["rotor4"]
    roll, pitch = r.euler[:, 0], r.euler[:, 1]
    # Roll increases at every sample and accelerates: constant moment k l Oh^2
    # gives quadratic growth, ratio 4; measured 4.02 (116.5 / 29.0 deg).
    assert np.all(np.diff(roll) > 0.0)
    assert roll[-1] > 3.5 * roll[_at(r, 0.125)]
    # Pitch follows, smaller: measured |pitch| <= 0.113 |roll|, -9.8 deg at 0.25 s.
    # Negative: the gyroscopic q_dot = (Jr/Jyy) p Omega, Omega = -Oh, drives q < 0,
    # and theta_dot = q cos(phi) - r sin(phi) with r > 0 adds to it (with Jr = 0
    # q turns positive but pitch still ends at -4.0 deg, measured).
    assert np.all(np.abs(pitch[1:]) <= 0.25 * np.abs(roll[1:]))
    assert pitch[-1] < -5 * DEG


@pytest.mark.parametrize("case", ["rotors34", "rotors234"])
def test_adjacent_and_triple_loss_move_all_three_angles(runs, case):
    r = runs[case]
    # Measured max |roll, pitch, yaw| over 0.25 s: rotors34 (169, 45, 89) deg,
    # rotors234 (159, 80, 151) deg.
    assert np.all(np.max(np.abs(r.euler), axis=0) > 20 * DEG)


def test_triple_loss_against_adjacent_pair(runs):
    r34, r234 = runs["rotors34"], runs["rotors234"]
    w34, w234 = _rates(r34, -1), _rates(r234, -1)
    # The triple loss is faster in yaw and in altitude: rotor 1 alone leaves a
    # yaw moment d Oh^2 (measured r = 0.88 rad/s at 0.25 s) where the adjacent
    # pair's d (O1^2 - O2^2) cancels (r = 0 exactly, Jxx = Jyy), and with one
    # rotor it falls faster (measured z 2.763 m vs 2.814 m).
    assert w234[2] > 0.5 and abs(w34[2]) < 1e-9
    assert r234.states[-1, 2] < r34.states[-1, 2] - 0.03
    # Departure from the paper's "faster in the 4th case" for roll/pitch: the
    # adjacent pair leaves two thrust moments k l Oh^2 at right angles, the
    # triple loss one, so |w| is sqrt(2) larger (measured 23.03 vs 16.18 rad/s,
    # ratio 1.423).  See docs/openloop.md.
    assert np.linalg.norm(w34) > 1.3 * np.linalg.norm(w234)


def test_bad_case_is_rejected():
    with pytest.raises(ValueError, match="rotors24"):
        simulate_case("rotor5", Config())


# ---- command line -----------------------------------------------------------

def test_cli_writes_figures_and_csv(tmp_path, capsys):
    out = tmp_path / "new" / "dir"
    assert main(["openloop", "--case", "rotor4", "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["case"] == "rotor4"
    for name in ("fig05_rotor4_angles.png", "rotor4.csv"):
        assert (out / name).stat().st_size > 0
        assert str(out / name) in result["files"]
    assert result["summary"]["max_abs_roll_deg"] > 90.0  # measured 116.5 deg
    lines = (out / "rotor4.csv").read_text().splitlines()
    assert lines[0].split(",") == CSV_COLUMNS
    assert len(lines) == 1 + 251  # 0.25 s logged every 1 ms, both ends included


def test_cli_profile_writes_three_figures(tmp_path):
    assert main(["openloop", "--case", "profile", "--out", str(tmp_path)]) == 0
    for name in ("fig02_rotor_speeds.png", "fig03_angles.png", "fig04_position.png",
                 "profile.csv"):
        assert (tmp_path / name).stat().st_size > 0


def test_cli_rejects_bad_case_and_bad_out(tmp_path):
    with pytest.raises(SystemExit) as e:
        main(["openloop", "--case", "rotor5", "--out", str(tmp_path)])
    assert e.value.code == 2
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    assert main(["openloop", "--case", "rotor4", "--out", str(a_file)]) == 2
