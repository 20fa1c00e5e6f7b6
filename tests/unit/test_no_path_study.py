"""The no_path study's reading of a mission report (studies/no_path.py)."""

import json

from rotorloss_drake.studies import no_path


def test_each_ending_is_read_from_the_mission_note():
    assert no_path.ending({}) == "replan"  # no note: the rotor-loss replan found no path
    assert no_path.ending({"note": "held for movers until the time limit "
                                   "(planner.max_blocked_time used up)"}) == "blocked"
    assert no_path.ending({"note": "the time limit came before the target (flying its plan)"}) \
        == "flying"
    assert no_path.ending({"note": "something else"}) == "something else"


def test_the_table_counts_endings_and_the_replan_cap(tmp_path):
    rows = [dict(case_id=3, failed="2", failure_time=12.5, world="default", outcome="no_path",
                 ending="blocked", obstacle_replans=12, obstacle_replans_found=10,
                 blocked_time_s=120.0, goal_error_m=4.25),
            dict(case_id=1, failed="4", failure_time=3.0, world="field_a", outcome="no_path",
                 ending="flying", obstacle_replans=2, obstacle_replans_found=2,
                 blocked_time_s=10.0, goal_error_m=None),
            dict(case_id=2, failed="1", failure_time=9.0, world="default",
                 outcome="reached_goal", ending=None, obstacle_replans=1,
                 obstacle_replans_found=1, blocked_time_s=0.0, goal_error_m=0.1)]
    f, g = tmp_path / "s.jsonl", tmp_path / "t.jsonl"
    f.write_text("".join(json.dumps(r) + "\n" for r in rows[:2]))
    g.write_text("".join(json.dumps(r) + "\n" for r in rows[1:]))  # case 1 in both halves
    text = no_path.table([str(f), str(g)], cap=12)
    lines = text.splitlines()
    assert lines[2].startswith("| 1 |") and lines[4].startswith("| 3 |")  # by case id
    assert "12 (10), the cap" in lines[4] and "| 4.25 |" in lines[4]
    assert "3 cases; outcomes: no_path 2, reached_goal 1" in text
    assert "- 1 no_path: " + no_path.ENDINGS["blocked"] in text
    assert "- 1 no_path reached the obstacle-replan cap (12)" in text


def test_the_session_30_no_path_table_in_the_planning_docs_is_the_data():
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    files = [str(root / "docs" / "studies" / f"moving_s30_nopath{s}.jsonl") for s in ("", "_b")]
    text = no_path.table(files, cap=12)
    assert text in (root / "docs" / "planning.md").read_text()
    assert "43 cases; outcomes: no_path 39, reached_goal 4" in text


def test_an_unwritable_out_is_refused_before_any_flight(tmp_path, capsys):
    import pytest
    with pytest.raises(SystemExit):
        from pathlib import Path
        spec = Path(__file__).resolve().parents[2] / "examples" / "campaigns" / "movers.yaml"
        no_path.main([str(spec), "--cases", "1",
                      "--out", str(tmp_path / "missing" / "a.jsonl")])
    assert "cannot be written" in capsys.readouterr().err
