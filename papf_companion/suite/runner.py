"""Running a suite's runs in parallel: a local process pool, or Ray tasks on a cluster.

Every run is independent and deterministic (lockstep: its outcome depends on the scenario, the
seed and the config, never on the machine), so results come back in any order and are put back
in the suite's order; a Ray run and a process-pool run of the same suite give the same rows.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from papf_companion.suite.run import RunTask, run_task

Result = dict[str, Any]
OnDone = Callable[[Result], None]

WORKER_STOP_S = 15.0
"""How long a stopped worker has to take its run's simulator down before it is killed."""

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
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        pending = {pool.submit(_worker_task, t): i for i, t in enumerate(tasks)}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                i = pending.pop(fut)
                results[i] = fut.result()
                if on_done:
                    on_done(results[i])  # type: ignore[arg-type]
    except BaseException:
        # Ctrl-C, SIGTERM or a failure here: the runs still going would otherwise go on (and
        # start the queued ones) after the suite has gone, each with its simulator
        _stop_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return results  # type: ignore[return-value]


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and stop every worker; each takes its simulator down."""
    pool.shutdown(wait=False, cancel_futures=True)
    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    for child in children:
        child.join(WORKER_STOP_S)
        if child.is_alive():
            child.kill()
            child.join(WORKER_STOP_S)


def _worker_init(parent_pid: int) -> None:
    """A pool worker ends on SIGTERM (its run's `finally` stops the simulator on the way out),
    gets SIGTERM when the suite process dies however it dies (Linux: PR_SET_PDEATHSIG), and
    leaves Ctrl-C, which the terminal sends the whole process group, to the suite process."""
    signal.signal(signal.SIGTERM, _exit_on_signal)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        pr_set_pdeathsig = 1
        ctypes.CDLL(None).prctl(pr_set_pdeathsig, int(signal.SIGTERM))
    if os.getppid() != parent_pid:  # the suite died before the request took effect
        os._exit(128 + signal.SIGTERM)


def _exit_on_signal(signum: int, _frame: Any) -> None:
    raise SystemExit(128 + signum)


def _worker_task(task: RunTask) -> Result:
    """run_task in a pool worker. A SystemExit (SIGTERM) has unwound the run, simulator
    included, by the time it gets here; the pool would catch it and hand the worker the next
    task, so the worker leaves itself."""
    try:
        return run_task(task)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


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
        # ray.init installs its own SIGTERM handler in the driver, which ends the process at
        # once with a native stack dump; the suite's own (stop as on Ctrl-C) is put back
        previous = signal.getsignal(signal.SIGTERM)
        ray.init(**ray_init_kwargs(address, workers))
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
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
