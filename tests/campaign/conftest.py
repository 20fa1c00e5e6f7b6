"""Shared fixtures of the campaign tests: the tiny spec and its serial run."""

import pytest
from campaign_util import run_cli, strict_json, write_spec


@pytest.fixture(scope="session")
def tiny_spec(tmp_path_factory):
    return write_spec(tmp_path_factory.mktemp("spec") / "tiny.yaml")


@pytest.fixture(scope="session")
def serial_run(tiny_spec, tmp_path_factory):
    """The tiny campaign on one worker (in this process): (out dir, summary, rows)."""
    from rotorloss_drake.campaign.results import ResultStore
    out = tmp_path_factory.mktemp("serial") / "run"
    rc, text, err = run_cli(["campaign", tiny_spec, "--out", out, "--workers", "1", "--json"])
    assert rc == 0, err
    return out, strict_json(text), ResultStore.reader(out).read_rows()
