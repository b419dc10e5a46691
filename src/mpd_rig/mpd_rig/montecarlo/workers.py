"""Where a Monte Carlo study's chunks run, and the study loop that stores each as it finishes.

In this process (:class:`InProcess`), on an embedded Dask ``LocalCluster`` of worker
processes, or on the workers of an existing Dask scheduler (:class:`DaskWorkers`). A chunk
runs the same code wherever it runs, so a seed gives the same results everywhere; a Dask
worker also returns its :func:`~mpd_rig.montecarlo.store.code_version`, and a chunk from other code
stops the study.

A remote scheduler is reached with the security of the Dask configuration (TLS:
``distributed.comm.tls.*``, e.g. ``DASK_DISTRIBUTED__COMM__TLS__CA_FILE``); connecting, and
waiting for a first worker, are bounded by ``distributed.comm.timeouts.connect``. Its workers
keep their own configuration: started with ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False``
they run a chunk as fast as the embedded cluster's workers do.
"""

from __future__ import annotations

import dataclasses
import socket
from asyncio import CancelledError
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from mpd_common.scenario import Scenario

from .store import StudyStore, code_version, study_identity
from .study import (
    CHUNK,
    DEFAULTS,
    Bounds,
    ChunkResult,
    Settings,
    bounds_for,
    chunk_seeds,
    chunk_sizes,
    run_chunk,
    study_result,
)

if TYPE_CHECKING:
    from distributed import Client


class WorkersError(Exception):
    """The Dask workers cannot run the study; the message says why."""


@dataclass(frozen=True)
class ChunkTask:
    """One chunk to run: its index in the study, its seed and its number of plants."""

    index: int
    seed: np.random.SeedSequence
    size: int


def run_on_worker(scenario: Scenario, bounds: Bounds, task: ChunkTask, chunk: int,
                  settings: Settings) -> tuple[str, str, ChunkResult]:
    """Run one chunk on a Dask worker: the worker's host name, its code version, the chunk."""
    return socket.gethostname(), code_version(), run_chunk(scenario, bounds, task.seed,
                                                           task.size, chunk, settings)


class InProcess:
    """Runs the chunks one after the other in this process."""

    description = "in process"

    def map(self, scenario: Scenario, bounds: Bounds, tasks: Iterable[ChunkTask], chunk: int,
            settings: Settings) -> Iterator[tuple[int, ChunkResult]]:
        """Each chunk's index and result, in task order."""
        for task in tasks:
            yield task.index, run_chunk(scenario, bounds, task.seed, task.size, chunk, settings)


class DaskWorkers:
    """Runs the chunks on the workers of a Dask client, all submitted at once."""

    def __init__(self, client: Client, description: str) -> None:
        self.client = client
        self.description = description

    def map(self, scenario: Scenario, bounds: Bounds, tasks: Iterable[ChunkTask], chunk: int,
            settings: Settings) -> Iterator[tuple[int, ChunkResult]]:
        """Each chunk's index and result, as they finish."""
        from distributed import as_completed

        futures = {self.client.submit(run_on_worker, scenario, bounds, task, chunk, settings,
                                      pure=False): task.index for task in tasks}
        mine = code_version()
        for future in as_completed(futures):
            index = futures.pop(future)
            try:
                host, version, result = future.result()
            except (Exception, CancelledError) as exc:
                raise WorkersError(f"chunk {index} failed on the Dask workers: "
                                   f"{type(exc).__name__}: {exc}") from None
            if version != mine:
                raise WorkersError(f"a worker on {host} runs other code ({version}; here "
                                   f"{mine}): install the same commit and requirements there")
            yield index, result


@contextmanager
def open_workers(workers: int | None = None, scheduler: str | None = None
                 ) -> Iterator[InProcess | DaskWorkers]:
    """In process (neither given), a LocalCluster of ``workers`` processes, or the workers of
    the Dask scheduler at ``scheduler``; closed on leaving."""
    if workers is None and scheduler is None:
        yield InProcess()
        return
    if workers is not None and scheduler is not None:
        raise WorkersError("give either a number of local workers or a scheduler, not both")
    import dask.config
    from distributed import Client, LocalCluster

    timeout = dask.config.get("distributed.comm.timeouts.connect")
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, ValueError, TypeError) as exc:
            raise WorkersError(f"cannot connect to the Dask scheduler at {scheduler!r}: "
                               f"{exc}") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=timeout)
            except OSError:  # TimeoutError
                raise WorkersError(f"the Dask scheduler at {scheduler} has no worker after "
                                   f"{timeout} (distributed.comm.timeouts.connect)") from None
            yield DaskWorkers(client, f"on the workers of {scheduler}")
        return
    if workers < 1:
        raise WorkersError(f"--workers needs at least one worker, got {workers}")
    try:
        # its HTTP server on a free port (not 8787), so that several clusters can run at once;
        # without the workers' sampling profiler (for the dashboard), which slows a chunk ~40 %
        with dask.config.set({"distributed.worker.profile.enabled": False}):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0")
    except (OSError, RuntimeError) as exc:
        raise WorkersError(f"cannot start a local Dask cluster of {workers} workers: "
                           f"{exc}") from None
    with cluster, Client(cluster) as client:
        yield DaskWorkers(client, f"on {workers} local worker process"
                                  f"{'es' if workers > 1 else ''}")


class Study:
    """One study: its chunks and its folder of partial results, checked and the stored chunks
    loaded on creation (a resume), the missing ones run by :meth:`run`."""

    def __init__(self, scenario: Scenario, n: int, seed: int, folder: Path,
                 chunk: int = CHUNK, settings: Settings = DEFAULTS) -> None:
        self.n, self.seed, self.chunk, self.settings = n, seed, chunk, settings
        self.scenario = dataclasses.replace(scenario, duration=settings.duration)
        self.bounds = bounds_for(scenario.name)
        self.sizes = chunk_sizes(n, chunk)
        self.seeds = chunk_seeds(seed, len(self.sizes))
        self.store = StudyStore(folder, study_identity(self.scenario, n, seed, chunk,
                                                       self.bounds, settings))
        self.done = {i: r for i in range(len(self.sizes))
                     if (r := self.store.load(i, self.seeds[i], self.sizes[i], chunk,
                                              settings.tau_0_error)) is not None}
        self.resumed = len(self.done)  #: chunks found in the folder

    def run(self, workers: InProcess | DaskWorkers,
            progress: Callable[[int, int], None] | None = None) -> dict:
        """Run the missing chunks on ``workers``, storing each as it finishes; the result.
        ``progress(plants done, N)`` first and after each chunk."""
        plants = sum(self.sizes[i] for i in self.done)
        if progress:
            progress(plants, self.n)
        tasks = [ChunkTask(i, self.seeds[i], self.sizes[i]) for i in range(len(self.sizes))
                 if i not in self.done]
        for index, result in workers.map(self.scenario, self.bounds, tasks, self.chunk,
                                         self.settings):
            self.store.save(index, result)
            self.done[index] = result
            plants += self.sizes[index]
            if progress:
                progress(plants, self.n)
        result = study_result(self.scenario.name, self.seed, self.bounds,
                              [self.done[i] for i in range(len(self.sizes))], self.settings)
        return result | {"chunk": self.chunk, "code_version": self.store.identity["code_version"]}
