"""Where a sweep, fit or posterior runs on a cluster: the ``[scheduler]`` table.

``--scheduler`` of ``spheroid sweep | fit | infer`` takes either a Dask scheduler address
(``tcp://host:8786``, an already running cluster) or a *kind*:

``local``
    A Dask :class:`~distributed.LocalCluster` on this machine (``workers`` processes).
``slurm``, ``pbs``
    A batch-queue cluster through dask-jobqueue: the command starts a Dask scheduler in
    its own process, submits ``jobs`` batch jobs (each ``cores`` cores, ``memory``,
    ``walltime``; one single-threaded worker process per core unless ``processes`` says
    otherwise), runs the work on the workers as they join, and cancels the jobs when it
    ends — also on an error or Ctrl-C.
``subprocess``
    The same job script run as local subprocesses instead of submitted (dask-jobqueue's
    local cluster): checks a recipe on a login node without a queue.

The parameters of a kind come from the configuration's ``[scheduler]`` table::

    [scheduler]
    kind = "slurm"
    jobs = 4                  # batch jobs
    cores = 32                # per job (one worker process per core)
    memory = "64GB"           # per job
    walltime = "02:00:00"
    queue = "compute"
    account = "my-project"
    prologue = ["module load python/3.11", "source ~/venvs/spheroid/bin/activate"]

``spheroid sweep sweep.toml --out s.zarr --scheduler slurm`` then runs it (a table with
``kind`` runs without the option too; ``--scheduler`` overrides the table's kind or gives
an address). The schedulers started here count every worker death as the engine does on
its own local cluster (``allowed-failures`` 0, ``worker-saturation`` 1.0), so a point
that kills its worker is charged, retried and recorded ``crashed`` as on one machine.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..core.errors import ConfigError
from ..core.schema import Key

__all__ = ["SchedulerSpec", "SCHEDULER_KINDS", "scheduler_from_config", "resolve_scheduler",
           "make_cluster", "job_script", "open_executor", "JOBQUEUE_INSTALL_HINT"]

SCHEDULER_KINDS = ("local", "slurm", "pbs", "subprocess")
_QUEUE_KINDS = ("slurm", "pbs", "subprocess")
JOBQUEUE_INSTALL_HINT = ("[scheduler] kind = {kind!r} needs dask-jobqueue; install it with  "
                         "pip install 'spheroid[dask]'  (or pip install dask-jobqueue)")
_SCHEDULER_KEYS = ("kind", "address", "workers", "jobs", "cores", "processes", "memory",
                   "walltime", "queue", "account", "job_extra", "prologue", "python",
                   "interface", "local_directory", "log_directory", "lifetime")

_KEY_DOCS: dict[str, dict[str, Key]] = {
    "scheduler": {
        "kind": Key("string", "where the work runs: a local Dask cluster, a SLURM or PBS "
                    "batch queue through dask-jobqueue, or the job script run as local "
                    "subprocesses (a recipe check); `--scheduler KIND` overrides it",
                    allowed='"local" | "slurm" | "pbs" | "subprocess"'),
        "address": Key("string", "address of a running Dask scheduler (instead of kind); "
                       "`--scheduler ADDRESS` overrides it", allowed='"tcp://host:port"'),
        "workers": Key("int", "local: worker processes", default="all cores",
                       allowed=">= 1"),
        "jobs": Key("int", "slurm, pbs, subprocess: batch jobs submitted", default=1,
                    allowed=">= 1"),
        "cores": Key("int", "cores per job", default=1, allowed=">= 1"),
        "processes": Key("int", "worker processes per job (each gets cores/processes "
                         "threads)", default="cores (one single-threaded worker per core)",
                         allowed="1 ... cores, dividing cores"),
        "memory": Key("string", "memory per job, e.g. \"64GB\" (shared by its workers)",
                      default="required for slurm, pbs"),
        "walltime": Key("string", "wall-time limit per job", default="01:00:00",
                        allowed='"HH:MM:SS" (or "D-HH:MM:SS" for slurm)'),
        "queue": Key("string", "partition (slurm `-p`) or queue (pbs `-q`)",
                     default="the queue's default"),
        "account": Key("string", "account charged (`-A`)", default="the queue's default"),
        "job_extra": Key("list of strings", "further directives of the job script, e.g. "
                         "[\"--constraint=cpu\"] (written after #SBATCH / #PBS)",
                         default="[]"),
        "prologue": Key("list of strings", "shell commands run in each job before its "
                        "workers start, e.g. module loads and activating the environment "
                        "that has spheroid installed", default="[]"),
        "python": Key("string", "the Python of the compute nodes (with spheroid "
                      "installed)", default="this Python"),
        "interface": Key("string", "network interface the workers and scheduler talk on, "
                         "e.g. \"ib0\"", default="the host's default"),
        "local_directory": Key("string", "workers' scratch directory on the compute "
                               "nodes", default="the current directory"),
        "log_directory": Key("string", "directory of the jobs' output files",
                             default="the current directory"),
        "lifetime": Key("string", "workers retire after this long (set it below walltime, "
                        "e.g. \"55m\" for 01:00:00, so the queue never kills a worker "
                        "mid-point)", default="none"),
    },
}


@dataclass(frozen=True)
class SchedulerSpec:
    """A resolved ``[scheduler]``: where the work of one command runs.

    ``kind`` is ``"address"`` (a running scheduler at ``address``) or one of
    :data:`SCHEDULER_KINDS`; the other fields are those of the ``[scheduler]`` table.
    """

    kind: str
    address: str | None = None
    workers: int | None = None
    jobs: int = 1
    cores: int = 1
    processes: int | None = None
    memory: str | None = None
    walltime: str = "01:00:00"
    queue: str | None = None
    account: str | None = None
    job_extra: tuple[str, ...] = ()
    prologue: tuple[str, ...] = ()
    python: str | None = None
    interface: str | None = None
    local_directory: str | None = None
    log_directory: str | None = None
    lifetime: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        if self.kind == "address":
            return f"Dask scheduler {self.address}"
        if self.kind == "local":
            return f"local Dask cluster ({self.workers or os.cpu_count()} workers)"
        return (f"{self.kind} cluster: {self.jobs} job(s) x {self.cores} core(s), "
                f"{self.memory}, walltime {self.walltime}")

    def jobqueue_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of the dask-jobqueue cluster class of :attr:`kind`."""
        processes = self.processes or self.cores
        kw: dict[str, Any] = {
            "cores": self.cores, "processes": processes,
            "memory": self.memory or "2GB", "walltime": self.walltime,
            "job_extra_directives": list(self.job_extra),
            "job_script_prologue": list(self.prologue),
            "python": self.python or sys.executable,
            # the scheduler runs inside this command; no dashboard port to collide
            "scheduler_options": {"dashboard_address": ":0"},
            "job_name": "spheroid-worker",
        }
        for name in ("queue", "account", "interface", "local_directory", "log_directory"):
            value = getattr(self, name)
            if value is not None:
                kw[name] = value
        if self.kind == "subprocess":
            kw.pop("account", None)
            kw.pop("walltime", None)  # no queue to enforce it
        if self.lifetime:
            kw["worker_extra_args"] = ["--lifetime", self.lifetime, "--lifetime-stagger",
                                       "2m"]
        return kw


