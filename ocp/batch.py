"""Many solves at once, on any ``concurrent.futures``-style executor.

A problem holds CasADi graphs, which do not travel between processes, so a
batch sends a *recipe*: a picklable function ``build`` (defined at module
level) that returns an :class:`~ocp.OptimalControlProblem`, and one item of
``arguments`` per solve.  Two ways to use it:

* ``solve_many(build, arguments)``: each solve calls ``build(item)`` and
  solves the problem it returns;
* ``solve_many(build, arguments, update=update)``: each worker calls
  ``build()`` once and keeps the problem; each solve calls
  ``update(problem, item)`` (new references, parameters, bounds, initial
  states: numbers only) and solves again without rebuilding.

An item is passed as keyword arguments when it is a dict, as positional ones
when it is a tuple, else as one argument.  The executor is a local process
pool by default; any object with ``submit(fn, *args)`` returning futures
works, e.g. ``concurrent.futures.ThreadPoolExecutor`` or a Dask
``distributed.Client`` (``pip install "symmuscle[cluster]"``) to solve on a
cluster.  Results come back in the order of ``arguments``; a solve that
fails is reported in its slot (:class:`BatchResult`) and the others go on.
"""

from __future__ import annotations

import concurrent.futures
import os
import threading
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .solution import Solution, SolveError

if TYPE_CHECKING:
    from .problem import OptimalControlProblem

_local = threading.local()      # per worker thread: build function -> kept problem


@dataclass
class BatchResult:
    """One slot of a batch: the solution (also the last iterate of a failed
    solve) or the error that stopped it."""

    index: int
    arguments: object
    solution: Solution | None = None
    error: str | None = None          # "ExceptionType: message"
    details: str | None = None        # the traceback, for errors other than SolveError

    @property
    def success(self) -> bool:
        """True when the slot's solve succeeded (no error, a successful solution)."""
        return self.error is None and self.solution is not None and self.solution.success


def _call(function, item, *leading):
    if isinstance(item, dict):
        return function(*leading, **item)
    if isinstance(item, tuple):
        return function(*leading, *item)
    return function(*leading, item)


def _kept_problem(build):
    problems = getattr(_local, "problems", None)
    if problems is None:
        problems = _local.problems = {}
    key = (getattr(build, "__module__", None), getattr(build, "__qualname__", repr(build)))
    if key not in problems:
        problems[key] = build()
    return problems[key]


def solve_one(index: int, build: Callable[..., OptimalControlProblem], item: Any,
              update: Callable[..., Any] | None = None,
              solve_options: dict | None = None) -> BatchResult:
    """One slot of :func:`solve_many` (run where the executor runs it)."""
    options = {"quiet": True, **(solve_options or {})}
    try:
        if update is None:
            problem = _call(build, item)
        else:
            problem = _kept_problem(build)
            _call(update, item, problem)
        solution = problem.solve(**options)
        return BatchResult(index, item, solution.detached())
    except SolveError as error:
        return BatchResult(index, item, error.solution.detached(),
                           f"SolveError: {error}")
    except Exception as error:   # noqa: BLE001 - reported in its slot, the batch goes on
        return BatchResult(index, item, None, f"{type(error).__name__}: {error}",
                           traceback.format_exc())


def solve_many(build: Callable[..., OptimalControlProblem], arguments: Iterable,
               executor: concurrent.futures.Executor | str | None = None,
               update: Callable[..., Any] | None = None, solve_options: dict | None = None,
               max_workers: int | None = None) -> list[BatchResult]:
    """Solve one problem per item of ``arguments`` (see the module docstring).

    ``executor``: ``None`` for a local process pool of ``max_workers``
    processes (default: the CPU count), ``"serial"`` to solve one after the
    other in this process, or any executor-like object with ``submit``.
    ``solve_options`` are passed to every ``problem.solve``
    (``quiet=True`` unless given).  Returns one :class:`BatchResult` per item,
    in order."""
    items = list(arguments)
    if executor == "serial":
        return [solve_one(k, build, item, update, solve_options) for k, item in enumerate(items)]
    owned = executor is None
    if owned:
        executor = concurrent.futures.ProcessPoolExecutor(max_workers or os.cpu_count() or 1)
    elif not hasattr(executor, "submit"):
        raise ValueError(f"executor must be None, 'serial' or have a submit method, "
                         f"got {executor!r}")
    try:
        futures = [executor.submit(solve_one, k, build, item, update, solve_options)
                   for k, item in enumerate(items)]
        results = []
        for k, future in enumerate(futures):
            try:
                results.append(future.result())
            except Exception as error:   # noqa: BLE001 - a lost worker, say
                results.append(BatchResult(k, items[k], None,
                                           f"{type(error).__name__}: {error}",
                                           traceback.format_exc()))
        return results
    finally:
        if owned:
            executor.shutdown()
