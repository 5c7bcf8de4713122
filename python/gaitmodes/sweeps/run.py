"""Running a sweep: chunks through the engine, locally or on Dask, resumable, planned up front."""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..checks import count, max_threads, refuse
from ..fields import EXTRA_DIMS, FIELDS
from ..files import atomic, check_folder, write_fault
from ..simulation import ensemble
from .lock import LOCK_FILES, folder_lock
from .spec import SweepSpec, load_spec
from .store import (
    PROGRESS,
    STORE,
    chunk_digest,
    create_store,
    damaged_chunks,
    open_store,
    read_progress,
    stored_spec,
    write_chunk,
    write_progress,
)

__all__ = ["MAX_RUNS", "MAX_STORE_BYTES", "plan", "run_chunk", "sweep"]

Record = Callable[[int, int, dict[str, np.ndarray]], None]
"""Stores one finished chunk ``(a, b, results)``."""


DASHBOARD = "127.0.0.1:0"
"""Where a local cluster's scheduler serves HTTP: loopback, a port of its own."""
SCHEDULER_ADDRESS = re.compile(r"(tcp|tls|inproc|ws|wss)://\S+")
"""What a dask scheduler's address looks like."""
SCHEDULER_TIMEOUT = 5
"""Seconds to wait for a dask scheduler to answer."""


def run_chunk(spec_json: str, a: int, b: int, threads: int = 0) -> dict[str, np.ndarray]:
    """Integrate and analyse grid points ``a..b`` (all seeds): one engine call.

    A pure function of the spec and the range, so any process may run it.
    """
    spec = SweepSpec.model_validate_json(spec_json)
    seeds = spec.run.seeds
    cases = [spec.params_at(p) for p in range(a, b)]
    params = [c[0] for c in cases for _ in range(seeds)]
    omegas = [c[1] for c in cases for _ in range(seeds)]
    ens = ensemble(
        params,
        omegas,
        n=len(params),
        t_end=spec.run.t_end,
        window=spec.run.window,
        dt=spec.run.dt,
        method=spec.run.method,
        seed=spec.run.seed,
        init=spec.run.init,
        first_id=a * seeds,
        threads=threads,
    )
    shape = (b - a, seeds)
    return {
        name: arr.reshape((*shape, *(EXTRA_DIMS[d] for d in FIELDS[name][0])))
        for name, arr in ens.run_fields().items()
    }


MAX_RUNS = 10**7
"""Sweeps of more runs than this need ``yes=True`` (``--yes``)."""


MAX_STORE_BYTES = 10 * 10**9
"""Sweeps whose store would exceed this need ``yes=True`` (``--yes``)."""


_STEPS_PER_SECOND = 4.0e7
"""Trajectory-steps per second per core, for the up-front time estimate: the
slow phase of a noisy ensemble in benches/RESULTS.md (0.85·10⁸ on 2 cores),
less the gait analysis. A sweep of examples/basin_omega.toml measured 6·10⁷."""


