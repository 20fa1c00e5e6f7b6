"""Resume (finished cases are skipped, no duplicates), interrupted runs (only
whole parts, no finished case lost), error rows, and a changed spec."""

import os

import pytest
from campaign_util import TINY, run_cli, strict_json, without_timing, write_spec

from rotorloss_drake.campaign import cases as cases_module
from rotorloss_drake.campaign.results import ResultStore


def _rows(out):
    return ResultStore.reader(out).read_rows()


def test_resume_extends_and_skips_finished_cases(serial_run, tmp_path):
    spec = write_spec(tmp_path / "s.yaml", TINY.replace("cases: 4", "cases: 2"))
    out = tmp_path / "out"
    rc, text, err = run_cli(["campaign", spec, "--out", out, "--workers", "1", "--json"])
    assert rc == 0, err
    assert strict_json(text)["done"] == 2
    first = _rows(out)
    # A killed writer's leftovers: a hidden temporary part is never read, and removed.
    (out / "results" / ".tmp-part-deadbeef.parquet").write_bytes(b"PAR1 truncated")
    assert [r["case_id"] for r in _rows(out)] == [0, 1]
    # The same spec with more cases (cases is not in the spec's hash): only 2 and 3 run.
    write_spec(spec, TINY)
    rc, text, err = run_cli(["campaign", spec, "--out", out, "--workers", "1", "--json"])
    assert rc == 0, err
    s = strict_json(text)
    assert s["done"] == 4 and s["run"]["ran"] == 2
    rows = _rows(out)
    assert [r["case_id"] for r in rows] == [0, 1, 2, 3]
    assert rows[:2] == first  # untouched, wall_s included
    assert without_timing(rows) == without_timing(serial_run[2])
    assert not any(n.startswith(".tmp-part-") for n in os.listdir(out / "results"))
    # The finished campaign is compacted into one part.
    assert len([n for n in os.listdir(out / "results") if n.startswith("part-")]) == 1
    # Rerun: nothing to fly, nothing written.
    before = sorted(os.listdir(out / "results"))
    rc, text, _ = run_cli(["campaign", spec, "--out", out, "--json"])
    assert rc == 0 and strict_json(text)["done"] == 4 and "run" not in strict_json(text)
    assert sorted(os.listdir(out / "results")) == before


def test_ctrl_c_keeps_the_finished_cases(monkeypatch, serial_run, tmp_path):
    spec = write_spec(tmp_path / "s.yaml")
    out = tmp_path / "out"
    real = cases_module.fly_case

    def interrupted_at_case_2(task):
        if task["case_id"] == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(cases_module, "fly_case", interrupted_at_case_2)
    rc, text, err = run_cli(["campaign", spec, "--out", out, "--workers", "1", "--json"])
    assert rc == 130 and text == ""
    assert "interrupted (Ctrl-C); 2 finished cases are saved" in err and err.count("\n") == 1
    assert [r["case_id"] for r in _rows(out)] == [0, 1]
    monkeypatch.setattr(cases_module, "fly_case", real)
    rc, text, err = run_cli(["campaign", spec, "--out", out, "--workers", "1", "--json"])
    assert rc == 0 and strict_json(text)["run"]["ran"] == 2
    assert without_timing(_rows(out)) == without_timing(serial_run[2])


