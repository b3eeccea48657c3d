"""Jobs in worker processes on the local cores, with a progress bar on stderr."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from a1studio.progress import show_progress


def run_jobs(
    function: Callable[..., Any], jobs: Sequence[tuple], workers: int, describe: Callable[[tuple], str]
) -> list[Any]:
    """`function(*job)` for every job in `workers` processes; the results in job order. The bar names each job
    as it finishes (`describe(job)`)."""
    results: list[Any] = [None] * len(jobs)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(function, *job): i for i, job in enumerate(jobs)}
        for done, future in enumerate(as_completed(futures), 1):
            index = futures[future]
            results[index] = future.result()
            show_progress(done / len(jobs), f"{done}/{len(jobs)} {describe(jobs[index])}")
    sys.stderr.write("\n")
    return results
