"""Studies as independent tasks: one core, a process pool or a Dask cluster, one code path.

A :class:`SweepTask` is everything one sweep needs (the parameters, the guess, the grid, the
directory of its point store, which direction to walk); :func:`run_task` is a pure function
of it to a :class:`TaskRecord` (the sweep's result, its time, where it ran). Every task
builds its own Pinocchio model (``find_orbit`` builds the leg from the parameters), so a task
runs the same in this process, in a spawned worker process or on a Dask worker.

A *runner* executes a list of tasks and yields their records as they finish:

* :class:`SerialRunner` (``workers=1``): in this process, one after the other;
* :class:`PoolRunner` (``workers=N``): N worker processes started with the ``spawn``
  context (no ``fork``: a forked child would share the parent's Pinocchio and BLAS state);
  the workers ignore SIGINT (the coordinator stops them) and die with the coordinator
  (``PR_SET_PDEATHSIG`` on Linux), so a killed run leaves no process behind;
* :class:`DaskRunner` (``scheduler="tcp://HOST:PORT"``): an existing dask.distributed
  scheduler; ``scheduler="local"`` starts a LocalCluster on 127.0.0.1 with N worker
  processes (closed with the run).

Stores and resuming: every task writes its points into its own :class:`PointStore`
directory as it finds them (the workers and the coordinator share the file system: same
machine, or a directory shared by the cluster at the same path), and the coordinator writes
one record per finished task (``result.json`` of the task's store). A killed run resumes:
the same tasks run again and each continues from its own store.

A sweep is two tasks, one per direction (``up`` from the start value to ``hi``, ``down`` to
``lo``), in the sub-stores ``DIR/up/`` and ``DIR/down/``; the coordinator copies their rows
into ``DIR/points.csv`` as they appear, and the final :class:`SweepResult` is computed by
:func:`sweep` itself from that combined store (with both directions recorded as finished it
solves nothing), so it is the serial sweep's. When :func:`sweep` accepts ``directions``,
each direction task walks the whole range in its direction; until then a direction task is
the sweep over the half range ``[start, hi]`` or ``[lo, start]``, which the natural
continuation walks identically.
"""

from __future__ import annotations

import csv
import ctypes
import dataclasses
import inspect
import io
import json
import math
import os
import shutil
import signal
import socket
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Callable, Iterator, Sequence

from ..errors import InputError
from ..leg.params import Params
from .continuation import get_path
from .sweep import PointStore, SweepPoint, SweepResult, sweep

__all__ = ["SweepTask", "TaskRecord", "Progress", "run_task", "SerialRunner", "PoolRunner",
           "DaskRunner", "make_runner", "SchedulerError", "direction_tasks", "parallel_sweep",
           "grid_size", "run_tasks", "SweepSpec", "sweeps_as_tasks", "read_points", "CallTask",
           "pack_params", "unpack_params"]

DIRECTIONS = ("up", "down")
#: ``sweep()`` walks one direction of the whole range when it takes ``directions``
_SWEEP_HAS_DIRECTIONS = "directions" in inspect.signature(sweep).parameters


# ------------------------------------------------------------------------------ the tasks
def _pack(p: Params) -> dict:
    """``Params`` as picklable fields (its ``cases`` are read-only mapping proxies)."""
    d = {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}
    d["cases"] = {k: dict(v) for k, v in p.cases.items()}
    return d


def _unpack(d: dict) -> Params:
    cases = MappingProxyType({k: MappingProxyType(dict(v)) for k, v in d["cases"].items()})
    return Params(**dict(d, cases=cases))


pack_params, unpack_params = _pack, _unpack


@dataclass(frozen=True)
class CallTask:
    """Any other independent piece of work as a task: ``fn(*args)`` in whatever process
    runs it (``fn`` a module-level function, ``args`` picklable; e.g. one tuner
    evaluation or one run of a Pareto scan). Its record's ``result`` is the return value."""

    name: str
    fn: Callable
    args: tuple = ()


