"""Running cases in parallel: local process pools (bench, sweep, leaderboard) and a Ray session.

Workers come from a ``forkserver`` whose server process has already imported the simulator, so
each worker starts in milliseconds without inheriting the parent's threads (a Ray client, a
progress bar) the way a plain ``fork`` would. Each task is one case: a (Scenario, start) pair.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _ignore_interrupts() -> None:
    """A worker's initializer: Ctrl-C (SIGINT, sent to the whole process group) is the parent's to
    handle; it stops the pool (:func:`stop`). A worker that died of it would look like a crash,
    and a sweep would record its case as one."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes with wmrsim's simulator preloaded (they ignore Ctrl-C)."""
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["wmrsim.runner"])
    else:
        context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_ignore_interrupts)


def stop(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now (on Ctrl-C): cancel the cases not started and end the workers running one,
    instead of waiting for the rest of the suite (``shutdown(wait=True)`` runs every queued case)."""
    workers = list((getattr(pool, "_processes", None) or {}).values())  # not public: the executor keeps no other handle
    manager = getattr(pool, "_executor_manager_thread", None)  # shutdown() drops it
    pool.shutdown(wait=False, cancel_futures=True)
    for process in workers:
        with contextlib.suppress(Exception):
            process.terminate()
    for process in workers:
        with contextlib.suppress(Exception):
            process.join(timeout=5)
    # join the executor's manager thread now that its workers are gone (the first shutdown dropped
    # the executor's handle on it, so a second shutdown would not), and forget its wake-up pipe:
    # otherwise the exit hook (concurrent.futures.process._python_exit) can write to that pipe
    # while the thread closes it ("Exception ignored ... Bad file descriptor"; not public either)
    with contextlib.suppress(Exception):
        pool.shutdown(wait=True)
    if manager is not None:
        with contextlib.suppress(Exception):
            manager.join(timeout=5)
        with contextlib.suppress(Exception):
            from concurrent.futures import process as futures_process

            futures_process._threads_wakeups.pop(manager, None)


@contextlib.contextmanager
def ray_session(*, address: str | None, workers: int | None, error: type[Exception]) -> Iterator[Any]:
    """The ``ray`` module, initialized: ``ray.init()`` starts a local instance with ``workers`` CPUs
    unless ``address`` names a cluster, and is shut down afterwards (a session already running is
    used as it is). Without Ray, raises ``error`` naming the extra to install."""
    try:
        import ray
    except ImportError:
        raise error("the ray backend needs Ray: pip install 'wmrsim[ray]'") from None
    started = not ray.is_initialized()
    if started:
        options: dict[str, Any] = {"address": address, "include_dashboard": False, "log_to_driver": False}
        if address is None and workers is not None:
            options["num_cpus"] = workers
        ray.init(**options)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()
