"""Where runs execute: this process, local worker processes (joblib's loky), or a Dask cluster.

Each executor offers the same calls (``submit(fn, arg)`` returning a future, ``wait_first(futures)``,
``close()``) and ``completed`` drives any of them through one loop, so a sweep or a tuning study takes
the same path whatever runs it. Functions and arguments must pickle, and a remote Dask worker must
have syncsbc installed.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
from abc import ABC, abstractmethod
from typing import Any, Callable, Iterable, Iterator

from ..errors import RunFailure, UserError, require_extra

#: How long to try reaching a Dask scheduler before giving up, seconds.
CONNECT_TIMEOUT_S = 5.0
#: How long a Dask cluster may have no worker (at the start or later) before the sweep gives up, seconds.
NO_WORKERS_TIMEOUT_S = 30.0
#: Attempts per run when the worker running it is lost (killed, out of memory): the first and 2 retries.
MAX_ATTEMPTS = 3


class WorkerLost(Exception):
    """The process running a call died before returning; the call may be tried again."""


class Executor(ABC):
    """Runs ``fn(arg)`` somewhere; ``workers`` is how many run at once, ``where`` says where in words."""

    workers: int = 1
    where: str = ""

    @abstractmethod
    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Any:
        """Start ``fn(arg)``; returns a future with ``result()``."""

    @abstractmethod
    def wait_first(self, futures: set) -> tuple[set, set]:
        """Block until at least one of ``futures`` is done; returns (done, not done)."""

    def close(self, abort: bool = False) -> None:
        """Release the workers; ``abort`` (on an error or Ctrl-C) stops runs still going."""

    def lost(self, exc: BaseException) -> bool:
        """Whether ``exc`` (raised by a future's ``result()``) means its worker died, not that the call raised."""
        return isinstance(exc, WorkerLost)

    def recover(self) -> None:
        """Make the executor usable again after a lost worker (a local pool is rebuilt)."""

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(abort=exc_type is not None)


class InlineExecutor(Executor):
    """Runs each call at submit time, in this process (``--workers 1``)."""

    where = "this process"

    def submit(self, fn, arg):
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(arg))
        except BaseException as exc:  # handed to the caller through the future, like a worker's
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            future.set_exception(exc)
        return future

    def wait_first(self, futures):
        return set(futures), set()


class LokyExecutor(Executor):
    """``workers`` local processes from joblib's loky (which notices and reports a worker that dies)."""

    def __init__(self, workers: int):
        self.workers = int(workers)
        self.where = f"{self.workers} local worker processes"
        self._pool = self._new_pool()

    def _new_pool(self):
        from joblib.externals.loky import ProcessPoolExecutor

        return ProcessPoolExecutor(max_workers=self.workers)

    def submit(self, fn, arg):
        return self._pool.submit(fn, arg)

    def lost(self, exc):
        from joblib.externals.loky.process_executor import BrokenProcessPool

        return isinstance(exc, (BrokenProcessPool, WorkerLost))

    def recover(self):
        self._pool.shutdown(wait=False, kill_workers=True)
        self._pool = self._new_pool()

    def wait_first(self, futures):
        from joblib.externals.loky import FIRST_COMPLETED, wait

        done, pending = wait(futures, return_when=FIRST_COMPLETED)
        return set(done), set(pending)

    def close(self, abort: bool = False) -> None:
        self._pool.shutdown(wait=not abort, kill_workers=abort)


def _quiet_loggers(prefix: str) -> list[tuple[logging.Logger, int]]:
    """Set ``prefix`` and every logger below it that exists now to CRITICAL; returns the old levels."""
    names = [prefix] + [n for n in logging.root.manager.loggerDict if n.startswith(prefix + ".")]
    loud = [(logging.getLogger(n), logging.getLogger(n).level) for n in names]
    for logger, _ in loud:
        logger.setLevel(logging.CRITICAL)
    return loud


