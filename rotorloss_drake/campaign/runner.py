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

from ..batch import losses
from .batched import case_problem, execute_batch
from .cases import WorkerMismatch, error_row, execute_case, make_task
from .executors import SerialExecutor
from .sampler import case_parameters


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


def chunks(campaign, ids, batch: int):
    """``ids`` in the units a worker flies: one id each (``batch`` 1), or
    up to ``batch`` single-flight ids of one lost-rotor set together (a
    batch, :mod:`.batched`; ids taken in order, a set's unit sent once
    full, the rest at the end); a mission or a case a batch cannot fly
    goes alone, and every case of a configuration no batch flies."""
    if batch <= 1 or losses.unsupported(campaign.config) is not None:
        for i in ids:
            yield [i]
        return
    spec = campaign.spec
    open_ = {}
    for i in ids:
        p = case_parameters(spec, i)
        if case_problem(p, spec.mission) is not None:
            yield [i]
            continue
        key = tuple(sorted(p["failed"]))
        unit = open_.setdefault(key, [])
        unit.append(i)
        if len(unit) >= batch:
            yield open_.pop(key)
    for unit in open_.values():
        yield unit


def run_campaign(campaign, store, backend, ids=None, *, retry_errors: bool = False,
                 progress=None, batch_rows: int = 50, flush_s: float = 10.0,
                 batch: int = 1) -> RunStats:
    """Fly the cases ``ids`` (default: every unfinished one) on ``backend``
    (a :class:`.executors.Backend`), writing their rows into ``store``.
    ``batch`` > 1: single flights of one lost-rotor set are flown up to that
    many in one diagram (:func:`chunks`, :func:`.batched.execute_batch`).

    ``progress(i, n)`` is called as cases finish.  Raises KeyboardInterrupt
    (after saving the finished rows) on Ctrl-C and :class:`CampaignStopped`
    when the executor fails."""
    if ids is None:
        ids = pending_ids(campaign, store, retry_errors)
    stats = RunStats(workers=backend.workers, backend=backend.label)
    t_start = time.perf_counter()
    todo = chunks(campaign, ids, int(batch))
    # Cases queued ahead of the workers; a serial executor runs each at
    # submit, so it takes one at a time and its rows are written as they end.
    window = 1 if isinstance(backend.executor, SerialExecutor) else 2 * backend.workers + 2
    in_flight = {}
    buffer = []
    last_write = time.monotonic()
    total = len(ids)

    def fill():
        while len(in_flight) < window:
            unit = next(todo, None)
            if unit is None:
                return
            tasks = [make_task(campaign, i) for i in unit]
            fut = backend.executor.submit(execute_case, tasks[0]) if batch <= 1 else \
                backend.executor.submit(execute_batch, tasks)
            in_flight[fut] = unit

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
                unit = in_flight.pop(fut)
                i = unit[0] if len(unit) == 1 else unit
                if fut.cancelled():
                    continue
                try:
                    outs = _outs(fut.result())
                except cf.BrokenExecutor as e:
                    raise CampaignStopped(f"a worker process died ({type(e).__name__}) while "
                                          f"case {i} ran")
                except WorkerMismatch as e:
                    raise CampaignStopped(str(e))
                except Exception as e:
                    if not _is_killed_worker(e):
                        raise CampaignStopped(f"case {i}: the executor failed: "
                                              f"{type(e).__name__}: {e}")
                    outs = []
                    for j in unit:
                        row = error_row(make_task(campaign, j), e)
                        row["error"] = ("KilledWorker: the case killed its worker process "
                                        "repeatedly (out of memory or a crash in native code)")
                        outs.append({"row": row, "sim_s": 0.0})
                for out in outs:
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
                for out in _outs(fut.result()):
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


def _outs(result) -> list:
    """A unit's results as a list (one case: its dict; a batch: its list)."""
    return result if isinstance(result, list) else [result]
