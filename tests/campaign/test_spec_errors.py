"""A bad spec or option is one line on stderr and exit status 2, before any flight."""

import time

import pytest
from campaign_util import TINY, run_cli, write_spec

FACTORS = "cases: 3\nfactors:\n"


@pytest.mark.parametrize("text, fragment", [
    (FACTORS + "  sped: [0, 1]\n", "unknown key 'factors.sped'"),
    ("casse: 3\n", "unknown key 'casse'"),
    ("cases: three\n", "cases = 'three': must be an integer"),
    (FACTORS + "  speed: []\n", "factors.speed = []: empty range"),
    (FACTORS + "  speed: [3.0, 0.0]\n", "inverted range"),
    (FACTORS + "  speed: [0, 1, 2]\n", "give a range [lo, hi]"),
    (FACTORS + "  speed: [0, 100]\n", "values must be finite numbers in [0, 20] m/s"),
    (FACTORS + "  failed: [[5]]\n", "rotor number 5 is out of range"),
    (FACTORS + "  failed: [[1, 2]]\n", "adjacent"),
    (FACTORS + "  failed: [[1, 2, 3, 4]]\n", "all four rotors lost"),
    ("cases: 3\nmission: true\nfactors:\n  failed: [[]]\n", "empty rotor set"),
    (FACTORS + "  failed: [[], []]\n", "the healthy flight [] is listed twice"),
    (FACTORS + "  failed: [[4], [4]]\n", "listed twice"),
    (FACTORS + "  cruise: [fast]\n", "factors.cruise = ['fast']: list each of brake, steady"),
    (FACTORS + "  cruise: []\n", "factors.cruise = []"),
    ("cases: 3\nmission: true\nfactors:\n  cruise: [steady]\n", "does not apply to a mission"),
    ("cases: 0\n", "cases = 0: must be an integer >= 1"),
    ("cases: -5\n", "cases = -5: must be an integer >= 1"),
    ("cases: 3\nsampler: sobol\n", "allowed random, grid"),
    ("cases: 3\nduration: 0\n", "duration = 0"),
    ("cases: 100\nsampler: grid\n", "the grid has only 1 points"),
    ("cases: 3\nmission: true\nfactors:\n  speed: [0, 1]\n", "does not apply to a mission"),
    ("cases: 3\nworld: field_a\n", "world applies only to a mission campaign"),
    (FACTORS + "  route_seed: [0, 3]\n", "applies only to a mission campaign"),
    ("cases: 3\nmission: true\nworld: nowhere.yaml\n", "does not exist"),
    ("cases: 3\nconfig: missing.yaml\n", "config file"),
    ("", "is empty"),
    (FACTORS + "  staged: [maybe]\n", "factors.staged[0] = 'maybe': must be true or false"),
    (FACTORS + "  staged: [true]\n  failed: [[1, 3], [2, 3, 4]]\n",
     "factors.failed[1] = [2, 3, 4]: cannot be staged"),
    (FACTORS + "  stage_delay: [5, 10]\n", "applies only to staged cases"),
    (FACTORS + "  health: [0, 1]\n", "factors.health = [0.0, 1.0]: values must be finite numbers "
     "in [0, 0.99]"),
    ("cases: 3\nmission: true\nfactors:\n  health: [0.5]\n", "does not apply to a mission"),
    (FACTORS + "  staged: [true, false, true]\n", "factors.staged = [True, False, True]"),
    (FACTORS + "  staged: [true]\n  stage_delay: [-1, 10]\n",
     "factors.stage_delay = [-1.0, 10.0]: values must be finite numbers in [0, 600] s"),
])
def test_bad_spec_is_one_line_exit_2(tmp_path, text, fragment):
    spec = write_spec(tmp_path / "s.yaml", text)
    rc, out, err = run_cli(["campaign", spec, "--out", tmp_path / "out"])
    assert rc == 2 and out == "", err
    assert fragment in err and err.count("\n") == 1, err
    assert not (tmp_path / "out").exists()  # nothing written before the checks pass


@pytest.mark.parametrize("args, fragment", [
    (["--case", "4"], "the spec has cases 0-3"),
    (["--html", "x.html", "--out", "o"], "give --case ID"),
    (["--workers", "2", "--dask", "local:2", "--out", "o"], "not allowed with"),
    (["--workers", "0", "--out", "o"], "--workers 0: must be an integer >= 1"),
    (["--dask", "not an address", "--out", "o"], "give a scheduler address"),
    (["--dask", "local:0", "--out", "o"], "local:N needs 1 <= N"),
    ([], "give --out DIR"),
    (["--case", "1", "--plot"], "--plot does not apply"),
])
def test_bad_options_are_one_line_exit_2(tmp_path, args, fragment):
    spec = write_spec(tmp_path / "s.yaml", TINY)
    rc, out, err = run_cli(["campaign", spec] + args)
    assert rc == 2 and out == "", err
    assert fragment in err and err.count("\n") == 1, err


def test_missing_spec_and_report_of_a_non_campaign(tmp_path):
    rc, _, err = run_cli(["campaign", tmp_path / "none.yaml", "--out", tmp_path / "o"])
    assert rc == 2 and "does not exist" in err
    rc, _, err = run_cli(["campaign", "--report", tmp_path])
    assert rc == 2 and "holds no campaign" in err and err.count("\n") == 1


def test_out_that_is_not_a_campaign_directory(tmp_path):
    spec = write_spec(tmp_path / "s.yaml", TINY)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    rc, _, err = run_cli(["campaign", spec, "--out", tmp_path / "busy"])
    assert rc == 2 and "is not empty and holds no campaign" in err


def test_unreachable_dask_scheduler_fails_instead_of_hanging(tmp_path):
    # The scheduler's connect timeout is 5 s; the bound leaves room for
    # Dask's import and a loaded machine (it failed at 10 s once with a
    # campaign running beside the suite): it guards against a hang, it does
    # not time the error.
    spec = write_spec(tmp_path / "s.yaml", TINY)
    t0 = time.monotonic()
    rc, out, err = run_cli(["campaign", spec, "--out", tmp_path / "o", "--dask",
                            "tcp://127.0.0.1:9"])
    elapsed = time.monotonic() - t0
    assert rc == 2 and out == "" and "cannot reach a Dask scheduler" in err, err
    assert err.count("\n") == 1 and elapsed < 60.0, (elapsed, err)


def test_cases_list_parses_and_rejects_bad_entries():
    import pytest

    from rotorloss_drake.cli.campaign import parse_ids
    assert parse_ids("2,20,5-7,2", 30) == [2, 5, 6, 7, 20]
    for bad, word in (("3,x", "'x'"), ("5-2", "'5-2'"), ("40", "0-29"), ("", "''")):
        with pytest.raises(ValueError, match=word):
            parse_ids(bad, 30)


def test_cases_option_bad_entry_is_one_line_exit_2(tmp_path):
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "rotorloss_drake", "campaign",
                          "examples/campaigns/tiny.yaml", "--out", str(tmp_path / "o"),
                          "--cases", "1,zz"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "--cases entry 'zz'" in out.stderr
    assert not (tmp_path / "o").exists()