@dataclass(frozen=True)
class SweepTask:
    """One sweep (or one direction of it) as a picklable value."""

    name: str                       # e.g. "spine/up", "col_003", "sweep/down"
    packed_params: dict             # see :func:`_pack`; use :attr:`params`
    path: str
    lo: float
    hi: float
    step: float
    guess: tuple                    # touchdown state near the orbit at the start value
    store: str | None = None        # the directory of its PointStore (None: none)
    direction: str | None = None    # "up", "down" or None (both)
    log: bool = False               # print the sweep's messages to the worker's stderr
    event_changes: str = "all"      # which event changes it locates (locate_bifurcations)

    @classmethod
    def make(cls, name: str, params: Params, path: str, lo: float, hi: float, step: float,
             guess, *, store: Path | str | None = None, direction: str | None = None,
             log: bool = False, event_changes: str = "all") -> "SweepTask":
        if direction not in (None, *DIRECTIONS):
            raise ValueError(f"direction: {direction!r}; allowed: up, down or None")
        return cls(name, _pack(params), path, float(lo), float(hi), float(step),
                   tuple(float(x) for x in guess), None if store is None else str(store),
                   direction, log, event_changes)

    @property
    def params(self) -> Params:
        return _unpack(self.packed_params)

    @property
    def start_value(self) -> float:
        return float(get_path(self.params, self.path))

    def walked_range(self) -> tuple[float, float]:
        """The [lo, hi] the sweep of this task is called with."""
        if self.direction is None or _SWEEP_HAS_DIRECTIONS:
            return self.lo, self.hi
        v0 = self.start_value
        return (v0, self.hi) if self.direction == "up" else (self.lo, v0)

    def point_store(self) -> PointStore | None:
        if self.store is None:
            return None
        lo, hi = self.walked_range()
        return PointStore(Path(self.store), self.params, self.path, lo, hi, self.step)


@dataclass(frozen=True)
class TaskRecord:
    """A finished task: its sweep's result, the wall time it took and where it ran."""

    name: str
    result: SweepResult             # a CallTask's: the return value of its function
    seconds: float
    worker: str                     # "host:pid"


