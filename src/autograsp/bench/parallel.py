"""Running a benchmark's cases over worker processes (``--workers``): each case is a
top-level function of picklable arguments, so that it runs the same in a spawned process
as in this one; the rows come back in case order whatever order they finish in. Spawned,
not forked: each worker opens its own rendering context."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any


def map_cases(fn: Callable[..., dict], cases: Sequence[tuple], workers: int = 1, desc: str = "",
              progress: bool = True) -> list[dict]:
    """``fn(*case)`` for each of ``cases``, in order; over ``workers`` processes when more
    than one (and more than one case)."""
    from tqdm import tqdm

    if workers <= 1 or len(cases) <= 1:
        return [fn(*c) for c in tqdm(cases, desc=desc, disable=not progress)]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
        futures: list[Any] = [ex.submit(fn, *c) for c in cases]
        for _ in tqdm(as_completed(futures), total=len(futures), desc=desc, disable=not progress):
            pass
        return [f.result() for f in futures]
