"""The results directory: atomic parts, the newest row of a case wins, stray
temporaries are ignored, foreign parts are refused; a killed worker stops
the run with every finished case saved."""

import os
import signal

import pyarrow.parquet as pq
import pytest
from campaign_util import without_timing

from rotorloss_drake.campaign.executors import open_backend
from rotorloss_drake.campaign.load import load_campaign
from rotorloss_drake.campaign.results import ResultsError, ResultStore, empty_row
from rotorloss_drake.campaign.runner import CampaignStopped, run_campaign


def _row(i, outcome="recovered", wall=1.0):
    r = empty_row()
    r.update(case_id=i, failed="4", outcome=outcome, wall_s=wall)
    return r


def test_parts_are_whole_and_the_newest_row_wins(tiny_spec, tmp_path):
    camp = load_campaign(tiny_spec)
    with ResultStore.open(tmp_path / "o", camp) as store:
        store.write_part([_row(0), _row(1, "error")])
        store.write_part([_row(1, "crashed"), _row(2)])
        names = sorted(os.listdir(store.dir))
        assert [n[:12] for n in names] == ["part-000001-", "part-000002-"]
        # pyarrow reads the directory too; the temporary names are hidden from it.
        (tmp_path / "o" / "results" / ".tmp-part-0badf00d.parquet").write_bytes(b"junk")
        assert pq.read_table(store.dir).num_rows == 4
        rows = store.read_rows()
        assert [(r["case_id"], r["outcome"]) for r in rows] == \
            [(0, "recovered"), (1, "crashed"), (2, "recovered")]
        store.compact()
        assert len(store.parts()) == 1 and store.read_rows() == rows
    assert store.table().num_rows == 3


def test_a_part_of_another_campaign_is_refused(tiny_spec, tmp_path):
    camp = load_campaign(tiny_spec)
    with ResultStore.open(tmp_path / "a", camp) as a:
        path = a.write_part([_row(0)])
    with ResultStore.open(tmp_path / "b", camp) as b:
        b.manifest["spec_hash"] = "0" * 64  # as if b were another spec
        os.replace(path, os.path.join(b.dir, os.path.basename(path)))
        with pytest.raises(ResultsError, match="a part of another campaign"):
            b.read_rows()


def test_a_killed_worker_stops_the_run_and_keeps_finished_cases(serial_run, tiny_spec,
                                                               tmp_path):
    camp = load_campaign(tiny_spec)
    out = tmp_path / "o"
    with ResultStore.open(out, camp) as store, open_backend(workers=2) as backend:
        pool = backend.executor

        def kill_a_worker(done, total):
            if done == 1:
                pid = next(iter(pool._processes))  # a test may reach into the pool
                os.kill(pid, signal.SIGKILL)

        with pytest.raises(CampaignStopped, match="a worker process died"):
            run_campaign(camp, store, backend, progress=kill_a_worker)
        saved = store.read_rows()
    assert 1 <= len(saved) < 4
    assert not any(n.startswith(".tmp") for n in os.listdir(out / "results"))
    by_id = {r["case_id"]: r for r in without_timing(serial_run[2])}
    assert all(r == by_id[r["case_id"]] for r in without_timing(saved))
    with ResultStore.open(out, camp) as store, open_backend(workers=1) as backend:
        stats = run_campaign(camp, store, backend)
        assert stats.ran == 4 - len(saved)
        assert without_timing(store.read_rows()) == without_timing(serial_run[2])


def test_a_serial_run_saves_each_case_as_it_ends(tiny_spec, tmp_path):
    """One worker runs each case at submit: the cases are taken one at a
    time, so a row is on disk when the next case starts (a long mission
    campaign stopped on one worker loses at most the case it was flying)."""
    camp = load_campaign(tiny_spec)
    seen = []
    with ResultStore.open(tmp_path / "o", camp) as store, open_backend(workers=1) as backend:
        def count(done, total):
            seen.append((done, len(store.read_rows())))

        run_campaign(camp, store, backend, progress=count, flush_s=0.0)
    # progress is called as each case is collected, before its row is written:
    # the rows of every earlier case are already there.
    assert [d for d, _ in seen] == [1, 2, 3, 4]
    assert [n for _, n in seen] == [0, 1, 2, 3]
