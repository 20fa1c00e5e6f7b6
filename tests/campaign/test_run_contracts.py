"""The run contracts on real (short) flights: the same rows on 1 worker, 2
workers and a Dask LocalCluster; the summary's keys; one case rerun alone
(--json, --html); the figures; the report of a results directory."""

import json
import math
import os

from campaign_util import run_cli, strict_json, without_timing

from rotorloss_drake.campaign.results import COLUMN_NAMES, ResultStore


def test_serial_run_rows_and_summary(serial_run):
    out, s, rows = serial_run
    assert [r["case_id"] for r in rows] == [0, 1, 2, 3]
    for k in ("cases", "done", "errors", "recovered", "recovery_rate", "by_failed",
              "throughput_cases_per_s", "out"):
        assert k in s, k
    assert s["cases"] == s["done"] == 4 and s["errors"] == 0 and s["out"] == str(out)
    assert s["throughput_cases_per_s"] > 0
    for g in s["by_failed"].values():
        assert {"n", "recovered", "rate", "ci95"} <= set(g)
        lo, hi = g["ci95"]
        assert 0.0 <= lo <= g["rate"] <= hi <= 1.0
    assert sum(g["n"] for g in s["by_failed"].values()) == 4
    assert set(s["by_failed"]) <= {"4", "2,4"}
    for r in rows:
        assert set(r) == set(COLUMN_NAMES)
        assert r["outcome"] in ("recovered", "crashed", "not_settled") and r["error"] is None
        assert r["failed"] in ("4", "2,4") and 0.0 <= r["failure_time"] <= 0.2
        assert 0.95 <= r["mass_scale"] <= 1.05 and r["wall_s"] > 0
        # The failure met the cruise: at most 3 m/s^2 of braking for <= 0.2 s.
        assert r["speed_at_failure_m_s"] >= r["speed"] - 3.0 * r["failure_time"] - 0.05
        assert math.isclose(math.hypot(r["body_rate_x"], r["body_rate_y"], r["body_rate_z"]),
                            r["body_rate"], abs_tol=1e-12)
        assert (r["min_altitude_m"] < 0.0) == r["crashed"]  # ground contact: z < 0
        assert r["min_altitude_m"] <= r["altitude"] + 0.05
        if r["outcome"] == "recovered":
            assert r["final_error_m"] <= 0.3 and r["settle_time_s"] is not None
    m = json.loads((out / "campaign.json").read_text())
    assert {"spec", "spec_hash", "config_hash", "versions"} <= set(m)
    assert {"rotorloss_drake", "drake"} <= set(m["versions"]) and m["spec"]["cases"] == 4


def test_two_worker_process_pool_gives_the_same_rows(serial_run, tiny_spec, tmp_path):
    rc, text, err = run_cli(["campaign", tiny_spec, "--out", tmp_path / "p", "--workers", "2",
                             "--json"])
    assert rc == 0, err
    assert strict_json(text)["run"]["workers"] == 2
    rows = ResultStore.reader(tmp_path / "p").read_rows()
    assert without_timing(rows) == without_timing(serial_run[2])


def test_dask_local_cluster_gives_the_same_rows(serial_run, tiny_spec, tmp_path):
    rc, text, err = run_cli(["campaign", tiny_spec, "--out", tmp_path / "d", "--dask",
                             "local:2", "--json"])
    assert rc == 0, err
    s = strict_json(text)
    assert s["run"]["backend"] == "dask local:2" and s["run"]["workers"] == 2
    rows = ResultStore.reader(tmp_path / "d").read_rows()
    assert without_timing(rows) == without_timing(serial_run[2])


def test_one_case_alone_reproduces_its_row(serial_run, tiny_spec):
    out, _, rows = serial_run
    rc, text, err = run_cli(["campaign", tiny_spec, "--case", "2", "--json", "--out", out])
    assert rc == 0, err
    r = strict_json(text)
    assert r["matches_stored"] is True and r["differs_in"] == []
    assert without_timing([{k: r[k] for k in COLUMN_NAMES}]) == without_timing([rows[2]])
    rc, text, _ = run_cli(["campaign", tiny_spec, "--case", "2"])  # the human form
    assert rc == 0 and text.startswith(f"case 2: {rows[2]['outcome']}")


def test_one_case_html_replay(tiny_spec, tmp_path):
    html = tmp_path / "case1.html"
    rc, text, err = run_cli(["campaign", tiny_spec, "--case", "1", "--html", html, "--json"])
    assert rc == 0, err
    assert strict_json(text)["html"] == str(html)
    page = html.read_text(encoding="utf-8")
    assert "MeshCat" in page and len(page) > 10_000


def test_plot_and_report(serial_run, tiny_spec, tmp_path):
    out, s, rows = serial_run
    # A finished campaign rerun: nothing flies, the summary and figures come from DIR.
    rc, text, err = run_cli(["campaign", tiny_spec, "--out", out, "--workers", "2", "--plot",
                             "--json"])
    assert rc == 0, err
    again = strict_json(text)
    assert again["done"] == 4 and "run" not in again and again["throughput_cases_per_s"] is None
    names = sorted(os.path.basename(f) for f in again["files"])
    assert names == ["failing_cases.md", "histograms.png", "recovery_map.png"]
    for f in again["files"]:
        assert os.path.getsize(f) > 200
    failing = (out / "figures" / "failing_cases.md").read_text()
    for r in rows:
        assert (f"| {r['case_id']} |" in failing) == (r["outcome"] != "recovered")
    rc, text, err = run_cli(["campaign", "--report", out, "--json"])
    assert rc == 0, err
    rep = strict_json(text)
    assert rep["by_failed"] == s["by_failed"] and rep["recovered"] == s["recovered"]
    rc, text, _ = run_cli(["campaign", "--report", out])
    assert rc == 0 and "rotors lost" in text and "95 % interval" in text
