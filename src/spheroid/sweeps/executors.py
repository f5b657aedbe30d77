"""Executors: where the simulations of a sweep run.

An executor runs a *task* — a picklable callable ``point dict -> result dict`` — on many
points and yields each outcome as it finishes, in completion order. It knows nothing about
the physics, the design or the results store; the engine (:mod:`.engine`) does not know
where the task runs. Points travel in **chunks** (:class:`ChunkPolicy`: automatic from the
measured per-task overhead and per-point cost, or a fixed size), so a scheduler's round
trip is paid once per chunk; a task with a ``batch(points)`` method runs a whole chunk in
one call (:func:`call_chunk`), and a failed point still fails alone. Three executors:

:class:`SerialExecutor`
    In the calling process, one point after another (debugging, reference results).
:class:`ProcessExecutor`
    A pool of local worker processes (default: one per core). Each worker holds one
    chunk at a time and marks the point it is running in shared memory, so the parent
    knows exactly which point a worker was running; a worker that dies (killed, out of
    memory, segfault) costs only that point, which is retried on a fresh worker up to
    ``retries`` times and then reported as ``crashed`` (the points of its chunk it had
    not started are sent again, uncharged).
:class:`DaskExecutor`
    A Dask distributed cluster given by its scheduler address, a client (e.g. of a
    dask-jobqueue SLURM/PBS cluster, :mod:`.cluster`), or a
    :class:`~distributed.LocalCluster` started on demand; one task per chunk. When a
    worker dies the scheduler reschedules its tasks until
    ``distributed.scheduler.allowed-failures`` deaths (0 on the on-demand cluster, the
    scheduler's setting — default 3 — on an external one) and then reports
    ``KilledWorker``. A lost chunk of several points charges none of them and sends each
    point again alone; a lost single point is submitted again up to ``retries`` times
    before it is reported as ``crashed``. The scheduler charges a death to every task it
    had sent to the dead worker; the on-demand cluster sends one task per worker thread at
    a time (``worker-saturation`` 1.0) so that only the running chunk is charged — set the
    same on an external scheduler for the same guarantee. Dask is an optional extra.

Every outcome is a dict with at least ``status`` and ``message``; an exception raised by
the task is caught in the worker and returned as status ``error`` with the exception's
type and text, so a bad point never stops a sweep.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import pickle
import signal
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from multiprocessing.connection import wait
from typing import Any

from ..core.errors import ConfigError
from ..core.status import RunStatus

__all__ = ["Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor", "make_executor",
           "call_task", "call_chunk", "run_chunk", "ChunkPolicy", "as_chunk_policy",
           "EXECUTORS", "DASK_INSTALL_HINT", "default_workers", "ENGINE_DASK_CONFIG"]

EXECUTORS = ("serial", "process", "dask")


def default_workers() -> int:
    """The CPU cores this process may run on (its affinity mask: a batch job's or a
    container's share, not every core of the machine)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - no affinity masks on this platform
        return max(1, os.cpu_count() or 1)
DASK_INSTALL_HINT = ("the Dask executor needs the optional dependency dask[distributed]; "
                     "install it with  pip install 'spheroid[dask]'  (or "
                     "pip install 'dask[distributed]'), or use the serial or process executor")

Task = Callable[[dict[str, float]], Mapping[str, Any]]
Outcome = dict[str, Any]


def _outcome(result: Any, t0: float) -> Outcome:
    """A task's result as an outcome dict (status, message, wall_s since ``t0``)."""
    if not isinstance(result, Mapping):
        out = {"status": "error",
               "message": f"task returned {type(result).__name__}, expected a dict"}
    else:
        out = dict(result)
    out.setdefault("status", "success")
    out.setdefault("message", "")
    out["wall_s"] = time.perf_counter() - t0
    return out


def _error(exc: BaseException, t0: float) -> Outcome:
    return {"status": "error", "message": f"{type(exc).__name__}: {exc}",
            "wall_s": time.perf_counter() - t0}


def call_task(task: Task, point: dict[str, float]) -> Outcome:
    """Run ``task(point)`` and return its result dict; never raises.

    An exception becomes ``{"status": "error", "message": "<Type>: <text>"}``. The wall
    time of the call is added as ``wall_s``.
    """
    t0 = time.perf_counter()
    try:
        result = task(point)
    except Exception as exc:  # a failed point is a recorded outcome, not a crash
        return _error(exc, t0)
    return _outcome(result, t0)


def call_chunk(task: Task, points: Sequence[dict[str, float]]) -> Iterator[Outcome]:
    """Run ``task`` on every point of a chunk; yield one outcome per point, in order.

    A task with a ``batch(points)`` method (an iterator of result dicts, one per point,
    in order, computed lazily) runs the whole chunk in one call: its set-up is shared
    by the chunk's points. Otherwise ``task(point)`` runs per point. Never raises (like
    :func:`call_task`): if the batch raises at point *k*, point *k* is recorded as
    ``error`` and the points after it run one by one, so a failed point fails alone.
    ``wall_s`` of each outcome is the time its own result took.
    """
    points = list(points)
    batch = getattr(task, "batch", None)
    if not callable(batch):
        for p in points:
            yield call_task(task, p)
        return
    done = 0
    t0 = time.perf_counter()
    try:
        it = iter(batch(points))
    except Exception as exc:  # the batch could not even start: every point alone
        it, broken = None, exc
    else:
        broken = None
    while it is not None and done < len(points):
        t0 = time.perf_counter()
        try:
            result = next(it)
        except StopIteration:  # fewer results than points: the rest alone
            break
        except Exception as exc:
            broken = exc
            break
        yield _outcome(result, t0)
        done += 1
    if broken is not None and it is not None and done < len(points):
        yield _error(broken, t0)
        done += 1
    for p in points[done:]:
        yield call_task(task, p)


def run_chunk(task: Task, points: Sequence[dict[str, float]]) -> list[Outcome]:
    """:func:`call_chunk` as a list."""
    return list(call_chunk(task, points))


def run_chunk_packed(task: Task, points: Sequence[dict[str, float]]) -> bytes:
    """:func:`run_chunk` pickled into one bytes object: the unit of work sent to a Dask
    worker. One opaque result per task is what Dask handles cheapest (one frame to send,
    no size estimate or buffer split of each point's arrays in the worker, one unpickle in
    the parent)."""
    return pickle.dumps(run_chunk(task, points), protocol=pickle.HIGHEST_PROTOCOL)


def _crashed(attempts: int, why: str) -> Outcome:
    return {"status": RunStatus.CRASHED.value,
            "message": f"{why}; gave up after {attempts} attempt(s). The point may need more "
                       "memory or time than a worker has; rerun with --retry-failed to try "
                       "it again"}


class ChunkPolicy:
    """How many points an executor sends to a worker in one task.

    With a fixed ``size`` every task carries that many points (1 = one point per task,
    the engine's behaviour before chunking). Automatic (``size=None``): the first task of
    each worker carries one point; then, from the measured mean cost of a point *c*
    (in the worker) and the executor's measured per-task overhead *o* (a round trip of
    an empty task), a chunk holds

        n = ceil(o / (target · c))          (the overhead is at most ``target`` of the work)

    points, at least ``min_seconds / c`` (every task wakes the parent — a message to
    receive, points to send — which costs CPU on the cores the workers use even where
    the round trip is fast), but at most ``max_seconds / c`` (bounds the work a dead
    worker loses and the
    latency of progress) and at most the larger of ``s / per_worker`` and
    ``sqrt(2 s o / c)``, where ``s`` = remaining points per worker: every worker gets
    several chunks, so the last ones finish together — unless the batch is so small that
    the overhead of more tasks would cost more than the uneven end (the square root
    minimises the overhead ``(s / n) o`` plus half a chunk ``n c / 2``).

    Parameters
    ----------
    size : int, optional
        Fixed points per task (overrides the automatic choice).
    target : float
        Largest share of a task's time spent on overhead (automatic mode), default 0.02.
    min_seconds : float
        Least expected work of one chunk [s] (automatic mode), default 0.02: the
        interval at which a process worker sends results on anyway, so progress and
        fault handling are unchanged.
    max_seconds : float
        Largest expected work of one chunk [s], default 2.
    per_worker : int
        Least number of chunks per worker over the remaining points, default 4.
    prefetch : bool
        Process pool: send a worker its next chunk while it runs the current one (so it
        never waits for the parent between chunks); default True. ``ChunkPolicy(1,
        prefetch=False)`` is the engine without chunks: one point per worker at a time.
    """

    def __init__(self, size: int | None = None, *, target: float = 0.02,
                 min_seconds: float = 0.02, max_seconds: float = 2.0, per_worker: int = 4,
                 prefetch: bool = True):
        if size is not None and (isinstance(size, bool) or not isinstance(size, int)
                                 or size < 1):
            raise ConfigError(f"chunk size must be a positive integer (points per task) or "
                              f"None (automatic), got {size!r}")
        if not 0 < target < 1:
            raise ConfigError(f"chunk 'target' (overhead share) must be in (0, 1), got "
                              f"{target!r}")
        if not 0 <= min_seconds < max_seconds:
            raise ConfigError(f"chunk 'min_seconds' = {min_seconds!r} and 'max_seconds' = "
                              f"{max_seconds!r} must satisfy 0 <= min_seconds < max_seconds")
        self.fixed = size
        self.target, self.max_seconds, self.per_worker = target, max_seconds, per_worker
        self.min_seconds = min_seconds
        self.prefetch = prefetch
        self.cost: float | None = None      # mean seconds per point (in the worker)
        self.overhead: float | None = None  # seconds per task (executor round trip)
        self.largest = 0                    # largest chunk handed out so far
        self._n = 0

    @property
    def automatic(self) -> bool:
        return self.fixed is None

    def observe(self, wall_s: Any) -> None:
        """Record the in-worker time of one finished point."""
        try:
            w = float(wall_s)
        except (TypeError, ValueError):
            return
        if not math.isfinite(w) or w < 0:
            return
        self._n += 1
        # running mean for the first points, then an exponential average (drifting costs)
        a = max(1.0 / self._n, 0.01)
        self.cost = w if self.cost is None else (1 - a) * self.cost + a * w

    def size(self, remaining: int | None = None, workers: int = 1) -> int:
        """Points of the next task."""
        n = self._size(remaining, workers)
        self.largest = max(self.largest, n)
        return n

    def _size(self, remaining: int | None, workers: int) -> int:
        if self.fixed is not None:
            return self.fixed
        if self.cost is None:
            return 1
        c = max(self.cost, 1e-7)
        n = math.ceil((self.overhead or 0.0) / (self.target * c))
        n = max(n, math.ceil(self.min_seconds / c))
        n = min(n, max(1, int(self.max_seconds / c)))
        if remaining is not None:
            share = remaining / max(1, workers)
            n = min(n, max(math.ceil(share / self.per_worker),
                           round(math.sqrt(2.0 * share * (self.overhead or 0.0) / c))))
        return max(1, n)

    def describe(self) -> str:
        if self.fixed is not None:
            return f"chunks of {self.fixed}"
        parts = ["automatic chunks"]
        if self.overhead is not None:
            parts.append(f"overhead {1e3 * self.overhead:.2f} ms/task")
        if self.cost is not None:
            parts.append(f"{1e3 * self.cost:.2f} ms/point")
        return ", ".join(parts)


def as_chunk_policy(chunk: int | ChunkPolicy | None) -> ChunkPolicy:
    """A :class:`ChunkPolicy` from ``None`` (automatic), a fixed size or a policy."""
    return chunk if isinstance(chunk, ChunkPolicy) else ChunkPolicy(chunk)


class _Source:
    """The points still to start: points to start again first, then the (lazy) input."""

    def __init__(self, items: Iterable[tuple[int, dict[str, float]]]):
        self.total = len(items) if hasattr(items, "__len__") else None
        self._it = iter(items)
        self.again: deque[tuple[int, dict]] = deque()
        self.taken = 0
        self.exhausted = False

    def take(self, n: int) -> list[tuple[int, dict]]:
        out = []
        while self.again and len(out) < n:
            out.append(self.again.popleft())
        while len(out) < n and not self.exhausted:
            try:
                out.append(next(self._it))
                self.taken += 1
            except StopIteration:
                self.exhausted = True
        return out

    @property
    def remaining(self) -> int | None:
        if self.total is None:
            return None
        return max(0, self.total - self.taken) + len(self.again)

    def __bool__(self) -> bool:
        if self.again:
            return True
        if self.exhausted:
            return False
        try:
            self.again.append(next(self._it))
            self.taken += 1
        except StopIteration:
            self.exhausted = True
            return False
        return True


class Executor:
    """Interface: :meth:`map` yields ``(index, outcome, attempts)`` as points finish.

    ``items`` may be a lazy iterable of ``(index, point)`` (a 10⁶-point sweep never holds
    its points in memory); ``chunk`` is a :class:`ChunkPolicy`, a fixed size or ``None``
    (the executor's own policy, automatic unless set). ``attempts`` counts the runs
    charged to the point (see the executors for what a worker death charges).
    """

    name = "executor"
    chunk: ChunkPolicy

    def map(self, task: Task, items: Iterable[tuple[int, dict[str, float]]],
            retries: int = 2, chunk: int | ChunkPolicy | None = None
            ) -> Iterator[tuple[int, Outcome, int]]:
        raise NotImplementedError

    def _policy(self, chunk) -> ChunkPolicy:
        if chunk is None:
            if getattr(self, "chunk", None) is None:
                self.chunk = ChunkPolicy()
            return self.chunk
        return as_chunk_policy(chunk)

    def describe(self) -> str:
        return self.name


class SerialExecutor(Executor):
    """Run every point in the calling process, in order.

    A task with a batch entry gets chunks (of the fixed size, or 64 points: there is no
    per-task overhead to amortise, only the batch's own set-up); results still come one
    by one, so an interruption loses nothing finished.
    """

    name = "serial"

    def __init__(self, chunk: int | ChunkPolicy | None = None):
        self.chunk = as_chunk_policy(chunk)

    def map(self, task, items, retries=2, chunk=None):
        policy = self._policy(chunk)
        src = _Source(items)
        n = policy.fixed or 64
        while True:
            part = src.take(n if callable(getattr(task, "batch", None)) else 1)
            if not part:
                return
            for (index, _), out in zip(part, call_chunk(task, [p for _, p in part]),
                                       strict=True):
                yield index, out, 1


# --------------------------------------------------------------------------- processes

#: a worker sends its finished points at least this often [s] (and at the end of a chunk)
#: The Dask settings of the clusters the engine starts (local and batch-queue ones).
#: The scheduler counts a worker's death against every task it had sent to that worker:
#: worker-saturation 1.0 sends a single-threaded worker one task at a time, so a death is
#: charged to the running chunk only; allowed-failures 0 surfaces the first death
#: (KilledWorker) and the engine counts the retries. The rest keeps the scheduler, the
#: nannies and the workers' event loops off the cores the simulations need (on a local
#: cluster the scheduler and the nannies share the machine with the workers): no
#: statistical profiler sampling each worker's task thread every 10 ms, event-loop health
#: ticks every 1 s instead of 20 ms, the system monitor every 5 s instead of 0.5 s and the
#: memory monitor every 0.5 s instead of 0.1 s (benchmarks/sweep_throughput.py measures
#: both settings).
ENGINE_DASK_CONFIG: dict[str, Any] = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "500ms",
}

