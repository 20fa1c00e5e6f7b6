"""Where cases run: every backend is a ``concurrent.futures.Executor``.

- ``--workers 1``: :class:`SerialExecutor`, in this process (no pickling,
  no start-up; a debugger and Ctrl-C work as usual).
- ``--workers N``: a local ``ProcessPoolExecutor`` of N processes, started
  with ``spawn`` (a fresh interpreter: Drake's threads and ``fork`` do not
  mix).
- ``--dask ADDRESS``: an existing ``dask.distributed`` scheduler
  (``dask scheduler`` and ``dask worker`` on other machines); the executor
  is ``Client(ADDRESS).get_executor()``.
- ``--dask local:N``: a ``LocalCluster(n_workers=N, threads_per_worker=1,
  processes=True)`` started for the run and stopped after it.

The runner (:mod:`.runner`) only calls ``submit`` and waits on the futures,
so the same code runs on each.
"""

import concurrent.futures as cf
import contextlib
import dataclasses as dc
import multiprocessing
import os
import re

from ..yamlio import one_line

# Seconds to wait for a Dask scheduler before giving up.
DASK_CONNECT_TIMEOUT = 5.0
MAX_WORKERS = 256
# Settings of the workers of a --dask local:N cluster (on a real cluster, set them
# on the workers: DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False dask worker ...).
DASK_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}


class SerialExecutor(cf.Executor):
    """Runs each call at ``submit``, in the calling thread."""

    def submit(self, fn, /, *args, **kwargs):
        f = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as e:
            f.set_exception(e)
        return f


@dc.dataclass
class Backend:
    """An executor and what the summary says about it."""

    executor: cf.Executor
    workers: int  # parallel slots
    label: str  # "serial", "process pool", "dask tcp://...", "dask local:2"

    def close(self, wait: bool = True) -> None:
        """Stop the executor; pending calls are cancelled."""
        ex = self.executor
        try:
            ex.shutdown(wait=wait, cancel_futures=True)
        except TypeError:  # Dask's ClientExecutor has no cancel_futures
            ex.shutdown(wait=wait)


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def check_dask_address(address: str) -> str:
    """``address`` if it is ``local:N`` or a scheduler address, else ValueError."""
    m = re.fullmatch(r"local:(\d+)", address)
    if m:
        n = int(m.group(1))
        if not 1 <= n <= MAX_WORKERS:
            raise ValueError(f"--dask {address}: local:N needs 1 <= N <= {MAX_WORKERS} workers")
        return address
    if not re.fullmatch(r"(tcp|tls|inproc|ws|wss|ucx)://[A-Za-z0-9_.:\[\]%/-]{1,300}|"
                        r"[A-Za-z0-9_.\[\]%-]{1,253}:\d{1,5}", address):
        raise ValueError(f"--dask {one_line(address, 80)!r}: give a scheduler address such as "
                         "tcp://HOST:8786, or local:N for a local cluster of N workers")
    return address


def _dask_client(address: str):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("--dask needs dask.distributed: pip install 'distributed>=2024.1'")
    import logging
    m = re.fullmatch(r"local:(\d+)", address)
    if m:
        import dask
        # Dask's statistical profiler interrupts the flight's thread every 10 ms
        # for the GIL; nobody reads it here (no dashboard), so it is off.
        with dask.config.set(DASK_WORKER_CONFIG):
            cluster = LocalCluster(n_workers=int(m.group(1)), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
        return Client(cluster), cluster
    try:
        client = Client(address, timeout=f"{DASK_CONNECT_TIMEOUT}s")
    except (OSError, TimeoutError) as e:
        raise ValueError(f"--dask {one_line(address, 80)}: cannot reach a Dask scheduler "
                         f"within {DASK_CONNECT_TIMEOUT:g} s ({one_line(e, 120)})")
    except Exception as e:  # something answered that is no Dask scheduler
        raise ValueError(f"--dask {one_line(address, 80)}: no Dask scheduler answers there "
                         f"({type(e).__name__}: {one_line(e, 120)})")
    return client, None


@contextlib.contextmanager
def open_backend(workers=None, dask=None):
    """A :class:`Backend` for ``--workers N`` or ``--dask ADDRESS`` (see the
    module docstring), closed on exit (pending calls cancelled)."""
    if dask:
        check_dask_address(dask)
        client, cluster = _dask_client(dask)
        try:
            n = sum(client.nthreads().values())
            if n == 0:
                try:
                    client.wait_for_workers(1, timeout=DASK_CONNECT_TIMEOUT)
                except (OSError, TimeoutError):
                    raise ValueError(f"--dask {one_line(dask, 80)}: the scheduler has no "
                                     "workers; start some with: dask worker ADDRESS")
                n = sum(client.nthreads().values())
            yield Backend(client.get_executor(), n, f"dask {dask}")
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return
    n = default_workers() if workers is None else int(workers)
    if n == 1:
        backend = Backend(SerialExecutor(), 1, "serial")
    else:
        backend = Backend(cf.ProcessPoolExecutor(
            n, mp_context=multiprocessing.get_context("spawn")), n, "process pool")
    ok = False
    try:
        yield backend
        ok = True
    finally:
        backend.close(wait=ok)
