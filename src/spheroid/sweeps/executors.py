"""Executors: where the simulations of a sweep run.

An executor runs a *task* — a picklable callable ``point dict -> result dict`` — on many
points and yields each outcome as it finishes, in completion order. It knows nothing about
the physics, the design or the results store; the engine (:mod:`.engine`) does not know
where the task runs. Three executors:

:class:`SerialExecutor`
    In the calling process, one point after another (debugging, reference results).
:class:`ProcessExecutor`
    A pool of local worker processes (default: one per core). Each worker runs one point
    at a time, so the parent knows exactly which point a worker holds; a worker that dies
    (killed, out of memory, segfault) costs only that point, which is retried on a fresh
    worker up to ``retries`` times and then reported as ``crashed``.
:class:`DaskExecutor`
    A Dask distributed cluster given by its scheduler address, or a
    :class:`~distributed.LocalCluster` started on demand. When a worker dies the
    scheduler reschedules its tasks until ``distributed.scheduler.allowed-failures``
    deaths (0 on the on-demand cluster, the scheduler's setting — default 3 — on an
    external one) and then reports ``KilledWorker``; the point is then submitted again up
    to ``retries`` times before it is reported as ``crashed``. The scheduler charges a
    death to every task it had sent to the dead worker; the on-demand cluster sends one
    task per worker thread at a time (``worker-saturation`` 1.0) so that only the running
    point is charged — set the same on an external scheduler for the same guarantee.
    Dask is an optional extra.

Every outcome is a dict with at least ``status`` and ``message``; an exception raised by
the task is caught in the worker and returned as status ``error`` with the exception's
type and text, so a bad point never stops a sweep.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import signal
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from multiprocessing.connection import wait
from typing import Any

from ..errors import ConfigError

__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor",
           "call_task", "EXECUTORS", "DASK_INSTALL_HINT"]

EXECUTORS = ("serial", "process", "dask")
DASK_INSTALL_HINT = ("the Dask executor needs the optional dependency dask[distributed]; "
                     "install it with  pip install 'spheroid[dask]'  (or "
                     "pip install 'dask[distributed]'), or use the serial or process executor")

Task = Callable[[dict[str, float]], Mapping[str, Any]]
Outcome = dict[str, Any]


def call_task(task: Task, point: dict[str, float]) -> Outcome:
    """Run ``task(point)`` and return its result dict; never raises.

    An exception becomes ``{"status": "error", "message": "<Type>: <text>"}``. The wall
    time of the call is added as ``wall_s``.
    """
    t0 = time.perf_counter()
    try:
        result = task(point)
        if not isinstance(result, Mapping):
            out = {"status": "error",
                   "message": f"task returned {type(result).__name__}, expected a dict"}
        else:
            out = dict(result)
    except Exception as exc:  # a failed point is a recorded outcome, not a crash
        out = {"status": "error", "message": f"{type(exc).__name__}: {exc}"}
    out.setdefault("status", "success")
    out.setdefault("message", "")
    out["wall_s"] = time.perf_counter() - t0
    return out


def _crashed(attempts: int, why: str) -> Outcome:
    return {"status": "crashed",
            "message": f"{why}; gave up after {attempts} attempt(s). The point may need more "
                       "memory or time than a worker has; rerun with --retry-failed to try "
                       "it again"}


class Executor:
    """Interface: :meth:`map` yields ``(index, outcome, attempts)`` as points finish."""

    name = "executor"

    def map(self, task: Task, items: Iterable[tuple[int, dict[str, float]]],
            retries: int = 2) -> Iterator[tuple[int, Outcome, int]]:
        raise NotImplementedError

    def describe(self) -> str:
        return self.name


class SerialExecutor(Executor):
    """Run every point in the calling process, in order."""

    name = "serial"

    def map(self, task, items, retries=2):
        for index, point in items:
            yield index, call_task(task, point), 1


# --------------------------------------------------------------------------- processes

def _worker_main(conn) -> None:
    """Body of a worker process.

    Messages: ``("task", task)`` sets the task of the current map; ``("run", index,
    point)`` runs it and answers ``(index, outcome)``; ``None`` ends the worker. A task
    that cannot be loaded here (e.g. a function defined in a notebook, which workers cannot
    import) makes every point answer status ``error`` with the reason, instead of the
    worker dying over and over.
    """
    # Ctrl-C goes to the whole process group; the parent decides what to do.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    task = None
    task_error = ""
    while True:
        try:
            raw = conn.recv_bytes()
        except (EOFError, OSError):
            return
        try:
            msg = pickle.loads(raw)
        except Exception as exc:  # only the task can fail to load; points are plain data
            task, task_error = None, (
                f"the task could not be loaded in the worker process ({type(exc).__name__}: "
                f"{exc}); define it in an importable module (not in __main__ of a notebook "
                "or an interactive session) or use executor='serial'")
            continue
        if msg is None:
            return
        if msg[0] == "task":
            task, task_error = msg[1], ""
            continue
        _, index, point = msg
        if task is None:
            conn.send((index, {"status": "error", "message": task_error or "no task"}))
        else:
            conn.send((index, call_task(task, point)))


class _Worker:
    __slots__ = ("process", "conn", "item")

    def __init__(self, process, conn):
        self.process = process
        self.conn = conn
        self.item: tuple[int, dict] | None = None

    def send(self, msg) -> None:
        try:
            self.conn.send(msg)
        except OSError:
            pass  # the worker is dead; its sentinel reports it in the next wait

    def stop(self, timeout: float) -> None:
        self.send(None)
        self.process.join(timeout=timeout)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout=1.0)
        self.conn.close()


def _check_picklable(task) -> None:
    try:
        pickle.dumps(task)
    except Exception as exc:
        raise ConfigError(
            f"the sweep task {task!r} cannot be sent to worker processes ({type(exc).__name__}: "
            f"{exc}); use a top-level function or an instance of a top-level class (not a "
            "lambda or a nested function), or executor='serial'") from exc


def _default_start_method() -> str:
    return "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"


def _exit_reason(exitcode: int | None) -> str:
    if exitcode is None:
        return "the worker process stopped responding"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"the worker process was killed by {name}"
    return f"the worker process exited with code {exitcode}"


class ProcessExecutor(Executor):
    """A pool of local worker processes, one point per worker at a time.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes (default: ``os.cpu_count()``).
    start_method : str, optional
        :mod:`multiprocessing` start method; default ``"forkserver"`` where available
        (workers fork from a server that has already imported spheroid, so replacing a
        dead worker is cheap), else ``"spawn"``. ``"fork"`` is avoided because the parent
        may hold threads (progress bar, Dask client).

    Notes
    -----
    Workers are started for each :meth:`map` and stopped after it, unless the executor
    is opened (:meth:`open`, or ``with ProcessExecutor(...) as ex:``): then they live
    until :meth:`close`, which saves the start-up for callers that map many small batches
    (an optimiser's generations).
    """

    name = "process"

    def __init__(self, workers: int | None = None, start_method: str | None = None):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise ConfigError(f"'workers' must be a positive integer, got {workers!r}")
        self.workers = workers or os.cpu_count() or 1
        self.start_method = start_method or _default_start_method()
        if self.start_method not in mp.get_all_start_methods():
            raise ConfigError(f"start_method {self.start_method!r} is not available here; "
                              f"allowed: {', '.join(mp.get_all_start_methods())}")
        self._pool: list[_Worker] | None = None

    def describe(self) -> str:
        return f"process ({self.workers} workers)"

    def open(self, retries: int = 2) -> ProcessExecutor:
        """Keep the worker processes alive between :meth:`map` calls."""
        if self._pool is None:
            self._pool = []
        return self

    def close(self) -> None:
        """Stop the workers kept by :meth:`open`."""
        pool, self._pool = self._pool, None
        for w in pool or []:  # one still busy (a map stopped by Ctrl-C) is killed
            w.stop(timeout=2.0 if w.item is None else 0.05)

    def __enter__(self) -> ProcessExecutor:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def _start(self, ctx) -> _Worker:
        parent_conn, child_conn = ctx.Pipe(duplex=True)
        proc = ctx.Process(target=_worker_main, args=(child_conn,), daemon=True,
                           name="spheroid-sweep-worker")
        proc.start()
        child_conn.close()
        return _Worker(proc, parent_conn)

    def map(self, task, items, retries=2):
        _check_picklable(task)
        ctx = mp.get_context(self.start_method)
        if self.start_method == "forkserver":
            ctx.set_forkserver_preload(["__main__", "spheroid", "spheroid.sweeps",
                                        "spheroid.sweeps._warm"])
        queue: deque[tuple[int, dict]] = deque(items)
        attempts: dict[int, int] = {}
        persistent = self._pool is not None
        workers: list[_Worker] = []
        if persistent:
            for w in self._pool:
                if w.process.is_alive():
                    workers.append(w)
                else:
                    w.conn.close()
            self._pool[:] = workers

        def assign(w: _Worker) -> None:
            if queue:
                index, point = queue.popleft()
                attempts[index] = attempts.get(index, 0) + 1
                w.item = (index, point)
                w.send(("run", index, point))

        def new_worker() -> _Worker:
            w = self._start(ctx)
            w.send(("task", task))
            workers.append(w)
            return w

        clean = False
        try:
            for w in workers:
                w.send(("task", task))
            while len(workers) < min(self.workers, len(queue)):
                new_worker()
            for w in workers:
                assign(w)
            while True:
                busy = [w for w in workers if w.item is not None]
                if not busy:
                    break
                ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
                for w in busy:
                    if w.conn not in ready and w.process.sentinel not in ready:
                        continue
                    got = None
                    try:
                        if w.conn.poll():
                            got = w.conn.recv()
                    except (EOFError, OSError):
                        got = None
                    if got is not None:
                        index, out = got
                        w.item = None
                        assign(w)
                        yield index, out, attempts[index]
                        continue
                    # The worker died while holding its point: only that point is lost.
                    index, point = w.item
                    w.process.join(timeout=5.0)
                    reason = _exit_reason(w.process.exitcode)
                    w.conn.close()
                    workers.remove(w)
                    if attempts[index] <= retries:
                        queue.appendleft((index, point))
                    if queue:
                        assign(new_worker())
                    if attempts[index] > retries:
                        yield index, _crashed(attempts[index], reason +
                                              " while running this point"), attempts[index]
            clean = True
        finally:
            keep = []
            for w in workers:
                # a worker still busy (the caller stopped early) would answer the next map
                if persistent and clean and w.item is None and w.process.is_alive():
                    keep.append(w)
                else:  # a busy one (Ctrl-C, an error) is killed: its point is lost anyway
                    w.stop(timeout=2.0 if w.item is None else 0.05)
            if persistent and self._pool is not None:
                self._pool[:] = keep


# --------------------------------------------------------------------------- Dask

def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ConfigError(DASK_INSTALL_HINT) from exc
    return distributed


class DaskExecutor(Executor):
    """Run points on a Dask distributed cluster.

    Parameters
    ----------
    address : str, optional
        Scheduler address, e.g. ``"tcp://10.0.0.5:8786"``. Without it a
        :class:`~distributed.LocalCluster` of worker processes is started on loopback for
        the duration of :meth:`map` and stopped afterwards.
    workers : int, optional
        Workers of the on-demand local cluster (default: ``os.cpu_count()``); ignored with
        ``address``.
    client : distributed.Client, optional
        An existing client to use (then neither ``address`` nor ``workers`` apply and the
        client is left open).
    window : int, optional
        Points in flight at a time (default: 4 per worker thread, at least 16); bounds the
        scheduler's memory for very large sweeps.
    """

    name = "dask"

    def __init__(self, address: str | None = None, workers: int | None = None, *,
                 client: Any = None, window: int | None = None):
        _import_distributed()
        if address is not None and (not isinstance(address, str) or "://" not in address):
            raise ConfigError(f"Dask scheduler address {address!r} must look like "
                              "'tcp://host:port'")
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise ConfigError(f"'workers' must be a positive integer, got {workers!r}")
        self.address = address
        self.workers = workers
        self.client = client
        self.window = window
        self._session: tuple[Any, list] | None = None

    def open(self, retries: int = 2) -> DaskExecutor:
        """Connect (or start the local cluster) now and keep it until :meth:`close`."""
        if self._session is None:
            self._session = self._connect(retries)
        return self

    def close(self) -> None:
        """Close the client and local cluster opened by :meth:`open`."""
        if self._session is not None:
            _, to_close = self._session
            self._session = None
            for obj in to_close:
                try:
                    obj.close()
                except Exception:  # closing a broken cluster must not hide the real error
                    pass

    def __enter__(self) -> DaskExecutor:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def describe(self) -> str:
        if self.client is not None:
            return f"dask (client {self.client.scheduler.address})"
        if self.address:
            return f"dask (scheduler {self.address})"
        return f"dask (local cluster, {self.workers or os.cpu_count()} workers)"

    def _connect(self, retries: int):
        distributed = _import_distributed()
        import dask

        if self.client is not None:
            return self.client, []
        if self.address is not None:
            client = distributed.Client(self.address, timeout="30s")
            return client, [client]
        # The scheduler counts a worker's death against every task it had sent to that
        # worker. worker-saturation 1.0 sends a single-threaded worker one task at a time,
        # so a death is charged to the point that was running only; allowed-failures 0
        # surfaces the first death (KilledWorker) and the retries are counted here.
        with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                              "distributed.scheduler.worker-saturation": 1.0}):
            cluster = distributed.LocalCluster(
                n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1,
                processes=True, host="127.0.0.1", dashboard_address=None)
            client = distributed.Client(cluster)
        return client, [client, cluster]

    def map(self, task, items, retries=2):
        distributed = _import_distributed()
        KilledWorker = distributed.KilledWorker
        if self._session is not None:
            client, to_close = self._session[0], []
        else:
            client, to_close = self._connect(retries)
        pending: deque[tuple[int, dict]] = deque(items)
        attempts: dict[int, int] = {}
        running: dict[Any, tuple[int, dict]] = {}
        try:
            n_threads = sum(client.nthreads().values()) or 1
            window = self.window or max(16, 4 * n_threads)

            def submit(index, point):
                attempts[index] = attempts.get(index, 0) + 1
                fut = client.submit(call_task, task, point, pure=False)
                running[fut] = (index, point)
                return fut

            first = [submit(*pending.popleft()) for _ in range(min(window, len(pending)))]
            # with_results: results are gathered in batches in the background instead of
            # one blocking round trip per future
            done_iter = distributed.as_completed(first, with_results=True, raise_errors=False)
            for fut, res in done_iter:
                index, point = running.pop(fut)
                status = fut.status
                if status == "finished" and isinstance(res, Mapping):
                    fut.release()
                    if pending:
                        done_iter.add(submit(*pending.popleft()))
                    yield index, res, attempts[index]
                    continue
                exc = res if isinstance(res, BaseException) else None
                if exc is None and status == "error":
                    try:
                        exc = fut.exception(timeout=10)
                    except Exception as err:  # the exception itself could not be fetched
                        exc = err
                fut.release()
                if attempts[index] > retries:
                    why = ("Dask workers died while running this point (KilledWorker)"
                           if isinstance(exc, KilledWorker) else
                           f"Dask task {status}: {type(exc).__name__}: {exc}")
                    if pending:
                        done_iter.add(submit(*pending.popleft()))
                    yield index, _crashed(attempts[index], why), attempts[index]
                else:
                    done_iter.add(submit(index, point))
        finally:
            if running:
                client.cancel(list(running))
            for obj in to_close:
                try:
                    obj.close()
                except Exception:  # closing a broken cluster must not hide the real error
                    pass


def make_executor(executor: str | Executor | None = None, *, workers: int | None = None,
                  scheduler: str | None = None) -> Executor:
    """An executor from a name (``"serial"``, ``"process"``, ``"dask"``) or instance.

    ``scheduler`` (a Dask scheduler address) implies ``"dask"``. The default is
    ``"process"`` with all cores.
    """
    if isinstance(executor, Executor):
        return executor
    if executor is None:
        executor = "dask" if scheduler else "process"
    if executor not in EXECUTORS:
        raise ConfigError(f"executor {executor!r} is unknown; allowed: {', '.join(EXECUTORS)}")
    if scheduler is not None and executor != "dask":
        raise ConfigError(f"a Dask scheduler address was given but executor = {executor!r}; "
                          "drop --scheduler or use the dask executor")
    if executor == "serial":
        return SerialExecutor()
    if executor == "process":
        return ProcessExecutor(workers)
    return DaskExecutor(scheduler, workers)


