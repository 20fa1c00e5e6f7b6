"""Session 30's mover missions in the three forms (docs/control.md,
section 8, "Mover missions in the three forms"): the numbers the docs quote
are these directories' rows."""

import math
import statistics
from pathlib import Path

import pytest

from rotorloss_drake.campaign.results import ResultStore

STUDIES = Path(__file__).resolve().parents[2] / "docs" / "studies"


def _rows(name):
    return {r["case_id"]: r for r in ResultStore.reader(str(STUDIES / name)).read_rows()}


def _differ(a, b, tol):
    out = []
    for k, x in a.items():
        if k == "wall_s":
            continue
        y = b[k]
        if isinstance(x, float) and isinstance(y, float):
            if not (x == y or (math.isnan(x) and math.isnan(y))
                    or abs(x - y) <= tol * max(1.0, abs(x))):
                out.append(k)
        elif x != y:
            out.append(k)
    return out


@pytest.mark.parametrize("study,medians,ratios", [
    ("wall", (80.4, 48.7, 43.5), (0.51, 0.59)),
    ("warm", (71.7, 40.2, 63.1), (0.57, 0.79)),
])
def test_the_fused_rows_are_the_default_rows_and_the_quoted_wall_times(study, medians, ratios):
    d, f, c = (_rows(f"moving_s30_{study}_{form}") for form in ("default", "fused", "fast"))
    assert set(d) == set(f) == set(c) and len(d) == {"wall": 12, "warm": 6}[study]
    for i in d:
        assert not _differ(d[i], f[i], 0.0), i  # every column but the wall time
        diff = _differ(d[i], c[i], 1e-6)
        # Round-off turns two missions' decisions: 39 (its outcome), 111 (a flown candidate).
        assert not diff or (i == 39 and "mission_outcome" in diff) or \
            (i == 111 and diff == ["flown_candidates"]), (i, diff)
    ids = sorted(d)
    got = tuple(round(statistics.median(x[i]["wall_s"] for i in ids), 1) for x in (d, f, c))
    assert got == medians
    got = tuple(round(statistics.median(x[i]["wall_s"] / d[i]["wall_s"] for i in ids), 2)
                for x in (f, c))
    assert got == ratios
    if study == "wall":
        assert d[39]["mission_outcome"] == f[39]["mission_outcome"] == "reached_goal"
        assert c[39]["mission_outcome"] == "no_path"
        assert (d[111]["flown_candidates"], c[111]["flown_candidates"]) == (57, 56)
