"""``campaign.tables --union``: one campaign flown into several directories
is joined only when the spec is the same and no case id repeats."""

import pathlib

import pytest

from rotorloss_drake.campaign.results import union_rows
from rotorloss_drake.campaign.tables import main

STUDIES = pathlib.Path(__file__).resolve().parents[2] / "docs" / "studies"
WIDE = str(STUDIES / "reliability_s8" / "inflight_wide")
OTHER = str(STUDIES / "reliability_s7" / "inflight_run")


def test_a_case_id_in_two_directories_is_refused():
    with pytest.raises(ValueError, match=r"case 0 is in both"):
        union_rows([WIDE, WIDE])


def test_directories_of_different_specs_are_refused(capsys):
    with pytest.raises(ValueError, match="different specs"):
        union_rows([WIDE, OTHER])
    with pytest.raises(SystemExit, match="--union: the directories hold different specs"):
        main(["--union", WIDE, OTHER])


def test_one_directory_joined_alone_prints_its_own_tables(capsys):
    main([WIDE])
    alone = capsys.readouterr().out.split("\n", 1)[1]
    with pytest.raises(SystemExit, match="usage"):
        main(["--union", WIDE])
    rows, _, line = union_rows([WIDE])
    assert line.startswith("<!-- rotorloss_drake.campaign.tables --union ")
    assert f": {len(rows)} rows" in line
    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.tables import _print_tables
    _print_tables(rows, ResultStore.reader(WIDE))
    assert capsys.readouterr().out == alone