class DaskExecutor(Executor):
    """A Dask cluster: ``address`` is a scheduler (``tcp://HOST:PORT``) or ``local`` for a LocalCluster of
    ``workers`` single-threaded processes. An unreachable scheduler is a UserError after ``timeout_s``
    (default CONNECT_TIMEOUT_S)."""

    def __init__(self, address: str, workers: int = 1, timeout_s: float | None = None,
                 no_workers_timeout_s: float | None = None):
        from distributed import Client, LocalCluster

        timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
        self._address = address
        # The executor reports what matters itself (lost scheduler, no workers, lost workers) in one line;
        # distributed's own client-side logs would add reconnect tracebacks, so they are quiet meanwhile.
        self._loud = _quiet_loggers("distributed")
        self._no_workers_s = NO_WORKERS_TIMEOUT_S if no_workers_timeout_s is None else no_workers_timeout_s

        self._cluster = None
        if address == "local":
            self._cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                                         dashboard_address=None, silence_logs=logging.ERROR)
            self._client = Client(self._cluster)
        else:
            if "://" not in address:
                raise UserError(f"{address!r} is not a scheduler address like tcp://HOST:PORT (or 'local')", source="--dask")
            try:
                self._client = Client(address, timeout=f"{timeout_s}s")
            except (OSError, TimeoutError, ValueError) as exc:
                first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                raise UserError(f"cannot reach the Dask scheduler at {address}: {first}", source="--dask") from None
        try:
            self._client.wait_for_workers(1, timeout=self._no_workers_s)
        except (TimeoutError, OSError):
            self.close()
            raise UserError(f"the Dask cluster at {address} has no workers (waited {self._no_workers_s:g} s)",
                            source="--dask") from None
        self.workers = max(1, sum(self._client.nthreads().values()))
        self.where = f"Dask at {address} ({self.workers} worker threads)"

    def submit(self, fn, arg):
        try:
            return self._client.submit(fn, arg, pure=False)
        except Exception as exc:  # the client lost its scheduler
            raise self._lost_scheduler(exc) from None

    def _lost_scheduler(self, exc: BaseException) -> RunFailure:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return RunFailure(f"lost the Dask scheduler at {self._address}: {first}; finished runs are in the store, "
                          "a rerun continues from them")

    def lost(self, exc):
        from distributed.scheduler import KilledWorker

        return isinstance(exc, (KilledWorker, WorkerLost))

    def wait_first(self, futures):
        import time

        from distributed import wait

        idle_since = None
        while True:
            try:
                done, pending = wait(list(futures), timeout=1.0, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done, pending = set(), set(futures)
            except Exception as exc:  # CommClosedError and kin: the scheduler is gone
                raise self._lost_scheduler(exc) from None
            if done:
                return set(done), set(pending)
            if self._client.status not in ("running", "connecting"):
                raise self._lost_scheduler(RuntimeError(f"client {self._client.status}"))
            try:
                workers = len(self._client.nthreads())
            except Exception as exc:
                raise self._lost_scheduler(exc) from None
            if workers:
                idle_since = None
            elif idle_since is None:
                idle_since = time.monotonic()
            elif time.monotonic() - idle_since > self._no_workers_s:
                raise RunFailure(f"the Dask cluster at {self._address} has had no workers for {self._no_workers_s:g} s; "
                                 "finished runs are in the store, a rerun continues from them")

    def close(self, abort: bool = False) -> None:
        try:
            self._client.close()
            if self._cluster is not None:
                self._cluster.close()
        except Exception:  # closing after a lost scheduler must not hide why the sweep stopped
            pass
        finally:
            for logger, level in self._loud:
                logger.setLevel(level)


def make_executor(workers: int = 1, dask: str | None = None, timeout_s: float | None = None) -> Executor:
    """The executor for ``--workers N`` / ``--dask ADDRESS``; connecting (or starting) happens here."""
    if workers < 1:
        raise UserError("must be at least 1", source="--workers")
    if dask:
        require_extra("distributed", "sweep", "running on Dask", source="--dask")
        return DaskExecutor(dask, workers, timeout_s)
    return InlineExecutor() if workers == 1 else LokyExecutor(workers)


def completed(executor: Executor, fn: Callable[[Any], Any], items: Iterable[Any],
              max_in_flight: int | None = None,
              on_lost: Callable[[Any, int, BaseException], Any] | None = None,
              max_attempts: int = MAX_ATTEMPTS) -> Iterator[tuple[Any, Any]]:
    """Run ``fn`` on each item, yielding ``(item, result)`` as runs finish, with at most ``max_in_flight``
    submitted and not yet yielded (default: twice the workers). ``items`` is pulled lazily, only when a
    slot is free, so a caller may decide the next item from the results so far. A worker's exception is
    raised here.

    When a worker dies (SIGKILL, out of memory) its calls are tried again, up to ``max_attempts`` in all;
    after a loss the calls that were in flight are retried one at a time, so a call that kills its worker
    is found without costing the others their attempts. A call lost ``max_attempts`` times yields
    ``on_lost(item, attempts, exc)`` as its result (or, without ``on_lost``, ends with a RunFailure).
    """
    limit = max_in_flight or (1 if isinstance(executor, InlineExecutor) else 2 * executor.workers)
    source = iter(items)
    in_flight: dict[Any, tuple[Any, int]] = {}
    suspects: list[tuple[Any, int]] = []  # (item, attempts so far) lost with a worker, retried alone
    exhausted = False
    while True:
        while len(in_flight) < (1 if suspects else limit):
            if suspects:
                item, attempts = suspects.pop(0)
            elif not exhausted:
                try:
                    item, attempts = next(source), 0
                except StopIteration:
                    exhausted = True
                    break
            else:
                break
            in_flight[executor.submit(fn, item)] = (item, attempts + 1)
        if not in_flight:
            return
        done, _ = executor.wait_first(set(in_flight))
        broken = False
        for future in done:
            item, attempts = in_flight.pop(future)
            try:
                result = future.result()
            except BaseException as exc:
                if not executor.lost(exc):
                    raise
                broken = True
                if attempts < max_attempts:
                    suspects.append((item, attempts))
                    continue
                if on_lost is None:
                    raise RunFailure(f"a worker was lost {attempts} times running the same call ({type(exc).__name__})") from None
                result = on_lost(item, attempts, exc)
            yield item, result
        if broken and isinstance(executor, LokyExecutor):
            # a broken pool fails every call still in flight: keep what finished, retry the rest on a fresh pool
            for future, (item, attempts) in list(in_flight.items()):
                if future.done() and future.exception() is None:
                    yield item, future.result()
                else:
                    suspects.append((item, attempts))
            in_flight.clear()
            executor.recover()