def _positive_int(table: Mapping, key: str, default: int | None) -> int | None:
    value = table.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"[scheduler] {key} must be an integer >= 1, got {value!r}")
    return value


def _string(table: Mapping, key: str, default: str | None = None) -> str | None:
    value = table.get(key, default)
    if value is not None and (not isinstance(value, str) or not value.strip()):
        raise ConfigError(f"[scheduler] {key} must be a non-empty string, got {value!r}")
    return value


def _strings(table: Mapping, key: str) -> tuple[str, ...]:
    value = table.get(key, [])
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"[scheduler] {key} must be a list of strings, got {value!r}")
    return tuple(value)


_WALLTIME = re.compile(r"^(\d+-)?\d{1,3}:\d{2}(:\d{2})?$")
_MEMORY = re.compile(r"^\s*\d+(\.\d+)?\s*([kKmMgGtT]i?[bB]?|[bB])\s*$")


def scheduler_from_config(table: Mapping[str, Any], kind: str | None = None
                          ) -> SchedulerSpec:
    """Validate a ``[scheduler]`` table (``kind`` overrides its ``kind``).

    Raises
    ------
    ConfigError
        Naming the key, the value and what is allowed.
    """
    if not isinstance(table, Mapping):
        raise ConfigError(f"[scheduler] must be a table, got {table!r}")
    unknown = [k for k in table if k not in _SCHEDULER_KEYS]
    if unknown:
        raise ConfigError(f"unknown key {unknown[0]!r} in [scheduler]; allowed: "
                          + ", ".join(_SCHEDULER_KEYS))
    address = _string(table, "address")
    kind = kind or table.get("kind")
    if kind is None and address is None:
        raise ConfigError("[scheduler] needs kind = " + " | ".join(
            repr(k) for k in SCHEDULER_KINDS) + " or address = 'tcp://host:port'")
    if kind is not None and kind not in SCHEDULER_KINDS:
        raise ConfigError(f"[scheduler] kind = {kind!r} is unknown; allowed: "
                          + ", ".join(repr(k) for k in SCHEDULER_KINDS))
    if kind is None:
        if "://" not in address:
            raise ConfigError(f"[scheduler] address = {address!r} must look like "
                              "'tcp://host:port'")
        return SchedulerSpec("address", address=address)
    cores = _positive_int(table, "cores", 1)
    processes = _positive_int(table, "processes", None)
    if processes is not None and (processes > cores or cores % processes):
        raise ConfigError(f"[scheduler] processes = {processes} must divide cores = "
                          f"{cores} (each worker process gets cores/processes threads)")
    memory = _string(table, "memory")
    if memory is not None and not _MEMORY.match(memory):
        raise ConfigError(f"[scheduler] memory = {memory!r} must be an amount such as "
                          "'64GB' or '500MB'")
    if kind in ("slurm", "pbs") and memory is None:
        raise ConfigError(f"[scheduler] kind = {kind!r} needs memory (per job, e.g. "
                          "memory = \"64GB\")")
    walltime = _string(table, "walltime", "01:00:00")
    if not _WALLTIME.match(walltime):
        raise ConfigError(f"[scheduler] walltime = {walltime!r} must look like 'HH:MM:SS' "
                          "(or 'D-HH:MM:SS')")
    return SchedulerSpec(
        kind=kind, address=None, workers=_positive_int(table, "workers", None),
        jobs=_positive_int(table, "jobs", 1), cores=cores, processes=processes,
        memory=memory, walltime=walltime, queue=_string(table, "queue"),
        account=_string(table, "account"), job_extra=_strings(table, "job_extra"),
        prologue=_strings(table, "prologue"), python=_string(table, "python"),
        interface=_string(table, "interface"),
        local_directory=_string(table, "local_directory"),
        log_directory=_string(table, "log_directory"), lifetime=_string(table, "lifetime"))


