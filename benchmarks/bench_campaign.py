"""Campaign throughput on 1 and 2 local workers and on a 2-worker Dask
LocalCluster, measured in the same run (issue 8).

The same in-flight campaign (every single rotor and both opposing pairs,
cruise 0-3 m/s, any heading, delay 0.05-0.2 s, +-10 % mass and inertia,
+-5 % thrust coefficient) is flown into a fresh results directory on each
backend, after the workers have imported the package (start-up is not
timed).  Printed:

- throughput [cases/s] and the speed-up over 1 worker (target >= 1.8x on 2);
- the per-case overhead: everything in the case's wall time in the worker
  but ``simulate_flight`` (sampling, the cruise state, the row), as a share
  of that wall time (target <= 5 %);
- the run overhead: 1 - (simulation time) / (workers x elapsed), which adds
  dispatch, Parquet writes and idle workers at the end of the run;
- the simulation time per case on each backend (a case slower on 2 workers
  than on 1 means the CPUs are shared: other processes, or Dask's own);
- for scale, the diagram build inside ``simulate_flight`` (designs cached),
  as a share of a mean case.

Ratios are printed, never asserted.  Run:
    python benchmarks/bench_campaign.py [--cases 24] [--duration 10]
"""

import argparse
import os
import tempfile
import time

SPEC = """\
cases: {cases}
seed: 8
duration: {duration}
factors:
  failed: [[1], [2], [3], [4], [1, 3], [2, 4]]
  failure_time: [0.0, 0.3]
  speed: [0.0, 3.0]
  heading_deg: [0.0, 360.0]
  detection_delay: [0.05, 0.2]
  mass_scale: [0.9, 1.1]
  inertia_scale: [0.9, 1.1]
  thrust_coefficient_scale: [0.95, 1.05]
"""


def _warm():
    """Import what a case needs (run in each worker before timing)."""
    import rotorloss_drake.campaign.cases  # noqa: F401
    import rotorloss_drake.simulate  # noqa: F401
    return os.getpid()


def _run(camp, workers=None, dask=None):
    from rotorloss_drake.campaign.executors import open_backend
    from rotorloss_drake.campaign.results import ResultStore
    from rotorloss_drake.campaign.runner import run_campaign
    with open_backend(workers, dask) as backend:
        for f in [backend.executor.submit(_warm) for _ in range(2 * backend.workers)]:
            f.result()
        with tempfile.TemporaryDirectory() as d, ResultStore.open(os.path.join(d, "o"),
                                                                  camp) as store:
            stats = run_campaign(camp, store, backend)
            rows = store.read_rows()
    return stats.as_dict(), rows


def _build_time(camp, repeats=5) -> float:
    """Mean time to build one case's closed loop, designs cached [s]."""
    from rotorloss_drake.builders import build_closed_loop
    from rotorloss_drake.failure import RotorFailure
    build_closed_loop(camp.config, failures=[RotorFailure([4], 0.1)])
    t0 = time.perf_counter()
    for _ in range(repeats):
        build_closed_loop(camp.config, failures=[RotorFailure([4], 0.1)])
    return (time.perf_counter() - t0) / repeats


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=24)
    ap.add_argument("--duration", type=float, default=10.0, help="[s] after the failure")
    a = ap.parse_args()
    from rotorloss_drake.campaign.spec import load_campaign
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "bench.yaml")
        with open(path, "w") as f:
            f.write(SPEC.format(cases=a.cases, duration=a.duration))
        camp = load_campaign(path)
    load = os.getloadavg()[0]
    print(f"campaign: {a.cases} in-flight cases of {a.duration:g} s after the failure; "
          f"{os.cpu_count()} CPUs, load average {load:.2f} before the run"
          + ("  (other processes are busy: the speed-ups understate)" if load > 0.5 else ""))
    results = {}
    for label, kw in (("1 worker (in process)", {"workers": 1}),
                      ("2 workers (process pool)", {"workers": 2}),
                      ("2 workers (Dask LocalCluster)", {"dask": "local:2"})):
        results[label] = _run(camp, **kw)
        s = results[label][0]
        print(f"{label:<31} {s['throughput_cases_per_s']:.3f} cases/s  elapsed "
              f"{s['elapsed_s']:.1f} s  simulation {s['simulation_s'] / s['ran']:.3f} s/case  "
              f"per-case overhead "
              f"{100 * s['case_overhead_fraction']:.2f} %  run overhead "
              f"{100 * s['run_overhead_fraction']:.1f} %")
    base = results["1 worker (in process)"]
    for label in ("2 workers (process pool)", "2 workers (Dask LocalCluster)"):
        s, rows = results[label]
        same = [{k: v for k, v in r.items() if k != "wall_s"} for r in rows] == \
            [{k: v for k, v in r.items() if k != "wall_s"} for r in base[1]]
        ratio = s["throughput_cases_per_s"] / base[0]["throughput_cases_per_s"]
        print(f"speed-up {label}: {ratio:.2f}x (target >= 1.8x); rows identical to 1 worker: "
              f"{same}")
    mean_case = base[0]["case_wall_s"] / max(base[0]["ran"], 1)
    b = _build_time(camp)
    print(f"mean case {mean_case:.3f} s; diagram build inside simulate_flight {1e3 * b:.1f} ms "
          f"= {100 * b / mean_case:.1f} % of a case (designs cached; counted as simulation)")
    print(f"per-case overhead (target <= 5 %): "
          f"{100 * base[0]['case_overhead_fraction']:.2f} % on 1 worker")


if __name__ == "__main__":
    main()
