"""Each run in campaign.json names the source's git commit (so rows resumed
across commits can be told apart)."""

import json
import re
import shutil

from rotorloss_drake.campaign import results


def test_a_recorded_run_names_the_source_commit(tmp_path):
    store = results.ResultStore(tmp_path, {"runs": []})
    store.record_run({"backend": "serial", "ran": 1})
    run = json.loads((tmp_path / results.MANIFEST).read_text())["runs"][0]
    assert run["backend"] == "serial" and "source_commit" in run
    c = run["source_commit"]
    if shutil.which("git") is None:
        assert c is None
    else:  # this checkout (a wheel installed elsewhere gives None)
        assert c is None or re.fullmatch(r"[0-9a-f]{40}(\+modified)?", c), c


def test_no_git_gives_none(monkeypatch):
    def boom(*a, **k):
        raise FileNotFoundError("git")
    results.source_commit.cache_clear()
    monkeypatch.setattr(results.subprocess, "run", boom)
    try:
        assert results.source_commit() is None
    finally:
        results.source_commit.cache_clear()
