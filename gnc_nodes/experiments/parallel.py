"""Monte Carlo cases in parallel processes: one home for the experiments' process pool."""
from __future__ import annotations

import json
import multiprocessing
import os
from pathlib import Path
from typing import Callable, Iterable, Iterator, Optional

__all__ = ["resolve_jobs", "imap_cases", "collect_cases"]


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


def collect_cases(fn: Callable, cases: Iterable, jobs: Optional[int], describe: Callable,
                  what: str = "case(s)", json_path=None) -> list:
    """Run a CLI campaign: fn(case) -> summary dict on :func:`resolve_jobs` processes, printing
    a start line and describe(summary) as each case ends (progress on long campaigns), the
    summaries rewritten to ``json_path`` after every case (a campaign cut short keeps its
    finished cases). Returns the summaries in case order."""
    cases = list(cases)
    n_jobs = resolve_jobs(jobs, len(cases))
    print(f"{len(cases)} {what} on {n_jobs} process(es); each prints when it ends", flush=True)
    summaries = []
    for summary in imap_cases(fn, cases, n_jobs):
        summaries.append(summary)
        print(describe(summary), flush=True)
        if json_path:
            Path(json_path).write_text(json.dumps(summaries, indent=1, default=float))
    return summaries
