"""Monte Carlo cases in parallel processes: one home for the experiments' process pool."""
from __future__ import annotations

import multiprocessing
import os
from typing import Callable, Iterable, Iterator, Optional

__all__ = ["resolve_jobs", "imap_cases"]


def resolve_jobs(jobs: Optional[int], n_cases: int) -> int:
    """Worker count: ``jobs`` (default all cores), at least 1, at most one per case."""
    wanted = (os.cpu_count() or 1) if jobs is None else max(1, int(jobs))
    return max(1, min(wanted, int(n_cases)))


def imap_cases(fn: Callable, cases: Iterable, jobs: int) -> Iterator:
    """fn(case) for each case, in order, on ``jobs`` forked processes (in-process for 1).

    fn must be a module-level function (it is pickled by reference). Results arrive as each
    case ends in order, so a caller can print progress on long campaigns.
    """
    cases = list(cases)
    if jobs <= 1 or len(cases) <= 1:
        yield from map(fn, cases)
        return
    with multiprocessing.get_context("fork").Pool(jobs) as pool:
        yield from pool.imap(fn, cases)
