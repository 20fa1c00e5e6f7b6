"""Three rotors lost at once from hover (docs/control.md section 7, "Three
rotors lost at once from hover"): the spin-up bound, the tumble, and the
three-lost controller's fall, with the numbers the docs quote."""

import math
import re
from pathlib import Path

import pytest

from rotorloss_drake.studies.three_at_once import closed_loop_from_hover, spin_up_bound

DOC = (Path(__file__).resolve().parents[2] / "docs" / "control.md").read_text(encoding="utf-8")
SECTION = DOC.split("### Three rotors lost at once from hover")[1].split("\n## ")[0]


def _quoted(pattern: str) -> float:
    m = re.search(pattern, SECTION.replace("\n", " ").replace("  ", " "))
    assert m, f"docs/control.md no longer says {pattern!r}"
    return float(m.group(1))


@pytest.fixture(scope="module")
def bound():
    return spin_up_bound()


def test_no_spin_up_reaches_the_relaxed_hover_sooner_than_the_yaw_bound(bound):
    """The analytic bound is the full-thrust flight's without the motor lag:
    the flown time is at least it, and close."""
    assert bound["r_bar"] == pytest.approx(32.92, abs=0.01)
    assert bound["spin_up_time_analytic_s"] == pytest.approx(
        5.5e-3 / 2.75e-3 * math.log(bound["r_inf"] / (bound["r_inf"] - bound["r_bar"])))
    assert bound["spin_up_time_analytic_s"] <= bound["spin_up_time_flown_s"] + 1e-3
    assert bound["spin_up_time_flown_s"] - bound["spin_up_time_analytic_s"] < 0.05
    # At full thrust the body tumbles far faster than the relaxed hover turns.
    assert bound["full_thrust"]["peak_transverse_rate"] > bound["tumble_rate_at_start"] > 36.0


def test_the_docs_quote_the_spin_up_numbers(bound):
    assert _quoted(r"no sooner than t = .*? = \*\*([0-9.]+) s\*\*") == pytest.approx(
        bound["spin_up_time_analytic_s"], abs=5e-4)
    assert _quoted(r"the same command takes ([0-9.]+) s") == pytest.approx(
        bound["spin_up_time_flown_s"], abs=5e-3)
    assert _quoted(r"takes ([0-9.]+) N s of thrust impulse") == pytest.approx(
        bound["thrust_impulse_for_spin_up_Ns"], abs=0.05)
    assert _quoted(r"would give ([0-9.]+) rad/s of transverse rate") == pytest.approx(
        bound["transverse_rate_without_precession"], abs=0.5)
    assert _quoted(r"a circle of ([0-9.]+) rad/s") == pytest.approx(
        bound["tumble_rate_at_start"], abs=0.05)
    full = bound["full_thrust"]
    assert _quoted(r"tumbles at up to ([0-9.]+) rad/s") == pytest.approx(
        full["peak_transverse_rate"], abs=0.5)
    assert _quoted(r"It has lost ([0-9.]+) m of altitude") == pytest.approx(
        full["altitude_lost_m"], abs=0.05)
    assert _quoted(r"falls at ([0-9.]+) m/s, when r reaches") == pytest.approx(
        -full["vertical_speed"], abs=0.05)


def test_the_three_lost_controller_does_not_catch_an_at_once_loss_from_hover():
    """A finding, not a goal: from 150 m the vehicle falls to the ground."""
    r = closed_loop_from_hover(altitude=150.0)
    assert r["crashed"]
    assert r["altitude_lost_m"] == pytest.approx(
        _quoted(r"the vehicle falls ([0-9.]+) m to the ground"), abs=0.05)
    assert r["peak_body_rate"] == pytest.approx(_quoted(r"turns over at up to ([0-9.]+) rad/s"),
                                                abs=0.05)
    assert -r["final_vertical_speed"] == pytest.approx(
        _quoted(r"to the ground at ([0-9.]+) m/s"), abs=0.05)


def test_collocation_finds_no_recovery_within_a_20_m_floor():
    """The optimiser's verdict the docs quote (SNOPT on DirectCollocation,
    60 knots, at most 6 s): no feasible trajectory keeps within 20 m."""
    from rotorloss_drake.studies.three_at_once import collocation_attempt
    r = collocation_attempt(floor_m=20.0)
    assert not r["success"]
    assert f"With a 20 m floor, it reported `{r['result']}`" in SECTION.replace("\n  ", " ")