def plan(spec: SweepSpec, threads: int = 0) -> dict[str, Any]:
    """What a sweep will cost: runs, store size and an estimated time, before it starts."""
    per_run = sum(
        np.dtype(dtype).itemsize * math.prod(EXTRA_DIMS[d] for d in more)
        for more, dtype, *_ in FIELDS.values()
    )
    steps = spec.n_runs * round(spec.run.t_end / spec.run.dt)
    cores = threads or os.cpu_count() or 1
    return {
        "n_runs": spec.n_runs,
        "n_chunks": math.prod(-(-n // b) for n, b in zip(spec.shape, spec.block(), strict=True)),
        "store_bytes": per_run * spec.n_runs,
        "estimated_s": steps / (_STEPS_PER_SECOND * cores),
    }


def _check_plan(cost: dict[str, Any], yes: bool) -> None:
    if yes:
        return
    if cost["n_runs"] > MAX_RUNS:
        raise refuse(
            "grid",
            f"{cost['n_runs']:.3g} runs",
            f"at most {MAX_RUNS:.0e} runs without --yes (about "
            f"{cost['store_bytes'] / 1e9:.3g} GB and {cost['estimated_s'] / 3600:.3g} h)",
        )
    if cost["store_bytes"] > MAX_STORE_BYTES:
        raise refuse(
            "grid",
            f"{cost['store_bytes'] / 1e9:.3g} GB",
            f"a store of at most {MAX_STORE_BYTES / 1e9:g} GB without --yes",
        )


def sweep(
    spec: SweepSpec | str | Path | dict[str, Any],
    out: str | Path = "sweep",
    *,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    threads: int = 0,
    progress: bool | Callable[[int, int], None] = False,
    format: Literal["zarr", "netcdf"] = "zarr",
    yes: bool = False,
) -> Any:
    """Run a sweep into ``out/sweep.zarr`` and return it as an xarray Dataset.

    Parameters
    ----------
    spec : SweepSpec, path, TOML text or dict
        What to run.
    out : path
        Output folder: ``sweep.zarr`` and ``progress.json``. A new sweep needs
        a new or empty folder.
    resume : bool
        Finish a sweep that was stopped: every chunk recorded as done is
        checked against its checksum, and what is missing or damaged is
        recomputed. A store written by a different spec is refused.
    scheduler : str, optional
        Address of a running dask.distributed scheduler (``tcp://host:8786``).
    workers : int, optional
        Start a local dask.distributed cluster of this many worker processes.
    threads : int
        Engine threads per chunk (0: all cores; under Dask, 1 per worker thread).
    progress : bool or callable
        A progress bar, or ``progress(runs_done, runs_total)`` after each chunk.
    format : {"zarr", "netcdf"}
        ``"netcdf"`` also writes the finished dataset to ``out/sweep.nc``
        (the Zarr store stays, as the resumable working copy).
    yes : bool
        Run a sweep of more than :data:`MAX_RUNS` runs or a store over
        :data:`MAX_STORE_BYTES` (refused otherwise, before anything is written).

    Returns
    -------
    xarray.Dataset
        Dimensions: one per swept parameter, ``seed``, ``leg``, ``mode``.
    """
    if format not in ("zarr", "netcdf"):
        raise refuse("format", format, "'zarr', 'netcdf'")
    threads = count("threads", threads, low=0, high=max_threads())
    if workers is not None:
        workers = count("workers", workers, low=1, high=max_threads())
    if scheduler is not None and not (
        isinstance(scheduler, str) and SCHEDULER_ADDRESS.fullmatch(scheduler)
    ):
        raise refuse("scheduler", scheduler, "an address such as tcp://host:8786")
    spec = spec if isinstance(spec, SweepSpec) else load_spec(spec)
    _check_plan(plan(spec, threads), yes)
    out = check_folder("out", out, create=True)
    # What the run and the reading back import, imported before anything is
    # written: an import that fails (for want of memory) leaves no store.
    import xarray  # noqa: F401
    import zarr  # noqa: F401

    store = out / STORE
    if resume or out.exists():
        _check_out(out, spec, resume)  # refused before anything is written, the lock included
    with Runner(scheduler, workers, threads) as run:  # connected before anything is written
        out.mkdir(parents=True, exist_ok=True)
        with folder_lock(out):
            _check_out(out, spec, resume)  # again, under the lock: another sweep may have begun
            if not store.exists():
                try:
                    create_store(out, spec)
                except OSError as exc:
                    raise write_fault(store, exc) from None
                if (out / PROGRESS).exists():
                    (out / PROGRESS).unlink()  # from a store that never was whole
            prog = read_progress(out)
            damaged = set(damaged_chunks(store, spec, prog)) if prog["done"] else set()
            prog = {"digest": spec.digest(), **prog}
            prog["done"] = [e for e in prog["done"] if (e[0], e[1]) not in damaged]
            done = {(a, b) for a, b, _ in prog["done"]}
            todo = [c for c in spec.chunks() if c not in done]
            total = spec.n_runs
            finished = sum((b - a) * spec.run.seeds for a, b in done)
            tick = sweep_bar(progress, total)
            tick(finished)

            def record(a: int, b: int, res: dict[str, np.ndarray]) -> None:
                nonlocal finished
                try:
                    write_chunk(store, spec, a, b, res)
                    prog["done"].append([a, b, chunk_digest(res)])
                    write_progress(out, prog)  # after the data: a chunk marked done is stored
                except OSError as exc:
                    # Resumable: a chunk is done only once its data and its record are.
                    raise write_fault(store, exc) from None
                finished += (b - a) * spec.run.seeds
                tick(finished)

            try:
                run(spec, todo, record)
            finally:
                tick(None)
            ds = open_store(store).load()
            if format == "netcdf":
                with atomic(out / "sweep.nc") as tmp:
                    ds.to_netcdf(tmp, engine="scipy")
    return ds


def _check_out(out: Path, spec: SweepSpec, resume: bool) -> None:
    """Refuse an ``out`` that holds another sweep, or no sweep to resume."""
    store = out / STORE
    if resume:
        if not (store.exists() or (out / f".{STORE}.partial").exists()):
            raise refuse("out", str(out), "a folder that holds a sweep to resume (none is here)")
        if store.exists():
            have = stored_spec(out).digest()
            if have != spec.digest():
                raise refuse(
                    "out",
                    str(out),
                    f"a sweep of this spec (the store there is of a different spec: digest "
                    f"{have}, this spec {spec.digest()}); refusing to mix them",
                )
    elif not out.is_dir() or any(p.name not in LOCK_FILES for p in out.iterdir()):
        raise refuse(
            "out", str(out), "a new or empty folder (or --resume to finish the sweep there)"
        )


class Runner:
    """Runs chunks locally or on Dask; the connection is made on entry."""

    def __init__(self, scheduler: str | None, workers: int | None, threads: int) -> None:
        self.scheduler, self.workers, self.threads = scheduler, workers, threads
        self.client: Any = None
        self.cluster: Any = None

    def __enter__(self) -> Callable[..., None]:
        if not (self.scheduler or self.workers):
            return self._local
        from distributed import Client, LocalCluster

        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=SCHEDULER_TIMEOUT)
            except (OSError, TimeoutError) as exc:
                raise refuse(
                    "scheduler",
                    self.scheduler,
                    f"the address of a running dask scheduler (none answered within "
                    f"{SCHEDULER_TIMEOUT} s: {type(exc).__name__})",
                ) from None
        else:
            import logging
            import signal

            # The workers' processes start with Ctrl-C ignored: a terminal's
            # Ctrl-C reaches its whole process group, and this process, which
            # stops them, is the one that answers it (no worker's traceback).
            before = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                self.cluster = LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=True,
                    # The workers' own logs (a Ctrl-C's cancelled tasks, a heartbeat
                    # that meets the closing scheduler) are not the sweep's output: a
                    # task's failure reaches the sweep as its exception all the same.
                    silence_logs=logging.CRITICAL,
                    # The scheduler's HTTP server (a dashboard with bokeh, /health
                    # without) on a free loopback port: by default it takes 8787
                    # on every interface, and two sweeps at once fight over it.
                    dashboard_address=DASHBOARD,
                )
            finally:
                signal.signal(signal.SIGINT, before)
            self.client = Client(self.cluster)
        return self._dask

    def __exit__(self, kind: Any, *exc: Any) -> None:
        if kind is not None and issubclass(kind, KeyboardInterrupt):
            # Stopping the cluster mid-task: its cancelled tasks are expected.
            import logging

            logging.getLogger("distributed").setLevel(logging.ERROR)
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def _local(self, spec: SweepSpec, todo: list[tuple[int, int]], record: Record) -> None:
        spec_json = spec.model_dump_json()
        for a, b in todo:
            record(a, b, run_chunk(spec_json, a, b, self.threads))

    def _dask(self, spec: SweepSpec, todo: list[tuple[int, int]], record: Record) -> None:
        spec_json = spec.model_dump_json()
        jobs = [(f"chunk-{a}-{b}", (spec_json, a, b, 1)) for a, b in todo]
        self.map(run_chunk, jobs, lambda key, res: record(*_span(key), res))

    def map(
        self,
        fn: Callable[..., Any],
        jobs: list[tuple[str, tuple[Any, ...]]],
        record: Callable[[str, Any], None],
        processes: int = 1,
    ) -> None:
        """``record(key, fn(*args))`` for each job ``(key, args)``, as each finishes.

        On the Dask client when there is one; else in this process
        (``processes`` 1) or a pool of that many worker processes. A job is
        recorded only once its result is whole; on Ctrl-C the jobs in
        flight are dropped (the pool's workers, or the cluster's, stop).
        """
        if self.client is not None:
            from distributed import as_completed

            futures = {
                self.client.submit(fn, *args, pure=False, key=key): key for key, args in jobs
            }
            # On Ctrl-C, leaving the context closes the client and the cluster,
            # which stops the tasks in flight; their results are never recorded.
            for fut in as_completed(futures):
                record(futures[fut], fut.result())
            return
        if processes <= 1:
            for key, args in jobs:
                record(key, fn(*args))
            return
        import multiprocessing as mp

        # Fresh interpreters (spawn): no state forked from this one. The
        # workers leave Ctrl-C to this process, which ends them at once.
        pool = mp.get_context("spawn").Pool(processes, initializer=_ignore_sigint)
        try:
            for key, res in pool.imap_unordered(_call, [(fn, key, args) for key, args in jobs]):
                record(key, res)
        except BaseException:
            pool.terminate()
            raise
        else:
            pool.close()
        finally:
            pool.join()


def _ignore_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _call(job: tuple[Callable[..., Any], str, tuple[Any, ...]]) -> tuple[str, Any]:
    fn, key, args = job
    return key, fn(*args)


def _span(key: str) -> tuple[int, int]:
    """The chunk ``(a, b)`` of a job key ``chunk-a-b``."""
    _, a, b = key.split("-")
    return int(a), int(b)


def sweep_bar(progress: Any, total: int) -> Callable[[int | None], None]:
    if callable(progress):
        return lambda done: None if done is None else progress(done, total)
    if not progress:
        return lambda done: None
    from ..progress import progress_bar

    return progress_bar("runs", total, rate="runs", transient=False)