def run_task(task: SweepTask, say: Callable[[str], None] | None = None) -> TaskRecord:
    """Run one task (in whatever process calls it): a pure function of the task, apart from
    the rows it appends to its own store."""
    if isinstance(task, CallTask):
        t0 = time.perf_counter()
        out = task.fn(*task.args)
        return TaskRecord(task.name, out, time.perf_counter() - t0,
                          f"{socket.gethostname()}:{os.getpid()}")
    if say is None and task.log:
        import sys

        def say(msg: str, _name=task.name) -> None:
            print(f"[{_name}] {msg}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    p = task.params
    lo, hi = task.walked_range()
    kw = {}
    if task.direction is not None and _SWEEP_HAS_DIRECTIONS:
        kw["directions"] = (task.direction,)
    if task.event_changes != "all":
        kw["event_changes"] = task.event_changes
    res = sweep(p, task.path, lo, hi, task.step, task.guess, store=task.point_store(),
                progress=say, **kw)
    return TaskRecord(task.name, res, time.perf_counter() - t0,
                      f"{socket.gethostname()}:{os.getpid()}")


# ----------------------------------------------------------------------------- the runners
class SchedulerError(InputError):
    """The Dask scheduler named by the user cannot be reached."""


class SerialRunner:
    """All tasks in this process, one after the other (``--workers 1``)."""

    workers = 1
    shares_files = True
    description = "1 process"

    def __init__(self, say: Callable[[str], None] | None = None):
        self._say = say

    def run(self, tasks: Sequence[SweepTask]) -> Iterator[TaskRecord]:
        for t in tasks:
            yield run_task(t, say=self._say)

    def close(self, abort: bool = False) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(abort=exc_type is not None)


def _worker_init(parent: int) -> None:
    """In every pool worker: Ctrl-C is the coordinator's to handle, and the worker dies with
    the coordinator (so a SIGKILLed run leaves no worker writing into its stores)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)        # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:                       # the coordinator died before that
        os._exit(1)


class PoolRunner:
    """Tasks in ``workers`` spawned processes, yielded as they finish (``--workers N``)."""

    shares_files = True

    def __init__(self, workers: int):
        self.workers = int(workers)
        self.description = f"{self.workers} worker processes"
        self._pool = None

    def _get_pool(self):
        if self._pool is None:
            import multiprocessing as mp
            ctx = mp.get_context("spawn")
            # Ctrl-C while the pool launches its workers would cut the data a child reads
            # to start (it then prints a traceback): the signal waits until they have it
            mask = getattr(signal, "pthread_sigmask", None)     # POSIX only
            blocked = mask(signal.SIG_BLOCK, {signal.SIGINT}) if mask else None
            try:
                self._pool = ctx.Pool(self.workers, initializer=_worker_init,
                                      initargs=(os.getpid(),))
            finally:
                if mask:
                    mask(signal.SIG_SETMASK, blocked)
        return self._pool

    def run(self, tasks: Sequence[SweepTask]) -> Iterator[TaskRecord]:
        if not tasks:
            return
        yield from self._get_pool().imap_unordered(run_task, list(tasks), chunksize=1)

    def close(self, abort: bool = False) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if abort:
            pool.terminate()
        else:
            pool.close()
        pool.join()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(abort=exc_type is not None)


class DaskRunner:
    """Tasks on a dask.distributed cluster: an existing scheduler (``tcp://HOST:PORT``) or
    ``local``, a LocalCluster on 127.0.0.1 with ``workers`` single-threaded processes."""

    def __init__(self, scheduler: str, workers: int = 1, timeout: float = 5.0):
        from distributed import Client, LocalCluster
        self.scheduler = scheduler
        self._cluster = None
        if scheduler == "local":
            self._cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1,
                                         processes=True, host="127.0.0.1",
                                         dashboard_address=None)
            address = self._cluster.scheduler_address
        else:
            address = scheduler
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as e:
            if self._cluster is not None:
                self._cluster.close()
            raise SchedulerError(f"--scheduler: cannot reach the Dask scheduler at "
                                 f"{scheduler} ({type(e).__name__}); allowed: the address of "
                                 f"a running scheduler (tcp://HOST:PORT) or 'local'") from None
        n = len(self.client.scheduler_info().get("workers", {}))
        self.workers = max(n, 1)
        self.description = (f"Dask LocalCluster, {n} workers" if self._cluster is not None
                            else f"Dask scheduler {scheduler}, {n} workers")
        # a remote cluster may not see this machine's files: only given stores are used
        self.shares_files = self._cluster is not None
        self._futures = []

    def run(self, tasks: Sequence[SweepTask]) -> Iterator[TaskRecord]:
        from distributed import as_completed
        if not tasks:
            return
        futs = [self.client.submit(run_task, t, pure=False, key=f"hopleg-{t.name}-{os.getpid()}"
                                   f"-{time.monotonic_ns()}") for t in tasks]
        self._futures.extend(futs)
        for f in as_completed(futs, loop=self.client.loop):
            yield f.result()

    def close(self, abort: bool = False) -> None:
        if self._futures and abort:
            try:
                self.client.cancel(self._futures, force=True)
            except Exception:   # noqa: BLE001 - closing anyway
                pass
        self._futures = []
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close(abort=exc_type is not None)


def make_runner(workers: int | None = None, scheduler: str | None = None,
                say: Callable[[str], None] | None = None):
    """The runner of ``--workers`` (default: the number of cores) and ``--scheduler``.
    A Dask scheduler is connected here, so an unreachable one fails before any work."""
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"--workers: {workers!r}; allowed: an integer >= 1")
    if scheduler:
        if scheduler != "local" and "://" not in scheduler:
            raise InputError(f"--scheduler: {scheduler!r} is no scheduler address; allowed: "
                             f"tcp://HOST:PORT or 'local'")
        return DaskRunner(scheduler, workers)
    return SerialRunner(say) if workers == 1 else PoolRunner(workers)


# -------------------------------------------------------------------------------- progress
@dataclass(frozen=True)
class Progress:
    """Counts of a running study, for a progress bar: grid points with an orbit so far out
    of the grid points asked for (``points_total`` grows when a map's columns are known and
    shrinks by the grid beyond the end of each finished direction, so a finished study
    reads 100 %), and finished tasks."""

    stage: str
    points_done: int
    points_total: int
    tasks_done: int
    tasks_total: int


def grid_size(v0: float, lo: float, hi: float, step: float) -> int:
    """Grid points of a sweep: the start value and ``v0 +- k step`` within [lo, hi]."""
    up = int(math.floor((hi - v0) / step + 1e-9))
    down = int(math.floor((v0 - lo) / step + 1e-9))
    return 1 + max(up, 0) + max(down, 0)


def read_points(directory: Path | str) -> list[SweepPoint]:
    """The whole rows of a store's points.csv, read only (a store a worker is writing)."""
    f = Path(directory) / "points.csv"
    try:
        raw = f.read_bytes()
    except OSError:
        return []
    text = raw[:raw.rfind(b"\n") + 1].decode()
    out = []
    for r in csv.DictReader(io.StringIO(text)):
        try:
            out.append(SweepPoint.from_row(r))
        except (KeyError, TypeError, ValueError):
            break
    return out


def _key(p: SweepPoint) -> tuple:
    """A row's identity: the start once; a walked point by its value and orbit (a branch
    through a fold may pass the same value twice)."""
    return (0, p.value) if p.direction == 0 else (p.direction, p.value, p.touchdown_state)


def _completed(res: SweepResult) -> bool:
    return getattr(res.status, "value", res.status) == "completed"


class _Group:
    """The stores of one sweep (one directory, or its up/ and down/ sub-stores) for the
    progress counts and for copying the direction rows into the sweep's own store."""

    def __init__(self, leaves: Sequence[Path], v0: float, lo: float, hi: float, step: float,
                 combined: PointStore | None = None):
        self.leaves, self.v0, self.step = list(leaves), v0, step
        self.total = grid_size(v0, lo, hi, step)
        self.open_total = self.total    # less the grid a finished direction found no orbit at
        self._counts = {"up": max(int(math.floor((hi - v0) / step + 1e-9)), 0),
                        "down": max(int(math.floor((v0 - lo) / step + 1e-9)), 0)}
        self.combined = combined
        self._copied: set = set()
        self._lock = threading.Lock()
        if combined is not None:
            self._copied = {_key(p) for p in read_points(combined.dir)}

    def _not_found(self, leaf: Path, found: set[int]) -> int:
        """Grid points without an orbit on the side of every direction ``leaf`` has
        finished (its ends.json; ``found``: the grid indices of its orbits): beyond its
        furthest point, or inside its range where Newton found none (B at 1300 J,
        K_v = -0.7); a progress bar must not wait for them."""
        try:
            ends = json.loads((Path(leaf) / "ends.json").read_text())
        except (OSError, ValueError):
            return 0
        n = 0
        for name, sign in (("up", 1), ("down", -1)):
            if name in ends:
                n += max(self._counts[name] - sum(sign * k > 0 for k in found), 0)
        return n

    def sync(self) -> int:
        """Grid points found so far (copying new rows into the combined store); updates
        ``open_total``, the grid points that may still get an orbit or have one."""
        with self._lock:
            grid = set()
            beyond = 0
            for leaf in self.leaves:
                mine = set()
                for p in read_points(leaf):
                    k = (p.value - self.v0) / self.step
                    if abs(k - round(k)) < 1e-6:
                        mine.add(round(k))
                    if self.combined is not None and _key(p) not in self._copied:
                        self.combined.add(p)
                        self._copied.add(_key(p))
                beyond += self._not_found(leaf, mine)
                grid |= mine
            self.open_total = self.total - beyond
            return min(len(grid), self.open_total)


class _Poller:
    """Counts the points in the stores every ``interval`` s in a background thread."""

    def __init__(self, callback: Callable[[Progress], None] | None, interval: float = 0.5):
        self.callback, self.interval = callback, interval
        self.groups: list[_Group] = []
        self.stage, self.tasks_done, self.tasks_total, self.extra_total = "", 0, 0, 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def tick(self) -> None:
        done = sum(g.sync() for g in self.groups)
        if self.callback is not None:
            total = sum(g.open_total for g in self.groups) + self.extra_total
            self.callback(Progress(self.stage, done, max(total, done), self.tasks_done,
                                   self.tasks_total))

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            try:
                self.tick()
            except Exception:   # noqa: BLE001 - a count is not worth a crash
                pass

    def __enter__(self):
        self._thread = threading.Thread(target=self._loop, name="hopleg-progress", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        try:
            self.tick()     # the last rows copied, the final counts reported
        except Exception:   # noqa: BLE001 - do not hide the exception that ended the run
            if exc[0] is None:
                raise


def run_tasks(runner, tasks: Sequence[SweepTask], poller: _Poller | None = None,
              on_record: Callable[[TaskRecord], None] | None = None) -> dict[str, TaskRecord]:
    """Run ``tasks`` on ``runner``; their records by name. An interrupt or an error stops
    the runner's workers (the caller closes the runner)."""
    out = {}
    if poller is not None:
        poller.tasks_total += len(tasks)
    for rec in runner.run(tasks):
        out[rec.name] = rec
        if on_record is not None:
            on_record(rec)
        if poller is not None:
            poller.tasks_done += 1
            poller.tick()
    return out


# ------------------------------------------------------------------------ a sweep as tasks
def direction_tasks(name: str, params: Params, path: str, lo: float, hi: float, step: float,
                    guess, root: Path | None, log: bool = False,
                    event_changes: str = "all") -> list[SweepTask]:
    """The two direction tasks of a sweep stored in ``root`` (sub-stores up/ and down/)."""
    return [SweepTask.make(f"{name}/{d}", params, path, lo, hi, step, guess,
                           store=None if root is None else Path(root) / d, direction=d, log=log,
                           event_changes=event_changes)
            for d in DIRECTIONS]


def _assemble(params: Params, path: str, lo: float, hi: float, step: float, guess,
              store: PointStore, records: dict, name: str, group: _Group) -> SweepResult:
    """The sweep's result from its direction records, by :func:`sweep` on the combined
    store (which then holds every point and how both directions ended)."""
    recs = [records[f"{name}/{d}"] for d in DIRECTIONS]
    for r in recs:
        if not _completed(r.result):
            return r.result          # the start failed: the same for both directions
    group.sync()
    for d, r in zip(DIRECTIONS, recs):
        if hasattr(store, "set_bifurcations"):      # located on this direction's walk
            store.set_bifurcations(d, [b for b in getattr(r.result, "bifurcations", ())
                                       if b.get("direction") == d])
        store.set_end(d, r.result.ends[d])
    res = sweep(params, path, lo, hi, step, guess,
                store=PointStore(store.dir, params, path, lo, hi, step))
    store.write_result(res, params)
    return res


class _Scratch:
    """The directory of a study's stores: ``out``, or a temporary one (removed at the end)
    when the runner's workers see this machine's files, else none."""

    def __init__(self, out: Path | None, runner):
        self.out = None if out is None else Path(out)
        self.tmp = None
        if self.out is None and getattr(runner, "shares_files", True):
            self.tmp = Path(tempfile.mkdtemp(prefix="hopleg-"))

    @property
    def root(self) -> Path | None:
        return self.out if self.out is not None else self.tmp

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)


@dataclass(frozen=True)
class SweepSpec:
    """One sweep of a study: its name (e.g. "spine", "col_003"), its inputs and the
    directory of its store (None: kept in memory)."""

    name: str
    params: Params
    path: str
    lo: float
    hi: float
    step: float
    guess: tuple
    root: Path | None = None
    event_changes: str = "all"      # which event changes its walks locate


def _from_results(spec: SweepSpec, recs: dict) -> SweepResult:
    """A sweep assembled from its direction results alone (no store shared with the
    workers): their points written into a temporary combined store, in walk order."""
    with tempfile.TemporaryDirectory(prefix="hopleg-") as tmp:
        store = PointStore(Path(tmp), spec.params, spec.path, spec.lo, spec.hi, spec.step)
        store.open()
        seen = set()
        for d in DIRECTIONS:
            # a result lists the down walk reversed (by value): store it in walk order
            pts = recs[f"{spec.name}/{d}"].result.points
            for p in (pts if d == "up" else reversed(pts)):
                if _key(p) not in seen:
                    seen.add(_key(p))
                    store.add(p)
        v0 = float(get_path(spec.params, spec.path))
        return _assemble(spec.params, spec.path, spec.lo, spec.hi, spec.step, spec.guess,
                         store, recs, spec.name, _Group([], v0, spec.lo, spec.hi, spec.step))


def sweeps_as_tasks(runner, specs: Sequence[SweepSpec], poller: _Poller,
                    on_sweep: Callable[[SweepSpec, SweepResult], None] | None = None
                    ) -> list[SweepResult]:
    """Several sweeps, each as its two direction tasks, all submitted at once (so that N
    workers stay busy to the end); a sweep is assembled as soon as both its tasks are done
    (``on_sweep`` is then called). Results in the order of ``specs``."""
    tasks, of, groups, stores = [], {}, {}, {}
    for spec in specs:
        ts = direction_tasks(spec.name, spec.params, spec.path, spec.lo, spec.hi, spec.step,
                             spec.guess, spec.root, event_changes=spec.event_changes)
        tasks += ts
        of.update({t.name: (spec, t) for t in ts})
        if spec.root is not None:
            store = PointStore(Path(spec.root), spec.params, spec.path, spec.lo, spec.hi,
                               spec.step)
            store.open()        # refuses another sweep in the directory before any work
            v0 = float(get_path(spec.params, spec.path))
            groups[spec.name] = _Group([t.store for t in ts], v0, spec.lo, spec.hi,
                                       spec.step, combined=store)
            stores[spec.name] = store
            poller.groups.append(groups[spec.name])
    recs: dict[str, TaskRecord] = {}
    results: dict[str, SweepResult] = {}

    def finished(rec: TaskRecord) -> None:
        spec, t = of[rec.name]
        recs[rec.name] = rec
        if t.store is not None:         # the coordinator's record of the finished task
            t.point_store().write_result(rec.result, spec.params)
        if all(f"{spec.name}/{d}" in recs for d in DIRECTIONS):
            if spec.root is None:
                res = _from_results(spec, recs)
            else:
                res = _assemble(spec.params, spec.path, spec.lo, spec.hi, spec.step,
                                spec.guess, stores[spec.name], recs, spec.name,
                                groups[spec.name])
            results[spec.name] = res
            if on_sweep is not None:
                on_sweep(spec, res)

    run_tasks(runner, tasks, poller, on_record=finished)
    return [results[spec.name] for spec in specs]


def _sweep_in(runner, params, path, lo, hi, step, guess, root: Path | None, name: str,
              poller: _Poller, event_changes: str = "all") -> SweepResult:
    """One sweep as its two direction tasks, stored in ``root`` (None: kept in memory)."""
    spec = SweepSpec(name, params, path, float(lo), float(hi), float(step),
                     tuple(float(x) for x in guess), None if root is None else Path(root),
                     event_changes)
    return sweeps_as_tasks(runner, [spec], poller)[0]


def parallel_sweep(params: Params, path: str, lo: float, hi: float, step: float, guess, *,
                   runner=None, out: Path | None = None,
                   counts: Callable[[Progress], None] | None = None,
                   interval: float = 0.5) -> SweepResult:
    """:func:`sweep` with its two directions as two tasks on ``runner`` (default: this
    process). ``out``: the sweep's directory (points.csv, and up/, down/ of the tasks);
    ``counts``: called with :class:`Progress` from a background thread."""
    runner = runner or SerialRunner()
    poller = _Poller(counts, interval)
    poller.stage = "sweep"
    with _Scratch(out, runner) as scratch, poller:
        return _sweep_in(runner, params, path, lo, hi, step, guess, scratch.root, "sweep",
                         poller)
