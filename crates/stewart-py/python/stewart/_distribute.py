"""Runs on a `concurrent.futures.Executor`, and the progress line of many runs.

`simulate_many(runs, executor=...)` comes here: each run goes to the
executor as its plain option dict, is built and run by `stewart.simulate`
on a worker, and comes back as a pickled Run (or as the exception that
stopped it). Nothing here depends on a particular executor: Dask's
`Client.get_executor()`, a `ProcessPoolExecutor` or a `ThreadPoolExecutor`
all work.
"""

from __future__ import annotations

import concurrent.futures
import importlib
import sys
from collections.abc import Iterable
from typing import Any

# how often the caller wakes to show the progress and to see Ctrl-C [s]
_POLL = 0.1


class Progress:
    """Runs done out of `total`, on stderr: a tqdm bar when tqdm is
    installed, a plain line rewritten in place otherwise."""

    def __init__(self, total: int) -> None:
        self._total = total
        self._done = 0
        self._bar: Any = None
        try:
            # optional, and untyped: imported by name
            tqdm = importlib.import_module("tqdm")
        except ImportError:
            self._write()
        else:
            self._bar = tqdm.tqdm(total=total, unit="run", desc="stewart", file=sys.stderr)

    def _write(self) -> None:
        sys.stderr.write(f"\rstewart: {self._done}/{self._total} runs")
        sys.stderr.flush()

    def show(self, done: int) -> None:
        """Show `done` runs finished."""
        if done == self._done:
            return
        if self._bar is not None:
            self._bar.update(done - self._done)
        self._done = done
        if self._bar is None:
            self._write()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        else:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _run(options: dict[str, Any], max_record_bytes: int) -> Any:
    """One run on a worker: its options built and run there."""
    import stewart

    return stewart.simulate(max_record_bytes=max_record_bytes, **options)


def collect(
    futures: list[concurrent.futures.Future[Any] | BaseException],
    progress: bool,
) -> list[Any]:
    """The results of `futures` in order, each failure as its exception;
    Ctrl-C cancels the futures not yet started and raises."""
    bar = Progress(len(futures)) if progress else None
    pending = {f for f in futures if isinstance(f, concurrent.futures.Future)}
    try:
        while pending:
            _, pending = concurrent.futures.wait(pending, timeout=_POLL, return_when=concurrent.futures.FIRST_COMPLETED)
            if bar is not None:
                bar.show(len(futures) - len(pending))
    except BaseException:
        for f in pending:
            f.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()
    out: list[Any] = []
    for item in futures:
        if isinstance(item, BaseException):
            out.append(item)
            continue
        error = item.exception()
        out.append(item.result() if error is None else error)
    return out


def submit_all(executor: Any, function: Any, items: Iterable[tuple[Any, ...]]) -> list[concurrent.futures.Future[Any] | BaseException]:
    """`executor.submit(function, *args)` for each args; a submission that
    fails (e.g. an argument that cannot be pickled) keeps its place as its
    exception. Ctrl-C while submitting cancels what was submitted."""
    futures: list[concurrent.futures.Future[Any] | BaseException] = []
    try:
        for args in items:
            try:
                futures.append(executor.submit(function, *args))
            except Exception as e:  # noqa: BLE001 - the failure is the result
                futures.append(e)
    except BaseException:
        for f in futures:
            if isinstance(f, concurrent.futures.Future):
                f.cancel()
        raise
    return futures


def simulate_on(runs: Iterable[Any], executor: Any, progress: bool, max_record_bytes: int) -> list[Any]:
    """`simulate_many(runs, executor=executor)`."""
    items: list[Any] = list(runs)
    futures: list[concurrent.futures.Future[Any] | BaseException] = []
    submitted = submit_all(
        executor,
        _run,
        ((options, max_record_bytes) for options in items if isinstance(options, dict)),
    )
    it = iter(submitted)
    for options in items:
        futures.append(next(it) if isinstance(options, dict) else TypeError("each run must be a dict of simulate() options"))
    return collect(futures, progress)
