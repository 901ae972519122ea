"""Local process pools for running cases in parallel (bench and sweep).

Workers come from a ``forkserver`` whose server process has already imported the simulator, so
each worker starts in milliseconds without inheriting the parent's threads (a Ray client, a
progress bar) the way a plain ``fork`` would. Each task is one case: a (Scenario, start) pair.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes with wmrsim's simulator preloaded."""
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["wmrsim.runner"])
    else:
        context = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=context)
