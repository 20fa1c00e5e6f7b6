"""docs/reliability.md quotes the committed campaign results: its tables are
recomputed here from the Parquet rows under docs/studies/reliability/, so a
number in the page cannot drift from the data."""

import pathlib

from rotorloss_drake.campaign.results import ResultStore
from rotorloss_drake.campaign.tables import cause_groups, inflight_tables, mission_tables

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "reliability.md").read_text()
STUDY = ROOT / "docs" / "studies" / "reliability"


def _rows(name):
    return ResultStore.reader(STUDY / name).read_rows()


def test_inflight_tables_in_the_page_are_the_data():
    rows = _rows("inflight_run")
    assert len(rows) == 2000
    md = inflight_tables(rows)
    by_set = md.split("\n\n")[1]  # the per-rotor-set table
    assert by_set in DOC
    assert cause_groups(rows) in DOC


def test_mission_tables_in_the_page_are_the_data():
    rows = _rows("missions_run")
    assert len(rows) == 200
    for table in mission_tables(rows).split("\n\n"):
        assert table in DOC


def test_detection_tables_in_the_page_are_the_data():
    """The residual-detection campaign and the same case ids flown with the
    oracle (noisy and noiseless): docs/reliability.md, 'Detection from
    measured signals'."""
    from rotorloss_drake.campaign.detection import (
        detection_findings,
        detection_table,
        differing_cases,
        recovery_table,
    )
    fdi, oracle = _rows("inflight_fdi_run"), _rows("inflight_fdi_oracle_run")
    assert len(fdi) == 600 and len(oracle) == 600
    ids = {r["case_id"] for r in fdi}
    paper = [r for r in _rows("inflight_run") if r["case_id"] in ids]
    assert detection_table(fdi) in DOC
    assert detection_findings(fdi) in DOC
    named = [("residual, noisy", fdi), ("oracle, noisy", oracle), ("oracle, noiseless", paper)]
    assert recovery_table(named) in DOC
    assert differing_cases(named) in DOC
    # The same case ids fly the same losses in all three.
    by = {r["case_id"]: r for r in paper}
    for r in fdi:
        assert r["failed"] == by[r["case_id"]]["failed"]
        assert r["speed"] == by[r["case_id"]]["speed"]


def test_session7_rerun_in_the_page_is_the_data():
    """The same 2,000 ids flown with integral action, the jerk limit and the
    hull's ground test (docs/studies/reliability_s7/inflight_run)."""
    new = ResultStore.reader(ROOT / "docs" / "studies" / "reliability_s7" / "inflight_run") \
        .read_rows()
    old = _rows("inflight_run")
    assert len(new) == 2000
    assert sorted(r["case_id"] for r in new) == sorted(r["case_id"] for r in old)
    by_set = inflight_tables(new).split("\n\n")[1]
    assert by_set in DOC
    n = {o: sum(r["outcome"] == o for r in new) for o in ("recovered", "crashed", "not_settled")}
    b = {o: sum(r["outcome"] == o for r in old) for o in ("recovered", "crashed", "not_settled")}
    line = (f"{b['recovered']:,} → {n['recovered']:,} recovered, {b['crashed']} → "
            f"{n['crashed']} crashed, {b['not_settled']} → {n['not_settled']} not\nsettled")
    assert line in DOC


def test_final_gating_rerun_in_the_page_is_the_data():
    rows = ResultStore.reader(ROOT / "docs" / "studies" / "reliability_s7" / "inflight_final") \
        .read_rows()
    ids = {r["case_id"] for r in _rows("inflight_run")}
    assert {r["case_id"] for r in rows} <= ids
    assert len({r["case_id"] for r in rows}) == len(rows)
    n, ok = len(rows), sum(r["outcome"] == "recovered" for r in rows)
    assert f"**{ok:,} of {n:,} recovered**" in DOC
    assert f"{n:,} of the 2,000 ids" in DOC


def test_the_second_campaign_in_the_page_is_the_data():
    """docs/reliability.md, "A second campaign": the counts and the tables
    are the committed rows of examples/campaigns/inflight_wide.yaml, ids
    0-574 (session 8) and 575-1999 (session 14) joined as one campaign."""
    import statistics

    from rotorloss_drake.campaign.results import union_rows
    from rotorloss_drake.campaign.tables import inflight_tables
    studies = ROOT / "docs" / "studies"
    first = ResultStore.reader(studies / "reliability_s8" / "inflight_wide").read_rows()
    assert {r["case_id"] for r in first} == set(range(575))
    rows, _, _ = union_rows([str(studies / "reliability_s8" / "inflight_wide"),
                             str(studies / "reliability_s14" / "inflight_wide")])
    n = len(rows)
    assert {r["case_id"] for r in rows} == set(range(n))
    ok = sum(r["outcome"] == "recovered" for r in rows)
    assert f"**{ok:,} of {n:,} recovered**" in DOC
    assert all(r["cruise"] == "steady" and r["detector"] == "residual" for r in rows)
    iso = sum(bool(r["isolation_correct"]) for r in rows)
    d = statistics.median(r["detection_delay_s"] for r in rows
                          if r["detection_delay_s"] is not None)
    flat = " ".join(DOC.split())
    assert f"isolated the lost set in {iso:,} of {n:,} (median delay {d * 1000:.0f} ms)" in flat
    blocks = inflight_tables(rows).split("\n\n")
    for b in blocks[:4]:
        assert b in DOC
    # Every failing case, and the false alarms named with their ids.
    from rotorloss_drake.campaign.tables import failing_table
    assert failing_table(rows, False) in DOC
    fa = sorted(r["case_id"] for r in rows if (r["false_alarms"] or 0) > 0)
    assert f"with {sum(r['false_alarms'] or 0 for r in rows)} false alarms (cases " \
           f"{', '.join(map(str, fa))})" in flat
    heavy = [r for r in rows if r["mass_scale"] > 1.12 and r["inertia_scale"] < 0.88
             and "," not in r["failed"]]
    ok_heavy = sum(r["outcome"] == "recovered" for r in heavy)
    assert (f"Of the {len(heavy)} single-rotor cases more than 12 % heavier with more than "
            f"12 % less inertia, {ok_heavy} recovered") in flat


def test_missions_flown_again_are_the_same_rows_in_less_time():
    """docs/campaigns.md, "Mission wall time, the same missions flown again":
    the table is studies/reflown.py's, and every re-flown row is identical
    to its first flight in the fields compared."""
    from rotorloss_drake.studies.reflown import SETS, table_rows
    studies = ROOT / "docs" / "studies"
    doc = (ROOT / "docs" / "campaigns.md").read_text()
    rows = table_rows(studies)
    assert len(rows) == len(SETS)
    for line in rows:
        assert line in doc, line
        same = line.split(" | ")[2]
        n, m = same.split("/")
        assert n == m, line
