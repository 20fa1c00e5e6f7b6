"""``rotorloss campaign``: a fault campaign (run, resume, rerun one case, report)."""

import contextlib
import os
import sys
import warnings

from ..campaign.executors import MAX_WORKERS
from ..campaign.load import parse_ids
from ..campaign.spec import MAX_CASES
from .checks import number

NAME = "campaign"
HELP = ("Fly the cases a campaign spec (YAML) samples - in-flight rotor losses over failure "
        "times, cruise speeds, headings, detection delays and vehicle uncertainty, or whole "
        "missions - on a local process pool (--workers) or a Dask cluster (--dask), writing "
        "one Parquet row per case under --out DIR/results as cases finish.  Rerunning the "
        "same command resumes (finished cases are skipped); a changed spec in the same DIR is "
        "an error.  --case ID reruns one case and prints its row (--html FILE: its replay); "
        "--report DIR summarises existing results.  Guide: docs/campaigns.md.")
EXAMPLE = ("rotorloss campaign examples/campaigns/tiny.yaml --out out/tiny --workers 2 --plot; "
           "rotorloss campaign examples/campaigns/tiny.yaml --case 3 --json")


def add_arguments(p):
    p.add_argument("spec", nargs="?", metavar="SPEC.yaml", help="the campaign spec (YAML)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="results directory (created; rerun with the same DIR to resume)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=number(1, MAX_WORKERS, integer=True), default=None,
                       metavar="N",
                       help="local worker processes (default: the CPUs available; 1 = in "
                            "this process)")
    where.add_argument("--dask", metavar="ADDRESS", default=None,
                       help="run on a Dask scheduler (tcp://HOST:8786), or local:N for a "
                            "LocalCluster of N single-threaded worker processes")
    p.add_argument("--batch", type=number(1, 1024, integer=True), default=1, metavar="N",
                   help="fly up to N single-flight cases of one lost-rotor set in one "
                        "diagram (batched systems; rows agree with those flown one by one "
                        "to the integrator's local error; default 1: one by one)")
    p.add_argument("--case", type=number(0, MAX_CASES - 1, integer=True), default=None,
                   metavar="ID", help="rerun case ID alone (in this process) and print its row")
    p.add_argument("--cases", metavar="IDS", default=None,
                   help="fly only these case ids into --out (e.g. 2,20,25-30): a partial "
                        "campaign, to rerun a study's failing cases or a sample of it")
    p.add_argument("--plot", action="store_true",
                   help="draw the recovery map, histograms and failing-case list into "
                        "DIR/figures")
    p.add_argument("--report", metavar="DIR", default=None,
                   help="summarise (and with --plot draw) the results in DIR; runs nothing")
    p.add_argument("--retry-errors", action="store_true",
                   help="rerun the cases whose row is an error (their new rows replace them)")
    from .viz import add_viz_arguments
    add_viz_arguments(p)


def _viz_given(args) -> str | None:
    for opt, v in (("--html", args.html), ("--meshcat", args.meshcat),
                   ("--host", args.host)):
        if v:
            return opt
    return None


def check(args, config, outputs):
    from ..campaign.load import load_campaign
    from ..campaign.results import MANIFEST, check_compatible, read_manifest, versions
    from ..yamlio import one_line
    del config  # the campaign's configuration: the spec's config file or --config
    from .checks import Resolved
    r = Resolved(plot_target=None, campaign=None)
    viz = _viz_given(args)
    if args.report is not None:
        for opt, v in (("SPEC.yaml", args.spec), ("--out", args.out), ("--case", args.case),
                       ("--workers", args.workers), ("--dask", args.dask), (viz, viz),
                       ("--retry-errors", args.retry_errors), ("--config", args.config)):
            if v is not None and v is not False:
                raise ValueError(f"--report DIR summarises existing results: {opt} does not "
                                 "apply")
        read_manifest(args.report)  # a one-line error if DIR holds no campaign
        if args.plot:
            r.plot_target = outputs.directory("--plot", os.path.join(args.report, "figures"))
        return r
    if args.spec is None:
        raise ValueError("give the campaign spec (SPEC.yaml), or --report DIR")
    r.campaign = camp = load_campaign(args.spec, args.config)
    if args.noise is not None or args.noise_seed is not None or args.detector:
        # --noise, --noise-seed and --detector change the campaign's own
        # configuration (and so its hash: another results directory).
        from pydrake.common.yaml import yaml_dump_typed

        from .checks import apply_noise
        apply_noise(args, camp.config)
        if args.detector:
            camp.config.controller.detector = args.detector
        camp.config_text = yaml_dump_typed(camp.config)
    if args.cases is not None:
        if args.case is not None:
            raise ValueError("--cases flies a list into --out; --case reruns one: give one")
        parse_ids(args.cases, camp.spec.cases)  # a one-line error before any work
    if args.case is not None:
        if args.case >= camp.spec.cases:
            raise ValueError(f"--case {args.case}: the spec has cases 0-{camp.spec.cases - 1}")
        for opt, v in (("--workers", args.workers), ("--dask", args.dask),
                       ("--plot", args.plot), ("--retry-errors", args.retry_errors)):
            if v:
                raise ValueError(f"--case reruns one case in this process: {opt} does not apply")
        if args.out is not None and os.path.exists(os.path.join(args.out, MANIFEST)):
            check_compatible(args.out, camp)  # its stored row is then comparable
        from .viz import check_viz_arguments
        check_viz_arguments(args, outputs, r)
        return r
    if viz:
        raise ValueError(f"{viz} replays one case: give --case ID")
    if args.out is None:
        raise ValueError("give --out DIR (the results directory), or --case ID")
    if args.dask is not None:
        from ..campaign.executors import check_dask_address
        check_dask_address(args.dask)
    m = check_compatible(args.out, camp)
    if m is not None and m.get("versions") not in (None, versions()):
        warnings.warn(f"--out {one_line(args.out, 160)} was last run with {m['versions']}, "
                      f"now {versions()}: the rows may mix versions", stacklevel=2)
    if args.plot:
        r.plot_target = outputs.directory("--plot", os.path.join(args.out, "figures"))
    return r