#: ... and of the engine's own local cluster: every worker (and a replacement of a dead
#: one) loads the compiled solver when it starts, as the process pool's workers do
#: (:mod:`._warm`), not on its first point, where the loading would count as the point's
#: cost and, on a small sweep, dominate it
_LOCAL_DASK_CONFIG: dict[str, Any] = {**ENGINE_DASK_CONFIG,
                                      "distributed.worker.preload": [
                                          "spheroid.sweeps._warm"]}

_SEND_EVERY = 0.02


def _worker_main(conn, running=None) -> None:
    """Body of a worker process.

    Messages: ``("task", task)`` sets the task of the current map; ``("run", chunk)``
    runs it on a chunk of ``(index, point)`` and answers lists of ``(index, outcome)`` —
    the points finished so far, at least every ``_SEND_EVERY`` seconds and at the end of
    the chunk; before each point it writes the point's index to the shared ``running``
    value (no system call), so the parent knows which point was
    running if the process dies; ``("ping",)`` answers ``("pong",)`` (the overhead
    probe); ``None`` ends the worker. A task that cannot be loaded here (e.g. a function
    defined in a notebook, which workers cannot import) makes every point answer status
    ``error`` with the reason, instead of the worker dying over and over.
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
        if msg[0] == "ping":
            conn.send(("pong",))
            continue
        chunk = msg[1]
        if task is None:
            conn.send([(index, {"status": "error", "message": task_error or "no task"})
                       for index, _ in chunk])
            continue
        done: list[tuple[int, Outcome]] = []
        last = time.perf_counter()
        results = call_chunk(task, [p for _, p in chunk])
        for k, (index, _) in enumerate(chunk):
            if running is not None:
                running.value = index
            done.append((index, next(results)))
            now = time.perf_counter()
            if now - last >= _SEND_EVERY or k == len(chunk) - 1:
                conn.send(done)
                done, last = [], now


class _Worker:
    __slots__ = ("process", "conn", "items", "running", "last")

    def __init__(self, process, conn, running=None):
        self.process = process
        self.conn = conn
        self.running = running  # shared: index of the point the worker runs
        self.last = 0           # size of the last chunk sent
        self.items: deque[tuple[int, dict]] = deque()  # sent, not yet answered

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


def _probe_pipe(w: _Worker, n: int = 6) -> float | None:
    """Per-task overhead of a worker pipe: the fastest of ``n`` ping round trips after
    the first (which waits for the worker to start)."""
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        w.send(("ping",))
        try:
            if not w.conn.poll(30.0):
                return None
            w.conn.recv()
        except (EOFError, OSError):
            return None
        times.append(time.perf_counter() - t0)
    return min(times[1:]) if len(times) > 1 else times[0]


class ProcessExecutor(Executor):
    """A pool of local worker processes, each fed chunks of points.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes (default: ``os.cpu_count()``).
    start_method : str, optional
        :mod:`multiprocessing` start method; default ``"forkserver"`` where available
        (workers fork from a server that has already imported spheroid, so replacing a
        dead worker is cheap), else ``"spawn"``. ``"fork"`` is avoided because the parent
        may hold threads (progress bar, Dask client).
    chunk : int or ChunkPolicy, optional
        Points per task (default automatic, :class:`ChunkPolicy`).

    Notes
    -----
    A worker holds its current chunk and the next one (``ChunkPolicy.prefetch``), sends
    its finished points in small batches (every 20 ms, and at the end of a chunk) and
    marks the point it is running in shared memory, so the parent knows which point was
    running when a worker dies: only that point is charged (one attempt; retried on a
    fresh worker up to ``retries`` times, then ``crashed``); the worker's other
    unanswered points go back to the queue uncharged.

    Workers are started for each :meth:`map` and stopped after it, unless the executor
    is opened (:meth:`open`, or ``with ProcessExecutor(...) as ex:``): then they live
    until :meth:`close`, which saves the start-up for callers that map many small batches
    (an optimiser's generations).
    """

    name = "process"

    def __init__(self, workers: int | None = None, start_method: str | None = None, *,
                 chunk: int | ChunkPolicy | None = None):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or workers < 1):
            raise ConfigError(f"'workers' must be a positive integer, got {workers!r}")
        self.workers = workers or default_workers()
        self.start_method = start_method or _default_start_method()
        if self.start_method not in mp.get_all_start_methods():
            raise ConfigError(f"start_method {self.start_method!r} is not available here; "
                              f"allowed: {', '.join(mp.get_all_start_methods())}")
        self.chunk = as_chunk_policy(chunk)
        self._pool: list[_Worker] | None = None

    def describe(self) -> str:
        return f"process ({self.workers} workers, {self.chunk.describe()})"

    def open(self, retries: int = 2) -> ProcessExecutor:
        """Keep the worker processes alive between :meth:`map` calls."""
        if self._pool is None:
            self._pool = []
        return self

    def close(self) -> None:
        """Stop the workers kept by :meth:`open`."""
        pool, self._pool = self._pool, None
        for w in pool or []:  # one still busy (a map stopped by Ctrl-C) is killed
            w.stop(timeout=2.0 if not w.items else 0.05)

    def __enter__(self) -> ProcessExecutor:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def _start(self, ctx) -> _Worker:
        parent_conn, child_conn = ctx.Pipe(duplex=True)
        running = ctx.RawValue("q", -1)
        proc = ctx.Process(target=_worker_main, args=(child_conn, running), daemon=True,
                           name="spheroid-sweep-worker")
        proc.start()
        child_conn.close()
        return _Worker(proc, parent_conn, running)

    def map(self, task, items, retries=2, chunk=None):
        _check_picklable(task)
        policy = self._policy(chunk)
        ctx = mp.get_context(self.start_method)
        if self.start_method == "forkserver":
            ctx.set_forkserver_preload(["__main__", "spheroid", "spheroid.sweeps",
                                        "spheroid.sweeps._warm"])
        src = _Source(items)
        attempts: dict[int, int] = {}
        persistent = self._pool is not None
        workers: list[_Worker] = []
        spare: list[_Worker] = []
        if persistent:
            for w in self._pool:
                if w.process.is_alive():
                    spare.append(w)
                else:
                    w.conn.close()
            self._pool[:] = spare

        def dispatch(w: _Worker) -> bool:
            part = src.take(policy.size(src.remaining, self.workers))
            if not part:
                return False
            for index, _ in part:
                attempts[index] = attempts.get(index, 0) + 1
            if not w.items and w.running is not None:
                w.running.value = -1  # not an index of this map (a kept worker's last)
            w.items.extend(part)
            w.last = len(part)
            w.send(("run", part))
            return True

        def feed(w: _Worker) -> None:
            # the next chunk is sent before the current one ends, so a worker never
            # waits for the parent between chunks (unless the policy says not to)
            while len(w.items) <= (w.last if policy.prefetch else 0) and dispatch(w):
                pass

        def worker() -> _Worker:
            w = spare.pop() if spare else self._start(ctx)
            w.send(("task", task))
            workers.append(w)
            if policy.automatic and policy.overhead is None:
                policy.overhead = _probe_pipe(w)
            return w

        clean = False
        try:
            while len(workers) < self.workers and src:
                feed(worker())
            while True:
                busy = [w for w in workers if w.items]
                if not busy:
                    break
                ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
                for w in busy:
                    if w.conn not in ready and w.process.sentinel not in ready:
                        continue
                    got, eof = [], False
                    try:  # the results it sent before anything else (it may have died since)
                        while w.items and w.conn.poll():
                            got.extend(w.conn.recv())
                    except (EOFError, OSError):
                        eof = True
                    for index, out in got:
                        w.items.popleft()
                        policy.observe(out.get("wall_s"))
                        feed(w)
                        yield index, out, attempts.pop(index)
                    if not w.items or not (eof or not w.process.is_alive()):
                        continue
                    # The worker died while running the point `running`: only that point
                    # is charged. Its points finished but not sent yet, and those it had not
                    # started, go back to the queue uncharged.
                    items = list(w.items)
                    now = w.running.value if w.running is not None else None
                    k = next((j for j, (i, _) in enumerate(items) if i == now), 0)
                    (index, point), rest = items[k], items[:k] + items[k + 1:]
                    w.items.clear()
                    w.process.join(timeout=5.0)
                    reason = _exit_reason(w.process.exitcode)
                    w.conn.close()
                    workers.remove(w)
                    for i, _ in rest:
                        attempts[i] -= 1
                    src.again.extendleft(reversed(rest))
                    give_up = attempts[index] > retries
                    if give_up:
                        n = attempts.pop(index)
                    else:
                        src.again.appendleft((index, point))
                    if src:
                        feed(worker())
                    if give_up:
                        yield index, _crashed(n, reason + " while running this point"), n
            clean = True
        finally:
            keep = []
            for w in workers + spare:
                # a worker still busy (the caller stopped early) would answer the next map
                if persistent and clean and not w.items and w.process.is_alive():
                    keep.append(w)
                else:  # a busy one (Ctrl-C, an error) is killed: its point is lost anyway
                    w.stop(timeout=2.0 if not w.items else 0.05)
            if persistent and self._pool is not None:
                self._pool[:] = keep


# --------------------------------------------------------------------------- Dask

def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ConfigError(DASK_INSTALL_HINT) from exc
    return distributed


def _noop() -> None:
    return None


class DaskExecutor(Executor):
    """Run chunks of points on a Dask distributed cluster.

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
        client is left open), e.g. one of a dask-jobqueue cluster
        (:mod:`spheroid.sweeps.cluster`).
    window : int, optional
        Chunks in flight at a time (default: 2 per worker thread, at least 8); bounds the
        scheduler's memory for very large sweeps.
    chunk : int or ChunkPolicy, optional
        Points per task (default automatic from the measured per-task overhead — a round
        trip of an empty task through the scheduler — and per-point cost).
    dask_config : mapping, optional
        Dask settings of the on-demand local cluster (default
        :data:`ENGINE_DASK_CONFIG`, and workers that load the compiled solver when they
        start).

    Notes
    -----
    One task is one chunk, so the scheduler's round trip (milliseconds) is paid once per
    chunk, not per point. A chunk whose worker dies is lost as a whole and the engine
    cannot tell which of its points was running: none is charged, and each of its points
    is submitted again *alone*, so that the next death is charged to the point that
    caused it (``attempts`` counts those charged runs).
    """

    name = "dask"

    def __init__(self, address: str | None = None, workers: int | None = None, *,
                 client: Any = None, window: int | None = None,
                 chunk: int | ChunkPolicy | None = None,
                 dask_config: Mapping[str, Any] | None = None):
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
        self.chunk = as_chunk_policy(chunk)
        self.dask_config = dict(_LOCAL_DASK_CONFIG if dask_config is None else dask_config)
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
            where = f"client {self.client.scheduler.address}"
        elif self.address:
            where = f"scheduler {self.address}"
        else:
            where = f"local cluster, {self.workers or os.cpu_count()} workers"
        return f"dask ({where}, {self.chunk.describe()})"

    def _connect(self, retries: int):
        distributed = _import_distributed()
        import dask

        if self.client is not None:
            return self.client, []
        if self.address is not None:
            client = distributed.Client(self.address, timeout="30s")
            return client, [client]
        with dask.config.set(self.dask_config):
            cluster = distributed.LocalCluster(
                n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1,
                processes=True, host="127.0.0.1", dashboard_address=None)
            client = distributed.Client(cluster)
        return client, [client, cluster]

    @staticmethod
    def _probe(client, n: int = 6) -> float:
        """Per-task overhead: the fastest of ``n`` round trips of an empty task (after the
        first, which may wait for a worker to join)."""
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            client.submit(_noop, pure=False).result()
            times.append(time.perf_counter() - t0)
        return min(times[1:])

    def map(self, task, items, retries=2, chunk=None):
        distributed = _import_distributed()
        KilledWorker = distributed.KilledWorker
        policy = self._policy(chunk)
        if self._session is not None:
            client, to_close = self._session[0], []
        else:
            client, to_close = self._connect(retries)
        src = _Source(items)
        attempts: dict[int, int] = {}
        running: dict[Any, list[tuple[int, dict]]] = {}
        try:
            if policy.automatic and policy.overhead is None and src:
                policy.overhead = self._probe(client)
            n_threads = sum(client.nthreads().values()) or 1
            checked = time.monotonic()

            def submit(part):
                for index, _ in part:
                    attempts[index] = attempts.get(index, 0) + 1
                fut = client.submit(run_chunk_packed, task, [p for _, p in part],
                                    pure=False)
                running[fut] = part
                return fut

            def refill():
                nonlocal n_threads, checked
                if time.monotonic() - checked > 5.0:  # an adaptive cluster grows/shrinks
                    n_threads = sum(client.nthreads().values()) or n_threads
                    checked = time.monotonic()
                window = self.window or max(8, 2 * n_threads)
                new = []
                while len(running) < window:
                    part = src.take(policy.size(src.remaining, n_threads))
                    if not part:
                        break
                    new.append(submit(part))
                return new

            # with_results: results are gathered in batches in the background instead of
            # one blocking round trip per future
            done_iter = distributed.as_completed(refill(), with_results=True,
                                                 raise_errors=False)
            for fut, res in done_iter:
                part = running.pop(fut)
                status = fut.status
                if status == "finished" and isinstance(res, bytes):
                    res = pickle.loads(res)
                if status == "finished" and isinstance(res, list) and len(res) == len(part):
                    fut.release()
                    for index_out in zip(part, res, strict=True):
                        policy.observe(index_out[1].get("wall_s"))
                    done_iter.update(refill())
                    for (index, _), out in zip(part, res, strict=True):
                        yield index, out, attempts.pop(index)
                    continue
                exc = res if isinstance(res, BaseException) else None
                if exc is None and status == "error":
                    try:
                        exc = fut.exception(timeout=10)
                    except Exception as err:  # the exception itself could not be fetched
                        exc = err
                fut.release()
                if len(part) > 1:
                    # which point was running is unknown: charge none, run each alone
                    for index, _ in part:
                        attempts[index] -= 1
                    done_iter.update([submit([item]) for item in part])
                    continue
                index, point = part[0]
                if attempts[index] > retries:
                    why = ("Dask workers died while running this point (KilledWorker)"
                           if isinstance(exc, KilledWorker) else
                           f"Dask task {status}: {type(exc).__name__}: {exc}")
                    done_iter.update(refill())
                    n = attempts.pop(index)
                    yield index, _crashed(n, why), n
                else:
                    done_iter.add(submit(part))
        finally:
            if running:
                client.cancel(list(running))
            for obj in to_close:
                try:
                    obj.close()
                except Exception:  # closing a broken cluster must not hide the real error
                    pass


def make_executor(executor: str | Executor | None = None, *, workers: int | None = None,
                  scheduler: str | None = None,
                  chunk: int | ChunkPolicy | None = None) -> Executor:
    """An executor from a name (``"serial"``, ``"process"``, ``"dask"``) or instance.

    ``scheduler`` (a Dask scheduler address) implies ``"dask"``. The default is
    ``"process"`` with all cores. ``chunk``: points per task (``None``: automatic).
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
        return SerialExecutor(chunk)
    if executor == "process":
        return ProcessExecutor(workers, chunk=chunk)
    return DaskExecutor(scheduler, workers, chunk=chunk)


