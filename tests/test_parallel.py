"""Sweeps on every core or on Ray: the same results on every engine, in order, and a worker that
dies costs only its own run."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from samavatar.parallel import RunFailed, configure, default_engine, failures, run_many


def _square_or_die(x: object) -> object:
    if x == "die":
        os._exit(3)  # the worker process dies (as if killed or out of memory)
    if x == "raise":
        raise ValueError("a run that raises")
    assert isinstance(x, int)
    return x * x


def test_the_local_pool_gives_the_serial_results_in_order() -> None:
    seen: list[tuple[int, int]] = []
    serial = run_many(_square_or_die, list(range(6)))
    pooled = run_many(_square_or_die, list(range(6)), jobs=2, on_done=lambda n, total, i, r: seen.append((n, i)))
    assert serial == pooled == [0, 1, 4, 9, 16, 25]
    assert [n for n, _ in seen] == [1, 2, 3, 4, 5, 6] and sorted(i for _, i in seen) == list(range(6))


def test_a_dying_worker_costs_only_its_own_run() -> None:
    """A worker that dies breaks the whole process pool; every other run still comes back."""
    items = [1, 2, "die", 3, 4, "raise", 5]
    out = run_many(_square_or_die, items, jobs=2)
    assert [r for r in out if not isinstance(r, RunFailed)] == [1, 4, 9, 16, 25]
    bad = failures(out)
    assert [(f.index, "died" in f.error) for f in bad] == [(2, True), (5, False)]
    assert "ValueError: a run that raises" in bad[1].error
    serial = run_many(_square_or_die, [1, "raise", 2])
    assert serial[0] == 1 and isinstance(serial[1], RunFailed) and serial[2] == 4


def test_engine_settings_are_checked() -> None:
    with pytest.raises(ValueError, match="engine must be one of local, ray"):
        run_many(_square_or_die, [1], engine="spark")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="jobs must be at least 1"):
        run_many(_square_or_die, [1], jobs=0)
    with pytest.raises(ValueError, match="only the ray engine"):
        configure("local", "auto")
    try:
        configure("ray")
        assert default_engine() == ("ray", None)
    finally:
        configure(None, None)
    assert default_engine()[0] == os.environ.get("SAMAVATAR_ENGINE", "local")


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    import ray  # the ray extra: a dev dependency, so the suite always runs this

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        yield
    finally:
        ray.shutdown()


def test_a_sweep_on_a_local_ray_instance_equals_the_local_path(local_ray: None) -> None:
    """Validation flights (short ones) and a task run through Ray tasks on 2 CPUs: the figures are
    those of the same flights flown here, and a Ray worker that dies costs only its own run."""
    from samavatar.experiments.validation import Flight, fly
    from samavatar.sim.realism import load_world

    world = load_world("paper-rig")
    flights = [Flight("dji", 3, 0.05, world), Flight("proposed", 4, 0.05, world)]
    here = run_many(fly, flights)
    done: list[int] = []
    there = run_many(fly, flights, engine="ray", jobs=2, on_done=lambda n, total, i, r: done.append(i))
    assert sorted(done) == [0, 1]
    for a, b in zip(here, there, strict=True):
        assert {k: v for k, v in a.items() if k != "wall_s"} == {k: v for k, v in b.items() if k != "wall_s"}

    def square_or_die(x: int) -> int:  # sent to the workers by value
        if x == 2:
            os._exit(3)
        return x * x

    out = run_many(square_or_die, [1, 2, 3], engine="ray", jobs=2, retries=1)
    assert out[0] == 1 and out[2] == 9
    assert isinstance(out[1], RunFailed), out
    assert any(w in out[1].error.lower() for w in ("died", "crash", "exit")), out[1].error


def test_the_command_line_sends_a_study_to_ray() -> None:
    """`samavatar faults run none --engine ray`: the run goes through a local Ray instance (the
    runs' figures are the local path's), and a bad engine is refused by the parser."""
    import contextlib
    import io
    import json

    import ray

    from samavatar.cli import main

    def faults(*extra: str) -> dict[str, object]:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(["faults", "run", "none", "--after", "1", "--json", *extra]) == 0
        return dict(json.loads(buf.getvalue()))

    try:
        there = faults("--engine", "ray", "--jobs", "1")
        assert ray.is_initialized()
    finally:
        ray.shutdown()
        configure(None, None)
    here = faults()
    assert there == here
    with pytest.raises(SystemExit):
        main(["faults", "run", "none", "--engine", "spark"])
