"""Helpers of the campaign tests (imported by conftest.py and the tests).

The tiny campaign flies 4 cases of 2 s after the failure (about 2 s of wall
time in all), so each contract can be checked on real flights."""

import contextlib
import io
import json

from rotorloss_drake.cli import main

TINY = """\
cases: 4
seed: 3
duration: 2.0
factors:
  failed: [[4], [2, 4]]
  failure_time: [0.0, 0.2]
  speed: [0.0, 2.0]
  heading_deg: [0.0, 360.0]
  detection_delay: [0.05, 0.15]
  mass_scale: [0.95, 1.05]
  body_rate: [0.0, 0.5]
"""


def run_cli(args):
    """(exit status, stdout, stderr) of ``rotorloss ARGS`` run in this process."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main([str(a) for a in args])
        except SystemExit as e:  # argparse errors, Ctrl-C (130) and stops (1)
            rc = e.code
    return rc, out.getvalue(), err.getvalue()


def strict_json(text):
    def bad(token):
        raise AssertionError(f"non-strict JSON token {token}")
    return json.loads(text, parse_constant=bad)


def write_spec(path, text=TINY):
    path.write_text(text)
    return path


def without_timing(rows):
    from rotorloss_drake.campaign.results import TIMING_COLUMNS
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]