def _report(args, resolved, outputs) -> dict:
    from ..campaign.report import write_report
    from ..campaign.results import ResultStore
    from ..campaign.summary import summarise
    store = ResultStore.reader(args.report)
    spec = store.manifest["spec"]
    rows = store.read_rows()
    s = summarise(rows, spec["cases"], store.out, None, spec["mission"])
    if args.plot:
        s["files"] = _plot(resolved, outputs, rows, spec["mission"], write_report)
    return s


def _plot(resolved, outputs, rows, mission, write_report) -> list:
    t = resolved.plot_target
    files = write_report([r for r in rows], outputs.stage(t), mission)
    return [t.final_of(f) for f in files]


def _one_case(args, resolved, outputs) -> dict:
    import time

    from ..campaign.cases import error_row, fly_case, make_task
    from ..campaign.results import COLUMN_NAMES, LATER_COLUMNS, TIMING_COLUMNS, ResultStore
    task = make_task(resolved.campaign, args.case)
    t0 = time.perf_counter()
    flight = None
    try:
        flight = fly_case(task)
        row = flight.row
    except Exception as e:  # the same error row a worker would write
        row = error_row(task, e)
    row["wall_s"] = time.perf_counter() - t0
    out = dict(row)
    if args.out is not None and os.path.isdir(os.path.join(args.out, "results")):
        stored = {r["case_id"]: r for r in ResultStore.reader(args.out).read_rows()}
        if args.case in stored:
            old = stored[args.case]
            diff = [k for k in COLUMN_NAMES if k not in TIMING_COLUMNS and old[k] != row[k]
                    and not (k in LATER_COLUMNS and old[k] is None)]
            out["matches_stored"] = not diff
            out["differs_in"] = diff
    from .viz import show, wanted
    if wanted(args):
        if flight is None:
            raise ValueError(f"case {args.case} raised ({row['error']}): no flight to replay")
        out.update(show(args, resolved, outputs, flight.t, flight.x, flight.failures,
                        flight.vehicle,
                        flight.world, flight.path))
    return out


def run(args, config, outputs, resolved):
    if args.report is not None:
        return _report(args, resolved, outputs)
    if args.case is not None:
        return _one_case(args, resolved, outputs)
    from ..campaign.executors import open_backend
    from ..campaign.report import write_report
    from ..campaign.results import ResultStore
    from ..campaign.runner import CampaignStopped, pending_ids, run_campaign
    from ..campaign.summary import summarise
    from .progress import progress_bar
    camp = resolved.campaign
    prefix = f"rotorloss {NAME}"
    # Nothing to fly (a finished campaign rerun): no workers are started.
    idle = os.path.exists(os.path.join(args.out, "campaign.json")) and not pending_ids(
        camp, ResultStore.reader(args.out), args.retry_errors)
    stats = None
    with contextlib.ExitStack() as stack:
        # The executor first: an unreachable Dask scheduler leaves no directory behind.
        backend = None if idle else stack.enter_context(open_backend(args.workers, args.dask))
        store = stack.enter_context(ResultStore.open(args.out, camp))
        ids = pending_ids(camp, store, args.retry_errors)
        if args.cases is not None:
            wanted = set(parse_ids(args.cases, camp.spec.cases))
            ids = [i for i in ids if i in wanted]
        if ids and backend is not None:
            try:
                with progress_bar(f"campaign ({backend.workers} workers)", len(ids),
                                  args.quiet) as bar:
                    stats = run_campaign(camp, store, backend, ids, progress=bar,
                                         batch=args.batch)
            except KeyboardInterrupt:
                n = len(store.read_rows())
                print(f"{prefix}: interrupted (Ctrl-C); {n} finished cases are saved in "
                      f"{args.out}: rerun the same command to resume", file=sys.stderr)
                raise SystemExit(130)
            except CampaignStopped as e:
                n = len(store.read_rows())
                print(f"{prefix}: stopped: {e}; {n} finished cases are saved in {args.out}: "
                      "rerun the same command to resume", file=sys.stderr)
                raise SystemExit(1)
        rows = store.read_rows()
        if len([r for r in rows if r["case_id"] < camp.spec.cases]) >= camp.spec.cases:
            store.compact()
    s = summarise(rows, camp.spec.cases, args.out, stats.as_dict() if stats else None,
                  camp.spec.mission)
    if args.plot:
        s["files"] = _plot(resolved, outputs,
                           [r for r in rows if r["case_id"] < camp.spec.cases],
                           camp.spec.mission, write_report)
    return s


def format_human(r):
    if "outcome" in r and "case_id" in r:  # one case
        lines = [f"case {r['case_id']}: {r['outcome']}" + (f" ({r['error']})" if r["error"]
                                                            else "")]
        for k, v in r.items():
            if k in ("case_id", "outcome", "error") or v is None:
                continue
            lines.append(f"  {k:<26} {v:.4g}" if isinstance(v, float) else f"  {k:<26} {v}")
        return "\n".join(lines)
    from ..campaign.summary import format_table
    return format_table(r)
