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

from ..errors import UserError

#: How long to try reaching a Dask scheduler before giving up, seconds.
CONNECT_TIMEOUT_S = 5.0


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
        from joblib.externals.loky import ProcessPoolExecutor

        self.workers = int(workers)
        self.where = f"{self.workers} local worker processes"
        self._pool = ProcessPoolExecutor(max_workers=self.workers)

    def submit(self, fn, arg):
        return self._pool.submit(fn, arg)

    def wait_first(self, futures):
        from joblib.externals.loky import FIRST_COMPLETED, wait

        done, pending = wait(futures, return_when=FIRST_COMPLETED)
        return set(done), set(pending)

    def close(self, abort: bool = False) -> None:
        self._pool.shutdown(wait=not abort, kill_workers=abort)


class DaskExecutor(Executor):
    """A Dask cluster: ``address`` is a scheduler (``tcp://HOST:PORT``) or ``local`` for a LocalCluster of
    ``workers`` single-threaded processes. An unreachable scheduler is a UserError after ``timeout_s``
    (default CONNECT_TIMEOUT_S)."""

    def __init__(self, address: str, workers: int = 1, timeout_s: float | None = None):
        from distributed import Client, LocalCluster

        timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s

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
        self.workers = max(1, sum(self._client.nthreads().values()))
        self.where = f"Dask at {address} ({self.workers} worker threads)"

    def submit(self, fn, arg):
        return self._client.submit(fn, arg, pure=False)

    def wait_first(self, futures):
        from distributed import wait

        done, pending = wait(list(futures), return_when="FIRST_COMPLETED")
        return set(done), set(pending)

    def close(self, abort: bool = False) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(workers: int = 1, dask: str | None = None, timeout_s: float | None = None) -> Executor:
    """The executor for ``--workers N`` / ``--dask ADDRESS``; connecting (or starting) happens here."""
    if workers < 1:
        raise UserError("must be at least 1", source="--workers")
    if dask:
        return DaskExecutor(dask, workers, timeout_s)
    return InlineExecutor() if workers == 1 else LokyExecutor(workers)


def completed(executor: Executor, fn: Callable[[Any], Any], items: Iterable[Any],
              max_in_flight: int | None = None) -> Iterator[tuple[Any, Any]]:
    """Run ``fn`` on each item, yielding ``(item, result)`` as runs finish, with at most ``max_in_flight``
    submitted and not yet yielded (default: twice the workers). ``items`` is pulled lazily, only when a
    slot is free, so a caller may decide the next item from the results so far. A worker's exception is
    raised here."""
    limit = max_in_flight or (1 if isinstance(executor, InlineExecutor) else 2 * executor.workers)
    source = iter(items)
    in_flight: dict[Any, Any] = {}
    exhausted = False
    while True:
        while not exhausted and len(in_flight) < limit:
            try:
                item = next(source)
            except StopIteration:
                exhausted = True
                break
            in_flight[executor.submit(fn, item)] = item
        if not in_flight:
            return
        done, _ = executor.wait_first(set(in_flight))
        for future in done:
            item = in_flight.pop(future)
            yield item, future.result()