def resolve_scheduler(option: str | None, table: Mapping[str, Any] | None
                      ) -> SchedulerSpec | None:
    """The scheduler of a command from ``--scheduler`` and the ``[scheduler]`` table.

    ``option`` is an address (``tcp://...``), a kind, or ``None`` (the table's, if any;
    ``None`` when neither is given: the command runs on local processes).
    """
    if option is not None:
        if "://" in option:
            return SchedulerSpec("address", address=option)
        if option not in SCHEDULER_KINDS:
            raise ConfigError(f"--scheduler {option!r} is neither a Dask scheduler address "
                              "('tcp://host:port') nor a kind ("
                              + ", ".join(SCHEDULER_KINDS) + ")")
        return scheduler_from_config(dict(table or {}), kind=option)
    if table is None:
        return None
    return scheduler_from_config(table)


def _cluster_class(kind: str):
    try:
        import dask_jobqueue
    except ImportError as exc:
        raise ConfigError(JOBQUEUE_INSTALL_HINT.format(kind=kind)) from exc
    if kind == "subprocess":
        from dask_jobqueue.local import LocalCluster

        return LocalCluster
    return {"slurm": dask_jobqueue.SLURMCluster, "pbs": dask_jobqueue.PBSCluster}[kind]


def _engine_config():
    import dask

    from .executors import ENGINE_DASK_CONFIG

    # as on the engine's own local cluster: every worker death surfaces at once
    # (KilledWorker) and is charged by the engine; one task per worker thread at a time,
    # so a death is charged to the running chunk only; no profiler, slower ticks
    return dask.config.set(ENGINE_DASK_CONFIG)


def make_cluster(spec: SchedulerSpec):
    """The dask-jobqueue cluster of a slurm / pbs / subprocess spec (no job submitted
    yet: :meth:`scale` submits them). Its scheduler runs in this process."""
    if spec.kind not in _QUEUE_KINDS:
        raise ConfigError(f"make_cluster needs a batch-queue kind ({', '.join(_QUEUE_KINDS)}),"
                          f" got {spec.kind!r}")
    cls = _cluster_class(spec.kind)
    with _engine_config():
        return cls(**spec.jobqueue_kwargs())


def job_script(spec: SchedulerSpec) -> str:
    """The batch script each job of ``spec`` would run (nothing is submitted)."""
    cluster = make_cluster(spec)
    try:
        return cluster.job_script()
    finally:
        cluster.close()


@contextlib.contextmanager
def open_executor(spec: SchedulerSpec, *, chunk=None, log=None) -> Iterator[Any]:
    """A :class:`~.executors.DaskExecutor` on ``spec``'s cluster, open for the ``with``.

    For slurm / pbs / subprocess the cluster is started, scaled to ``jobs`` jobs and torn
    down (its jobs cancelled) when the block ends, however it ends. ``log`` (a callable
    taking a line) reports what was started, e.g. the job script.
    """
    from .executors import DaskExecutor

    if spec.kind == "address":
        ex = DaskExecutor(spec.address, chunk=chunk)
        with ex:
            yield ex
        return
    if spec.kind == "local":
        ex = DaskExecutor(workers=spec.workers, chunk=chunk)
        with ex:
            yield ex
        return
    import distributed

    cluster = make_cluster(spec)
    client = None
    try:
        if log is not None:
            log(f"{spec.describe()}; job script:\n{cluster.job_script()}")
        cluster.scale(jobs=spec.jobs)
        client = distributed.Client(cluster)
        ex = DaskExecutor(client=client, chunk=chunk)
        ex.expected_threads = spec.jobs * spec.cores  # before the jobs have started
        yield ex
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
        with contextlib.suppress(Exception):
            cluster.close()  # cancels the jobs still queued or running
