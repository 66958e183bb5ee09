"""Independent jobs side by side: a local process pool, or Ray tasks (on a cluster's address, or
a local Ray), for the reproduction's trials and the benchmark's rows alike.

:func:`as_finished` runs ``function(item)`` for every item, at most ``workers`` at a time, and
yields each ``(index, result)`` as it ends, so the caller saves and reports as results come.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, TypeVar

from ballooncomp.core.errors import UserError

#: where jobs run: ``local``, a process pool on this machine; ``ray``, Ray tasks
BACKENDS = ("local", "ray")

Item = TypeVar("Item")
Result = TypeVar("Result")
#: told how many jobs run and how many wait, whenever a wait for the next result begins
Running = Callable[[int, int], None]


def check_backend(backend: str) -> None:
    """A UserError naming the backends unless ``backend`` is one this installation has (Ray
    needs its extra): checked before anything is written."""
    if backend not in BACKENDS:
        raise UserError(f"unknown backend {backend!r}; use {' or '.join(BACKENDS)}")
    if backend == "ray":
        _import_ray()


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise UserError("--backend ray needs the [ray] extra: pip install -e '.[ray]'") from None
    return ray


def as_finished(
    function: Callable[[Item], Result],
    items: Sequence[Item],
    workers: int,
    backend: str = "local",
    address: str | None = None,
    running: Running | None = None,
) -> Iterator[tuple[int, Result]]:
    """``(index, function(items[index]))`` of every item, in the order the jobs end.

    ``function`` must be importable by name (a worker process, or a Ray worker on another
    machine, imports it). A job's error is raised once the jobs not yet started are cancelled;
    what ended before it, or with it, was yielded. ``address``: a Ray cluster's (``ray`` only);
    without one a local Ray of ``workers`` CPUs is started, and shut down at the end. Close the
    generator (``contextlib.closing``) where the caller may stop early: that cancels the rest.
    """
    check_backend(backend)
    told = running or (lambda _running, _left: None)
    if backend == "local":
        yield from _local(function, items, workers, told)
    else:
        yield from _ray(function, items, workers, address, told)


def exit_with_parent() -> None:
    """Pool initializer: a worker ends when its parent process dies, even by SIGKILL, rather
    than finish its job unseen and linger (a resumed run does the job again)."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def _local(
    function: Callable[[Any], Any], items: Sequence[Any], workers: int, told: Running
) -> Iterator[tuple[int, Any]]:
    with ProcessPoolExecutor(max_workers=workers, initializer=exit_with_parent) as pool:
        queue = list(range(len(items)))
        started: dict = {}
        try:
            while queue or started:
                while queue and len(started) < workers:
                    index = queue.pop(0)
                    started[pool.submit(function, items[index])] = index
                told(len(started), len(queue))
                ended, _ = wait(started, return_when=FIRST_COMPLETED)
                failed = [future for future in ended if future.exception() is not None]
                for future in ended:  # what ended well first, then the first error
                    index = started.pop(future)
                    if future not in failed:
                        yield index, future.result()
                if failed:
                    raise failed[0].exception()
        finally:  # an error, or the caller stopped: start nothing more
            for future in started:
                future.cancel()


def _ray(
    function: Callable[[Any], Any],
    items: Sequence[Any],
    workers: int,
    address: str | None,
    told: Running,
) -> Iterator[tuple[int, Any]]:
    ray = _import_ray()
    fresh = not ray.is_initialized()
    if fresh:
        if address:
            try:
                ray.init(address=address, log_to_driver=False)
            except ConnectionError:
                raise UserError(
                    f"--address {address!r}: no Ray cluster answers there; give a running "
                    "cluster's address (ray status shows it), or none for a local Ray"
                ) from None
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1)(function)
        started = {remote.remote(item): index for index, item in enumerate(items)}
        try:
            while started:
                # Ray queues what it cannot start yet: at most `workers` run at a time here.
                told(min(len(started), workers), max(len(started) - workers, 0))
                ended, _ = ray.wait(list(started), num_returns=1)
                for reference in ended:
                    index = started.pop(reference)
                    yield index, ray.get(reference)
        finally:
            for reference in started:
                ray.cancel(reference)
    finally:
        if fresh:
            ray.shutdown()
