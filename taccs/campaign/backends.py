"""Back ends of a campaign: ``concurrent.futures.ProcessPoolExecutor`` and Dask distributed.

No scheduler of our own: the pool or the Dask scheduler places the runs; this module only restarts a broken
pool, isolates the runs that were in flight when it broke, and turns a worker's death into the run's
failure (see :mod:`taccs.campaign.runner`).
"""

from __future__ import annotations

import logging
import multiprocessing
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from taccs.campaign.worker import RunFunction, RunTask, execute, killed_failure, raised_failure

__all__ = ["dask_client", "run_dask", "run_process_pool"]

log = logging.getLogger(__name__)

#: Modules the forkserver imports once for all pool workers (ImportErrors are ignored there).
_PRELOAD = ("__main__", "taccs.campaign.worker", "taccs.case", "taccs.kinematics.robot")


def _mp_context(name: str | None) -> Any:
    if name is None:
        # forkserver: fast start, and safe with the threads of tqdm and Dask in the parent (fork is not).
        name = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(name)
    if name == "forkserver":
        # Workers fork from a server that imported these once: a restarted pool starts in milliseconds.
        ctx.set_forkserver_preload(list(_PRELOAD))
    return ctx


def run_process_pool(
    tasks: list[RunTask],
    run_fn: RunFunction,
    workers: int,
    on_result: Callable[[RunTask, dict[str, Any]], None],
    max_kills: int,
    mp_context: str | None,
) -> None:
    """Run ``tasks`` on a ProcessPoolExecutor, restarting it when a worker dies.

    At most ``workers`` runs are in flight, so each has a process and a broken pool names its suspects.
    After a break, the suspects run alone (one at a time) until cleared: a run that breaks the pool alone
    is the culprit, and one that reaches ``max_kills`` breaks is recorded as failed.
    """
    ctx = _mp_context(mp_context)
    pending: deque[RunTask] = deque(tasks)
    suspects: deque[RunTask] = deque()
    kills: dict[str, int] = {}
    inflight: dict[Future, RunTask] = {}
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    broken = False
    try:
        while pending or suspects or inflight:
            if broken and not inflight:
                pool.shutdown(wait=True, cancel_futures=True)
                pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
                broken = False
            if not broken:
                queue, limit = (suspects, 1) if suspects else (pending, workers)
                while queue and len(inflight) < limit:
                    task = queue.popleft()
                    try:
                        inflight[pool.submit(execute, task, run_fn)] = task
                    except BrokenProcessPool:
                        queue.appendleft(task)
                        broken = True
                        break
            if not inflight:
                continue
            done, _ = wait(inflight, return_when=FIRST_COMPLETED)
            for fut in done:
                task = inflight.pop(fut)
                try:
                    result = fut.result()
                except BrokenProcessPool as exc:
                    broken = True
                    kills[task.key] = kills.get(task.key, 0) + 1
                    if kills[task.key] >= max_kills:
                        log.warning("run %s killed its worker %d times: failed", task.key, kills[task.key])
                        on_result(task, killed_failure(task, kills[task.key], exc, "ProcessPoolExecutor"))
                    else:
                        suspects.append(task)
                    continue
                except Exception as exc:  # pickling of the task or run function, for example
                    result = raised_failure(task, exc)
                if kills.get(task.key):
                    result = {**result, "kills": kills[task.key]}
                on_result(task, result)
    except BaseException:
        # Interrupted (Ctrl-C, a full disk): do not wait for runs that may take minutes.
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def dask_client(scheduler: Any, workers: int, max_kills: int) -> tuple[Any, list[Any]]:
    """(client, things to close): an existing Client, a scheduler address, a cluster, or ``"local"``."""
    try:
        import dask
        import distributed
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError("the Dask back end needs dask[distributed]: pip install 'taccs[campaign]'") from exc
    if isinstance(scheduler, distributed.Client):
        return scheduler, []
    if isinstance(scheduler, str) and scheduler != "local":
        client = distributed.Client(scheduler)
        return client, [client]
    if scheduler == "local":
        # The scheduler reads allowed-failures when it starts: max_kills worker deaths give KilledWorker.
        with dask.config.set({"distributed.scheduler.allowed-failures": max(0, max_kills - 1)}):
            cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
        client = distributed.Client(cluster)
        return client, [client, cluster]
    client = distributed.Client(scheduler)  # a cluster object (LocalCluster, SLURMCluster, ...)
    return client, [client]


def run_dask(
    tasks: list[RunTask],
    run_fn: RunFunction,
    client: Any,
    on_result: Callable[[RunTask, dict[str, Any]], None],
) -> None:
    """Run ``tasks`` on a Dask distributed client; a KilledWorker becomes the run's failure."""
    import distributed

    # Runs start in the spec's order (a later one has a lower priority), as on the process pool: a worker
    # death fails every run queued on that worker, so a run that kills its worker must not be taken before
    # the healthy runs queued beside it (test_dask_local_cluster_worker_death failed once that way).
    futures = {client.submit(execute, t, run_fn, pure=False, priority=-k): t for k, t in enumerate(tasks)}
    try:
        for fut in distributed.as_completed(futures):
            task = futures[fut]
            if fut.status == "error":
                exc = fut.exception()
                if isinstance(exc, distributed.KilledWorker):
                    result = killed_failure(task, None, exc, "dask")
                else:
                    result = raised_failure(task, exc)
            else:
                result = fut.result()
            on_result(task, result)
            fut.release()
    finally:
        for fut in futures:
            if not fut.done():
                fut.cancel()