def test_a_case_that_raises_is_an_error_row(monkeypatch, serial_run, tmp_path):
    spec = write_spec(tmp_path / "s.yaml")
    out = tmp_path / "out"
    real = cases_module._fly_single

    def broken_case_1(task, base):
        if task["case_id"] == 1:
            raise RuntimeError("injected failure")
        return real(task, base)

    monkeypatch.setattr(cases_module, "_fly_single", broken_case_1)
    rc, text, err = run_cli(["campaign", spec, "--out", out, "--workers", "1", "--json"])
    assert rc == 0, err  # the campaign goes on
    s = strict_json(text)
    assert s["errors"] == 1 and s["done"] == 4
    assert any(f["case_id"] == 1 and f["outcome"] == "error" for f in s["failing"])
    rows = _rows(out)
    bad = rows[1]
    assert bad["outcome"] == "error" and bad["error"].startswith("RuntimeError: injected failure")
    assert "in broken_case_1)" in bad["error"]  # where it raised
    assert bad["failed"] == serial_run[2][1]["failed"] and bad["crashed"] is None
    assert [r["outcome"] for r in rows if r["case_id"] != 1] == \
        [r["outcome"] for r in serial_run[2] if r["case_id"] != 1]
    # An error row is finished (a rerun does not retry it) ...
    rc, text, _ = run_cli(["campaign", spec, "--out", out, "--json"])
    assert rc == 0 and strict_json(text)["errors"] == 1
    # ... unless asked: its new row replaces it (no duplicate).
    monkeypatch.setattr(cases_module, "_fly_single", real)
    rc, text, err = run_cli(["campaign", spec, "--out", out, "--workers", "1", "--retry-errors",
                             "--json"])
    assert rc == 0, err
    assert strict_json(text)["errors"] == 0 and strict_json(text)["run"]["ran"] == 1
    assert without_timing(_rows(out)) == without_timing(serial_run[2])


@pytest.mark.parametrize("change, fragment", [
    (lambda t: t.replace("seed: 3", "seed: 4"), "holds a campaign of another spec"),
    (lambda t: t.replace("duration: 2.0", "duration: 2.5"), "holds a campaign of another spec"),
])
def test_a_changed_spec_in_the_same_directory_is_an_error(serial_run, tmp_path, change,
                                                           fragment):
    out = serial_run[0]
    spec = write_spec(tmp_path / "changed.yaml", change(TINY))
    before = sorted(os.listdir(out / "results"))
    rc, text, err = run_cli(["campaign", spec, "--out", out])
    assert rc == 2 and text == "" and fragment in err and err.count("\n") == 1
    assert sorted(os.listdir(out / "results")) == before


def test_a_changed_configuration_is_an_error(serial_run, tiny_spec, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("vehicle:\n  mass: 0.52\n")
    rc, _, err = run_cli(["campaign", tiny_spec, "--out", serial_run[0], "--config", cfg])
    assert rc == 2 and "was run with another configuration" in err


def test_a_second_writer_is_refused(serial_run, tiny_spec):
    from rotorloss_drake.campaign.load import load_campaign
    from rotorloss_drake.campaign.results import ResultsError
    camp = load_campaign(tiny_spec)
    with ResultStore.open(serial_run[0], camp):
        with pytest.raises(ResultsError, match="another campaign run is writing"):
            ResultStore.open(serial_run[0], camp)


def test_sigint_to_a_running_pool_saves_whole_parts(tmp_path):
    """A real Ctrl-C (SIGINT to the process group, as a terminal sends it) during a
    2-worker run: exit status 130 within seconds, one line, only whole parts, and
    every saved row is the row the case gives when flown alone."""
    import signal
    import subprocess
    import sys
    import time

    from rotorloss_drake.campaign.cases import make_task, run_case
    from rotorloss_drake.campaign.load import load_campaign
    spec = write_spec(tmp_path / "s.yaml", TINY.replace("cases: 4", "cases: 400"))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "rotorloss_drake", "campaign", str(spec),
                             "--out", str(out), "--workers", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            # A CI shell may start us with SIGINT ignored, which the
                            # child would inherit: give it the default disposition.
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        time.sleep(8.0)  # the pool starts (~2 s) and flies cases
        os.killpg(proc.pid, signal.SIGINT)
        t0 = time.monotonic()
        text, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130 and text == "", err
    assert time.monotonic() - t0 < 15.0
    assert "interrupted (Ctrl-C);" in err and "rerun the same command to resume" in err
    assert err.count("\n") == 1, err
    assert all(n.startswith("part-") for n in os.listdir(out / "results"))
    saved = _rows(out)
    assert len(saved) < 400
    camp = load_campaign(spec)
    for r in saved[:1] + saved[-1:]:
        alone = run_case(make_task(camp, r["case_id"]))
        assert without_timing([alone]) == without_timing([r])
