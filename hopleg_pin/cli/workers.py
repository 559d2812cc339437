"""Options and progress shared by the commands that run tasks (``sweep``, ``map``):
``--workers`` / ``--scheduler`` and a progress bar on stderr (stdout stays the result)."""

from __future__ import annotations

import os
import sys
import threading
from contextlib import contextmanager

from .common import CliError

__all__ = ["add_worker_options", "runner_from_args", "ProgressBar", "simulation_progress"]


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise CliError(f"--workers: {text!r}; allowed: an integer >= 1")
    return n


def add_worker_options(sp) -> None:
    n = os.cpu_count() or 1
    sp.add_argument("--workers", type=str, default=None, metavar="N",
                    help=f"worker processes (default: the number of cores, here {n}); "
                         "1 runs everything in this process")
    sp.add_argument("--scheduler", metavar="ADDR",
                    help="run the tasks on a dask.distributed cluster: tcp://HOST:PORT of a "
                         "running scheduler, or 'local' for a LocalCluster on 127.0.0.1 with "
                         "--workers processes")


def runner_from_args(args, max_workers: int | None = None):
    """The runner of ``--workers`` and ``--scheduler``; a scheduler is connected here, so
    call this before any work and before creating output directories."""
    from ..studies.parallel import make_runner
    workers = (os.cpu_count() or 1) if args.workers is None else _positive_int(args.workers)
    if max_workers is not None and args.scheduler != "local":
        workers = min(workers, max_workers)
    return make_runner(workers, args.scheduler)


class ProgressBar:
    """A tqdm bar on stderr fed with :class:`~hopleg_pin.studies.parallel.Progress` counts
    (orbits on the grid done / asked for, tasks done, ETA). Redrawn at most every 0.5 s on
    a terminal and every 30 s otherwise (a CI log gets a line now and then); ``TQDM_DISABLE=1``
    turns it off."""

    def __init__(self, desc: str, unit: str = "orbit"):
        from tqdm import tqdm
        tty = sys.stderr.isatty()
        self._bar = tqdm(total=None, desc=desc, unit=unit, file=sys.stderr, leave=True,
                         mininterval=0.5 if tty else 30.0, dynamic_ncols=True, smoothing=0.1)
        self._lock = threading.Lock()

    def __call__(self, pr) -> None:
        with self._lock:
            b = self._bar
            if b.total != pr.points_total:
                b.total = pr.points_total
            b.set_postfix_str(f"{pr.stage}, tasks {pr.tasks_done}/{pr.tasks_total}",
                              refresh=False)
            if pr.points_done > b.n:
                b.update(pr.points_done - b.n)

    def hop(self, done: int, total: int) -> None:
        """A count of simulated hops (the from-scratch start)."""
        with self._lock:
            b = self._bar
            if b.total != total:
                b.total = total
            if done > b.n:
                b.update(done - b.n)

    def write(self, msg: str) -> None:
        """A message above the bar."""
        self._bar.write(msg, file=sys.stderr)

    def close(self) -> None:
        self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@contextmanager
def simulation_progress(desc: str = "start: simulating"):
    """A bar of simulated hops for the start simulations run inside (the from-scratch start
    of ``first_orbit``: ``studies.homotopy.start_guess`` -> ``hybrid.simulate``).

    From outside, without a keyword in studies/homotopy.py: the ``simulate`` it calls is
    wrapped to pass simulate()'s own ``progress(done, hops)`` callback; restored on exit,
    only this process is affected."""
    from ..studies import homotopy
    real = homotopy.simulate

    def simulate_counted(*a, progress=None, **k):
        with ProgressBar(desc, unit="hop") as bar:
            def tick(done: int, total: int) -> None:
                bar.hop(done, total)
                if progress is not None:
                    progress(done, total)
            return real(*a, progress=tick, **k)

    homotopy.simulate = simulate_counted
    try:
        yield
    finally:
        homotopy.simulate = real
