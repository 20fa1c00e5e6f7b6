"""The in-flight campaign as a user runs it, one by one and batched (issue 23):
``rotorloss campaign examples/campaigns/inflight.yaml --cases 0-(K-1)
--workers 1 --out DIR [--batch N]``, each run a fresh subprocess timed by its
wall clock (interpreter start-up, imports and the controller designs
included; the designs come from a warm persistent cache in both).

Printed: the wall time and cases/s of each, the ratio batched / one by one
(cases per second on one core), and how the rows compare: outcomes equal,
and the largest difference of each measure [m, s] (the batch splits every
vehicle's integrator steps at the others' failure and end times, so the
measures agree to the integrator's local error, not to round-off).  Ratios
are printed, never asserted.  Run (other load on the machine shows in the
times; compare the ratio of one run):
    python benchmarks/bench_campaign_batch.py [--cases 256] [--batch 128] [--compiled]

``--compiled`` adds the batched run with ``simulation.compiled_plant: true``
(the plant's derivative by the kernel generated from dynamics.py,
rotorloss_drake.codegen), compared with the same two references.
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

RUN = "import sys; from rotorloss_drake.cli import main; sys.exit(main(sys.argv[1:]))"
SPEC = "examples/campaigns/inflight.yaml"
MEASURES = ("altitude_lost_m", "min_altitude_m", "max_excursion_m", "settle_time_s",
            "final_error_m", "speed_at_failure_m_s", "detection_delay_s", "saturation_fraction")


def run(out, cases, batch, config=None):
    argv = ["campaign", SPEC, "--cases", f"0-{cases - 1}", "--workers", "1", "--out", out,
            "--quiet"]
    if config:
        argv += ["--config", config]
    if batch > 1:
        argv += ["--batch", str(batch)]
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", RUN, *argv], capture_output=True, text=True,
                       check=False)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"rotorloss {' '.join(argv)} failed ({p.returncode}): {p.stderr}")
    return wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=256, help="cases 0 .. K-1 of the spec")
    ap.add_argument("--batch", type=int, default=128, help="--batch N of the batched run")
    ap.add_argument("--compiled", action="store_true",
                    help="also the batched run with simulation.compiled_plant: true")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    os.chdir(root)
    from rotorloss_drake.campaign.results import ResultStore

    with tempfile.TemporaryDirectory() as tmp:
        compiled = os.path.join(tmp, "compiled.yaml")
        with open(compiled, "w") as f:
            f.write("simulation:\n  compiled_plant: true\n")
        run(os.path.join(tmp, "warm"), 6, 1)  # the designs into the persistent cache
        run(os.path.join(tmp, "warm_c"), 2, 1, compiled)  # and the compiled plant
        runs = [("one by one", 1, None), (f"--batch {args.batch}", args.batch, None)]
        if args.compiled:
            runs.append((f"--batch {args.batch} compiled", args.batch, compiled))
        walls, rows = {}, {}
        for label, batch, config in runs:
            out = os.path.join(tmp, label.replace(" ", "_"))
            walls[label] = run(out, args.cases, batch, config)
            rows[label] = {r["case_id"]: r for r in ResultStore.reader(out).read_rows()}
    for label, w in walls.items():
        print(f"{label:26s} {w:8.1f} s  {args.cases / w:6.2f} cases/s")
    a_label, a = next(iter(rows.items()))
    for b_label, b in list(rows.items())[1:]:
        print(f"ratio (cases/s, {b_label} / {a_label}): {walls[a_label] / walls[b_label]:.2f}")
        compare(a, b)
    if args.compiled:
        b_label, c_label = list(rows)[1:]
        print(f"ratio (cases/s, {c_label} / {b_label}): {walls[b_label] / walls[c_label]:.2f}")


def compare(a, b):
    """Outcomes equal, and the largest difference of each measure."""
    same = sum(a[i]["outcome"] == b[i]["outcome"] for i in a)
    print(f"outcomes equal: {same} of {len(a)}")
    for k in MEASURES:
        d = [abs(a[i][k] - b[i][k]) for i in a
             if a[i][k] is not None and b[i][k] is not None
             and math.isfinite(a[i][k]) and math.isfinite(b[i][k])]
        none = sum((a[i][k] is None) != (b[i][k] is None) for i in a)
        print(f"  {k:22s} largest difference {max(d) if d else 0.0:.2e}"
              + (f"  ({none} rows None in one only)" if none else ""))


if __name__ == "__main__":
    main()
