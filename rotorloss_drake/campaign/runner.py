"""Running a campaign's unfinished cases on an Executor, writing rows as they finish.

The runner keeps a bounded window of submitted cases (twice the workers,
plus two), so Ctrl-C stops promptly and cancels what has not started.
Finished rows are buffered and written as one Parquet part every
``batch_rows`` rows or ``flush_s`` seconds, and always when the run ends -
normally, on Ctrl-C, or when the executor breaks (a worker process killed):
no finished case is lost, and a rerun resumes with the cases not yet written.
"""

import concurrent.futures as cf
import dataclasses as dc
import time

from .cases import WorkerMismatch, error_row, execute_case, make_task
from .executors import SerialExecutor


class CampaignStopped(RuntimeError):
    """The executor failed (not a case): the finished rows are saved."""


@dc.dataclass
class RunStats:
    """What one run did (the summary's throughput and overhead)."""

    ran: int = 0  # cases flown and written by this run
    elapsed_s: float = 0.0  # wall time of the run [s]
    simulation_s: float = 0.0  # sum over cases of the time in simulate_flight / run_mission [s]
    case_wall_s: float = 0.0  # sum over cases of their wall time in the worker [s]
    workers: int = 1
    backend: str = "serial"
    interrupted: bool = False

    def as_dict(self) -> dict:
        d = dc.asdict(self)
        slots = self.workers * self.elapsed_s
        d["throughput_cases_per_s"] = self.ran / self.elapsed_s if self.ran and \
            self.elapsed_s > 0 else None
        # Everything but the simulation, as a share of the case's wall time in
        # the worker, and of the worker time the run had (incl. dispatch, idle).
        d["case_overhead_fraction"] = 1.0 - self.simulation_s / self.case_wall_s \
            if self.case_wall_s > 0 else None
        d["run_overhead_fraction"] = 1.0 - self.simulation_s / slots \
            if self.ran and slots > 0 else None
        return d


def pending_ids(campaign, store, retry_errors: bool = False) -> list:
    """Case ids of the campaign without a row in ``store`` (and, with
    ``retry_errors``, those whose row is an error)."""
    rows = store.read_rows()
    done = {r["case_id"] for r in rows if not (retry_errors and r["outcome"] == "error")}
    return [i for i in range(campaign.spec.cases) if i not in done]


def _is_killed_worker(e: BaseException) -> bool:
    return type(e).__name__ == "KilledWorker"  # distributed.scheduler.KilledWorker


def run_campaign(campaign, store, backend, ids=None, *, retry_errors: bool = False,
                 progress=None, batch_rows: int = 50, flush_s: float = 10.0) -> RunStats:
    """Fly the cases ``ids`` (default: every unfinished one) on ``backend``
    (a :class:`.executors.Backend`), writing their rows into ``store``.

    ``progress(i, n)`` is called as cases finish.  Raises KeyboardInterrupt
    (after saving the finished rows) on Ctrl-C and :class:`CampaignStopped`
    when the executor fails."""
    if ids is None:
        ids = pending_ids(campaign, store, retry_errors)
    stats = RunStats(workers=backend.workers, backend=backend.label)
    t_start = time.perf_counter()
    todo = iter(ids)
    # Cases queued ahead of the workers; a serial executor runs each at
    # submit, so it takes one at a time and its rows are written as they end.
    window = 1 if isinstance(backend.executor, SerialExecutor) else 2 * backend.workers + 2
    in_flight = {}
    buffer = []
    last_write = time.monotonic()
    total = len(ids)

    def fill():
        while len(in_flight) < window:
            i = next(todo, None)
            if i is None:
                return
            in_flight[backend.executor.submit(execute_case, make_task(campaign, i))] = i

    def flush():
        nonlocal buffer, last_write
        if buffer:
            store.write_part(buffer)
            stats.ran += len(buffer)
            buffer = []
        last_write = time.monotonic()

    try:
        fill()
        while in_flight:
            done, _ = cf.wait(list(in_flight), timeout=flush_s,
                              return_when=cf.FIRST_COMPLETED)
            for fut in done:
                i = in_flight.pop(fut)
                if fut.cancelled():
                    continue
                try:
                    out = fut.result()
                except cf.BrokenExecutor as e:
                    raise CampaignStopped(f"a worker process died ({type(e).__name__}) while "
                                          f"case {i} ran")
                except WorkerMismatch as e:
                    raise CampaignStopped(str(e))
                except Exception as e:
                    if not _is_killed_worker(e):
                        raise CampaignStopped(f"case {i}: the executor failed: "
                                              f"{type(e).__name__}: {e}")
                    row = error_row(make_task(campaign, i), e)
                    row["error"] = ("KilledWorker: the case killed its worker process "
                                    "repeatedly (out of memory or a crash in native code)")
                    out = {"row": row, "sim_s": 0.0}
                buffer.append(out["row"])
                stats.simulation_s += out["sim_s"]
                stats.case_wall_s += out["row"]["wall_s"] or 0.0
                if progress is not None:
                    progress(stats.ran + len(buffer), total)
            if len(buffer) >= batch_rows or time.monotonic() - last_write >= flush_s:
                flush()
            fill()
    except BaseException:  # Ctrl-C, a broken executor: the finished rows are still saved
        stats.interrupted = True
        raise
    finally:
        for fut in in_flight:  # finished but not yet collected: keep them
            if fut.done() and not fut.cancelled() and fut.exception() is None:
                out = fut.result()
                buffer.append(out["row"])
                stats.simulation_s += out["sim_s"]
                stats.case_wall_s += out["row"]["wall_s"] or 0.0
            else:
                fut.cancel()
        flush()
        stats.elapsed_s = time.perf_counter() - t_start
        store.record_run({"finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                          "ran": stats.ran, "elapsed_s": round(stats.elapsed_s, 3),
                          "backend": stats.backend, "workers": stats.workers,
                          "interrupted": stats.interrupted})
    return stats
