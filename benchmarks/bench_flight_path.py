"""The CLI's flight path in one process (issue 23): ``simulate_flight``, with
its loggers and measures, as ``rotorloss simulate`` calls it, timed without
the process start-up and numba's machine-code load that make the CLI's own
benchmark (``bench_cli_simulate.py``) noisy for the compiled forms.

Each measurement is a fresh process that flies the flight once to warm
every cache, then a 1 s and an 11 s flight twice each; the difference of
the best of each is the cost of 10 simulated seconds.  With ``--against
DIR`` the same runs with another checkout's package first on PYTHONPATH
(for example ``git worktree add /tmp/before HEAD~1``), interleaved, and
the ratio of the two real-time factors is printed per round.  Ratios are
printed, never asserted.  Run:
    python benchmarks/bench_flight_path.py [--form fast|fused|default]
        [--failed 4] [--rounds 3] [--against DIR]
"""

import argparse
import os
import statistics
import subprocess
import sys

FORMS = {
    "default": {},
    "fused": {"fused_controller": True},
    "fast": {"fused_controller": True, "compiled_controller": True, "compiled_plant": True},
}

CHILD = """
import sys, time
from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.simulate import simulate_flight
cfg = Config()
for k, v in {form}.items():
    setattr(cfg.simulation, k, v)
failed = {failed}
kw = ({{"failures": [RotorFailure(list(failed), 0.5)]}} if {in_flight} else
      {{"initial_failed": failed}})
def run(T):
    t0 = time.perf_counter()
    simulate_flight(cfg, start=(0, 0, 3), goal=(1.5, -1, 3), duration=T, **kw)
    return time.perf_counter() - t0
run(11.0)
short = min(run(1.0) for _ in range(2))
long_ = min(run(11.0) for _ in range(2))
print(10.0 / (long_ - short))
"""


def rtf(form: str, failed: tuple, in_flight: bool, code=None) -> float:
    env = dict(os.environ)
    if code is not None:
        env["PYTHONPATH"] = os.pathsep.join([code] + [q for q in [env.get("PYTHONPATH")] if q])
    src = CHILD.format(form=FORMS[form], failed=tuple(failed), in_flight=in_flight)
    p = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True, env=env,
                       cwd=code, check=False)
    if p.returncode != 0:
        raise SystemExit(f"the flight failed ({p.returncode}): {p.stderr}")
    return float(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--form", choices=sorted(FORMS), default="fast")
    ap.add_argument("--failed", default="4", help="lost rotors, e.g. 4 or 2,4 ('' healthy)")
    ap.add_argument("--in-flight", action="store_true", help="lost at 0.5 s, not from the start")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--against", metavar="DIR", default=None)
    a = ap.parse_args(argv)
    if a.rounds < 1:
        ap.error(f"--rounds must be at least 1, got {a.rounds}")
    if a.against is not None and not os.path.isdir(os.path.join(a.against, "rotorloss_drake")):
        ap.error(f"--against {a.against!r}: not a checkout (no rotorloss_drake/ in it)")
    failed = tuple(int(r) for r in a.failed.split(",") if r.strip())
    this, that = [], []
    for i in range(a.rounds):
        this.append(rtf(a.form, failed, a.in_flight))
        line = f"  round {i + 1}: RTF {this[-1]:5.1f}"
        if a.against is not None:
            that.append(rtf(a.form, failed, a.in_flight, os.path.abspath(a.against)))
            line += f"   {a.against} RTF {that[-1]:5.1f}   this / that {this[-1] / that[-1]:4.2f}"
        print(line, flush=True)
    what = f"form {a.form}, lost {list(failed) or 'none'}{' in flight' if a.in_flight else ''}"
    line = f"simulate_flight, 10 simulated s, {what}: median RTF {statistics.median(this):5.1f}"
    if that:
        ratios = [x / y for x, y in zip(this, that)]
        line += (f"; against {a.against}: median RTF {statistics.median(that):5.1f}, "
                 f"median ratio {statistics.median(ratios):4.2f}")
    print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
