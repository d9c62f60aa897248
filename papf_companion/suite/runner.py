"""Running a suite's runs in parallel: a local process pool, or Ray tasks on a cluster.

Every run is independent and deterministic (lockstep: its outcome depends on the scenario, the
seed and the config, never on the machine), so results come back in any order and are put back
in the suite's order; a Ray run and a process-pool run of the same suite give the same rows.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from papf_companion.suite.run import RunTask, run_task

Result = dict[str, Any]
OnDone = Callable[[Result], None]

RAY_LOCAL_OBJECT_STORE_BYTES = 80 * 1024 * 1024
"""A local Ray's object store: the results are small rows, so the smallest Ray accepts will do
(Ray's default takes 30 % of the machine's memory)."""


def run_tasks(tasks: Sequence[RunTask], *, workers: int, ray_address: str | None = None,
              on_done: OnDone | None = None) -> list[Result]:
    """Run every task; results in the order of `tasks`. `on_done` sees each as it finishes."""
    if ray_address:
        return _run_ray(tasks, workers, ray_address, on_done)
    return _run_pool(tasks, workers, on_done)


def _run_pool(tasks: Sequence[RunTask], workers: int, on_done: OnDone | None) -> list[Result]:
    results: list[Result | None] = [None] * len(tasks)
    if workers <= 1:
        for i, t in enumerate(tasks):
            results[i] = run_task(t)
            if on_done:
                on_done(results[i])  # type: ignore[arg-type]
        return results  # type: ignore[return-value]
    ctx = multiprocessing.get_context("spawn")  # no forked asyncio or matplotlib state
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        pending = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = pending.pop(fut)
                    results[i] = fut.result()
                    if on_done:
                        on_done(results[i])  # type: ignore[arg-type]
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise
    return results  # type: ignore[return-value]


def ray_init_kwargs(address: str, workers: int) -> dict[str, Any]:
    """How to start or join Ray: `auto` starts a small local Ray, anything else is a cluster's
    address (`ray://HEAD:10001` for a Ray client, or `HEAD:6379` from a node of the cluster)."""
    if address == "auto":
        return {"num_cpus": max(1, workers), "include_dashboard": False,
                "object_store_memory": RAY_LOCAL_OBJECT_STORE_BYTES, "log_to_driver": False,
                "configure_logging": False}
    return {"address": address, "log_to_driver": False, "configure_logging": False}


def _run_ray(tasks: Sequence[RunTask], workers: int, address: str,
             on_done: OnDone | None) -> list[Result]:
    try:
        import ray
    except ImportError:
        from papf_companion.config.errors import ConfigError

        raise ConfigError("--ray", "", "Ray is not installed",
                          "pip install 'papf-companion[cluster]'") from None
    started = not ray.is_initialized()
    if started:
        ray.init(**ray_init_kwargs(address, workers))
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_task)
        refs = {remote.remote(t): i for i, t in enumerate(tasks)}
        results: list[Result | None] = [None] * len(tasks)
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                results[refs[ref]] = ray.get(ref)
                if on_done:
                    on_done(results[refs[ref]])  # type: ignore[arg-type]
        return results  # type: ignore[return-value]
    finally:
        if started:
            ray.shutdown()
