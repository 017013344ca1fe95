"""Many independent runs (validation flights, a fit's evaluations, task runs, faults) on every
core of this machine, or on a Ray cluster.

:func:`run_many` maps a function over items and returns the results in the items' order. Each
run is a pure function of its item (its seeds are in it), so the engines give the same results:

- ``local`` (the default): in this process (``jobs`` 1) or a pool of ``jobs`` processes;
- ``ray`` (the ``ray`` extra, ``pip install -e '.[ray]'``): Ray tasks, on a local Ray instance
  with ``jobs`` CPUs, or on an existing cluster (``address``: ``auto`` or ``ray://host:10001``;
  its nodes need this package installed, at the same version).

A worker that dies (killed, out of memory) does not lose the sweep: the runs that finished are
kept, each unfinished one is tried again ``retries`` times, and a run that still does not come
back (or raises) comes back as a :class:`RunFailed` naming why. ``on_done(done, total, index,
result)`` is called as each run finishes, on any engine (the callers draw their progress line
with it).

The command line chooses the engine with ``--engine`` and ``--address`` (:func:`configure`);
``SAMAVATAR_ENGINE`` and ``SAMAVATAR_RAY_ADDRESS`` do the same for a library user.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

Engine = Literal["local", "ray"]
ENGINES: tuple[Engine, ...] = ("local", "ray")
ENGINE_ENV, ADDRESS_ENV = "SAMAVATAR_ENGINE", "SAMAVATAR_RAY_ADDRESS"

_default: dict[str, Any] = {}


@dataclass(frozen=True)
class RunFailed:
    """A run that did not come back: which item, and why."""

    index: int
    error: str


def configure(engine: str | None = None, address: str | None = None) -> None:
    """The engine (and Ray address) every later :func:`run_many` of this process uses by default."""
    if engine is not None and engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if address is not None and engine not in (None, "ray"):
        raise ValueError("address: only the ray engine joins a cluster")
    _default.update(engine=engine or ("ray" if address else None), address=address)


def default_engine() -> tuple[Engine, str | None]:
    engine = _default.get("engine") or os.environ.get(ENGINE_ENV) or "local"
    if engine not in ENGINES:
        raise ValueError(f"{ENGINE_ENV} must be one of {', '.join(ENGINES)}, got {engine!r}")
    address = _default.get("address") or os.environ.get(ADDRESS_ENV) or None
    return engine, address


def run_many(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    *,
    jobs: int = 1,
    engine: Engine | None = None,
    address: str | None = None,
    retries: int = 1,
    on_done: Callable[[int, int, int, Any], None] | None = None,
) -> list[Any]:
    """``[fn(item) for item in items]`` on the engine, in order; a run that did not come back is a
    :class:`RunFailed` in its place."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if retries < 0:
        raise ValueError(f"retries must be >= 0, got {retries}")
    if engine is None:
        engine, configured = default_engine()
        address = address or configured
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    done = 0

    def finished(i: int, result: Any) -> None:
        nonlocal done
        done += 1
        if on_done is not None:
            on_done(done, len(items), i, result)

    if engine == "ray":
        return _run_ray(fn, items, jobs, address, retries, finished)
    if jobs == 1 or len(items) <= 1:
        out: list[Any] = []
        for i, item in enumerate(items):
            try:
                out.append(fn(item))
            except Exception as exc:  # one bad run is named, the sweep goes on
                out.append(RunFailed(i, f"{type(exc).__name__}: {exc}"))
            finished(i, out[-1])
        return out
    return _run_pool(fn, items, jobs, retries, finished)


def _run_pool(
    fn: Callable[[Any], Any], items: Sequence[Any], jobs: int, retries: int, finished: Callable[[int, Any], None]
) -> list[Any]:
    """A pool of ``jobs`` processes. A dying worker breaks the whole pool, so every run that had
    not finished is tried again, each alone in a process of its own: only the run that kills its
    worker fails."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    results: dict[int, Any] = {}

    def take(i: int, fut: Any) -> bool:
        try:
            results[i] = fut.result()
        except BrokenProcessPool:  # a worker died: this run is lost with the pool
            return False
        except Exception as exc:  # the run raised: named, not tried again
            results[i] = RunFailed(i, f"{type(exc).__name__}: {exc}")
        finished(i, results[i])
        return True

    lost: list[int] = []
    with ProcessPoolExecutor(max_workers=min(jobs, len(items))) as pool:
        futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
        for fut in as_completed(futures):
            if not take(futures[fut], fut):
                lost.append(futures[fut])
    for i in sorted(lost):
        for _ in range(retries):
            with ProcessPoolExecutor(max_workers=1) as alone:
                if take(i, alone.submit(fn, items[i])):
                    break
        else:
            results[i] = RunFailed(i, f"its worker process died (tried {retries + 1} times)")
            finished(i, results[i])
    return [results[i] for i in range(len(items))]


def _run_ray(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    jobs: int,
    address: str | None,
    retries: int,
    finished: Callable[[int, Any], None],
) -> list[Any]:
    try:
        import ray
    except ImportError as exc:
        raise ValueError(f"engine ray needs the ray extra: pip install -e '.[ray]' ({exc})") from None
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
        else:  # a local instance with as many CPUs as jobs (kept for this process's later sweeps)
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False, configure_logging=False)

    def call(item: Any) -> Any:  # Ray takes functions only (not a functools.partial, say)
        return fn(item)

    remote = ray.remote(max_retries=retries, retry_exceptions=False)(call)
    refs = [remote.remote(item) for item in items]
    index = {ref: i for i, ref in enumerate(refs)}
    results: dict[int, Any] = {}
    pending = list(refs)
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        for ref in ready:
            i = index[ref]
            try:
                results[i] = ray.get(ref)
            except ray.exceptions.RayTaskError as exc:  # the run raised
                cause = exc.cause if exc.cause is not None else exc
                results[i] = RunFailed(i, f"{type(cause).__name__}: {cause}")
            except ray.exceptions.RayError as exc:  # its worker (or node) died, after the retries
                results[i] = RunFailed(i, f"{type(exc).__name__}: {str(exc).splitlines()[0]}")
            finished(i, results[i])
    return [results[i] for i in range(len(items))]


def failures(results: Sequence[Any]) -> list[RunFailed]:
    return [r for r in results if isinstance(r, RunFailed)]
