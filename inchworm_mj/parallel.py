"""Independent simulations in parallel, one way for every command: each call is one Dask task.

By default the tasks run on an embedded ``LocalCluster``: one worker process per local core, one thread each (a
simulation is single-threaded and holds the GIL only between its MuJoCo steps: ``mj_step`` and the plugins' C
release it). ``--scheduler ADDRESS`` sends them to an existing Dask scheduler instead; its workers need this
package (same version) installed. ``--workers 1`` (with no scheduler) runs the calls one after another in the
command's own process, with no cluster at all.
"""

from __future__ import annotations

import logging
import os
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Sequence

from inchworm_mj.core.errors import ConfigError

SCHEDULER_TIMEOUT_S = 10.0
Calls = Sequence[tuple[Callable[..., Any], tuple]]


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on ``scheduler`` if given, else on a local cluster of ``workers`` processes."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler: cannot reach {scheduler!r} ({exc}); allowed: the address of a "
                              f"running Dask scheduler, e.g. tcp://host:8786") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=SCHEDULER_TIMEOUT_S)
            except TimeoutError:
                raise ConfigError(f"--scheduler: {scheduler!r} has no workers after {SCHEDULER_TIMEOUT_S:g} s; "
                                  f"allowed: a scheduler with workers (dask worker {scheduler})") from None
            yield client
        return
    with LocalCluster(n_workers=default_workers(workers), threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def default_workers(workers: int | None) -> int:
    """The workers simulations run on: ``--workers``, or the local cores (an outside scheduler's are not known here:
    counted as the local cores)."""
    return workers or os.cpu_count() or 1


class Runner:
    """``runner(calls)``: each ``(function, args)`` of ``calls`` run, the results in order, ``done(result)`` called
    as each ends; ``workers``: how many run at once."""

    def __init__(self, workers: int, run: Callable[[Calls], list]) -> None:
        self.workers, self._run = workers, run

    def __call__(self, calls: Calls) -> list:
        return self._run(calls)


@contextmanager
def task_runner(scheduler: str | None = None, workers: int | None = None,
                done: Callable[[Any], None] | None = None) -> Iterator[Runner]:
    """A :class:`Runner`: on a Dask cluster (``scheduler``, or a local one of ``workers`` processes, default all
    cores) the calls run at once; with ``workers`` 1 and no scheduler, one after another in this process."""
    report = done or (lambda result: None)
    if workers == 1 and not scheduler:
        def run_here(calls: Calls) -> list:
            results = []
            for function, args in calls:
                results.append(function(*args))
                report(results[-1])
            return results
        yield Runner(1, run_here)
        return
    from distributed import as_completed

    with dask_client(scheduler, workers) as client:
        def run_there(calls: Calls) -> list:
            futures = [client.submit(function, *args, pure=False) for function, args in calls]
            for future in as_completed(futures):
                report(future.result())
            return [f.result() for f in futures]
        yield Runner(len(client.scheduler_info()["workers"]), run_there)
